//! A recorded run's frames, rebuilt from the trace's events alone (no controller), for the
//! SVG frame and the HTML viewer.
//!
//! **Numbering**: frame `k` is the state after `k` ticks, so frame 0 is the start and frame
//! `N` (a trace of `N` ticks) is the end. A failure recorded in tick `F` (the outcome's
//! `tick`) happens between frame `F` and frame `F + 1`: frame `F` is "one tick before the
//! failure", the frame the viewer's "go to failure" shows.
//!
//! Traces record events, not plans: a bot's **path ahead** is its next recorded moves up to
//! its next load or drop, and its **goal** is the cell of its next recorded drop. Both are
//! what the recording says the bot did next, not what its controller intended.

use crate::engine::{EventKind, Outcome, Status};
use crate::fault::FaultKind;
use crate::trace::Trace;
use crate::world::{BotId, CellId};
use fixedbitset::FixedBitSet;

/// One bot at a frame, as the recorded events left it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BotFrame {
    /// Its cell.
    pub at: CellId,
    /// Whether it carries a block.
    pub carrying: bool,
    /// Active, crashed, removed, paused.
    pub status: Status,
    /// The tick and cell of this bot's last recorded bump, if any.
    pub last_bump: Option<(u64, CellId)>,
}

/// The world at one frame.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Frame {
    /// Ticks applied: this is frame `tick`.
    pub tick: u64,
    /// Blocks placed.
    pub blocks: FixedBitSet,
    /// Per bot.
    pub bots: Vec<BotFrame>,
    /// Blocks placed so far.
    pub placed: u64,
    /// Blocks loaded so far.
    pub loaded: u64,
    /// Blocks lost with removed bots.
    pub lost: u64,
}

impl Frame {
    /// Frame 0 of a trace: every bot on its start, no blocks.
    pub fn start(trace: &Trace) -> Frame {
        let a = &trace.scenario.arena;
        Frame {
            tick: 0,
            blocks: FixedBitSet::with_capacity(a.len() as usize),
            bots: trace
                .scenario
                .starts
                .iter()
                .map(|&p| BotFrame {
                    at: a.id(p),
                    carrying: false,
                    status: Status::Active,
                    last_bump: None,
                })
                .collect(),
            placed: 0,
            loaded: 0,
            lost: 0,
        }
    }

    /// Frame `k` (`k` at most the trace's tick count), by replaying ticks `0..k`.
    pub fn at(trace: &Trace, k: u64) -> Frame {
        let mut f = Frame::start(trace);
        while f.tick < k && (f.tick as usize) < trace.ticks.len() {
            f.advance(trace);
        }
        f
    }

    /// Applies the next recorded tick. Events naming a bot or cell that does not exist are
    /// skipped, so a hand-made trace cannot make this panic.
    pub fn advance(&mut self, trace: &Trace) {
        let t = self.tick;
        let Some(rec) = trace.ticks.get(t as usize) else {
            return;
        };
        let len = trace.scenario.arena.len();
        for b in &mut self.bots {
            if let Status::Paused { until } = b.status {
                if until <= t {
                    b.status = Status::Active;
                }
            }
        }
        for e in rec.events {
            let Some(b) = self.bots.get_mut(e.bot as usize) else {
                continue;
            };
            match e.kind {
                EventKind::Move { to } if to < len => b.at = to,
                EventKind::Load { .. } => {
                    b.carrying = true;
                    self.loaded += 1;
                }
                EventKind::Drop { at } if at < len => {
                    b.carrying = false;
                    if !self.blocks.put(at as usize) {
                        self.placed += 1;
                    }
                }
                EventKind::Bump { at } => b.last_bump = Some((t, at)),
                EventKind::Finish => b.status = Status::Finished,
                EventKind::Fault(FaultKind::Crash) => b.status = Status::Crashed,
                EventKind::Fault(FaultKind::Remove) => {
                    b.status = Status::Removed;
                    if b.carrying {
                        b.carrying = false;
                        self.lost += 1;
                    }
                }
                EventKind::Fault(FaultKind::Pause(k)) if b.status == Status::Active => {
                    b.status = Status::Paused {
                        until: t + u64::from(k),
                    };
                }
                _ => {}
            }
        }
        self.tick += 1;
    }

    /// Blocks carried at this frame.
    pub fn carried(&self) -> u64 {
        self.bots.iter().filter(|b| b.carrying).count() as u64
    }
}

