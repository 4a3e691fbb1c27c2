//! `swarmcheck bench`: construction quality (makespan against a lower bound, speedup,
//! efficiency, crowding, Amdahl's serial fraction, centre-out against the baselines) and
//! engine cost (bot activations per second, per-drop oracle cost against grid size).
//!
//! The runs themselves are deterministic; only the engine-cost figures are timings, taken
//! inside the process with `Instant` and reported as medians.

use super::fit;
use crate::controller::Controller;
use crate::engine::{Sim, State};
use crate::fault::FaultPlan;
use crate::oracle::{self, CheckMode, Oracle};
use crate::scenario::Scenario;
use crate::schedule::Shuffle;
use crate::world::{CellId, Pos};
use serde::Serialize;
use std::collections::{BTreeMap, VecDeque};
use std::path::Path;
use std::time::Instant;

/// A lower bound on the makespan (ticks until complete) of any run of `n` bots, whatever
/// the controller and the schedule.
///
/// Let `d(c)` be the length of a shortest path, in the empty world, from any loading cell to
/// any open cell N4-adjacent to target cell `c` (blocks only lengthen paths; bots never
/// shorten them). Delivering `c` takes a load, `d(c)` moves and a drop, each an activation
/// of the same bot in its own tick, and unless it is that bot's last delivery, `d(c)` moves
/// back to a loading cell. So:
/// - some bot needs at least `d(c) + 2` ticks for `c`: `T ≥ max_c d(c) + 2`;
/// - all bots together need at least `Σ_c (2·d(c) + 2)` activations, less the return
///   trips of at most `n` last deliveries (at most the `n` largest `d(c)`), and do at most
///   `n` activations a tick: `T ≥ ⌈(Σ_c (2·d(c) + 2) − Σ_{n largest} d(c)) / n⌉`.
///
/// The bound is the larger of the two.
pub fn lower_bound(s: &Scenario, n: u32) -> u64 {
    let d = stand_distances(s);
    if d.is_empty() {
        return 0;
    }
    let longest = d.iter().copied().max().unwrap_or(0) + 2;
    let mut sorted = d.clone();
    sorted.sort_unstable_by(|a, b| b.cmp(a));
    let total: u64 = d.iter().map(|&x| 2 * x + 2).sum();
    let saved: u64 = sorted.iter().take(n as usize).sum();
    let work = (total - saved).div_ceil(u64::from(n.max(1)));
    longest.max(work)
}

/// `d(c)` for every reachable target cell (see [`lower_bound`]).
pub fn stand_distances(s: &Scenario) -> Vec<u64> {
    let a = &s.arena;
    let mut dist = vec![u64::MAX; a.len() as usize];
    let mut q = VecDeque::new();
    for c in 0..a.len() {
        if a.is_loading(c) {
            dist[c as usize] = 0;
            q.push_back(c);
        }
    }
    while let Some(c) = q.pop_front() {
        for n in a.n4(c) {
            if a.is_open(n) && dist[n as usize] == u64::MAX {
                dist[n as usize] = dist[c as usize] + 1;
                q.push_back(n);
            }
        }
    }
    a.targets()
        .iter()
        .filter_map(|&c| {
            a.n4(c)
                .filter(|&n| a.is_open(n))
                .map(|n| dist[n as usize])
                .filter(|&x| x != u64::MAX)
                .min()
        })
        .collect()
}

/// The makespan of a set of runs: median and spread, over the completed ones.
#[derive(Clone, Debug, Serialize)]
pub struct Spread {
    /// Median over the completed runs (the mean of the middle two for an even count).
    pub median: f64,
    /// Shortest completed run.
    pub min: u64,
    /// Longest completed run.
    pub max: u64,
}

/// One (controller, bot count) cell of the bench.
#[derive(Clone, Debug, Serialize)]
pub struct Row {
    /// Bot count.
    pub bots: u32,
    /// Runs (seeds) at this bot count.
    pub runs: u64,
    /// Of those, how many completed the shape.
    pub completed: u64,
    /// How many runs ended in each outcome, so a row with no completed run says why.
    pub outcomes: BTreeMap<String, u64>,
    /// `None` when no run completed.
    pub makespan: Option<Spread>,
    /// The makespan lower bound at this bot count ([`lower_bound`]).
    pub lower_bound: u64,
    /// Median makespan over the lower bound: how far from the best any controller could do.
    pub makespan_over_lower_bound: Option<f64>,
    /// `T(1) / T(n)`, medians.
    pub speedup: Option<f64>,
    /// `speedup / n`.
    pub efficiency: Option<f64>,
    /// Bumps per target cell, over all runs: how much the bots get in each other's way.
    pub bumps_per_block: f64,
    /// Replans per target cell, over all runs.
    pub replans_per_block: f64,
}

