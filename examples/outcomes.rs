//! Outcome tables of controllers over many seeds: every spec in specs/, with the shuffle
//! schedule, judged by the oracle in fast mode. Prints Markdown tables on stdout: one row
//! per (spec, controller, bots, radius), with the outcome counts, the median makespan of the
//! completed runs, and how often each of the controller's named rules acted (summed).
//!
//!     cargo run --release --example outcomes -- [SEEDS] [OPTIONS]
//!
//! Options (each may be repeated or comma-separated):
//!
//!     --controller SPEC     paper, paper-literal, paper:give-way=off, raster, ... (default paper)
//!     --radius R            sensing radii (default 1,2,3)
//!     --bots N              bot counts (default: the scenario's own)
//!     --spec NAME           only these specs (file stems)
//!     --rules NAME          rule counters to show as columns (default rule4_substitutions,stuck_finishes)
//!
//! Examples: the radius table `-- 200 --controller paper,paper-literal`; the bot-count table
//! `-- 20 --radius 2 --bots 1,4,16`; an ablation `-- 200 --radius 2 --controller
//! paper,paper:patience=off,paper:give-way=off,paper:step-aside=off,paper:cautious=off`.
//!
//! Runs are independent, so they are spread over the machine's cores; the tables are the
//! same whatever the thread count.

use std::collections::BTreeMap;
use std::path::Path;
use swarmcheck::Scenario;
use swarmcheck::controller::{Builtin, Controller, builtin};
use swarmcheck::engine::{Outcome, Sim};
use swarmcheck::fault::FaultPlan;
use swarmcheck::schedule::Shuffle;

fn label(o: &Outcome) -> String {
    match o {
        Outcome::Violation { invariant, .. } => format!("violation: {invariant}"),
        other => other.name().to_string(),
    }
}

/// One row's results: outcome counts, makespans of completed runs, rule totals.
#[derive(Default)]
struct Row {
    counts: BTreeMap<String, u64>,
    makespans: Vec<u64>,
    rules: BTreeMap<String, u64>,
}

fn run_row<C: Controller>(ctrl: &C, s: &Scenario, seeds: u64) -> Row {
    let mut row = Row::default();
    for seed in 0..seeds {
        let mut sim = Sim::new(
            ctrl,
            s,
            Box::new(Shuffle::new(seed)),
            FaultPlan::default(),
            seed,
        );
        let o = sim.run(|_, _| {}).clone();
        if o == Outcome::Complete {
            row.makespans.push(sim.state.tick);
        }
        *row.counts.entry(label(&o)).or_insert(0) += 1;
        let t = sim.state.totals();
        for (n, v) in ctrl.tally_names().iter().zip(t.tally) {
            *row.rules.entry(n.to_string()).or_insert(0) += v;
        }
    }
    row.makespans.sort_unstable();
    row
}

fn run_spec(spec: &str, s: &Scenario, seeds: u64) -> Row {
    match builtin(spec).unwrap_or_else(|e| panic!("{e}")) {
        Builtin::Paper(p) => run_row(&p, s, seeds),
        Builtin::Baseline(b) => run_row(&b, s, seeds),
        Builtin::Safe(c) => run_row(&c, s, seeds),
    }
}

