//! Validation of a decoded trace: every index, count and length it holds is checked against
//! its own embedded scenario before anything (replay, diff, export, the pictures) uses it.
//! A file whose checksum is right can still have been written by a buggy or hostile tool;
//! what this refuses would otherwise index out of bounds, loop on a bogus count or
//! contradict the scenario.
//!
//! The checks look only at what the fields mean, not at how many fields there are (no
//! exhaustive destructuring), so a field added to [`Trace`] or [`Scenario`] later still
//! decodes; such a field needs its own check here if it holds an index.
//!
//! [`Scenario`]: crate::scenario::Scenario

use super::{Ticks, Trace};
use crate::engine::{EventKind, Outcome};
use crate::fault::FaultKind;
use crate::world::{Arena, Pos, Terrain};

impl Trace {
    /// `Ok` when the trace is internally consistent; else one line saying what is wrong.
    pub fn validate(&self) -> Result<(), String> {
        let s = &self.scenario;
        s.validate().map_err(|e| format!("scenario: {e}"))?;
        let a = &s.arena;
        let bots = s.bot_count();
        self.ticks.validate(a, bots)?;
        let faults = self.faults.events();
        if faults.windows(2).any(|w| w[0] >= w[1]) {
            return Err("the fault plan is not sorted, or repeats an event".into());
        }
        for f in faults {
            if f.bot >= bots {
                return Err(format!("fault {f} names bot {} of {bots}", f.bot));
            }
            if matches!(f.kind, FaultKind::Pause(0) | FaultKind::Blind(0)) {
                return Err(format!("fault {f} lasts 0 ticks"));
            }
        }
        let ticks = self.ticks.len() as u64;
        let bot_ok = |b: &[u32]| b.iter().all(|&b| b < bots);
        let cell_ok = |c: &[Pos]| c.iter().all(|p| p.x < a.width() && p.y < a.height());
        match &self.outcome {
            Outcome::Violation {
                tick,
                bots: b,
                cells,
                ..
            } => {
                if *tick >= ticks.max(1) {
                    return Err(format!(
                        "the violation is at tick {tick} of a {ticks}-tick run"
                    ));
                }
                if !bot_ok(b) {
                    return Err(format!("the violation names a bot out of 0..{bots}"));
                }
                if !cell_ok(cells) {
                    return Err("the violation names a cell off the grid".into());
                }
            }
            Outcome::Deadlock { tick, bots: b, .. } => {
                if *tick >= ticks.max(1) {
                    return Err(format!(
                        "the deadlock is at tick {tick} of a {ticks}-tick run"
                    ));
                }
                if !bot_ok(b) {
                    return Err(format!("the deadlock names a bot out of 0..{bots}"));
                }
            }
            _ => {}
        }
        Ok(())
    }
}

impl Ticks {
    /// The flat tables agree with each other, and every event names a bot of the scenario,
    /// a cell of its grid (a factory for a load, a target for a drop) and its own tick.
    pub(super) fn validate(&self, a: &Arena, bots: u32) -> Result<(), String> {
        if !self.well_formed() {
            return Err("inconsistent tick table".into());
        }
        let cells = a.len();
        for (t, rec) in self.iter().enumerate() {
            if let Some(&b) = rec.order.iter().find(|&&b| b >= bots) {
                return Err(format!("tick {t}: the order names bot {b} of {bots}"));
            }
            for e in rec.events {
                if e.tick != t as u64 {
                    return Err(format!("tick {t}: an event of tick {}", e.tick));
                }
                if e.bot >= bots {
                    return Err(format!("tick {t}: an event of bot {} of {bots}", e.bot));
                }
                let (cell, want) = match e.kind {
                    EventKind::Move { to } => (to, None),
                    EventKind::Bump { at } => (at, None),
                    EventKind::Load { factory } => (factory, Some(Terrain::Factory)),
                    EventKind::Drop { at } => (at, Some(Terrain::Target)),
                    EventKind::Fault(FaultKind::Pause(0) | FaultKind::Blind(0)) => {
                        return Err(format!("tick {t}: a fault lasting 0 ticks"));
                    }
                    EventKind::Finish | EventKind::Fault(_) => continue,
                };
                if cell >= cells {
                    return Err(format!("tick {t}: an event at cell {cell} of {cells}"));
                }
                if let Some(w) = want {
                    if a.terrain(cell) != w {
                        return Err(format!(
                            "tick {t}: bot {} {} at {}, which is not a {w:?} cell",
                            e.bot,
                            if w == Terrain::Factory {
                                "loads"
                            } else {
                                "drops"
                            },
                            a.pos(cell)
                        ));
                    }
                }
            }
        }
        Ok(())
    }
}
