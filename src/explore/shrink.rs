//! Shrinking a failing run: delta debugging (Zeller and Hildebrandt's ddmin) over what a
//! trace is made of, keeping the same failure (same outcome; for a violation, the same
//! invariant).
//!
//! Stages, each starting from the smallest failing run so far:
//! 1. **bots**: drop the highest-numbered bots while the failure survives;
//! 2. **faults**: ddmin over the fault events;
//! 3. **decisions**: ddmin over the ticks whose recorded order is kept — every other tick
//!    gets the round-robin order;
//! 4. **shape**: ddmin over the target cells (a dropped one becomes a free cell), so the
//!    failure is shown on a smaller shape of the same grid;
//! 5. **activations**: ddmin over single activations (a dropped one is a bot lagging).
//!
//! Every candidate is an ordinary run (recorded orders, then round-robin), so the result
//! is an ordinary trace that `replay` reproduces. A run budget bounds the work.

use crate::controller::Controller;
use crate::engine::Outcome;
use crate::fault::{FaultEvent, FaultPlan};
use crate::scenario::Scenario;
use crate::schedule::{RoundRobin, Schedule};
use crate::trace::{self, Trace};
use crate::world::{BotId, CellId, Terrain};

/// What a failure is, for "the same failure".
pub fn failure_kind(o: &Outcome) -> Option<String> {
    match o {
        Outcome::Violation { invariant, .. } => Some(format!("violation: {invariant}")),
        // A wait-for cycle and a swarm that stopped moving are different failures: a
        // shrunk schedule that merely starves every bot must not pass for a cycle.
        Outcome::Deadlock { detail, .. } if detail.contains("cycle") => {
            Some("deadlock: wait-for cycle".into())
        }
        Outcome::Deadlock { .. } => Some("deadlock: no progress".into()),
        Outcome::Livelock => Some("livelock".into()),
        _ => None,
    }
}

/// How big a failing run is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Size {
    /// Ticks.
    pub ticks: u64,
    /// Bot activations.
    pub activations: u64,
    /// Ticks whose order is not the round-robin one.
    pub decisions: u64,
    /// Fault events.
    pub faults: u64,
    /// Bots.
    pub bots: u64,
    /// Target cells.
    pub targets: u64,
}

impl Size {
    /// The size of a trace.
    pub fn of(t: &Trace) -> Size {
        let mut rr = Vec::new();
        let mut decisions = 0;
        let mut activations = 0;
        for (i, tick) in t.ticks.iter().enumerate() {
            activations += tick.order.len() as u64;
            // The active set is at least the bots named; compare with round-robin over them.
            let mut active: Vec<BotId> = tick.order.to_vec();
            active.sort_unstable();
            RoundRobin.order(i as u64, &active, &mut rr);
            if rr != tick.order {
                decisions += 1;
            }
        }
        Size {
            ticks: t.ticks.len() as u64,
            activations,
            decisions,
            faults: t.faults.events().len() as u64,
            bots: t.scenario.starts.len() as u64,
            targets: t.scenario.arena.targets().len() as u64,
        }
    }
}

impl std::fmt::Display for Size {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "{} ticks, {} activations, {} non-round-robin decisions, {} faults, {} bots, {} target cells",
            self.ticks, self.activations, self.decisions, self.faults, self.bots, self.targets
        )
    }
}

/// What shrinking came to.
pub struct Shrunk {
    /// The shrunk trace (an ordinary trace: replay it).
    pub trace: Trace,
    /// The size of the input trace.
    pub before: Size,
    /// The size of the shrunk trace.
    pub after: Size,
    /// Candidate runs tried.
    pub runs: u64,
    /// Whether the budget ran out, so that some candidate went untried: the result is
    /// smaller, but not known to be 1-minimal.
    pub budget_spent: bool,
}

/// Per tick: `Some(order)` to play, `None` for round-robin.
struct Mixed(Vec<Option<Vec<BotId>>>);

