//! Verdicts and what backs them: counts, coverage, figures, and the counterexample as an
//! ordinary trace (rebuilt by replaying the decision path through `engine::step`).

use super::Config;
use super::checker::{FailureKind, Params, Search, core_cycles, path};
use super::model::{Node, successors};
use crate::controller::Controller;
use crate::engine::{Event, Outcome, State};
use crate::fault::{FaultEvent, FaultPlan};
use crate::scenario::Scenario;
use crate::trace::{Ticks, Trace, fingerprint};
use crate::world::Pos;
use serde_json::json;
use std::collections::BTreeMap;

#[derive(Clone, Debug, PartialEq, Eq)]
/// What the exploration proved.
pub enum Verdict {
    /// Every reachable state within the bound keeps every invariant and none is stuck.
    Holds,
    /// A failure is reachable: the trace reaches it.
    Counterexample,
    /// The state limit stopped the search first: nothing is proved.
    Inconclusive,
}

impl Verdict {
    /// The verdict's name, as JSON and text print it.
    pub fn name(&self) -> &'static str {
        match self {
            Verdict::Holds => "holds",
            Verdict::Counterexample => "counterexample",
            Verdict::Inconclusive => "inconclusive",
        }
    }
}

/// A cycle of states without progress (no drop), which the progress judge can end only by
/// its bounds: a livelock under a schedule that keeps to the cycle.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Livelock {
    /// Distinct cores in the cycle's component.
    pub states: usize,
    /// Ticks from the initial state to the first state of the component reached.
    pub prefix: u32,
}

#[derive(Clone, Debug)]
/// Everything a verification found.
pub struct Report {
    /// The scenario's name.
    pub scenario: String,
    /// The controller spec.
    pub controller: String,
    /// The settings.
    pub config: Config,
    /// Whether bot symmetry reduction was applied.
    pub symmetric: bool,
    /// The grid symmetries the keys were reduced by (none: no grid reduction).
    pub grid_symmetries: Vec<String>,
    /// The tick bound.
    pub max_ticks: u64,
    /// The verdict.
    pub verdict: Verdict,
    /// What failed: an outcome class (`violation:no-enclosure`, `deadlock`, `livelock`) or
    /// `stuck` (a reachable state in which no decision changes anything).
    pub failure: Option<String>,
    /// The counterexample, as an ordinary trace.
    pub trace: Option<Trace>,
    /// The first possible livelock as a trace: the shortest way into the cycle, then the
    /// cycle repeated until the engine's own bounds end the run.
    pub livelock_trace: Option<Trace>,
    /// Ticks to the failure (the trace may go on: a stuck state is followed until the
    /// engine's own bounds end the run).
    pub failure_depth: Option<u32>,
    /// Distinct states.
    pub states: u64,
    /// Transitions.
    pub transitions: u64,
    /// The deepest state's depth.
    pub max_depth: u32,
    /// Whether some state at the tick bound was reached (a *holds* is then bounded by it;
    /// otherwise every reachable state was explored).
    pub bounded: bool,
    /// How often each kind of terminal state was reached.
    pub terminals: BTreeMap<String, u64>,
    /// Per target cell, whether some reached state fills it.
    pub coverage: Vec<(Pos, bool)>,
    /// Whether a complete state is reachable.
    pub complete_reached: bool,
    /// Possible livelock cycles.
    pub livelocks: Vec<Livelock>,
    /// Wall-clock seconds (not part of the verdict).
    pub seconds: f64,
    /// Memory per state.
    pub bytes_per_state: f64,
    /// The largest frontier.
    pub peak_frontier: usize,
    /// Every state's key, when asked for.
    pub keys: Option<Vec<u128>>,
    /// With `collect_keys` in an unreduced search: the reached states' canonical keys under
    /// bot symmetry, sorted.
    pub sym_keys: Option<Vec<u128>>,
    /// The same under the arena's grid symmetries.
    pub grid_keys: Option<Vec<u128>>,
    /// The same under both.
    pub sym_grid_keys: Option<Vec<u128>>,
    /// Whether the memory limit (rather than the state limit) stopped the search.
    pub memory_limited: bool,
    /// What the user should know about the settings.
    pub notes: Vec<String>,
    /// With `explore`: the explored graph as a self-contained HTML page.
    pub explore_html: Option<String>,
}

