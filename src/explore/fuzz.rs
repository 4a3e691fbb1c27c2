//! Generated runs for fuzzers and property tests: any input becomes a small scenario, a
//! byte-driven schedule and a fault plan, and [`check_case`] runs it and checks what must
//! hold for every run of every controller.
//!
//! The cargo-fuzz target `schedule` decodes its input with `arbitrary` exactly as
//! `swarmcheck from-fuzz` does ([`Input::from_bytes`]), so a crash input becomes an
//! ordinary trace.

use crate::controller::Controller;
use crate::engine::{Outcome, Sim, State};
use crate::fault::{FaultEvent, FaultKind, FaultPlan};
use crate::oracle::{CheckMode, Oracle};
use crate::scenario::Scenario;
use crate::schedule::Bytes;
use crate::trace::{self, Trace, replay};
use arbitrary::{Arbitrary, Unstructured};
use std::path::Path;

/// A fuzzer's input, structured by `arbitrary`.
#[derive(Arbitrary, Clone, Debug)]
pub struct Input {
    /// Grid width, folded into a small range.
    pub width: u8,
    /// Grid height, folded into a small range.
    pub height: u8,
    /// Two bits a cell: 0–1 free, 2 target, 3 obstacle (so shapes have holes, pieces and
    /// walls).
    pub cells: Vec<u8>,
    /// Bot count, folded into a small range.
    pub bots: u8,
    /// Sensing radius, folded into a small range.
    pub radius: u8,
    /// (tick, bot, kind, length).
    pub faults: Vec<(u16, u8, u8, u8)>,
    /// Bytes that drive the schedule ([`crate::schedule::Bytes`]).
    pub schedule: Vec<u8>,
}

/// One generated run.
#[derive(Clone, Debug)]
pub struct Case {
    /// The scenario built from the input.
    pub scenario: Scenario,
    /// The schedule's bytes.
    pub schedule: Vec<u8>,
    /// The faults the input asks for.
    pub faults: FaultPlan,
}

/// Runs are cut at this many ticks, so that every case is quick.
pub const MAX_TICKS: u64 = 1500;

impl Input {
    /// Decodes bytes as the fuzz target does (`arbitrary_take_rest`).
    pub fn from_bytes(data: &[u8]) -> Option<Input> {
        Input::arbitrary_take_rest(Unstructured::new(data)).ok()
    }

    /// The case, or `None` when the input describes no valid scenario (no target, no room
    /// for the bots): those inputs are uninteresting, not failures.
    pub fn case(&self) -> Option<Case> {
        let (w, h) = (
            3 + usize::from(self.width % 10),
            3 + usize::from(self.height % 10),
        );
        let mut map = String::new();
        for y in 0..h {
            for x in 0..w {
                let i = y * w + x;
                let bits = self
                    .cells
                    .get(i / 4)
                    .map_or(0, |b| (b >> ((i % 4) * 2)) & 3);
                map.push(match bits {
                    2 => '#',
                    3 => 'X',
                    _ => '.',
                });
            }
            map.push('\n');
        }
        let bots = 1 + u32::from(self.bots % 6);
        let radius = 1 + u32::from(self.radius % 3);
        let text = format!(
            "margin = 1\nbots = {bots}\nradius = {radius}\nmax_ticks = {MAX_TICKS}\n[shape]\nmap = \"\"\"\n{map}\"\"\"\n"
        );
        let scenario =
            Scenario::from_toml("fuzz.toml", &text, Path::new("."), "fuzz".into()).ok()?;
        let events = self
            .faults
            .iter()
            .take(8)
            .map(|&(tick, bot, kind, k)| FaultEvent {
                tick: u64::from(tick % 400),
                bot: u32::from(bot) % bots,
                kind: match kind % 4 {
                    0 => FaultKind::Crash,
                    1 => FaultKind::Remove,
                    2 => FaultKind::Pause(1 + u32::from(k % 40)),
                    _ => FaultKind::Blind(1 + u32::from(k % 40)),
                },
            })
            .collect();
        Some(Case {
            scenario,
            schedule: self.schedule.clone(),
            faults: FaultPlan::new(events),
        })
    }
}

/// Runs a case, recorded, with the oracle in `check` mode.
pub fn run_case<C: Controller>(
    ctrl: &C,
    case: &Case,
    check: CheckMode,
) -> (State<C::Memory>, Trace) {
    let sched = Box::new(Bytes::new(case.schedule.clone()));
    trace::record(ctrl, &case.scenario, sched, case.faults.clone(), 0, check)
}

/// What holds for every run: the physical invariants are never broken (only the
/// controller-level ones, no-enclosure and no-unreachable-hole, may be); blocks are
/// conserved; a second run gives the same run, tick by tick; fast and full checks agree.
///
/// The fast-check run and a full-check run go in lockstep, and must have the same events
/// and outcome at every tick and the same end state: one comparison shows both that the
/// run is deterministic and that the checks agree. Nothing is recorded: fingerprinting
/// every tick cost a case about as much as running it, and what a recording would add,
/// that traces replay, has its own tests and fuzz target (`trace_replay`). Only a
/// disagreement pays for the recorded runs that tell a nondeterministic run from
/// disagreeing checks.
pub fn check_case<C: Controller>(ctrl: &C, case: &Case) -> Result<State<C::Memory>, String> {
    let sim = |check| {
        let sched = Box::new(Bytes::new(case.schedule.clone()));
        let mut sim = Sim::new(ctrl, &case.scenario, sched, case.faults.clone(), 0);
        sim.oracle = Oracle::new(check);
        sim
    };
    let (mut fast, mut full) = (sim(CheckMode::Fast), sim(CheckMode::Full));
    let (mut a, mut b) = (Vec::new(), Vec::new());
    while fast.state.outcome.is_none() {
        a.clear();
        b.clear();
        fast.tick(&mut a);
        full.tick(&mut b);
        if a != b || fast.state.outcome != full.state.outcome {
            return Err(explain_disagreement(ctrl, case));
        }
    }
    if full.state != fast.state {
        return Err(explain_disagreement(ctrl, case));
    }
    let st = fast.state;
    if let Some(Outcome::Violation {
        invariant, detail, ..
    }) = &st.outcome
    {
        if !matches!(invariant.as_str(), "no-enclosure" | "no-unreachable-hole") {
            return Err(format!("physics broken: {invariant}: {detail}"));
        }
    }
    if st.loaded != u64::from(st.world.placed()) + st.carried() + st.lost {
        return Err("blocks not conserved".into());
    }
    Ok(st)
}

/// Why the fast and full runs of a case differ: a run that is not deterministic, or checks
/// that disagree. The recording of the fast run, replayed as it is and under the full
/// check, tells which.
fn explain_disagreement<C: Controller>(ctrl: &C, case: &Case) -> String {
    let (_, t) = run_case(ctrl, case, CheckMode::Fast);
    if let Some(p) = replay::replay(ctrl, &t, |_| {}).divergence {
        return format!("replay diverges at {:?}: {}", p.tick, p.what);
    }
    let full = replay::replay_checked(ctrl, &t, CheckMode::Full, |_| {});
    match full.divergence {
        Some(d) => format!(
            "fast and full checks disagree at {:?}: {} (fast: {}, full: {})",
            d.tick,
            d.what,
            t.outcome.name(),
            full.outcome.as_ref().map_or("none", |o| o.name()),
        ),
        None => "a re-run of the case differs from its first run, yet its recording replays \
                 identically under both checks"
            .into(),
    }
}
