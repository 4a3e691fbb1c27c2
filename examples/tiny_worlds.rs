//! The smallest worlds on which `paper` can fail, found by `verify` over every free
//! polyomino of up to `MAX_CELLS` cells (one factory in the corner, a free margin of one
//! cell), for 1 and 2 bots and radius 1 and 2. Prints the table of docs/FINDINGS.md and
//! saves each row's counterexample into `corpus/` (with `--save`).
//!
//! `cargo run --release --example tiny_worlds [-- MAX_CELLS [--save]]` (MAX_CELLS 1 to 7,
//! default 5; bad input is refused with exit status 2)
//!
//! With `--safe`, proves `safe` instead (issue 11): the same shapes with 2 and 3 bots at
//! radius 1 and 2, every order of every tick, no end `incomplete` (`--fail-incomplete`:
//! without faults, work given up is a failure), bot symmetry and partial-order reduction on
//! (`safe` is identity-free; it does not declare itself grid-equivariant, its parking cells
//! being taken in cell order, so `verify` leaves grid symmetry off and says so, and one
//! orientation of each free polyomino is checked), at most `--max-states N`
//! states a world (default 300,000), breadth-first and, where that is inconclusive, once
//! more depth-first (which finds failures deep in a large space, not shortest ones). Prints the verdicts per (bots, radius) and names every
//! world that is not proved; a counterexample would be a bug of `safe`, and is saved to
//! `corpus/` with `--save`.
//!
//! `cargo run --release --example tiny_worlds -- 6 --safe [--max-states N] [--save]
//! [--bots N] [--only tiny5-0,tiny5-11] [--threads N] [--memory-limit SIZE]` (`--bots`
//! and `--only` run part of the enumeration, to give the worlds left inconclusive a larger
//! `--max-states`; a search is also stopped, inconclusive, past `--memory-limit`, 4G by
//! default)

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;
use swarmcheck::controller::Safe;
use swarmcheck::verify::{Config, ScheduleSpace, Verdict, verify};
use swarmcheck::{Paper, Scenario};

type Shape = Vec<(i32, i32)>;

fn normalize(s: &[(i32, i32)]) -> Shape {
    let x0 = s.iter().map(|c| c.0).min().unwrap();
    let y0 = s.iter().map(|c| c.1).min().unwrap();
    let mut v: Shape = s.iter().map(|&(x, y)| (x - x0, y - y0)).collect();
    v.sort_unstable();
    v
}

/// The canonical form under rotations and reflections.
fn canonical(s: &[(i32, i32)]) -> Shape {
    let mut best: Option<Shape> = None;
    for r in 0..8 {
        let t: Shape = s
            .iter()
            .map(|&(x, y)| {
                let (x, y) = if r & 4 != 0 { (-x, y) } else { (x, y) };
                match r & 3 {
                    0 => (x, y),
                    1 => (-y, x),
                    2 => (-x, -y),
                    _ => (y, -x),
                }
            })
            .collect();
        let n = normalize(&t);
        if best.as_ref().is_none_or(|b| n < *b) {
            best = Some(n);
        }
    }
    best.unwrap()
}

/// Free polyominoes by size.
fn polyominoes(max: usize) -> Vec<Vec<Shape>> {
    let mut by_size = vec![Vec::new(), vec![vec![(0, 0)]]];
    for n in 2..=max {
        let mut seen = BTreeSet::new();
        for s in &by_size[n - 1] {
            for &(x, y) in s {
                for (dx, dy) in [(1, 0), (-1, 0), (0, 1), (0, -1)] {
                    let c = (x + dx, y + dy);
                    if s.contains(&c) {
                        continue;
                    }
                    let mut t = s.clone();
                    t.push(c);
                    seen.insert(canonical(&t));
                }
            }
        }
        by_size.push(seen.into_iter().collect());
    }
    by_size
}

fn map_of(s: &Shape) -> String {
    let w = s.iter().map(|c| c.0).max().unwrap() + 3;
    let h = s.iter().map(|c| c.1).max().unwrap() + 3;
    let mut out = String::new();
    for y in 0..h {
        for x in 0..w {
            out.push(if (x, y) == (0, 0) {
                'F'
            } else if s.contains(&(x - 1, y - 1)) {
                '#'
            } else {
                '.'
            });
        }
        out.push('\n');
    }
    out
}

fn tiny(name: &str, bots: u32, radius: u32, map: &str) -> Scenario {
    let text = format!(
        "name = \"{name}\"\nbots = {bots}\nradius = {radius}\n[shape]\nmap = \"\"\"\n{map}\"\"\"\n"
    );
    Scenario::from_toml("tiny.toml", &text, Path::new("."), name.to_string())
        .expect("a valid tiny world")
}