impl Schedule for Mixed {
    fn name(&self) -> String {
        "shrunk".into()
    }
    fn order(&mut self, tick: u64, active: &[BotId], out: &mut Vec<BotId>) {
        match self.0.get(tick as usize) {
            Some(Some(o)) => {
                out.clear();
                out.extend(o.iter().copied().filter(|b| active.contains(b)));
            }
            _ => RoundRobin.order(tick, active, out),
        }
    }
}

struct Shrinker<'a, C: Controller> {
    ctrl: &'a C,
    kind: String,
    best: Trace,
    runs: u64,
    budget: u64,
    budget_spent: bool,
    progress: &'a dyn Fn(u64),
}

impl<C: Controller> Shrinker<'_, C> {
    /// Runs a candidate; if it fails the same way and is no longer than the best so far,
    /// it becomes the best.
    fn test(
        &mut self,
        scenario: &Scenario,
        orders: Vec<Option<Vec<BotId>>>,
        faults: Vec<FaultEvent>,
    ) -> bool {
        if self.runs >= self.budget {
            self.budget_spent = true;
            return false;
        }
        self.runs += 1;
        (self.progress)(self.runs);
        let seed = self.best.seed;
        let (_, mut t) = trace::record(
            self.ctrl,
            scenario,
            Box::new(Mixed(orders)),
            FaultPlan::new(faults),
            seed,
            self.best.check,
        );
        if failure_kind(&t.outcome).as_deref() != Some(self.kind.as_str())
            || t.ticks.len() > self.best.ticks.len()
        {
            return false;
        }
        t.schedule = format!("shrunk from {}", self.best.schedule);
        self.best = t;
        true
    }

    fn orders(&self) -> Vec<Option<Vec<BotId>>> {
        self.best
            .ticks
            .iter()
            .map(|t| Some(t.order.to_vec()))
            .collect()
    }
}

/// Zeller's ddmin: a 1-minimal subset of `items` for which `fails` holds (given that it
/// holds for all of them), stopping early when `fails` starts refusing (budget spent).
pub fn ddmin<T: Clone>(mut items: Vec<T>, mut fails: impl FnMut(&[T]) -> bool) -> Vec<T> {
    let mut n = 2usize;
    while items.len() >= 2 {
        let chunk = items.len().div_ceil(n);
        let parts: Vec<Vec<T>> = items.chunks(chunk).map(|c| c.to_vec()).collect();
        let mut reduced = false;
        for p in &parts {
            if fails(p) {
                items = p.clone();
                n = 2;
                reduced = true;
                break;
            }
        }
        if !reduced && parts.len() > 2 {
            for i in 0..parts.len() {
                let rest: Vec<T> = parts
                    .iter()
                    .enumerate()
                    .filter(|(j, _)| *j != i)
                    .flat_map(|(_, p)| p.clone())
                    .collect();
                if fails(&rest) {
                    items = rest;
                    n = (n - 1).max(2);
                    reduced = true;
                    break;
                }
            }
        }
        if !reduced {
            if n >= items.len() {
                break;
            }
            n = (2 * n).min(items.len());
        }
    }
    items
}

/// Shrinks a failing trace with at most `budget` candidate runs.
pub fn shrink<C: Controller>(ctrl: &C, t: &Trace, budget: u64) -> Result<Shrunk, String> {
    shrink_observed(ctrl, t, budget, &|_| {})
}

