//! What a run came to, for people and for machines: the failure explanation that `run` and
//! `replay` share, the marked pictures, and the `run --json` object.
//!
//! It lives in the library, not the CLI, so that a run and a replay of its trace cannot
//! drift apart in how they tell a failure: both build one [`Failure`] from the outcome and
//! print it, draw it and serialize it the same way.
//!
//! **One tick numbering everywhere.** Ticks are numbered from 0; an outcome's `tick` is the
//! tick in which it happened, a picture labelled `tick T` shows the state after tick `T`
//! (the viewer's frame `T + 1`), and `ticks` is a count: a run that fails in tick 665 has
//! run 666 ticks.

use crate::controller::Controller;
use crate::engine::{Outcome, Sim, State};
use crate::fault::FaultPlan;
use crate::oracle::{CheckMode, Oracle};
use crate::render;
use crate::scenario::Scenario;
use crate::schedule::Schedule;
use crate::trace::Trace;
use crate::trace::spool::Spool;
use crate::world::{BotId, CellId, Pos};
use serde_json::json;

/// A failing outcome explained: which invariant (for a violation), in which tick, which
/// bots and which cells. For a deadlock the cells are where the deadlocked bots stand, so
/// the picture can point at them.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Failure {
    /// The outcome's name: `violation`, `deadlock` or `livelock`.
    pub outcome: &'static str,
    /// The broken invariant (violations only).
    pub invariant: Option<String>,
    /// The tick it happened in (0-based; the run stopped at the end of it).
    pub tick: u64,
    /// The bots it names.
    pub bots: Vec<BotId>,
    /// The cells it names, marked `!` in pictures.
    pub cells: Vec<Pos>,
    /// The oracle's one-line account.
    pub detail: String,
}

impl Failure {
    /// The failure of an outcome, or `None` when the outcome is not a failure. `ticks` is
    /// how many ticks the run lasted (a livelock is tied to its last tick), `bot_at` where a
    /// bot stands at the end.
    pub fn of(
        outcome: &Outcome,
        ticks: u64,
        bot_at: impl Fn(BotId) -> Option<Pos>,
    ) -> Option<Self> {
        match outcome {
            Outcome::Violation {
                invariant,
                tick,
                bots,
                cells,
                detail,
            } => Some(Failure {
                outcome: outcome.name(),
                invariant: Some(invariant.clone()),
                tick: *tick,
                bots: bots.clone(),
                cells: cells.clone(),
                detail: detail.clone(),
            }),
            Outcome::Deadlock { tick, bots, detail } => Some(Failure {
                outcome: outcome.name(),
                invariant: None,
                tick: *tick,
                bots: bots.clone(),
                cells: bots.iter().filter_map(|&b| bot_at(b)).collect(),
                detail: detail.clone(),
            }),
            Outcome::Livelock => Some(Failure {
                outcome: outcome.name(),
                invariant: None,
                tick: ticks.saturating_sub(1),
                bots: Vec::new(),
                cells: Vec::new(),
                detail: "bots kept moving but nobody dropped a block within the livelock bound"
                    .into(),
            }),
            _ => None,
        }
    }

    /// The failure of a state's outcome, with the deadlocked bots' cells from the state.
    pub fn of_state<M>(st: &State<M>) -> Option<Self> {
        let outcome = st.outcome.as_ref()?;
        Failure::of(outcome, st.tick, |b| {
            st.bots
                .get(b as usize)
                .map(|bot| st.world.arena.pos(bot.at))
        })
    }

    /// The failure a trace recorded, with the deadlocked bots' cells rebuilt from its
    /// events: no controller needed.
    pub fn of_trace(trace: &Trace) -> Option<Self> {
        let n = trace.ticks.len() as u64;
        let end = crate::view::frame::Frame::at(trace, n);
        let a = &trace.scenario.arena;
        Failure::of(&trace.outcome, n, |b| {
            end.bots.get(b as usize).map(|bot| a.pos(bot.at))
        })
    }