impl Report {
    /// Exit status: 0 holds (or inconclusive), 1 a counterexample.
    pub fn exit_code(&self) -> i32 {
        match self.verdict {
            Verdict::Counterexample => 1,
            _ => 0,
        }
    }

    /// Exploration speed.
    pub fn states_per_second(&self) -> f64 {
        self.states as f64 / self.seconds.max(1e-9)
    }

    /// A *holds* that no reached state completes: true of a controller that never finishes
    /// too, so it is flagged.
    pub fn vacuous(&self) -> bool {
        self.verdict == Verdict::Holds && !self.complete_reached
    }

    /// The report as JSON.
    pub fn to_json(&self) -> serde_json::Value {
        let cov: Vec<_> = self
            .coverage
            .iter()
            .map(|(p, f)| json!({"x": p.x, "y": p.y, "filled": f}))
            .collect();
        json!({
            "scenario": self.scenario,
            "controller": self.controller,
            "schedule": self.config.schedule,
            "faults": self.config.faults,
            "fault_kinds": self.config.fault_kinds.names(),
            "fail_incomplete": self.config.fail_incomplete,
            "symmetry": self.symmetric,
            "grid_symmetries": self.grid_symmetries,
            "por": self.config.por,
            "search": if self.config.dfs { "dfs" } else { "bfs" },
            "threads": self.config.threads,
            "seed": self.config.seed,
            "max_ticks": self.max_ticks,
            "verdict": self.verdict.name(),
            "failure": self.failure,
            "failure_depth": self.failure_depth,
            "trace_ticks": self.trace.as_ref().map(|t| t.ticks.len()),
            "trace_outcome": self.trace.as_ref().map(|t| t.outcome.name()),
            "states": self.states,
            "transitions": self.transitions,
            "max_depth": self.max_depth,
            "bounded": self.bounded,
            "terminals": self.terminals,
            "complete_reached": self.complete_reached,
            "vacuous": self.vacuous(),
            "targets_covered": self.coverage.iter().filter(|c| c.1).count(),
            "targets": self.coverage.len(),
            "coverage": cov,
            "livelock_trace_ticks": self.livelock_trace.as_ref().map(|t| t.ticks.len()),
            "possible_livelocks": self.livelocks.iter().map(|l| json!({"states": l.states, "prefix_ticks": l.prefix})).collect::<Vec<_>>(),
            "seconds": self.seconds,
            "states_per_second": self.states_per_second(),
            "bytes_per_state": self.bytes_per_state,
            "peak_frontier": self.peak_frontier,
            "notes": self.notes,
        })
    }

    /// The report as text.
    pub fn text(&self) -> String {
        use std::fmt::Write;
        let mut s = String::new();
        let _ = write!(s, "{}", self.verdict.name());
        match self.verdict {
            Verdict::Holds => {
                if self.bounded {
                    let _ = write!(s, " up to {} ticks", self.max_ticks);
                } else {
                    let _ = write!(s, " (every reachable state explored)");
                }
                if self.vacuous() {
                    let _ = write!(s, "; VACUOUS: no reached state is complete");
                }
            }
            Verdict::Counterexample => {
                let _ = write!(
                    s,
                    ": {} after {} ticks",
                    self.failure.as_deref().unwrap_or("?"),
                    self.failure_depth.unwrap_or(0)
                );
            }
            Verdict::Inconclusive => {
                let limit = if self.memory_limited {
                    "memory"
                } else {
                    "state"
                };
                let _ = write!(s, ": the {limit} limit stopped the search");
            }
        }
        let _ = writeln!(s);
        let _ = writeln!(
            s,
            "  {} states, {} transitions, depth {}, {:.2} s, {:.0} states/s, {:.0} bytes/state",
            self.states,
            self.transitions,
            self.max_depth,
            self.seconds,
            self.states_per_second(),
            self.bytes_per_state
        );
        let covered = self.coverage.iter().filter(|c| c.1).count();
        let _ = writeln!(
            s,
            "  coverage: {covered}/{} target cells filled in some state; complete {}",
            self.coverage.len(),
            if self.complete_reached {
                "reached"
            } else {
                "never reached"
            }
        );
        if !self.terminals.is_empty() {
            let t: Vec<String> = self
                .terminals
                .iter()
                .map(|(k, v)| format!("{k} {v}"))
                .collect();
            let _ = writeln!(s, "  terminal states: {}", t.join(", "));
        }
        if !self.livelocks.is_empty() {
            let _ = writeln!(
                s,
                "  possible livelocks: {} cycles of states without a drop (largest {} states)",
                self.livelocks.len(),
                self.livelocks.iter().map(|l| l.states).max().unwrap_or(0)
            );
        }
        if self.symmetric || !self.grid_symmetries.is_empty() {
            let mut applied = Vec::new();
            if self.symmetric {
                applied.push("bots".to_string());
            }
            if !self.grid_symmetries.is_empty() {
                applied.push(format!("grid ({})", self.grid_symmetries.join(", ")));
            }
            let _ = writeln!(s, "  symmetries applied: {}", applied.join("; "));
        }
        for n in &self.notes {
            let _ = writeln!(s, "  note: {n}");
        }
        s
    }
}