fn main() {
    let mut args = std::env::args().skip(1).peekable();
    let mut seeds = 200u64;
    let mut controllers: Vec<String> = Vec::new();
    let mut radii: Vec<u32> = Vec::new();
    let mut bots: Vec<u32> = Vec::new();
    let mut only: Vec<String> = Vec::new();
    let mut rule_cols: Vec<String> = Vec::new();
    while let Some(a) = args.next() {
        let mut list = |name: &str| -> Vec<String> {
            let v = args
                .next()
                .unwrap_or_else(|| panic!("{name} needs a value"));
            v.split(',').map(str::to_string).collect()
        };
        match a.as_str() {
            "--controller" => controllers.extend(list("--controller")),
            "--radius" => radii.extend(list("--radius").iter().map(|r| r.parse::<u32>().unwrap())),
            "--bots" => bots.extend(list("--bots").iter().map(|b| b.parse::<u32>().unwrap())),
            "--spec" => only.extend(list("--spec")),
            "--rules" => rule_cols.extend(list("--rules")),
            n => seeds = n.parse().expect("SEEDS"),
        }
    }
    // A controller spec with options contains commas: rejoin `a=b` pieces with their spec.
    let mut specs_c: Vec<String> = Vec::new();
    for c in controllers {
        match specs_c.last_mut() {
            Some(prev) if prev.contains(':') && c.contains('=') && !c.contains(':') => {
                prev.push(',');
                prev.push_str(&c);
            }
            _ => specs_c.push(c),
        }
    }
    if specs_c.is_empty() {
        specs_c.push("paper".into());
    }
    if radii.is_empty() {
        radii = vec![1, 2, 3];
    }
    if rule_cols.is_empty() {
        rule_cols = vec!["rule4_substitutions".into(), "stuck_finishes".into()];
    }
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs");
    let mut files: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .filter(|p| {
            only.is_empty()
                || only
                    .iter()
                    .any(|o| p.file_stem().is_some_and(|s| s == o.as_str()))
        })
        .collect();
    files.sort();
    let mut jobs: Vec<(String, Scenario)> = Vec::new();
    for p in &files {
        for c in &specs_c {
            let counts: Vec<Option<u32>> = if bots.is_empty() {
                vec![None]
            } else {
                bots.iter().copied().map(Some).collect()
            };
            for &n in &counts {
                for &r in &radii {
                    let mut s = Scenario::load(p).unwrap();
                    if let Some(n) = n {
                        s.set_bots(n).unwrap();
                    }
                    s.radius = r;
                    jobs.push((c.clone(), s));
                }
            }
        }
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let results: Vec<Row> = std::thread::scope(|scope| {
        let chunks: Vec<_> = (0..threads)
            .map(|k| {
                let jobs = &jobs;
                scope.spawn(move || {
                    jobs.iter()
                        .enumerate()
                        .filter(|(i, _)| i % threads == k)
                        .map(|(i, (c, s))| (i, run_spec(c, s, seeds)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        let mut all: Vec<_> = chunks.into_iter().flat_map(|h| h.join().unwrap()).collect();
        all.sort_by_key(|(i, _)| *i);
        all.into_iter().map(|(_, r)| r).collect()
    });
    let cols = [
        "complete",
        "violation: no-enclosure",
        "violation: no-unreachable-hole",
        "deadlock",
        "livelock",
        "incomplete",
        "timeout",
    ];
    println!(
        "| spec | controller | bots | radius | {} | median makespan | {} |",
        cols.join(" | "),
        rule_cols.join(" | ")
    );
    println!(
        "|---|---|---|---|{}---|{}",
        "---|".repeat(cols.len()),
        "---|".repeat(rule_cols.len())
    );
    for ((c, s), row) in jobs.iter().zip(&results) {
        let other: u64 = row
            .counts
            .iter()
            .filter(|(k, _)| !cols.contains(&k.as_str()))
            .map(|(_, v)| v)
            .sum();
        assert_eq!(
            other, 0,
            "{}: outcomes outside the table: {:?}",
            s.name, row.counts
        );
        let cells: Vec<String> = cols
            .iter()
            .map(|k| row.counts.get(*k).copied().unwrap_or(0).to_string())
            .collect();
        let median = row
            .makespans
            .get(row.makespans.len() / 2)
            .map_or("-".to_string(), |m| m.to_string());
        let rules: Vec<String> = rule_cols
            .iter()
            .map(|r| row.rules.get(r).map_or("-".into(), |v| v.to_string()))
            .collect();
        println!(
            "| {} | {c} | {} | {} | {} | {median} | {} |",
            s.name,
            s.bot_count(),
            s.radius,
            cells.join(" | "),
            rules.join(" | ")
        );
    }
}