    /// One line: `INVARIANT at tick T: DETAIL (bots [..], cells (x,y) ...)` for a
    /// violation, `deadlock at tick T: DETAIL (bots [..])`, `livelock at tick T: ...`.
    pub fn line(&self) -> String {
        let named = match (&self.invariant, self.outcome) {
            (Some(_), _) => format!(
                " (bots {:?}, cells {})",
                self.bots,
                self.cells
                    .iter()
                    .map(|c| c.to_string())
                    .collect::<Vec<_>>()
                    .join(" ")
            ),
            (None, "deadlock") => format!(" (bots {:?})", self.bots),
            _ => String::new(),
        };
        let what = self.invariant.as_deref().unwrap_or(self.outcome);
        format!("{what} at tick {}: {}{named}", self.tick, self.detail)
    }

    /// Adds the failure's fields to a JSON object: `detail` (the [`line`](Self::line)),
    /// `invariant`, `failed_at_tick`, `offending_bots`, `cells` as `[x, y]` pairs.
    pub fn add_to(&self, v: &mut serde_json::Value) {
        v["detail"] = json!(self.line());
        if let Some(i) = &self.invariant {
            v["invariant"] = json!(i);
        }
        v["failed_at_tick"] = json!(self.tick);
        v["offending_bots"] = json!(self.bots);
        v["cells"] = json!(self.cells.iter().map(|c| [c.x, c.y]).collect::<Vec<_>>());
    }
}

/// The header of a picture of the state after `ticks` ticks: `tick T`, `T = ticks - 1`
/// (see the module's note on numbering), or `start` before any tick.
pub fn picture_label(ticks: u64) -> String {
    match ticks.checked_sub(1) {
        Some(t) => format!("tick {t}"),
        None => "start".into(),
    }
}

/// A state's picture with its failure's cells marked, under its label.
pub fn state_picture<M>(st: &State<M>) -> String {
    let failure = Failure::of_state(st);
    let marks = failure.as_ref().map_or(&[][..], |f| &f.cells[..]);
    let label = picture_label(st.tick);
    match &st.outcome {
        Some(o) => format!("{label} ({})\n{}", o.name(), render::ascii(st, marks)),
        None => format!("{label}\n{}", render::ascii(st, marks)),
    }
}

/// The picture of a trace after `ticks` ticks, rebuilt from its recorded events alone (no
/// controller), under its label; at the end, with the recorded failure's cells marked.
pub fn trace_picture(trace: &Trace, ticks: u64) -> String {
    use crate::render::{BotMark, paint};
    let n = trace.ticks.len() as u64;
    let f = crate::view::frame::Frame::at(trace, ticks.min(n));
    let bots: Vec<BotMark> = f
        .bots
        .iter()
        .map(|b| BotMark {
            at: b.at,
            carrying: b.carrying,
            status: b.status,
        })
        .collect();
    let at_end = ticks >= n;
    let failure = if at_end {
        Failure::of_trace(trace)
    } else {
        None
    };
    let marks = failure.as_ref().map_or(&[][..], |f| &f.cells[..]);
    let grid = paint(&trace.scenario.arena, &f.blocks, &bots, marks);
    let label = picture_label(f.tick);
    if at_end {
        format!("{label} ({})\n{grid}", trace.outcome.name())
    } else {
        format!("{label}\n{grid}")
    }
}

/// The controller's named counters as a JSON object, in the controller's order.
fn rule_counts(names: &[&str], tally: &[u64]) -> serde_json::Value {
    let m: serde_json::Map<String, serde_json::Value> = names
        .iter()
        .zip(tally)
        .map(|(n, &v)| (n.to_string(), json!(v)))
        .collect();
    serde_json::Value::Object(m)
}

