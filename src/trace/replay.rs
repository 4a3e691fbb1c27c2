//! Replay and diff: re-running a trace from its embedded inputs and checking it reproduces
//! tick by tick, and comparing two traces.

use super::{Trace, event_lines, fingerprint, picture_from_events};
use crate::controller::Controller;
use crate::engine::{self, Outcome, State};
use crate::oracle::Oracle;
use crate::render;
use similar::TextDiff;

/// Where a replay first departs from its recording.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Divergence {
    /// The tick (`None`: the initial state already differs).
    pub tick: Option<u64>,
    /// What differs.
    pub what: String,
    /// The grid as recorded (rebuilt from the recorded events) and as re-run.
    pub expected: String,
    /// The re-run grid.
    pub actual: String,
    /// That tick's decision and events, as recorded and as re-run (empty when the
    /// divergence is not about one tick's events).
    pub expected_events: String,
    /// The tick's decision and events as re-run.
    pub actual_events: String,
}

impl Divergence {
    /// A unified diff of the expected and the actual grid (empty when they agree).
    pub fn grid_diff(&self) -> String {
        unified(&self.expected, &self.actual, "expected", "actual")
    }
    /// A unified diff of the tick's events (empty when they agree).
    pub fn event_diff(&self) -> String {
        unified(
            &self.expected_events,
            &self.actual_events,
            "expected",
            "actual",
        )
    }
}

/// A unified diff with three lines of context.
pub fn unified(a: &str, b: &str, ha: &str, hb: &str) -> String {
    TextDiff::from_lines(a, b)
        .unified_diff()
        .context_radius(3)
        .header(ha, hb)
        .to_string()
}

#[derive(Clone, Debug, PartialEq, Eq)]
/// What a replay found.
pub struct ReplayReport {
    /// Ticks re-run.
    pub ticks: u64,
    /// The re-run's outcome.
    pub outcome: Option<Outcome>,
    /// Where it departed from the recording, if it did.
    pub divergence: Option<Divergence>,
}

/// Re-runs `trace` with `ctrl` (which must be the controller it names), comparing the
/// fingerprint and the events of every tick; stops at the first difference. `observe` sees
/// the state after every tick.
pub fn replay<C: Controller>(
    ctrl: &C,
    trace: &Trace,
    observe: impl FnMut(&State<C::Memory>),
) -> ReplayReport {
    replay_checked(ctrl, trace, trace.check, observe)
}

/// [`replay`] with the oracle in `check` mode instead of the recorded one. The check mode
/// changes nothing but how a drop is proved safe, so a replay under the other mode that
/// matches tick for tick shows at once that the run is deterministic and that the fast
/// and full checks agree on every tick of it (the fuzz targets' use).
pub fn replay_checked<C: Controller>(
    ctrl: &C,
    trace: &Trace,
    check: crate::oracle::CheckMode,
    mut observe: impl FnMut(&State<C::Memory>),
) -> ReplayReport {
    let mut st = State::new(ctrl, &trace.scenario, trace.seed);
    let mut oracle = Oracle::new(check);
    let mut buf = Vec::new();
    let mut events = Vec::new();
    let diverge = |tick: Option<u64>, what: String, st: &State<C::Memory>| Divergence {
        tick,
        what,
        expected: picture_from_events(trace, tick),
        actual: render::ascii(st, &[]),
        expected_events: String::new(),
        actual_events: String::new(),
    };
    if fingerprint(ctrl, &st, &mut buf) != trace.initial {
        let d = diverge(None, "the initial state differs".into(), &st);
        return ReplayReport {
            ticks: 0,
            outcome: None,
            divergence: Some(d),
        };
    }
    for (t, rec) in trace.ticks.iter().enumerate() {
        let t = t as u64;
        if st.outcome.is_some() {
            let what = format!(
                "the run ended after tick {} but the recording goes on",
                t - 1
            );
            let d = diverge(Some(t - 1), what, &st);
            return ReplayReport {
                ticks: t,
                outcome: st.outcome.clone(),
                divergence: Some(d),
            };
        }
        events.clear();
        engine::step(
            ctrl,
            &mut st,
            trace.faults.at(t),
            rec.order,
            &mut events,
            &mut oracle,
        );
        observe(&st);
        let what = if events != rec.events {
            Some("the events differ".to_string())
        } else if fingerprint(ctrl, &st, &mut buf) != rec.fingerprint {
            Some("the state fingerprint differs".to_string())
        } else {
            None
        };
        if let Some(what) = what {
            let mut d = diverge(Some(t), what, &st);
            let a = &trace.scenario.arena;
            d.expected_events = super::tick_lines(a, t, rec.order, rec.events);
            d.actual_events = super::tick_lines(a, t, rec.order, &events);
            return ReplayReport {
                ticks: t + 1,
                outcome: st.outcome.clone(),
                divergence: Some(d),
            };
        }
    }
    let n = trace.ticks.len() as u64;
    let last = n.checked_sub(1);
    let divergence = match &st.outcome {
        None => Some(diverge(
            last,
            "the recording ends but the run goes on".into(),
            &st,
        )),
        Some(o) if *o != trace.outcome => Some(diverge(
            last,
            format!(
                "the outcome differs: recorded {}, re-run {}",
                trace.outcome.name(),
                o.name()
            ),
            &st,
        )),
        Some(_) => None,
    };
    ReplayReport {
        ticks: n,
        outcome: st.outcome.clone(),
        divergence,
    }
}

/// The first difference between two traces.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FirstDifference {
    /// The first tick that differs.
    pub tick: u64,
    /// `decisions` (the orders differ), `events`, `state` (fingerprints), or `length`.
    pub kind: &'static str,
    /// A diff of the grids after that tick.
    pub grids: String,
    /// A diff of the events around it.
    pub events: String,
}

/// Compares two traces tick by tick. `None` when they agree on every tick and the outcome.
pub fn diff(a: &Trace, b: &Trace) -> Option<FirstDifference> {
    let n = a.ticks.len().max(b.ticks.len());
    let mut first = None;
    for t in 0..n {
        let kind = match (a.ticks.get(t), b.ticks.get(t)) {
            (Some(x), Some(y)) if x.order != y.order => "decisions",
            (Some(x), Some(y)) if x.events != y.events => "events",
            (Some(x), Some(y)) if x.fingerprint != y.fingerprint => "state",
            (Some(_), Some(_)) => continue,
            _ => "length",
        };
        first = Some((t as u64, kind));
        break;
    }
    if first.is_none() && (a.initial != b.initial || a.outcome != b.outcome) {
        first = Some((0, "state"));
    }
    let (tick, kind) = first?;
    let grids = unified(
        &picture_from_events(a, Some(tick)),
        &picture_from_events(b, Some(tick)),
        "A",
        "B",
    );
    let from = tick.saturating_sub(2);
    let events = unified(
        &event_lines(a, from, tick + 2),
        &event_lines(b, from, tick + 2),
        "A",
        "B",
    );
    Some(FirstDifference {
        tick,
        kind,
        grids,
        events,
    })
}