/// [`shrink`], telling `progress` the number of candidate runs so far after each one.
pub fn shrink_observed<C: Controller>(
    ctrl: &C,
    t: &Trace,
    budget: u64,
    progress: &dyn Fn(u64),
) -> Result<Shrunk, String> {
    let kind = failure_kind(&t.outcome)
        .ok_or_else(|| format!("the trace did not fail (outcome {})", t.outcome.name()))?;
    let before = Size::of(t);
    let mut s = Shrinker {
        ctrl,
        kind,
        best: t.clone(),
        runs: 0,
        budget,
        budget_spent: false,
        progress,
    };
    // Start from a re-run, so that every later comparison is with what this engine does.
    let orders = s.orders();
    let faults = t.faults.events().to_vec();
    if !s.test(&t.scenario.clone(), orders, faults) {
        return Err(
            "the trace does not fail the same way when re-run (replay it to see where it diverges)"
                .into(),
        );
    }

    // 1. Bots.
    loop {
        let n = s.best.scenario.starts.len();
        if n <= 1 {
            break;
        }
        let mut sc = s.best.scenario.clone();
        sc.starts.truncate(n - 1);
        let faults: Vec<FaultEvent> = s
            .best
            .faults
            .events()
            .iter()
            .copied()
            .filter(|f| (f.bot as usize) < n - 1)
            .collect();
        if !s.test(&sc, s.orders(), faults) {
            break;
        }
    }

    // 2. Faults.
    let all = s.best.faults.events().to_vec();
    if !all.is_empty() {
        let sc = s.best.scenario.clone();
        let orders = s.orders();
        if s.test(&sc, orders.clone(), vec![]) {
            // No fault is needed.
        } else {
            ddmin(all, |keep| s.test(&sc, orders.clone(), keep.to_vec()));
        }
    }

    // 3. Decisions: which ticks must keep their order.
    let ticks: Vec<usize> = (0..s.best.ticks.len()).collect();
    let sc = s.best.scenario.clone();
    let orders = s.orders();
    let faults = s.best.faults.events().to_vec();
    let mixed = |keep: &[usize]| {
        let mut o: Vec<Option<Vec<BotId>>> = vec![None; orders.len()];
        for &t in keep {
            o[t] = orders[t].clone();
        }
        o
    };
    if !s.test(&sc, mixed(&[]), faults.clone()) {
        ddmin(ticks, |keep| s.test(&sc, mixed(keep), faults.clone()));
    }

    // 4. Shape: which target cells must stay target.
    let targets: Vec<CellId> = s.best.scenario.arena.targets().to_vec();
    let sc = s.best.scenario.clone();
    let orders = s.orders();
    let faults = s.best.faults.events().to_vec();
    let with_targets = |keep: &[CellId]| {
        let a = &sc.arena;
        let terrain: Vec<Terrain> = (0..a.len())
            .map(|c| match a.terrain(c) {
                Terrain::Target if keep.binary_search(&c).is_err() => Terrain::Free,
                t => t,
            })
            .collect();
        let mut out = sc.clone();
        out.arena = crate::world::Arena::new(a.width(), a.height(), terrain);
        out
    };
    if targets.len() > 1 {
        ddmin(targets, |keep| {
            !keep.is_empty() && s.test(&with_targets(keep), orders.clone(), faults.clone())
        });
    }

    // 5. Activations: which single activations must happen.
    let sc = s.best.scenario.clone();
    let faults = s.best.faults.events().to_vec();
    let acts: Vec<(usize, BotId)> = s
        .best
        .ticks
        .iter()
        .enumerate()
        .flat_map(|(t, r)| r.order.iter().map(move |&b| (t, b)))
        .collect();
    let n_ticks = s.best.ticks.len();
    let from_acts = |keep: &[(usize, BotId)]| {
        let mut o: Vec<Option<Vec<BotId>>> = vec![Some(Vec::new()); n_ticks];
        for &(t, b) in keep {
            if let Some(v) = &mut o[t] {
                v.push(b);
            }
        }
        o
    };
    ddmin(acts, |keep| s.test(&sc, from_acts(keep), faults.clone()));

    let after = Size::of(&s.best);
    Ok(Shrunk {
        trace: s.best,
        before,
        after,
        runs: s.runs,
        budget_spent: s.budget_spent,
    })
}