/// Which part of the `--safe` enumeration to run, and with what.
struct SafeRun {
    max_states: u64,
    save: bool,
    /// Only these bot counts (`--bots N`); all of 2 and 3 when empty.
    bots: Vec<u32>,
    /// Only these worlds (`--only tiny5-0,tiny5-11`); all when empty.
    only: Vec<String>,
    /// Search threads per world (`--threads N`).
    threads: usize,
    /// Bytes a search may hold (`--memory-limit SIZE`); past it the world is inconclusive.
    memory_limit: u64,
}

/// `safe` on every shape, 2 and 3 bots, radius 1 and 2.
fn prove_safe(shapes: &[Vec<Shape>], max: usize, run: &SafeRun) {
    let (max_states, save) = (run.max_states, run.save);
    let started = std::time::Instant::now();
    // (bots, radius) -> (holds, holds without reaching completion, inconclusive, counterexamples, states)
    type Row = (u32, u32, u32, u32, u64);
    let mut table: BTreeMap<(u32, u32), Row> = BTreeMap::new();
    let mut unproved = Vec::new();
    for (cells, list) in shapes.iter().enumerate().skip(1) {
        for (i, shape) in list.iter().enumerate() {
            let map = map_of(shape);
            for bots in 2..=3u32 {
                for radius in 1..=2u32 {
                    let name = format!("tiny{cells}-{i}");
                    if (!run.bots.is_empty() && !run.bots.contains(&bots))
                        || (!run.only.is_empty() && !run.only.contains(&name))
                    {
                        continue;
                    }
                    let s = tiny(&name, bots, radius, &map);
                    let cfg = Config {
                        schedule: ScheduleSpace::Permutations,
                        symmetry: true,
                        por: true,
                        max_states,
                        threads: run.threads,
                        memory_limit: run.memory_limit,
                        fail_incomplete: true,
                        ..Config::default()
                    };
                    let mut r = verify(&Safe, &s, &cfg);
                    let mut how = "";
                    if r.verdict == Verdict::Inconclusive {
                        // A breadth-first search reaches only the first levels of a large
                        // space; a depth-first one runs down single runs, and finds a
                        // failure deep in them if there is one (not a shortest one).
                        let deep = verify(
                            &Safe,
                            &s,
                            &Config {
                                dfs: true,
                                ..cfg.clone()
                            },
                        );
                        if deep.verdict != Verdict::Inconclusive {
                            r = deep;
                            how = " (depth-first)";
                        }
                    }
                    let row = table.entry((bots, radius)).or_default();
                    row.4 += r.states;
                    match r.verdict {
                        Verdict::Holds if r.complete_reached => row.0 += 1,
                        Verdict::Holds => {
                            row.1 += 1;
                            unproved.push(format!("{name} {bots} bots r{radius}: holds, but no reached state is complete"));
                        }
                        Verdict::Inconclusive => {
                            row.2 += 1;
                            unproved.push(format!(
                                "{name} {bots} bots r{radius}: inconclusive after {} states{}",
                                r.states,
                                if r.memory_limited {
                                    " (memory limit)"
                                } else {
                                    ""
                                }
                            ));
                        }
                        Verdict::Counterexample => {
                            row.3 += 1;
                            let path = match (&r.trace, save) {
                                (Some(t), true) => {
                                    swarmcheck::trace::save_to_corpus(t, Path::new("corpus"))
                                        .map(|p| p.display().to_string())
                                        .unwrap_or_else(|e| format!("(not saved: {e})"))
                                }
                                _ => "-".to_string(),
                            };
                            unproved.push(format!(
                                "{name} {bots} bots r{radius}: COUNTEREXAMPLE{how} {:?} after {} ticks -> {path}",
                                r.failure,
                                r.failure_depth.unwrap_or(0)
                            ));
                        }
                    }
                }
            }
        }
    }
    println!(
        "safe over {} shapes of 1..={max} cells, at most {max_states} states each, {:.0} s",
        shapes.iter().map(Vec::len).sum::<usize>(),
        started.elapsed().as_secs_f64()
    );
    println!(
        "| bots | radius | proved | holds, never complete | inconclusive | counterexamples | states |"
    );
    println!("|---|---|---|---|---|---|---|");
    for ((bots, radius), (p, v, i, c, st)) in &table {
        println!("| {bots} | {radius} | {p} | {v} | {i} | {c} | {st} |");
    }
    for u in &unproved {
        println!("- {u}");
    }
}