#[derive(Clone, Debug, Serialize)]
/// One controller's bench on one scenario: a row per bot count.
pub struct ControllerBench {
    /// The controller's family name, as the ratios look it up.
    pub controller: String,
    /// One row per bot count, in the order given.
    pub rows: Vec<Row>,
    /// Amdahl's `s` from `T(n) = T(1)·(s + (1 − s)/n)` fitted by least squares (faer) over
    /// the bot counts with completed runs; `None` with fewer than two.
    pub serial_fraction: Option<f64>,
}

/// Centre-out (`paper`) makespan divided by a baseline's, per bot count (below 1: the
/// paper's placement is faster).
#[derive(Clone, Debug, Serialize)]
pub struct Ratio {
    /// Bot count.
    pub bots: u32,
    /// `paper` over `raster`; `None` unless both completed some run.
    pub paper_over_raster: Option<f64>,
    /// `paper` over `random-order`; `None` unless both completed some run.
    pub paper_over_random_order: Option<f64>,
}

#[derive(Clone, Debug, Serialize)]
/// One scenario's bench: every controller, and the ratios between them.
pub struct ScenarioBench {
    /// The scenario's name.
    pub scenario: String,
    /// Its target cells (blocks to place).
    pub targets: u64,
    /// Per controller, in the order given.
    pub controllers: Vec<ControllerBench>,
    /// Per bot count.
    pub ratios: Vec<Ratio>,
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(|a, b| a.total_cmp(b));
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

/// Runs one controller on one scenario for every bot count and `seeds` seeds (shuffle).
pub fn bench_controller<C: Controller>(
    ctrl: &C,
    s: &Scenario,
    bots: &[u32],
    seeds: u64,
) -> Result<ControllerBench, String> {
    bench_controller_observed(ctrl, s, bots, seeds, &|| {})
}

/// [`bench_controller`], telling `progress` after every finished run (for a progress bar).
pub fn bench_controller_observed<C: Controller>(
    ctrl: &C,
    s: &Scenario,
    bots: &[u32],
    seeds: u64,
    progress: &(dyn Fn() + Sync),
) -> Result<ControllerBench, String> {
    use rayon::prelude::*;
    let mut rows: Vec<Row> = Vec::new();
    for &n in bots {
        let mut sc = s.clone();
        sc.set_bots(n)
            .map_err(|e| format!("{}: --bots {n}: {e}", s.name))?;
        let results: Vec<(&'static str, u64, u64, u64)> = (0..seeds)
            .into_par_iter()
            .map(|seed| {
                let mut sim = Sim::new(
                    ctrl,
                    &sc,
                    Box::new(Shuffle::new(seed)),
                    FaultPlan::default(),
                    seed,
                );
                let o = sim.run(|_, _| {}).clone();
                let t = sim.state.totals();
                progress();
                (o.name(), sim.state.tick, t.bumps, t.replans)
            })
            .collect();
        let done: Vec<&(&str, u64, u64, u64)> =
            results.iter().filter(|r| r.0 == "complete").collect();
        let mut outcomes = BTreeMap::new();
        for r in &results {
            *outcomes.entry(r.0.to_string()).or_insert(0) += 1;
        }
        let blocks = (s.arena.targets().len() as f64) * results.len() as f64;
        let makespan = (!done.is_empty()).then(|| {
            let mut m: Vec<f64> = done.iter().map(|r| r.1 as f64).collect();
            Spread {
                median: median(&mut m),
                min: done.iter().map(|r| r.1).min().unwrap_or(0),
                max: done.iter().map(|r| r.1).max().unwrap_or(0),
            }
        });
        let lb = lower_bound(&sc, n);
        rows.push(Row {
            bots: n,
            runs: results.len() as u64,
            completed: done.len() as u64,
            outcomes,
            makespan_over_lower_bound: makespan.as_ref().map(|m| m.median / lb.max(1) as f64),
            makespan,
            lower_bound: lb,
            speedup: None,
            efficiency: None,
            bumps_per_block: results.iter().map(|r| r.2 as f64).sum::<f64>() / blocks,
            replans_per_block: results.iter().map(|r| r.3 as f64).sum::<f64>() / blocks,
        });
    }
    let t1 = rows
        .iter()
        .find(|r| r.bots == 1)
        .and_then(|r| r.makespan.as_ref())
        .map(|m| m.median);
    for r in &mut rows {
        if let (Some(t1), Some(m)) = (t1, &r.makespan) {
            let sp = t1 / m.median;
            r.speedup = Some(sp);
            r.efficiency = Some(sp / f64::from(r.bots));
        }
    }
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter_map(|r| r.makespan.as_ref().map(|m| (f64::from(r.bots), m.median)))
        .collect();
    let serial_fraction = (pts.len() >= 2).then(|| {
        let (n, t): (Vec<f64>, Vec<f64>) = pts.into_iter().unzip();
        fit::amdahl(&n, &t).0
    });
    Ok(ControllerBench {
        controller: ctrl.name().into(),
        rows,
        serial_fraction,
    })
}

/// The ratios of the `paper` controller's median makespan to each baseline's.
pub fn ratios(controllers: &[ControllerBench]) -> Vec<Ratio> {
    let get = |name: &str| controllers.iter().find(|c| c.controller == name);
    let Some(paper) = get("paper") else {
        return Vec::new();
    };
    let med = |c: Option<&ControllerBench>, n: u32| {
        c.and_then(|c| c.rows.iter().find(|r| r.bots == n))
            .and_then(|r| r.makespan.as_ref())
            .map(|m| m.median)
    };
    paper
        .rows
        .iter()
        .map(|r| {
            let p = r.makespan.as_ref().map(|m| m.median);
            let over = |b: Option<f64>| p.zip(b).map(|(p, b)| p / b);
            Ratio {
                bots: r.bots,
                paper_over_raster: over(med(get("raster"), r.bots)),
                paper_over_random_order: over(med(get("random-order"), r.bots)),
            }
        })
        .collect()
}

/// The world of the check-cost measurement: a square grid of `side` cells, a target square
/// of half the side in the middle, its centre filled out to a quarter of the side, and an
/// ordinary drop on the edge of the filled part. Returns the state and the drop cell.
pub fn check_world(side: u32) -> (State<crate::controller::paper::PaperMemory>, CellId) {
    let (lo, hi) = (side / 4, side - side / 4);
    let text = format!(
        "width = {side}\nheight = {side}\nmargin = {lo}\nbots = 1\n[shape]\npolygon = [[{lo},{lo}],[{hi},{lo}],[{hi},{hi}],[{lo},{hi}]]\n"
    );
    let s = Scenario::from_toml("bench.toml", &text, Path::new("."), "bench".into())
        .expect("a valid bench world");
    let mut st = State::new(&crate::Paper::DEFAULT, &s, 0);
    // A filled square round the middle of the target, and a drop beside it that must stay
    // a target cell: on small sides the target's last column is too close for side / 8.
    let last = s.arena.targets().iter().map(|&t| s.arena.pos(t).x).max();
    let c = side / 2;
    let r = (side / 8).min(last.unwrap_or(c).saturating_sub(c + 1));
    for y in c - r..=c + r {
        for x in c - r..=c + r {
            st.world.put_block(s.arena.id(Pos::new(x, y)));
        }
    }
    let d = s.arena.id(Pos::new(c + r + 1, c));
    assert!(
        s.arena.is_target(d) && !st.world.has_block(d),
        "bench world of side {side}: the drop cell is a free target cell"
    );
    st.world.put_block(d);
    (st, d)
}

#[derive(Clone, Debug, Serialize)]
/// The cost of judging one drop on a grid of one side.
pub struct CheckCost {
    /// Grid side in cells.
    pub side: u32,
    /// Nanoseconds per check on the fast path (median).
    pub fast_ns: f64,
    /// Nanoseconds per full search (median).
    pub full_ns: f64,
}

#[derive(Clone, Debug, Serialize)]
/// What the engine and the oracle cost, measured in this process (timings, so not deterministic).
pub struct EngineCost {
    /// Bot activations per second in single-threaded runs of the pentagram with 4 bots
    /// (median of 5 runs).
    pub activations_per_second: f64,
    /// Per grid side.
    pub check_cost: Vec<CheckCost>,
    /// Fitted exponent `e` of `cost = c·side^e` (least squares on logarithms, faer).
    pub fast_exponent: f64,
    /// Fitted exponent of the full check's cost in the side.
    pub full_exponent: f64,
}

/// Median time in nanoseconds of one call of `f`, over 7 batches of `reps` calls.
fn time_ns(reps: u32, mut f: impl FnMut()) -> f64 {
    let mut v: Vec<f64> = (0..7)
        .map(|_| {
            let t = Instant::now();
            for _ in 0..reps {
                f();
            }
            t.elapsed().as_nanos() as f64 / f64::from(reps)
        })
        .collect();
    median(&mut v)
}

/// Measures the engine on `pentagram` (activations per second) and the per-drop check on square worlds of each side.
pub fn engine_cost(pentagram: &Scenario, sides: &[u32]) -> EngineCost {
    let mut rates: Vec<f64> = (0..5)
        .map(|seed| {
            let t = Instant::now();
            let mut sim = Sim::new(
                &crate::Paper::DEFAULT,
                pentagram,
                Box::new(Shuffle::new(seed)),
                FaultPlan::default(),
                seed,
            );
            sim.run(|_, _| {});
            sim.state.totals().activations as f64 / t.elapsed().as_secs_f64()
        })
        .collect();
    let activations_per_second = median(&mut rates);
    let mut check_cost = Vec::new();
    for &side in sides {
        let (st, d) = check_world(side);
        let mut fast = Oracle::new(CheckMode::Fast);
        fast.after_drop(&st, 0, d); // verifies the world; later drops take the fast path
        let fast_ns = time_ns(20_000, || {
            std::hint::black_box(fast.after_drop(std::hint::black_box(&st), 0, d));
        });
        let full_reps = (4_000_000 / (side * side)).clamp(2, 2_000);
        let full_ns = time_ns(full_reps, || {
            std::hint::black_box(oracle::full_check(std::hint::black_box(&st), Some((0, d))));
        });
        check_cost.push(CheckCost {
            side,
            fast_ns,
            full_ns,
        });
    }
    let x: Vec<f64> = check_cost.iter().map(|c| f64::from(c.side)).collect();
    let fast: Vec<f64> = check_cost.iter().map(|c| c.fast_ns).collect();
    let full: Vec<f64> = check_cost.iter().map(|c| c.full_ns).collect();
    EngineCost {
        activations_per_second,
        fast_exponent: fit::power_law(&x, &fast).1,
        full_exponent: fit::power_law(&x, &full).1,
        check_cost,
    }
}

/// Everything `bench` reports: per scenario and controller, and the engine's cost. Kept
/// here rather than in the CLI so the text, the JSON and the charts cannot disagree.
#[derive(Clone, Debug, Serialize)]
pub struct BenchReport {
    /// Per scenario, in the order given.
    pub scenarios: Vec<ScenarioBench>,
    /// The engine's cost.
    pub engine: EngineCost,
    /// The scenario the engine's cost was taken on (4 bots).
    #[serde(skip)]
    pub engine_scenario: String,
}

impl BenchReport {
    /// The report as one JSON object: `scenarios` and `engine`.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(
            &serde_json::json!({"scenarios": self.scenarios, "engine": self.engine}),
        )
        .expect("the bench report serializes")
    }