/// What the recording says a bot did next, from a frame on.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Ahead {
    /// The cells of its next moves, up to its next load or drop (at most `horizon` ticks).
    pub path: Vec<CellId>,
    /// The cell of its next drop, if it drops within the horizon.
    pub goal: Option<CellId>,
}

/// The path ahead and goal of every bot from frame `from`, looking at most `horizon` ticks
/// forward: the path stops at the bot's next load or drop; the goal is its next drop.
pub fn ahead(trace: &Trace, from: u64, bots: usize, horizon: u64) -> Vec<Ahead> {
    let mut out = vec![Ahead::default(); bots];
    // Paths end at the next load or drop; goals at the next drop.
    let mut path_done = vec![false; bots];
    let mut goal_done = vec![false; bots];
    let mut open = bots;
    let end = (from.saturating_add(horizon) as usize).min(trace.ticks.len());
    for t in from as usize..end {
        if open == 0 {
            break;
        }
        let rec = trace.ticks.get(t).expect("in range");
        for e in rec.events {
            let i = e.bot as usize;
            if i >= bots || goal_done[i] {
                continue;
            }
            match e.kind {
                EventKind::Move { to } if !path_done[i] => out[i].path.push(to),
                EventKind::Load { .. } => path_done[i] = true,
                EventKind::Drop { at } => {
                    path_done[i] = true;
                    goal_done[i] = true;
                    out[i].goal = Some(at);
                    open -= 1;
                }
                EventKind::Fault(FaultKind::Crash | FaultKind::Remove) | EventKind::Finish => {
                    path_done[i] = true;
                    goal_done[i] = true;
                    open -= 1;
                }
                _ => {}
            }
        }
    }
    out
}

/// What a failure names, to highlight: cells, bots, and the frame it is tied to (the
/// outcome's tick; `None` for outcomes without one).
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Failure {
    /// The outcome's tick.
    pub tick: Option<u64>,
    /// Cells to highlight.
    pub cells: Vec<CellId>,
    /// Bots to highlight.
    pub bots: Vec<BotId>,
    /// Whether it is a deadlock (wait-for arrows are drawn).
    pub deadlock: bool,
    /// One line for the page.
    pub label: String,
}

/// What a trace's failure names.
pub fn failure(trace: &Trace) -> Failure {
    let a = &trace.scenario.arena;
    match &trace.outcome {
        Outcome::Violation {
            invariant,
            tick,
            bots,
            cells,
            detail,
        } => Failure {
            tick: Some(*tick),
            cells: cells
                .iter()
                .filter(|p| a.contains(i64::from(p.x), i64::from(p.y)))
                .map(|&p| a.id(p))
                .collect(),
            bots: bots.clone(),
            deadlock: false,
            label: format!("violation of {invariant} in tick {tick}: {detail}"),
        },
        Outcome::Deadlock { tick, bots, detail } => Failure {
            tick: Some(*tick),
            cells: Vec::new(),
            bots: bots.clone(),
            deadlock: true,
            label: format!("deadlock declared in tick {tick}: {detail}"),
        },
        Outcome::Livelock => Failure {
            tick: trace.ticks.len().checked_sub(1).map(|t| t as u64),
            label: "livelock: bots kept moving but nobody dropped a block".into(),
            ..Failure::default()
        },
        _ => Failure::default(),
    }
}

/// An arrow of the drawn wait-for picture: `from` waits for `to`; `known` when the
/// recording shows it (`from`'s last bump was into `to`'s cell), else the two are merely
/// N4-adjacent members of the deadlock, drawn both ways.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct WaitArrow {
    /// The waiting bot.
    pub from: BotId,
    /// The bot it waits for.
    pub to: BotId,
    /// Whether the recording shows it (a bump).
    pub known: bool,
}