/// Why a run that ended `incomplete` left work undone, judged from its last state (no
/// controller's rules) and the one fact of its past that bears on it: of the empty target
/// cells that count (a crashed bot's own cell does not, SPEC §8), how many a bot could
/// still reach, how many of those the oracle would let be filled, and which bots were
/// left. A run whose controller gave up on work it could have done shows `fillable > 0`
/// with bots left that are not crashed; `shut_in` cells are behind crashed bots, and no
/// controller could fill them, nor could the bots shut in behind them do anything;
/// `sealed` held bots (crashed, or stranded: finished while shut in behind crashed bots,
/// [`crate::engine::History::stranded`]) would be walled in by the finished shape, so no
/// controller could finish without a violation. Only a [`LeftOver::completable`] run is work a controller
/// left undone: `fillable` alone says one more block fits, not that all of them do. And
/// `reopened` says whether that work was out of every bot's reach until a removal, and how
/// long before the end: bots that cannot tell a crashed bot from a waiting one, nor see a
/// removal, had only that long.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct LeftOver {
    /// Empty target cells that count towards completion.
    pub cells: u32,
    /// Of those, cells with a side neighbour a bot could walk to from a loading cell
    /// (somewhere to drop from), held bots being walls (other finished bots are not: they
    /// chose to stop).
    pub reachable: u32,
    /// Of the reachable cells judged, those whose block alone the oracle would accept:
    /// every bot not removed, every other empty target and some cell to drop from still
    /// joined to a loading cell (bots are no walls). A lower bound when more than
    /// [`LeftOver::JUDGED`] cells are reachable (see `judged`).
    pub fillable: u32,
    /// How many reachable cells were judged for `fillable`.
    pub judged: u32,
    /// Cells behind crashed bots, or under a stranded bot: no bot can get beside them, or
    /// the bot on them stays.
    pub shut_in: u32,
    /// Held bots (crashed or stranded) that the finished shape would wall in: with every
    /// cell that counts filled, no way of unfilled cells (bots no walls) joins them to a
    /// loading cell. A bot crashed on a target deep in the shape is one: the cells between
    /// it and the open side must stay empty for good.
    pub sealed: u32,
    /// Bots that finished, crashed or were removed.
    pub finished: u32,
    /// Of the finished bots, those shut in behind crashed bots (in a dead end whose mouth a
    /// bot crashed on): they can reach no loading cell. The stranded ones count here too.
    pub finished_shut_in: u32,
    /// Of the finished bots, those that finished while shut in behind crashed bots and
    /// were not removed ([`crate::engine::History::stranded`]): they stay on their cells
    /// however the way opens later, so to this report they are walls, as crashed bots are.
    pub stranded: u32,
    /// See `finished`.
    pub crashed: u32,
    /// See `finished`.
    pub removed: u32,
    /// The tick of the last removal of a crashed bot that opened a way to cells or bots
    /// shut in behind crashed bots, or unsealed one (the finished shape would have walled
    /// it in: [`crate::engine::State::sealed`]), if any ([`crate::engine::History`]).
    pub reopened: Option<u64>,
    /// The tick the run ended in.
    pub ended: u64,
    /// The run's livelock bound: a removal that opened the way less than this long before
    /// the end came too late for bots whose give-up clocks must run out before it does
    /// ([`LeftOver::opened_late`]).
    pub livelock_ticks: u64,
}

impl LeftOver {
    /// How many reachable cells are judged one by one for `fillable` (each costs a flood
    /// of the grid).
    pub const JUDGED: u32 = 64;