    /// The report as tables, for people. A row where no run completed says how its runs
    /// ended instead of leaving a bare `0/N`.
    pub fn text(&self) -> String {
        use std::fmt::Write;
        let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.2}"));
        let mut out = String::new();
        for sb in &self.scenarios {
            let _ = writeln!(out, "{} ({} target cells)", sb.scenario, sb.targets);
            for c in &sb.controllers {
                let _ = writeln!(
                    out,
                    "  {}: serial fraction {}",
                    c.controller,
                    f(c.serial_fraction)
                );
                let _ = writeln!(
                    out,
                    "    bots  done  makespan (median [min..max])  lower bound  /bound  speedup  efficiency  bumps/block  replans/block"
                );
                for r in &c.rows {
                    let m = r.makespan.as_ref().map_or("-".to_string(), |m| {
                        format!("{:.0} [{}..{}]", m.median, m.min, m.max)
                    });
                    let _ = writeln!(
                        out,
                        "    {:>4}  {:>2}/{:<2} {:>27}  {:>11}  {:>6}  {:>7}  {:>10}  {:>11.2}  {:>13.2}",
                        r.bots,
                        r.completed,
                        r.runs,
                        m,
                        r.lower_bound,
                        f(r.makespan_over_lower_bound),
                        f(r.speedup),
                        f(r.efficiency),
                        r.bumps_per_block,
                        r.replans_per_block
                    );
                    if r.completed == 0 {
                        let why: Vec<String> =
                            r.outcomes.iter().map(|(o, n)| format!("{n} {o}")).collect();
                        let _ = writeln!(
                            out,
                            "          none of {} runs completed: {}",
                            r.runs,
                            why.join(", ")
                        );
                    }
                }
            }
            for r in &sb.ratios {
                let _ = writeln!(
                    out,
                    "  {} bots: paper/raster {}, paper/random-order {}",
                    r.bots,
                    f(r.paper_over_raster),
                    f(r.paper_over_random_order)
                );
            }
        }
        let e = &self.engine;
        let _ = writeln!(
            out,
            "engine: {:.0} bot activations per second ({}, 4 bots)",
            e.activations_per_second, self.engine_scenario
        );
        for c in &e.check_cost {
            let _ = writeln!(
                out,
                "  check at side {:>5}: fast {:>10.1} ns, full {:>14.1} ns",
                c.side, c.fast_ns, c.full_ns
            );
        }
        let _ = writeln!(
            out,
            "  fitted exponent in grid side: fast {:.2}, full {:.2}",
            e.fast_exponent, e.full_exponent
        );
        out
    }

    /// The charts, as (file name, SVG): the makespan against bots per scenario, and the
    /// per-drop check cost against the grid side.
    pub fn charts(&self) -> Vec<(String, String)> {
        use super::svg::{Series, chart};
        let mut out = Vec::new();
        for sb in &self.scenarios {
            let mut series: Vec<Series> = sb
                .controllers
                .iter()
                .map(|c| Series {
                    name: c.controller.clone(),
                    points: c
                        .rows
                        .iter()
                        .filter_map(|r| r.makespan.as_ref().map(|m| (f64::from(r.bots), m.median)))
                        .collect(),
                    dashed: false,
                })
                .collect();
            if let Some(c) = sb.controllers.first() {
                series.push(Series {
                    name: "lower bound".into(),
                    points: c
                        .rows
                        .iter()
                        .map(|r| (f64::from(r.bots), r.lower_bound as f64))
                        .collect(),
                    dashed: true,
                });
            }
            let svg = chart(
                &format!("{}: makespan against bots", sb.scenario),
                "bots",
                "ticks (median)",
                &series,
            );
            out.push((format!("makespan-{}.svg", sb.scenario), svg));
        }
        let e = &self.engine;
        let pts = |f: fn(&CheckCost) -> f64| {
            e.check_cost
                .iter()
                .map(|c| (f64::from(c.side), f(c)))
                .collect()
        };
        let series = vec![
            Series {
                name: format!("full (e = {:.2})", e.full_exponent),
                points: pts(|c| c.full_ns),
                dashed: false,
            },
            Series {
                name: format!("fast (e = {:.2})", e.fast_exponent),
                points: pts(|c| c.fast_ns),
                dashed: false,
            },
        ];
        out.push((
            "check-cost.svg".into(),
            chart(
                "per-drop check cost",
                "grid side (cells)",
                "ns per check (median)",
                &series,
            ),
        ));
        out
    }
}

#[cfg(test)]
mod tests {
    /// Every side `bench --sides` accepts builds a world whose blocks and drop cell are all
    /// free target cells (side 8 once put the drop cell off the target).
    #[test]
    fn check_worlds_put_blocks_on_targets_only() {
        for side in (8..=48).chain([100, 257]) {
            let (st, d) = super::check_world(side);
            assert!(st.world.arena.is_target(d), "side {side}");
            for c in st.world.blocks().ones() {
                assert!(
                    st.world.arena.is_target(c as u32),
                    "side {side}: block on {c}"
                );
            }
        }
    }
}
