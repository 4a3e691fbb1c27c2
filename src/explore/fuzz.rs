//! Generated runs for fuzzers and property tests: any input becomes a small scenario, a
//! byte-driven schedule and a fault plan, and [`check_case`] runs it and checks what must
//! hold for every run of every controller.
//!
//! The cargo-fuzz target `schedule` decodes its input with `arbitrary` exactly as
//! `swarmcheck from-fuzz` does ([`Input::from_bytes`]), so a crash input becomes an
//! ordinary trace.

use crate::controller::Controller;
use crate::engine::{Outcome, State};
use crate::fault::{FaultEvent, FaultKind, FaultPlan};
use crate::oracle::CheckMode;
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
/// conserved; the recording replays identically; fast and full checks agree.
pub fn check_case<C: Controller>(ctrl: &C, case: &Case) -> Result<Trace, String> {
    let (st, t) = run_case(ctrl, case, CheckMode::Fast);
    if let Outcome::Violation {
        invariant, detail, ..
    } = &t.outcome
    {
        if !matches!(invariant.as_str(), "no-enclosure" | "no-unreachable-hole") {
            return Err(format!("physics broken: {invariant}: {detail}"));
        }
    }
    if st.loaded != u64::from(st.world.placed()) + st.carried() + st.lost {
        return Err("blocks not conserved".into());
    }
    // One replay under the full check shows both that the run is deterministic and that
    // the fast and full checks agree on every tick (the fingerprint covers the outcome).
    // Only a failure pays for a second replay, to tell the two apart.
    let full = replay::replay_checked(ctrl, &t, CheckMode::Full, |_| {});
    if let Some(d) = full.divergence {
        let plain = replay::replay(ctrl, &t, |_| {});
        if let Some(p) = plain.divergence {
            return Err(format!("replay diverges at {:?}: {}", p.tick, p.what));
        }
        return Err(format!(
            "fast and full checks disagree at {:?}: {} (fast: {}, full: {})",
            d.tick,
            d.what,
            t.outcome.name(),
            full.outcome.as_ref().map_or("none", |o| o.name()),
        ));
    }
    Ok(t)
}
