//! What the engine and the oracle share, below both: a bot's body as the world sees it, the
//! events of a run, and the run as the oracle reads it ([`Judged`]).
//!
//! The oracle judges a run without the engine's types, so that the arrows point one way:
//! the engine steps a run and calls the oracle; the oracle reads this module and the
//! world. Neither a bot's map nor its memory is reachable from here, which is what keeps the
//! judge independent of every controller.

use crate::fault::FaultKind;
use crate::world::{BotId, CellId, World};
use serde::{Deserialize, Serialize};

/// Where a bot stands in its life. Only an `Active` bot is offered to the schedule and
/// acts; a `Paused` one comes back by itself; the other three never act again. The run is
/// `incomplete` once no bot is `Active` or `Paused` and work remains.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Status {
    /// Takes part in the schedule: it senses, decides and acts when activated.
    Active,
    /// Believes the work is done; stays where it is.
    Finished,
    /// Does nothing until this tick, then is active again.
    Paused {
        /// The first tick in which it is active again: a `pause k` applied in tick `t` gives
        /// `t + k`, so the bot misses exactly `k` ticks.
        until: u64,
    },
    /// Stopped for good by a fault: keeps its cell (still a body other bots cannot enter)
    /// and any block it carries. A crashed bot on an empty target cell exempts that cell from
    /// completion.
    Crashed,
    /// Taken out of the arena by a fault: it occupies no cell, its carried block is
    /// counted as lost, and the oracle ignores it. Its `at` keeps the last cell it stood on.
    Removed,
}

impl Status {
    /// The lower-case name used in JSON reports and pictures (`"active"`, `"paused"`, …);
    /// the pause's end is not part of it.
    pub fn name(&self) -> &'static str {
        match self {
            Status::Active => "active",
            Status::Finished => "finished",
            Status::Paused { .. } => "paused",
            Status::Crashed => "crashed",
            Status::Removed => "removed",
        }
    }
}

/// A bot as the world sees it: where it stands, whether it acts, whether it holds a block,
/// and which cell it declared it waits for. The oracle judges these and nothing else of it.
pub trait Body {
    /// The cell it stands on (a removed bot: the last cell it stood on).
    fn at(&self) -> CellId;
    /// Whether it acts, and if not, why.
    fn status(&self) -> Status;
    /// Whether it holds a block.
    fn carrying(&self) -> bool;
    /// The cell it said, at its last activation, that it waits for: the edge of the
    /// wait-for graph goes to whoever stands there.
    fn waiting_for(&self) -> Option<CellId>;
}

/// A run as the oracle reads it: the world, every bot's [`Body`] (indexed by [`BotId`]), and
/// the block counters that conservation compares.
pub trait Judged {
    /// The bots' type.
    type Body: Body;
    /// Blocks and occupancy on the static arena.
    fn world(&self) -> &World;
    /// Every bot, indexed by its id.
    fn bots(&self) -> &[Self::Body];
    /// Blocks taken from factories so far.
    fn loaded(&self) -> u64;
    /// Blocks that left the arena with a removed bot.
    fn lost(&self) -> u64;
}

/// What happened, in the order it took effect. The SPEC §8 trace is a projection of these.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum EventKind {
    /// A move that took effect: the bot left its cell for an N4 neighbour.
    Move {
        /// The cell entered (an N4 neighbour of the one left).
        to: CellId,
    },
    /// The bot, at a loading cell and empty-handed, took a block.
    Load {
        /// The factory the block came from: the first one in neighbour order.
        factory: CellId,
    },
    /// A block placed on an empty, bot-free target cell N4-adjacent to the bot; the oracle
    /// judges the drop invariants after it.
    Drop {
        /// The target cell that now holds the block.
        at: CellId,
    },
    /// A move or drop (or an impossible load) that did not succeed; no state changed.
    Bump {
        /// The cell the failed move or drop aimed at; the bot's own cell for a load, a move off
        /// the grid, or a drop onto a cell off the grid.
        at: CellId,
    },
    /// The bot chose to stop for good ([`Status::Finished`]), where it stands.
    Finish,
    /// A fault from the plan, applied at the start of the tick. Recorded even when it changed
    /// nothing (a pause of a bot that is not active); a fault on a removed or unknown bot is
    /// skipped and not recorded.
    Fault(FaultKind),
}

/// One event of a run: who, when and what, in the order the events took effect within
/// the tick (faults first, then the activations).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Event {
    /// The tick it happened in.
    pub tick: u64,
    /// The bot that acted, or that the fault struck.
    pub bot: BotId,
    /// What happened.
    pub kind: EventKind,
}