/// Replays the decision path to state `idx` through the engine, recording a trace; a stuck
/// state is then followed, every active bot acting in id order, until the engine ends the
/// run (its deadlock bound, at the latest its tick limit).
fn rebuild<C: Controller>(
    ctrl: &C,
    scenario: &Scenario,
    cfg: &Config,
    p: &Params,
    decisions: &[u32],
) -> Trace {
    let mut node = Node {
        state: Box::new(State::new(ctrl, scenario, cfg.seed)),
        faults_left: cfg.faults,
    };
    let mut buf = Vec::new();
    let initial = fingerprint(ctrl, &node.state, &mut buf);
    let mut ticks = Ticks::default();
    let mut faults = Vec::new();
    for &d in decisions {
        if node.state.outcome.is_some() {
            break;
        }
        let t = node.state.tick;
        let mut succs = successors(ctrl, &node, &p.space);
        let s = succs.swap_remove(d as usize);
        faults.extend(s.decision.faults.iter().map(|&(bot, kind)| FaultEvent {
            tick: t,
            bot,
            kind,
        }));
        ticks.push(
            &s.decision.order,
            &s.events,
            fingerprint(ctrl, &s.node.state, &mut buf),
        );
        node = s.node;
    }
    let mut oracle = crate::oracle::Oracle::new(cfg.check);
    let mut events: Vec<Event> = Vec::new();
    while node.state.outcome.is_none() {
        events.clear();
        let order = node.state.active_ids();
        crate::engine::step(ctrl, &mut node.state, &[], &order, &mut events, &mut oracle);
        ticks.push(&order, &events, fingerprint(ctrl, &node.state, &mut buf));
    }
    Trace {
        scenario: scenario.clone(),
        controller: ctrl.spec(),
        seed: cfg.seed,
        schedule: format!(
            "verify:{}:{}",
            if cfg.dfs { "dfs" } else { "bfs" },
            match cfg.schedule {
                super::ScheduleSpace::Permutations => "permutations",
                super::ScheduleSpace::Subsets => "subsets",
            }
        ),
        check: cfg.check,
        faults: FaultPlan::new(faults),
        initial,
        ticks,
        outcome: node.state.outcome.clone().unwrap_or(Outcome::Timeout),
    }
}