/// The command line. Bad input (an unparsable or out-of-range number, a `--safe` option
/// without `--safe`, a world `--only` names that the enumeration does not hold) is refused
/// with exit status 2 rather than ignored: a sweep that silently ran the defaults would be
/// reported as the one asked for.
#[derive(clap::Parser)]
#[command(
    about = "The smallest worlds on which `paper` can fail; with --safe, proves `safe` on them"
)]
struct Args {
    /// Shapes of up to this many cells.
    #[arg(default_value_t = 5, value_parser = clap::value_parser!(u64).range(1..=7))]
    max_cells: u64,
    /// Save each counterexample into corpus/.
    #[arg(long)]
    save: bool,
    /// Prove `safe` (2 and 3 bots) instead of searching for `paper`'s failures.
    #[arg(long)]
    safe: bool,
    /// At most this many states a world.
    #[arg(long, requires = "safe", default_value_t = 300_000,
          value_parser = clap::value_parser!(u64).range(1..))]
    max_states: u64,
    /// Only this bot count.
    #[arg(long, requires = "safe", value_parser = clap::value_parser!(u32).range(2..=3))]
    bots: Option<u32>,
    /// Only these worlds, by name (tiny5-0,tiny5-11).
    #[arg(long, requires = "safe", value_delimiter = ',')]
    only: Vec<String>,
    /// Search threads per world.
    #[arg(long, requires = "safe", default_value_t = 1,
          value_parser = clap::value_parser!(u64).range(1..=256))]
    threads: u64,
    /// What a search may hold (bytes, or with K, M, G, T), as `verify --memory-limit`; a
    /// world whose search would hold more is inconclusive.
    #[arg(long, requires = "safe", default_value = "4G",
          value_parser = swarmcheck::limits::parse_size)]
    memory_limit: u64,
}

fn main() {
    let args = <Args as clap::Parser>::parse();
    let (max, save) = (args.max_cells as usize, args.save);
    let shapes = polyominoes(max);
    if args.safe {
        let names: BTreeSet<String> = shapes
            .iter()
            .enumerate()
            .flat_map(|(cells, list)| (0..list.len()).map(move |i| format!("tiny{cells}-{i}")))
            .collect();
        if let Some(bad) = args.only.iter().find(|n| !names.contains(*n)) {
            eprintln!(
                "tiny_worlds: --only: no world '{bad}' among the shapes of up to {max} cells (tiny1-0 to tiny{max}-{})",
                shapes[max].len() - 1
            );
            std::process::exit(2);
        }
        let run = SafeRun {
            max_states: args.max_states,
            save,
            bots: args.bots.into_iter().collect(),
            only: args.only,
            threads: args.threads as usize,
            memory_limit: args.memory_limit,
        };
        prove_safe(&shapes, max, &run);
        return;
    }
    // (failure, radius) -> (cells, bots, shape index, map, trace ticks)
    let mut best: BTreeMap<(String, u32), (usize, u32, String, usize)> = BTreeMap::new();
    let mut runs = 0;
    let mut proved = 0;
    let mut inconclusive = 0;
    let started = std::time::Instant::now();
    for (cells, list) in shapes.iter().enumerate().skip(1) {
        for (i, shape) in list.iter().enumerate() {
            let map = map_of(shape);
            for bots in 1..=2u32 {
                for radius in 1..=2u32 {
                    let name = format!("tiny{cells}-{i}");
                    let s = tiny(&name, bots, radius, &map);
                    let cfg = Config {
                        schedule: ScheduleSpace::Permutations,
                        max_states: 300_000,
                        ..Config::default()
                    };
                    let r = verify(&Paper::default(), &s, &cfg);
                    runs += 1;
                    match r.verdict {
                        Verdict::Holds => proved += 1,
                        Verdict::Inconclusive => inconclusive += 1,
                        Verdict::Counterexample => {
                            let kind = r.failure.clone().unwrap();
                            let key = (kind, radius);
                            let t = r.trace.as_ref().unwrap();
                            let better = best.get(&key).is_none_or(|b| (cells, bots) < (b.0, b.1));
                            if better {
                                let path = if save {
                                    swarmcheck::trace::save_to_corpus(t, Path::new("corpus"))
                                        .map(|p| p.display().to_string())
                                        .unwrap_or_else(|e| format!("(not saved: {e})"))
                                } else {
                                    "-".to_string()
                                };
                                eprintln!("{key:?}: {name} bots {bots} -> {path}");
                                best.insert(key, (cells, bots, map.clone(), t.ticks.len()));
                            }
                        }
                    }
                }
            }
        }
    }
    println!(
        "{runs} runs over {} shapes of 1..={max} cells: {proved} proved, {inconclusive} inconclusive, {:.0} s",
        shapes.iter().map(Vec::len).sum::<usize>(),
        started.elapsed().as_secs_f64()
    );
    println!("| failure | radius | target cells | bots | trace ticks | world |");
    println!("|---|---|---|---|---|---|");
    for ((kind, radius), (cells, bots, map, ticks)) in &best {
        println!(
            "| {kind} | {radius} | {cells} | {bots} | {ticks} | `{}` |",
            map.trim_end().replace('\n', "/")
        );
    }
}