    /// The left-over work of `st`: O(cells) per flood, one flood plus one per judged cell,
    /// with no allocation per flood (the floods are `nav`'s, with reused buffers).
    pub fn of<M>(st: &State<M>) -> LeftOver {
        use crate::controller::nav::Scratch;
        use crate::engine::Status;
        let (w, a) = (&st.world, &st.world.arena);
        let mut lo = LeftOver {
            reopened: st.history.reopened,
            ended: st.tick.saturating_sub(1),
            livelock_ticks: st.bounds.livelock_ticks,
            ..LeftOver::default()
        };
        let mut reach = Scratch::default();
        // Blocks and held bots as walls.
        let walls = st.flood_past_crashed(None, &mut reach);
        lo.stranded = (0..st.bots.len())
            .filter(|&i| st.bots[i].status == Status::Finished && st.is_held(i))
            .count() as u32;
        for b in &st.bots {
            match b.status {
                Status::Crashed => lo.crashed += 1,
                Status::Finished => {
                    lo.finished += 1;
                    lo.finished_shut_in += u32::from(!reach.reached(b.at));
                }
                Status::Removed => lo.removed += 1,
                _ => {}
            }
        }
        let empty: Vec<CellId> = a
            .targets()
            .iter()
            .copied()
            .filter(|&t| !w.has_block(t))
            .collect();
        let mut judge = Scratch::default();
        let crashed_on = |t: CellId| {
            st.bots
                .iter()
                .any(|b| b.status == Status::Crashed && b.at == t)
        };
        for &t in &empty {
            // An empty target in `walls` holds a held bot. A crashed bot's cell does not
            // count; a stranded bot's does, and no bot will ever fill it.
            if walls.contains(t as usize) {
                if !crashed_on(t) {
                    lo.cells += 1;
                    lo.shut_in += 1;
                }
                continue;
            }
            lo.cells += 1;
            if !a.n4(t).any(|m| reach.reached(m)) {
                lo.shut_in += 1;
                continue;
            }
            lo.reachable += 1;
            if lo.judged == Self::JUDGED {
                continue;
            }
            lo.judged += 1;
            judge.flood_from_loading(a, w.blocks(), t);
            let joined = |c: CellId| judge.reached(c);
            if a.n4(t).any(|m| reach.reached(m) && joined(m))
                && empty.iter().all(|&e| e == t || joined(e))
                && st
                    .bots
                    .iter()
                    .all(|b| b.status == Status::Removed || b.at == t || joined(b.at))
            {
                lo.fillable += 1;
            }
        }
        lo.sealed = st.sealed(None, &mut judge);
        lo
    }

    /// Whether some order of drops could still finish the run without a violation, from
    /// the last state on: work is left, a bot is left that merely finished and can reach a
    /// loading cell, no cell is shut in, and the finished shape walls no held bot in.
    /// (Fill the cells in decreasing distance from the loading cells over today's free
    /// cells, crashed bots as walls: each cell left empty keeps its shortest way, through
    /// nearer cells, and a cell to drop from.) Where this is false, no controller could
    /// complete the run from here on, though the controller's own earlier drops may have
    /// made it so.
    pub fn completable(&self) -> bool {
        self.cells > 0
            && self.finished > self.finished_shut_in
            && self.shut_in == 0
            && self.sealed == 0
    }

    /// How many ticks before the end a removal opened the way (see `reopened`).
    pub fn reopened_before_end(&self) -> Option<u64> {
        self.reopened.map(|r| self.ended.saturating_sub(r))
    }

    /// Whether a removal opened the way less than one livelock bound before the end. Bots
    /// that cannot tell a crashed bot from a waiting one, nor see a removal or the drops out
    /// of view, give up a bounded time after the last drop they know of, within that bound:
    /// work opened so late may be left by any such controller. Completable work opened
    /// earlier (or never shut in) was within reach for longer than every bot's clock, and
    /// leaving it is the controller's doing.
    pub fn opened_late(&self) -> bool {
        self.reopened_before_end()
            .is_some_and(|ago| ago < self.livelock_ticks)
    }

    /// One line for people: `3 target cells left: 1 reachable (1 fillable), 2 shut in behind
    /// crashed bots, 1 held bot walled in if finished; bots: 14 finished (0 shut in),
    /// 2 crashed, 0 removed`, with `, 1 stranded` after it where a bot finished shut in,
    /// and where a removal opened a way, `; a removal opened the way
    /// at tick 624, 248 ticks before the end (within the livelock bound of 984)`.
    pub fn line(&self) -> String {
        let of = if self.judged < self.reachable {
            format!(" of {} judged", self.judged)
        } else {
            String::new()
        };
        let stranded = if self.stranded > 0 {
            format!(", {} stranded", self.stranded)
        } else {
            String::new()
        };
        let reopened = match (self.reopened, self.reopened_before_end()) {
            (Some(r), Some(ago)) => format!(
                "; a removal opened the way at tick {r}, {ago} ticks before the end ({} the livelock bound of {})",
                if self.opened_late() {
                    "within"
                } else {
                    "more than"
                },
                self.livelock_ticks
            ),
            _ => String::new(),
        };
        format!(
            "{} target cells left: {} reachable ({} fillable{of}), {} shut in behind crashed bots, {} held {} walled in if finished; bots: {} finished ({} shut in), {} crashed, {} removed{stranded}{reopened}",
            self.cells,
            self.reachable,
            self.fillable,
            self.shut_in,
            self.sealed,
            if self.sealed == 1 { "bot" } else { "bots" },
            self.finished,
            self.finished_shut_in,
            self.crashed,
            self.removed,
        )
    }

