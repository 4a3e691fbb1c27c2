//! The outcome table of a controller over many seeds: every spec in specs/, at sensing
//! radius 1, 2 and 3, with the scenario's own bot count and the shuffle schedule, judged by
//! the oracle in fast mode. Prints a Markdown table on stdout, with the median tick count.
//!
//!     cargo run --release --example outcomes -- [SEEDS]        (default 200)
//!     cargo run --release --example outcomes -- SEEDS bots     (1, 4, 16 bots at radius 2)
//!
//! Runs are independent, so they are spread over the machine's cores; the table is the same
//! whatever the thread count.

use std::collections::BTreeMap;
use std::path::Path;
use swarmcheck::engine::{Outcome, Sim};
use swarmcheck::fault::FaultPlan;
use swarmcheck::schedule::Shuffle;
use swarmcheck::{Paper, Scenario};

fn label(o: &Outcome) -> String {
    match o {
        Outcome::Violation { invariant, .. } => format!("violation: {invariant}"),
        other => other.name().to_string(),
    }
}

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .map_or(200, |s| s.parse().expect("SEEDS"));
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs");
    let mut specs: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    specs.sort();
    let by_bots = std::env::args().nth(2).is_some_and(|a| a == "bots");
    let mut jobs = Vec::new();
    for p in &specs {
        for k in [1, 2, 3] {
            let mut s = Scenario::load(p).unwrap();
            if by_bots {
                s.set_bots([1, 4, 16][k - 1]).unwrap();
            } else {
                s.radius = k as u32;
            }
            jobs.push(s);
        }
    }
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let results: Vec<(BTreeMap<String, u64>, u64)> = std::thread::scope(|scope| {
        let chunks: Vec<_> = (0..threads)
            .map(|k| {
                let jobs = &jobs;
                scope.spawn(move || {
                    let mut out = Vec::new();
                    for (i, s) in jobs.iter().enumerate().filter(|(i, _)| i % threads == k) {
                        let mut counts = BTreeMap::new();
                        let mut ticks = Vec::new();
                        for seed in 0..seeds {
                            let mut sim = Sim::new(
                                &Paper,
                                s,
                                Box::new(Shuffle::new(seed)),
                                FaultPlan::default(),
                                seed,
                            );
                            let o = sim.run(|_, _| {}).clone();
                            *counts.entry(label(&o)).or_insert(0) += 1;
                            ticks.push(sim.state.tick);
                        }
                        ticks.sort_unstable();
                        out.push((i, (counts, ticks[ticks.len() / 2])));
                    }
                    out
                })
            })
            .collect();
        let mut all: Vec<_> = chunks.into_iter().flat_map(|h| h.join().unwrap()).collect();
        all.sort_by_key(|(i, _)| *i);
        all.into_iter().map(|(_, c)| c).collect()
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
        "| spec | bots | radius | {} | median ticks |",
        cols.join(" | ")
    );
    println!("|---|---|---|{}---|", "---|".repeat(cols.len()));
    for (s, (counts, median)) in jobs.iter().zip(&results) {
        let other: u64 = counts
            .iter()
            .filter(|(k, _)| !cols.contains(&k.as_str()))
            .map(|(_, v)| v)
            .sum();
        assert_eq!(
            other, 0,
            "{}: outcomes outside the table: {counts:?}",
            s.name
        );
        let row: Vec<String> = cols
            .iter()
            .map(|c| counts.get(*c).copied().unwrap_or(0).to_string())
            .collect();
        println!(
            "| {} | {} | {} | {} | {median} |",
            s.name,
            s.bot_count(),
            s.radius,
            row.join(" | ")
        );
    }
}