/// The wait-for arrows among a deadlock's bots at `frame`: for every N4-adjacent pair of
/// them, an arrow from a bot whose last recorded bump was into the other's cell, or, when
/// neither bumped into the other, one undirected (`known: false`) arrow. Traces do not
/// record declared waits, so this is what the recording supports, no more.
pub fn wait_arrows(trace: &Trace, frame: &Frame, bots: &[BotId]) -> Vec<WaitArrow> {
    let a = &trace.scenario.arena;
    let live: Vec<BotId> = bots
        .iter()
        .copied()
        .filter(|&b| {
            frame
                .bots
                .get(b as usize)
                .is_some_and(|f| f.status != Status::Removed)
        })
        .collect();
    let mut out = Vec::new();
    for (i, &x) in live.iter().enumerate() {
        for &y in &live[i + 1..] {
            let (bx, by) = (&frame.bots[x as usize], &frame.bots[y as usize]);
            if bx.at >= a.len() || by.at >= a.len() || !a.adjacent(bx.at, by.at) {
                continue;
            }
            let x_to_y = bx.last_bump.is_some_and(|(_, c)| c == by.at);
            let y_to_x = by.last_bump.is_some_and(|(_, c)| c == bx.at);
            if x_to_y {
                out.push(WaitArrow {
                    from: x,
                    to: y,
                    known: true,
                });
            }
            if y_to_x {
                out.push(WaitArrow {
                    from: y,
                    to: x,
                    known: true,
                });
            }
            if !x_to_y && !y_to_x {
                out.push(WaitArrow {
                    from: x,
                    to: y,
                    known: false,
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fault::{FaultEvent, FaultPlan};

    type PaperState = crate::State<<crate::Paper as crate::Controller>::Memory>;

    // `Paper::default()`: the controller may carry options; Default builds it either way.
    #[allow(clippy::default_constructed_unit_structs)]
    fn recorded(spec: &str, faults: &[&str], seed: u64) -> (PaperState, Trace) {
        let path = format!("{}/specs/{spec}", env!("CARGO_MANIFEST_DIR"));
        let scenario = crate::Scenario::load(std::path::Path::new(&path)).unwrap();
        let faults: Vec<FaultEvent> = faults.iter().map(|f| f.parse().unwrap()).collect();
        let sched = crate::schedule::by_name("shuffle", seed, 1000).unwrap();
        let (st, trace) = crate::trace::record(
            &crate::Paper::default(),
            &scenario,
            sched,
            FaultPlan::new(faults),
            seed,
            crate::oracle::CheckMode::Fast,
        );
        (st, trace)
    }

    #[test]
    fn the_last_frame_is_the_engines_final_state() {
        for (spec, faults, seed) in [
            ("ring.toml", &[][..], 0),
            (
                "corridor.toml",
                &["pause=5@3:1", "blind=4@6:2", "crash@40:3", "remove@60:0"][..],
                7,
            ),
            ("square.toml", &["remove@30:2", "pause=20@10:0"][..], 3),
        ] {
            let (st, trace) = recorded(spec, faults, seed);
            let f = Frame::at(&trace, trace.ticks.len() as u64);
            assert_eq!(f.tick, st.tick, "{spec}");
            assert_eq!(&f.blocks, st.world.blocks(), "{spec}");
            assert_eq!(f.placed, u64::from(st.world.placed()), "{spec}");
            assert_eq!((f.loaded, f.lost), (st.loaded, st.lost), "{spec}");
            for (i, (a, b)) in f.bots.iter().zip(&st.bots).enumerate() {
                assert_eq!((a.at, a.carrying), (b.at, b.carrying), "{spec} bot {i}");
                // A pause that is over shows as active once the next tick begins; the
                // engine resumes it then too.
                let ended = |s: Status| match s {
                    Status::Paused { until } if until <= st.tick => Status::Active,
                    s => s,
                };
                assert_eq!(ended(a.status), ended(b.status), "{spec} bot {i}");
            }
        }
    }

    #[test]
    fn frames_agree_with_the_ascii_picture_from_events() {
        let (_, trace) = recorded("ring.toml", &[], 0);
        let n = trace.ticks.len() as u64;
        for k in [1, n / 4, n / 2, n] {
            let f = Frame::at(&trace, k);
            let pic = crate::trace::picture_from_events(&trace, Some(k - 1));
            assert_eq!(f.placed as usize, pic.matches('#').count(), "frame {k}");
        }
    }

    #[test]
    fn the_path_ahead_ends_at_the_next_drop_which_is_the_goal() {
        let (_, trace) = recorded("square.toml", &[], 1);
        let k = 20;
        let f = Frame::at(&trace, k);
        let ahead = ahead(&trace, k, f.bots.len(), 100_000);
        for (i, ah) in ahead.iter().enumerate() {
            // Walk the path: every step is to an N4 neighbour.
            let a = &trace.scenario.arena;
            let mut at = f.bots[i].at;
            for &c in &ah.path {
                assert!(a.adjacent(at, c), "bot {i}");
                at = c;
            }
            // A bot that carries now drops next, next to where its path ends.
            if f.bots[i].carrying {
                let g = ah.goal.expect("a carrying bot of a completed run drops");
                assert!(
                    a.adjacent(at, g),
                    "bot {i}: the drop is beside the path's end"
                );
            }
        }
    }
}