pub(super) fn build<C: Controller>(
    ctrl: &C,
    scenario: &Scenario,
    cfg: &Config,
    p: &Params,
    mut s: Search,
    seconds: f64,
    notes: Vec<String>,
) -> Report {
    let arena = &scenario.arena;
    let coverage = arena
        .targets()
        .iter()
        .map(|&c| (arena.pos(c), s.covered.contains(c as usize)))
        .collect();
    let (verdict, failure, trace, failure_depth) = match &s.failure {
        Some((idx, kind)) => {
            let decisions = path(&s.recs, *idx);
            let trace = rebuild(ctrl, scenario, cfg, p, &decisions);
            let name = match kind {
                FailureKind::Outcome(c) => c.clone(),
                FailureKind::StuckState => "stuck".to_string(),
            };
            (
                Verdict::Counterexample,
                Some(name),
                Some(trace),
                Some(decisions.len() as u32),
            )
        }
        None if s.hit_state_limit || s.hit_memory_limit.is_some() => {
            (Verdict::Inconclusive, None, None, None)
        }
        None => (Verdict::Holds, None, None, None),
    };
    let livelocks = if verdict == Verdict::Holds {
        core_cycles(&s)
            .iter()
            .map(|c| Livelock {
                states: c.len(),
                prefix: c
                    .iter()
                    .map(|&k| s.recs[s.core_rep[k as usize] as usize].depth)
                    .min()
                    .unwrap_or(0),
            })
            .collect()
    } else {
        Vec::new()
    };
    let livelock_trace = if verdict == Verdict::Holds {
        core_cycles(&s)
            .first()
            .and_then(|c| livelock_decisions(ctrl, scenario, cfg, p, &s, c))
            .map(|d| rebuild(ctrl, scenario, cfg, p, &d))
    } else {
        None
    };
    let states = s.recs.len() as u64;
    let mut canon = std::mem::take(&mut s.canon_keys).into_iter();
    let explore_html = s.graph.as_ref().map(|g| {
        let depths: Vec<u32> = s.recs.iter().map(|r| r.depth).collect();
        super::explore::html(
            &format!("{} ({})", scenario.name, ctrl.spec()),
            g,
            s.failure.as_ref().map(|f| f.0),
            &depths,
        )
    });
    Report {
        livelock_trace,
        scenario: scenario.name.clone(),
        controller: ctrl.spec(),
        config: cfg.clone(),
        symmetric: p.canon.bots,
        grid_symmetries: p.canon.grid.iter().map(|g| g.0.to_string()).collect(),
        max_ticks: scenario.max_ticks,
        verdict,
        failure,
        trace,
        failure_depth,
        states,
        transitions: s.transitions,
        max_depth: s.max_depth,
        bounded: s.terminals.contains_key("timeout"),
        terminals: s.terminals,
        coverage,
        complete_reached: s.complete_reached,
        livelocks,
        seconds,
        bytes_per_state: s.stored_bytes as f64 / states.max(1) as f64,
        peak_frontier: s.peak_frontier,
        keys: s.keys,
        sym_keys: canon.next(),
        grid_keys: canon.next(),
        sym_grid_keys: canon.next(),
        explore_html,
        memory_limited: s.hit_memory_limit.is_some(),
        notes,
    }
}

/// The decisions of a way into the cycle `cores` (a component of the core graph) and
/// round it once, repeated to cover the tick bound: the prefix is the search's path to the
/// component's first core; the loop is found by a breadth-first search from that state
/// through states whose cores lie in the component, back to its core.
fn livelock_decisions<C: Controller>(
    ctrl: &C,
    scenario: &Scenario,
    cfg: &Config,
    p: &Params,
    s: &Search,
    cores: &[u32],
) -> Option<Vec<u32>> {
    use super::model::Keyer;
    use std::collections::{HashSet, VecDeque};
    let in_cycle: HashSet<u32> = cores.iter().copied().collect();
    let start = s.core_rep[cores[0] as usize];
    let prefix = path(&s.recs, start);
    let mut node = Node {
        state: Box::new(State::new(ctrl, scenario, cfg.seed)),
        faults_left: cfg.faults,
    };
    for &d in &prefix {
        node = successors(ctrl, &node, &p.space)
            .swap_remove(d as usize)
            .node;
    }
    let mut keyer = Keyer::default();
    let home = keyer.key(ctrl, &node, &p.canon).core;
    let mut seen = HashSet::new();
    let mut queue = VecDeque::from([(node, Vec::<u32>::new())]);
    let mut lap = None;
    'search: while let Some((n, ds)) = queue.pop_front() {
        for (i, sc) in successors(ctrl, &n, &p.space).into_iter().enumerate() {
            if sc.node.state.outcome.is_some() {
                continue;
            }
            let k = keyer.key(ctrl, &sc.node, &p.canon);
            let mut d2 = ds.clone();
            d2.push(i as u32);
            if k.core == home {
                lap = Some(d2);
                break 'search;
            }
            let inside = s.core_of.get(&k.core).is_some_and(|c| in_cycle.contains(c));
            if inside && seen.insert(k.full) && seen.len() < 1_000_000 {
                queue.push_back((sc.node, d2));
            }
        }
    }
    let lap = lap?;
    let mut out = prefix;
    let bound = scenario.max_ticks as usize;
    while out.len() < bound {
        out.extend_from_slice(&lap);
    }
    Some(out)
}