    /// The same for machines.
    pub fn json(&self) -> serde_json::Value {
        json!({
            "cells": self.cells,
            "reachable": self.reachable,
            "fillable": self.fillable,
            "judged": self.judged,
            "shut_in": self.shut_in,
            "sealed": self.sealed,
            "completable": self.completable(),
            "finished": self.finished,
            "finished_shut_in": self.finished_shut_in,
            "stranded": self.stranded,
            "crashed": self.crashed,
            "removed": self.removed,
            "reopened": self.reopened,
            "reopened_before_end": self.reopened_before_end(),
            "opened_late": self.opened_late(),
        })
    }
}

/// The `run --json` object: outcome and metrics, no wall-clock figures, so two runs of the
/// same inputs print the same bytes.
pub fn summary_json<M>(
    controller: &str,
    tally_names: &[&str],
    schedule: &str,
    seed: u64,
    scenario: &Scenario,
    st: &State<M>,
) -> serde_json::Value {
    let t = st.totals();
    let bots: Vec<_> = st
        .bots
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let p = st.world.arena.pos(b.at);
            json!({
                "id": i,
                "status": b.status.name(),
                "at": [p.x, p.y],
                "carrying": b.carrying,
                "activations": b.stats.activations,
                "moves": b.stats.moves,
                "bumps": b.stats.bumps,
                "loads": b.stats.loads,
                "drops": b.stats.drops,
                "replans": b.stats.replans,
                "waits": b.stats.waits,
            })
        })
        .collect();
    let mut v = json!({
        "scenario": scenario.name,
        "controller": controller,
        "schedule": schedule,
        "seed": seed,
        "bot_count": st.bots.len(),
        "radius": st.radius,
        "targets": scenario.arena.targets().len(),
        "outcome": st.outcome.as_ref().map_or("none", |o| o.name()),
        "ticks": st.tick,
        "placed": st.world.placed(),
        "moves": t.moves,
        "bumps": t.bumps,
        "loads": t.loads,
        "replans": t.replans,
        "waits": t.waits,
        "activations": t.activations,
        "lost": st.lost,
        "carried": st.carried(),
        "rules": rule_counts(tally_names, &t.tally),
        "bots": bots,
    });
    if let Some(f) = Failure::of_state(st) {
        f.add_to(&mut v);
    }
    v
}

/// A run and everything `run` reports about it.
pub struct RunRecord {
    /// The recording, kept in temporary files ([`crate::trace::spool`]) so that a long
    /// run's memory does not grow with its length: `None` for a passing run nobody asked to
    /// record, `Err` saying why it was lost (a full or unwritable temporary folder, or a
    /// re-run that did not end where the run did), while the run itself went on to its end.
    pub recording: Result<Option<crate::trace::spool::Spooled>, String>,
    /// How the run ended.
    pub outcome: crate::engine::Outcome,
    /// The `--json` object ([`summary_json`]).
    pub summary: serde_json::Value,
    /// The final picture, failure cells marked ([`state_picture`]).
    pub picture: String,
    /// The one-line human summary: outcome, ticks, placed, moves, bumps, loads, replans.
    pub line: String,
    /// The failure, if the run failed.
    pub failure: Option<Failure>,
}

/// Runs a scenario to its end; records it from the start if `always`, else only if it
/// fails, by running it again with the recorder as [`crate::trace::record_failing`] does
/// (a passing run's recording would be thrown away, and fingerprinting every tick costs a
/// quarter to a third of a run). `on_tick` sees the state after every tick (with the
/// picture a `--every` frame shows), so pictures stream as the run goes, and whether it is
/// the re-run's (so that progress can go on showing while pictures are not drawn twice).
/// `schedule` makes the same schedule afresh for each run.
#[allow(clippy::too_many_arguments)]
pub fn record_run<C: Controller>(
    ctrl: &C,
    scenario: &Scenario,
    schedule: &dyn Fn() -> Box<dyn Schedule>,
    faults: FaultPlan,
    seed: u64,
    check: CheckMode,
    always: bool,
    mut on_tick: impl FnMut(&State<C::Memory>, bool),
) -> RunRecord {
    let sim_of = |faults| {
        let mut sim = Sim::new(ctrl, scenario, schedule(), faults, seed);
        sim.oracle = Oracle::new(check);
        sim
    };
    let mut sim = sim_of(faults.clone());
    let recording = if always {
        spool_run(&mut sim, scenario, seed, &mut |st| on_tick(st, false)).map(Some)
    } else {
        sim.run(|st, _| on_tick(st, false));
        if sim.state.outcome.as_ref().is_some_and(|o| o.is_failure()) {
            let mut again = sim_of(faults);
            let spooled = spool_run(&mut again, scenario, seed, &mut |st| on_tick(st, true));
            if again.state == sim.state {
                spooled.map(Some)
            } else {
                Err(crate::trace::not_deterministic(
                    &scenario.name,
                    seed,
                    &sim.state,
                    &again.state,
                ))
            }
        } else {
            Ok(None)
        }
    };
    let outcome = sim
        .state
        .outcome
        .clone()
        .unwrap_or(crate::engine::Outcome::Timeout);
    let st = &sim.state;
    let mut summary = summary_json(
        &ctrl.spec(),
        ctrl.tally_names(),
        &sim.schedule.name(),
        seed,
        scenario,
        st,
    );
    let t = st.totals();
    let line = format!(
        "{}: {} after {} ticks; placed {}/{}, moves {}, bumps {}, loads {}, replans {}",
        scenario.name,
        st.outcome.as_ref().map_or("none", |o| o.name()),
        st.tick,
        st.world.placed(),
        scenario.arena.targets().len(),
        t.moves,
        t.bumps,
        t.loads,
        t.replans
    );
    // An incomplete run says why, on a second line and as `left_over`.
    let line = if st.outcome == Some(Outcome::Incomplete) {
        let left = LeftOver::of(st);
        summary["left_over"] = left.json();
        format!("{line}\n  {}", left.line())
    } else {
        line
    };
    RunRecord {
        picture: state_picture(st),
        failure: Failure::of_state(st),
        recording,
        outcome,
        summary,
        line,
    }
}

/// Runs `sim` to its end while spooling its recording to temporary files.
fn spool_run<C: Controller>(
    sim: &mut Sim<'_, C>,
    scenario: &Scenario,
    seed: u64,
    on_tick: &mut dyn FnMut(&State<C::Memory>),
) -> Result<crate::trace::spool::Spooled, String> {
    let ctrl = sim.ctrl;
    let sched_name = sim.schedule.name();
    let lost = |e: std::io::Error| format!("the recording was lost (temporary file: {e})");
    let mut rec = Spool::new(ctrl, &sim.state).map_err(lost);
    let (mut events, mut order) = (Vec::new(), Vec::new());
    while sim.state.outcome.is_none() {
        events.clear();
        order.clear();
        order.extend_from_slice(sim.tick(&mut events));
        if let Ok(r) = &mut rec {
            if let Err(e) = r.tick(ctrl, &order, &events, &sim.state) {
                rec = Err(lost(e));
            }
        }
        on_tick(&sim.state);
    }
    rec.and_then(|r| r.finish(sim, scenario, seed, sched_name).map_err(lost))
}

/// The verdict `replay --json` prints: identical or where it diverged, the outcome, and
/// the recorded failure explained the way `run --json` explains it.
pub fn replay_json(
    trace: &Trace,
    report: &crate::trace::replay::ReplayReport,
) -> serde_json::Value {
    let outcome = report.outcome.as_ref().map_or("none", |o| o.name());
    let mut v = match &report.divergence {
        None => json!({"identical": true, "ticks": report.ticks, "outcome": outcome}),
        Some(d) => json!({
            "identical": false,
            "ticks": report.ticks,
            "diverged_at": d.tick,
            "what": d.what,
            "grid_diff": d.grid_diff(),
            "event_diff": d.event_diff(),
        }),
    };
    if report.divergence.is_none() {
        if let Some(f) = Failure::of_trace(trace) {
            f.add_to(&mut v);
        }
    }
    v
}
