//! `safe`: a controller that never walls a bot in and never cuts an empty target cell off,
//! under every schedule and every fault, and still finishes. The argument is docs/SAFE.md;
//! in short:
//!
//! - Every bot computes the same static [`Plan`] at `init` from the arena alone: the
//!   exterior `E` (never filled, always joined to a loading cell), the holes of the
//!   finished shape (never entered), and a spanning forest `T` of the targets rooted at `E`.
//! - **Drop rule**: a bot fills a target cell only when its own map shows every `T`-child
//!   of that cell filled. Maps are never wrong and blocks never go, so a filled cell's
//!   whole subtree is filled, and every empty target keeps a path of empty targets up `T`
//!   to `E`. Bots stand only on `E` and empty targets, so they stay joined to a loading
//!   cell. Nothing here depends on timing, on which bots are where, or on faults.
//! - Liveness is traffic: rule-1 detours round seen bots, loaded bots yielding to the way
//!   out after a few waits (a coin flip breaks symmetric stand-offs), bots with nothing to
//!   drop waiting off the shape, and a bot that can do nothing for long giving up and
//!   parking, so that a run whose remaining work a crashed bot blocks ends `incomplete`.

pub mod gates;
pub mod plan;

use super::nav;
use super::{Action, Controller, Decision, Feedback, View};
use crate::fault::LONGEST_RANDOM_FAULT;
use crate::schedule::rng::{Rng, SplitMix64};
use crate::world::{Arena, BotId, CellId, Dir};
use fixedbitset::FixedBitSet;
use plan::{Plan, Zone};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;
use std::sync::{Arc, Mutex, Weak};

/// Waits in a row with a bot on the next step, and no detour, after which a loaded bot
/// yields: it walks back to a roomy cell and holds there. In a one-cell passage the bots
/// heading in are loaded and the bots heading out empty, so the way out has priority, and a
/// queue of loaded bots unwinds from its back at about one step per activation.
pub const LOADED_PATIENCE: u32 = 3;

/// The same for an empty bot, which then yields only on a coin flip: two empty bots
/// meeting head-on (on their ways to different factories) are rare, and the coin settles
/// them.
pub const EMPTY_PATIENCE: u32 = 16;

/// Steps a detour round the bots in view (Rule 1) may add to the path it replaces and
/// still be taken at once, if its first step does not turn back: two is the way round a
/// bot that stands on a straight path in open ground.
pub const DETOUR_SLACK: usize = 2;

/// Waits in a row for the bot in the way before a detour that turns back, or adds more
/// than [`DETOUR_SLACK`] steps, is taken, where at most [`DETOUR_FEW`] bots are in view.
/// Taken at once, such detours let a few bots kept in step by an adversarial order circle
/// each other without end: on the one-cell ring round a tiny shape, bots meeting head-on
/// turned back the long way round, met again, and gave up with work left (`verify
/// --fail-incomplete` found such an order in six of the 42 three-bot (world, radius) cases;
/// docs/SAFE.md, "Traffic and termination"). One wait is not enough there; two settle all
/// 42.
pub const DETOUR_PATIENCE: u32 = 2;

/// The most bots in view for which a bot waits before a long detour. In a crowd the waits
/// cascade, each bot waiting for one that waits in turn: with every bot waiting so, 16
/// bots on the cross under `lag:0.3` took up to 2.7 times as long (seed 90: 469 → 1,255
/// ticks), and a crowd is not the orbit of a few bots that the wait is for.
pub const DETOUR_FEW: usize = 2;

/// The most cells of bots gone round that a bot remembers ([`SafeMemory::blockers`]).
pub const BLOCKERS_MAX: usize = 4;

/// The longest a bot holds still after stepping aside or finding nothing to drop, before
/// back-off (see [`SafeMemory::backoff`]).
pub const HOLD_MAX: u64 = 6;

/// The most doublings of [`HOLD_MAX`] by back-off.
pub const BACKOFF_MAX: u32 = 4;

/// The `safe` controller. It has no options.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Safe;

/// Slots of `safe`'s counters ([`Controller::tally_names`]).
pub mod tally {
    /// A drop cell chosen (nearest droppable cell on the map).
    pub const CHOICES: usize = 0;
    /// A choice passed over the nearest empty target because a child of it was not yet
    /// known filled: the drop rule deferring a cell.
    pub const CHILD_WAITS: usize = 1;
    /// The chosen cell was found filled, or with a bot on it, and given up.
    pub const RENEWALS: usize = 2;
    /// Nothing droppable known: the bot waited off the shape.
    pub const NOTHING_TO_DROP: usize = 3;
    /// Rule 1: a detour planned round the bots in view.
    pub const REROUTES: usize = 4;
    /// A loaded (or, later, an empty) bot with no detour walked back to a roomy cell.
    pub const YIELDS: usize = 5;
    /// A blocked bot with nowhere roomy to go stepped to a free neighbour.
    pub const SIDESTEPS: usize = 6;
    /// A bot that could do nothing for long gave up and went to park.
    pub const GIVE_UPS: usize = 7;
    /// A bot that started in a hole of the finished shape walked out of it.
    pub const ESCAPES: usize = 8;
    /// A bot finished on a parking cell.
    pub const PARKED: usize = 9;
    /// A bot finished where it stood (no parking cell reachable, or the work is done).
    pub const FINISHED_IN_PLACE: usize = 10;
    /// A bot waited at a lane's mouth for its direction's turn (docs/SAFE.md, "Lanes").
    pub const LANE_WAITS: usize = 11;
    /// The names, by slot, as they appear in `run --json` (`rules`) and in a `check`
    /// report.
    pub const NAMES: [&str; 12] = [
        "choices",
        "child_waits",
        "renewals",
        "nothing_to_drop",
        "reroutes",
        "yields",
        "sidesteps",
        "give_ups",
        "escapes",
        "parked",
        "finished_in_place",
        "lane_waits",
    ];
}

/// The shared plan in a memory. Every bot's plan is the same function of the arena, so it
/// is no part of a bot's state: equality, hashing and serde ignore it, and a memory read
/// back without it builds it again on its next activation.
#[derive(Clone, Default)]
pub struct PlanRef(Option<Arc<Plan>>);

outside_equality!(PlanRef);
impl std::fmt::Debug for PlanRef {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Plan")
    }
}

/// The plans in use, by arena, so that the bots of a run (and runs on the same arena at the
/// same time) share one instead of each keeping a copy (about 16 bytes per cell per bot).
/// A cache of a pure function of the arena: which entry is found never changes a decision.
/// Entries are weak, so a plan goes when its last memory does.
static PLANS: Mutex<Vec<Weak<Plan>>> = Mutex::new(Vec::new());

/// The plan of `arena`: a live one made for an equal arena if there is one, else a new one.
fn shared_plan(arena: &Arena) -> Arc<Plan> {
    let mut plans = PLANS.lock().unwrap_or_else(|e| e.into_inner());
    plans.retain(|w| w.strong_count() > 0);
    if let Some(p) = plans
        .iter()
        .filter_map(Weak::upgrade)
        .find(|p| p.made_for(arena))
    {
        return p;
    }
    let p = Arc::new(Plan::new(arena));
    plans.push(Arc::downgrade(&p));
    p
}

impl PlanRef {
    /// The address of the plan held, if any: for telling shared plans from copies.
    pub fn ptr(&self) -> Option<*const Plan> {
        self.0.as_ref().map(Arc::as_ptr)
    }

    fn get(&mut self, arena: &Arena) -> Arc<Plan> {
        match &self.0 {
            Some(p) if p.fits(arena) => p.clone(),
            _ => {
                let p = shared_plan(arena);
                self.0 = Some(p.clone());
                p
            }
        }
    }
}

/// What the bot is doing.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Mode {
    /// The ordinary cycle: fetch a block, choose a droppable cell, deliver it; also holding
    /// still (`hold > 0`) after a yield, a sidestep, or finding nothing droppable.
    #[default]
    Work,
    /// Walking back to a roomy cell to let others pass (a yield), then holding.
    Yield,
    /// Given up (or done): walking to a parking cell to finish there.
    Leave,
}

/// Where a stored path leads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Goal {
    /// No stored path: the next step plans afresh. Set after a drop, on giving up, yielding
    /// or sidestepping, and when a search finds no way (which tells `deliver` that its drop
    /// cell can no longer be reached on the map).
    #[default]
    None,
    /// Any loading cell (to load there).
    Loading,
    /// Any cell N4-adjacent to this drop cell (to drop from there).
    Beside(CellId),
    /// A roomy cell with no bot seen on it: in `E`, not a loading cell, no target beside it,
    /// not a passage on the map (where a yielding or idle bot holds without blocking anyone).
    Roomy,
    /// A parking cell of the plan with no bot seen on it, where a bot that gave up
    /// finishes.
    Park,
    /// A cell of `E` in no lane and at no mouth of one (leaving where no parking cell can be
    /// reached).
    Off,
    /// Any cell outside the holes: for a bot that started in a hole, the one search that may
    /// pass through hole cells.
    OutOfHole,
}

/// One bot's memory beyond its map.
#[derive(Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct SafeMemory {
    /// The plan every bot computes from the arena. Not part of the state (equality, hashing
    /// and serde skip it); a memory without it builds it again at its next activation.
    #[serde(skip)]
    pub plan: PlanRef,
    /// Working, yielding or leaving (see [`Mode`]).
    pub mode: Mode,
    /// The chosen drop cell.
    pub drop_at: Option<CellId>,
    /// Remaining steps, last step first.
    pub path: Vec<CellId>,
    /// What `path` leads to; a stored path is followed only towards the same goal, else the
    /// bot plans again.
    pub goal: Goal,
    /// Drop cells given up since the last drop (a bot on them, a bump).
    pub rejected: Vec<CellId>,
    /// The action chosen in the previous activation (`None` before the first). Read with the
    /// engine's [`Feedback`] to learn whether a drop, load or move took effect; a success
    /// resets the give-up counters.
    pub last: Option<Action>,
    /// Waits in a row with a bot on the next step.
    pub waits: u32,
    /// Moves in a row that bumped into a bot since the last one that went through, while
    /// seeing no bot. A bot that bumps is blind: it takes the bumped cell for a bot for one
    /// activation (`taken`), waits, and must try the step again to learn whether the bot
    /// has gone, and each try restarts `waits`. So a loaded bot yields after
    /// `LOADED_PATIENCE` bumps as after as many waits: counted by `waits` alone, a blind
    /// loaded bot at a notch's mouth alternated bump and wait, never gave way to the empty
    /// bot inside (which waits for the way out, the pocket rule), and both gave up with
    /// the work in reach (fig2 under `pct:3` with random faults).
    pub bumps: u32,
    /// Activations to hold still.
    pub hold: u32,
    /// Activations in a row without a successful move, load or drop.
    pub stalls: u32,
    /// The ticks the give-up clocks run from (see [`Clock`]). Kept out of serde because
    /// they are absolute ticks: [`Controller::encode_memory`] writes them as they are (for
    /// trace fingerprints), [`Controller::encode_memory_at`] relative to the tick (for
    /// `verify`'s state key, which must not tell ticks apart).
    #[serde(skip)]
    pub clock: Clock,
    /// The map's block count at the last activation.
    pub known: u32,
    /// A digest of the cells of the bots seen at the last activation: when it changes, the
    /// traffic round this bot moves, so it is not stuck.
    pub seen: u64,
    /// How many bots that digest is of. A view with fewer bots and another digest may
    /// only have lost one (a removal, which is no progress, or one that walked out of
    /// view), so only a view of as many bots or more counts as traffic moving.
    pub seen_n: u32,
    /// This bot's signal cell while it has not filled it: set for a bot that starts in a
    /// hole, whose first block goes there once it is out (see [`gates`]).
    pub duty: Option<CellId>,
    /// The gates of holes that bots start in; `None` where no bot does (then nothing is
    /// gated). The same for every bot of a run, from the arena and the starts.
    pub gates: Option<Arc<gates::Gates>>,
    /// Whether the last activation saw any bot. A blind look sees none, so only a look that
    /// saw one can have been a look at all, and only a block appearing since such a look is
    /// a witnessed drop (see `witnessed_drop`).
    pub saw_bots: bool,
    /// Yields and waits for nothing droppable since this bot's last drop: each one doubles
    /// the longest hold (up to [`BACKOFF_MAX`] doublings), so bots that keep meeting in the
    /// same passage or crowd spread out in time (exponential back-off).
    pub backoff: u32,
    /// Activations spent in [`Mode::Leave`] without reaching a parking cell.
    pub leaving: u32,
    /// Activations in a row spent waiting at a lane's mouth for its direction's turn
    /// (a successful move resets it); after [`plan::Lane::half`] of them the bot enters
    /// anyway (see `step_to`).
    pub gate_waits: u32,
    /// Cells of bots this bot waited for and then went the long way round (Rule 1), with
    /// the activations left to remember each: out of view, a planned path keeps off them
    /// as if the bot still stood there (see `age_blockers`). At most
    /// [`BLOCKERS_MAX`], the oldest first.
    pub blockers: Vec<(CellId, u32)>,
    /// A stream seeded by the run's seed and the start cell (not the bot's id), for the
    /// coin flips that break symmetric stand-offs.
    pub rng: SplitMix64,
    /// Search buffers reused between activations; no part of the state (equality, hashing
    /// and serde ignore them, and they never decide anything).
    #[serde(skip)]
    pub scratch: nav::ScratchBox,
}

/// Written by hand for `clone_from`, which `verify` copies every successor's memories
/// with: the derived one is a clone, which frees the destination's lists and search
/// buffers to allocate them again. Every field is named, so a new one fails to compile
/// until it is copied here.
impl Clone for SafeMemory {
    fn clone(&self) -> Self {
        let mut m = SafeMemory::default();
        m.clone_from(self);
        m
    }

    /// Copies every field into this memory's allocations. The search buffers are kept and
    /// their caches forgotten ([`nav::Scratch::forget`]): what a clone starts with, as far
    /// as any decision can tell.
    fn clone_from(&mut self, src: &Self) {
        let SafeMemory {
            plan,
            mode,
            drop_at,
            path,
            goal,
            rejected,
            last,
            waits,
            bumps,
            hold,
            stalls,
            clock,
            known,
            seen,
            seen_n,
            duty,
            gates,
            saw_bots,
            backoff,
            leaving,
            gate_waits,
            blockers,
            rng,
            scratch: _,
        } = src;
        self.plan.clone_from(plan);
        self.mode = *mode;
        self.drop_at = *drop_at;
        self.path.clone_from(path);
        self.goal = *goal;
        self.rejected.clone_from(rejected);
        self.last = *last;
        self.waits = *waits;
        self.bumps = *bumps;
        self.hold = *hold;
        self.stalls = *stalls;
        self.clock = *clock;
        self.known = *known;
        self.seen = *seen;
        self.seen_n = *seen_n;
        self.duty = *duty;
        self.gates.clone_from(gates);
        self.saw_bots = *saw_bots;
        self.backoff = *backoff;
        self.leaving = *leaving;
        self.gate_waits = *gate_waits;
        self.blockers.clone_from(blockers);
        self.rng = *rng;
        self.scratch.forget();
    }
}

/// A memory's encoding: bincode's of the serde fields, then the clock's four ticks
/// (absolute or as ages, as the caller chose), which serde skips.
fn encode_with_ticks(mem: &SafeMemory, ticks: [u64; 4], out: &mut Vec<u8>) {
    bincode::serde::encode_into_std_write(mem, out, bincode::config::standard())
        .expect("writing to a Vec cannot fail");
    for t in ticks {
        out.extend_from_slice(&t.to_le_bytes());
    }
}

/// `verify`'s key of a memory, written by hand: it is a third of the search's
/// instructions with three bots when bincode's serde path writes it (a varint and a
/// capacity check per field and per path cell). Fixed-width fields, tagged enums and
/// length-prefixed lists make it injective as bincode's is, so two memories encode alike
/// exactly when bincode's encodings are alike (test `the_key_encoding_tells_memories_apart_as_bincode_does`)
/// and every state count stays what it was. Trace fingerprints keep bincode's
/// ([`Controller::encode_memory`]), so saved traces still replay. Every field is named,
/// so a new one fails to compile until it is written here.
fn encode_key(mem: &SafeMemory, ticks: [u64; 4], out: &mut Vec<u8>) {
    let SafeMemory {
        plan: _,
        mode,
        drop_at,
        path,
        goal,
        rejected,
        last,
        waits,
        bumps,
        hold,
        stalls,
        clock: _,
        known,
        seen,
        seen_n,
        duty,
        gates,
        saw_bots,
        backoff,
        leaving,
        gate_waits,
        blockers,
        rng,
        scratch: _,
    } = mem;
    // Written into a slice sized for the most it can take, then cut to what it took: one
    // capacity check instead of one per field (they were half of this function's cost).
    let start = out.len();
    out.resize(
        start + 128 + 4 * (path.len() + rejected.len()) + 8 * blockers.len(),
        0,
    );
    let mut w = Put {
        buf: &mut out[start..],
        at: 0,
    };
    w.u8(match mode {
        Mode::Work => 0,
        Mode::Yield => 1,
        Mode::Leave => 2,
    });
    w.opt_cell(*drop_at);
    w.cells(path);
    match *goal {
        Goal::None => w.u8(0),
        Goal::Loading => w.u8(1),
        Goal::Beside(c) => {
            w.u8(2);
            w.u32(c);
        }
        Goal::Roomy => w.u8(3),
        Goal::Park => w.u8(4),
        Goal::Off => w.u8(5),
        Goal::OutOfHole => w.u8(6),
    }
    w.cells(rejected);
    match *last {
        None => w.u8(0),
        Some(Action::Move(d)) => {
            w.u8(1);
            w.u8(d as u8);
        }
        Some(Action::Load) => w.u8(2),
        Some(Action::Drop(c)) => {
            w.u8(3);
            w.u32(c);
        }
        Some(Action::Wait) => w.u8(4),
        Some(Action::Finish) => w.u8(5),
    }
    for v in [
        *waits,
        *bumps,
        *hold,
        *stalls,
        *known,
        *seen_n,
        *backoff,
        *leaving,
        *gate_waits,
    ] {
        w.u32(v);
    }
    w.u64(*seen);
    w.u64(rng.0);
    w.opt_cell(*duty);
    w.u8(u8::from(*saw_bots));
    // Bincode's length prefix of a short list is one byte; the key only needs the length
    // written before the entries.
    w.u32(blockers.len() as u32);
    for &(c, left) in blockers {
        w.u32(c);
        w.u32(left);
    }
    for t in ticks {
        w.u64(t);
    }
    w.u8(u8::from(gates.is_some()));
    let end = start + w.at;
    out.truncate(end);
    if let Some(g) = gates {
        g.encode(out);
    }
}

/// A cursor writing little-endian fields into a slice known to be long enough.
struct Put<'a> {
    buf: &'a mut [u8],
    at: usize,
}

impl Put<'_> {
    fn bytes<const N: usize>(&mut self, b: [u8; N]) {
        self.buf[self.at..self.at + N].copy_from_slice(&b);
        self.at += N;
    }
    fn u8(&mut self, v: u8) {
        self.bytes([v]);
    }
    fn u32(&mut self, v: u32) {
        self.bytes(v.to_le_bytes());
    }
    fn u64(&mut self, v: u64) {
        self.bytes(v.to_le_bytes());
    }
    fn opt_cell(&mut self, c: Option<CellId>) {
        match c {
            None => self.u8(0),
            Some(c) => {
                self.u8(1);
                self.u32(c);
            }
        }
    }
    fn cells(&mut self, cells: &[CellId]) {
        self.u32(cells.len() as u32);
        for &c in cells {
            self.u32(c);
        }
    }
}

/// The least common multiple, `None` on overflow.
fn lcm(a: u64, b: u64) -> Option<u64> {
    let (mut x, mut y) = (a, b);
    while y != 0 {
        (x, y) = (y, x % y);
    }
    (a / x).checked_mul(b)
}

/// The ticks a bot's give-up clocks run from, read from [`View::tick`]. The engine's
/// livelock bound counts ticks from the last drop, so the give-up clock counts ticks too:
/// counted in activations, it had to assume a rate (70 %) and gave up after less than half
/// the bound where every bot acts every tick (16 bots in the corridor under `pct:3` gave
/// up with one cell left and one of them 4 cells from it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct Clock {
    /// The give-up clock runs from here: the tick of the bot's last drop, or of its last
    /// look before a witnessed drop (no later than the drop itself). 0 at the start.
    pub idle_since: u64,
    /// The tick of the previous activation (the last look).
    pub looked: u64,
    /// The tick the bot gave up in (entered [`Mode::Leave`]).
    pub gave_up: u64,
    /// A tick before the last progress the bot knows of: its last success (move, load or
    /// drop; the tick it acted), or the look before it saw a new block or the bots in view
    /// move (the look that saw the old state, if that look saw some bot). So it is never
    /// later than the engine's last progress, and a bot that stops by this clock stops
    /// within the engine's no-progress bound (see [`leave`]).
    pub unstuck: u64,
}

/// The bounds of giving up, from the grid size alone (the bot cannot read the run's
/// bounds). `stall`: activations in a row without any success, well below the engine's
/// no-progress bound `2·(w + h) + 64` ticks even when a bot acts in only 70 % of the ticks;
/// `idle`: ticks without a drop (its own or a witnessed one), so that every bot gives up
/// (and the run ends `incomplete`) before the livelock bound `4·w·h + 256` ticks, with a
/// whole leave (`4·stall` ticks), a pause of up to 64 ticks and `stall` to spare after it.
/// How long a bot that gave up waits, on a target, in a lane or at a lane's mouth, with
/// nothing going on round it before it finishes there (see [`leave`]): the engine's
/// no-progress bound `2·(w + h) + 64` less the longest random pause and 8 ticks.
fn in_the_way(width: u32, height: u32) -> u64 {
    2 * u64::from(width + height) + 64 - u64::from(LONGEST_RANDOM_FAULT) - 8
}

fn limits(arena: &Arena) -> (u32, u64) {
    let (w, h) = (arena.width(), arena.height());
    let stall = w + h + 16;
    let livelock = 4 * u64::from(w) * u64::from(h) + 256;
    let idle = livelock
        .saturating_sub(5 * u64::from(stall) + 64)
        .max(u64::from(stall));
    (stall, idle)
}

impl Controller for Safe {
    type Memory = SafeMemory;

    fn name(&self) -> &'static str {
        "safe"
    }

    fn tally_names(&self) -> &'static [&'static str] {
        &tally::NAMES
    }

    /// Bincode's encoding, then the clock's ticks as they are.
    fn encode_memory(&self, mem: &SafeMemory, out: &mut Vec<u8>) {
        let Clock {
            idle_since,
            looked,
            gave_up,
            unstuck,
        } = mem.clock;
        encode_with_ticks(mem, [idle_since, looked, gave_up, unstuck], out);
    }

    /// The clock's ticks as ages at `now`. A bot that gave up never reads its idle clock
    /// again, one that has not never reads when it gave up, and one that never decides
    /// again reads none (else every tick after a bot finished would make a new state);
    /// those are written as 0. (The last look's age is written in `Mode::Leave` too, where
    /// nothing reads it either: leaving it out would merge more states, and move every
    /// pinned count.)
    fn encode_memory_at(&self, mem: &SafeMemory, now: Option<u64>, out: &mut Vec<u8>) {
        let Clock {
            idle_since,
            looked,
            gave_up,
            unstuck,
        } = mem.clock;
        let ages = match now {
            None => [0; 4],
            Some(now) => {
                let age = |t: u64| now.saturating_sub(t);
                // Read only as `age >= in_the_way`: older ages are one.
                let stuck = mem.plan.0.as_ref().map_or(age(unstuck), |p| {
                    age(unstuck).min(in_the_way(p.width, p.height))
                });
                if mem.mode == Mode::Leave {
                    [0, age(looked), age(gave_up), stuck]
                } else {
                    [age(idle_since), age(looked), 0, stuck]
                }
            }
        };
        encode_key(mem, ages, out);
    }

    /// The search buffers: a fresh set is what a clone starts with.
    fn shed_memory(&self, mem: &mut SafeMemory) -> Option<Box<nav::Scratch>> {
        mem.scratch.take()
    }

    fn refit_memory(
        &self,
        mem: &mut SafeMemory,
        spare: Box<nav::Scratch>,
    ) -> Option<Box<nav::Scratch>> {
        mem.scratch.refit(spare)
    }

    /// The lanes' timetables: each repeats every two halves, all of them together every
    /// least common multiple of those.
    fn tick_period(&self, arena: &Arena) -> Option<u64> {
        let plan = shared_plan(arena);
        let mut period: Option<u64> = None;
        for lane in plan.lanes() {
            let p = 2 * lane.half();
            period = Some(match period {
                None => p,
                Some(q) => lcm(q, p).unwrap_or(u64::MAX),
            });
        }
        period
    }

    /// `decide` never reads [`View::id`] and the memory's stream is seeded by the start
    /// cell, so renaming bots together with their memories renames every successor.
    fn identity_free(&self) -> bool {
        true
    }

    /// Without the deployment: as if no bot started in a hole.
    fn init(&self, arena: &Arena, id: BotId, start: CellId, seed: u64) -> SafeMemory {
        self.init_deployed(arena, id, start, &[], seed)
    }

    fn init_deployed(
        &self,
        arena: &Arena,
        _id: BotId,
        start: CellId,
        starts: &[CellId],
        seed: u64,
    ) -> SafeMemory {
        let mut m = SafeMemory {
            rng: SplitMix64(Rng::derive(seed, 0x3000 + u64::from(start))),
            ..SafeMemory::default()
        };
        let plan = m.plan.get(arena);
        m.gates = gates::Gates::new(arena, &plan, starts).map(Arc::new);
        m.duty = m.gates.as_ref().and_then(|g| g.duty(start));
        m
    }

    fn decide(&self, view: &View<'_>, mem: &mut SafeMemory) -> Decision {
        let plan = mem.plan.get(view.arena);
        let mut dec = Decision::new(Action::Wait);
        learn(view, mem, &plan);
        let (stall, idle) = limits(view.arena);
        age_blockers(view, mem, stall);
        let action = if view.known_complete() {
            // The map is never wrong: the work is done (the run ends this tick).
            dec.tally.bump(tally::FINISHED_IN_PLACE);
            Action::Finish
        } else {
            let idle_for = view.tick.saturating_sub(mem.clock.idle_since);
            if mem.mode != Mode::Leave && (mem.stalls >= stall || idle_for >= idle) {
                mem.mode = Mode::Leave;
                mem.clock.gave_up = view.tick;
                mem.path.clear();
                mem.goal = Goal::None;
                mem.leaving = 0;
                // A hold left from working would count towards finishing in place, on a
                // cell that is only roomy on this map, not a parking cell.
                mem.hold = 0;
                dec.tally.bump(tally::GIVE_UPS);
            }
            work(view, mem, &plan, &mut dec, stall)
        };
        // Waiting for a lane's turn is bounded by its timetable, not a stall.
        if !matches!(action, Action::Move(_) | Action::Load | Action::Drop(_))
            && dec.tally.0[tally::LANE_WAITS] == 0
        {
            mem.stalls += 1;
        }
        mem.last = Some(action);
        dec.action = action;
        dec
    }
}

/// Takes in what the last action did.
fn learn(view: &View<'_>, mem: &mut SafeMemory, plan: &Plan) {
    let bumped = matches!(view.feedback, Feedback::Bumped(_));
    match mem.last {
        Some(Action::Drop(d)) if !bumped => {
            if mem.duty == Some(d) {
                mem.duty = None;
            }
            mem.drop_at = None;
            mem.backoff = 0;
            mem.rejected.clear();
            mem.path.clear();
            mem.goal = Goal::None;
            mem.clock.idle_since = mem.clock.looked;
            mem.stalls = 0;
            mem.clock.unstuck = mem.clock.looked;
        }
        Some(Action::Drop(d)) => {
            mem.rejected.push(d);
            mem.drop_at = None;
        }
        // A load is a success (the stall clock restarts) but no drop, and the engine's
        // livelock bound runs from the last drop: so does the give-up clock. Restarted by
        // loads, a bot that took a whole `idle` bound to reach a factory had a second one
        // after it (a corridor under `lag:0.3` with random faults became a livelock).
        Some(Action::Load) if !bumped => {
            mem.stalls = 0;
            mem.clock.unstuck = mem.clock.looked;
        }
        Some(Action::Move(_)) if bumped => {
            // A move that failed is no success: a blind bot bumping into a bot it cannot
            // see is as stuck as one that waits.
            mem.path.clear();
            mem.stalls += 1;
            mem.bumps = mem.bumps.saturating_add(1);
        }
        Some(Action::Move(_)) => {
            mem.stalls = 0;
            mem.gate_waits = 0;
            mem.bumps = 0;
            mem.clock.unstuck = mem.clock.looked;
        }
        _ => {}
    }
    // A bot in view: the bot sees again, and sight, not bumps, tells it what is in the way.
    if !view.bots_seen.is_empty() {
        mem.bumps = 0;
    }
    // New blocks in view: the work goes on round this bot, so it is not stuck.
    if view.known_count != mem.known {
        if witnessed_drop(view, mem) {
            mem.clock.idle_since = mem.clock.looked;
        }
        mem.known = view.known_count;
        mem.stalls = 0;
        news(mem);
    }
    // Bots in view moved: the traffic round this bot goes on, so it is not wedged. Seeing
    // nobody (alone, or blind) tells nothing and keeps the last digest, so that blindness
    // coming and going is no news.
    let seen = view
        .bots_seen
        .iter()
        .fold(0u64, |h, &c| h.wrapping_add(mix(u64::from(c))));
    if !view.bots_seen.is_empty() && seen != mem.seen {
        let n = view.bots_seen.len() as u32;
        if n >= mem.seen_n {
            mem.stalls = 0;
            news(mem);
        }
        mem.seen = seen;
        mem.seen_n = n;
    }
    mem.saw_bots = !view.bots_seen.is_empty();
    mem.clock.looked = view.tick;
    if mem.path.last() == Some(&view.at) {
        mem.path.pop();
    }
    // A plan that no longer fits the map (a step now known filled) is planned again.
    if mem
        .path
        .iter()
        .any(|&c| view.known_blocks.contains(c as usize) || !plan.walkable(c))
    {
        mem.path.clear();
    }
}

/// News round the bot (a new block, the bots in view moved) as progress for
/// [`Clock::unstuck`], stamped with the last look: what it saw then was the old state, so
/// the change came later. Only a last look that saw some bot counts (a blind look sees
/// nothing, and a bot cannot tell a blind look from an empty one): after one that saw no
/// bot the change may be older, and the clock stays where it was.
fn news(mem: &mut SafeMemory) {
    if mem.saw_bots {
        mem.clock.unstuck = mem.clock.looked;
    }
}

fn work(
    view: &View<'_>,
    mem: &mut SafeMemory,
    plan: &Plan,
    dec: &mut Decision,
    stall: u32,
) -> Action {
    let arena = view.arena;
    if plan.zone(view.at) == Zone::Hole {
        // Started inside a hole of the finished shape: walk out first (holes are walls to
        // everyone else, so nobody follows).
        dec.tally.bump(tally::ESCAPES);
        return step_to(view, mem, plan, Goal::OutOfHole, dec, true);
    }
    if mem.mode == Mode::Leave {
        return leave(view, mem, plan, dec, stall);
    }
    if mem.hold > 0 {
        mem.hold -= 1;
        return Action::Wait;
    }
    if mem.mode == Mode::Yield {
        if roomy(view, plan, view.at) {
            mem.mode = Mode::Work;
            mem.path.clear();
            mem.goal = Goal::None;
            mem.hold = hold(mem, view.arena);
            return Action::Wait;
        }
        return to_roomy(view, mem, plan, dec);
    }
    if !view.carrying {
        if arena.is_loading(view.at) {
            return Action::Load;
        }
        return step_to(view, mem, plan, Goal::Loading, dec, false);
    }
    deliver(view, mem, plan, dec)
}

fn deliver(view: &View<'_>, mem: &mut SafeMemory, plan: &Plan, dec: &mut Decision) -> Action {
    let known = view.known_blocks;
    if let Some(d) = mem.drop_at {
        if known.contains(d as usize) || view.sees_bot_at(d) {
            if view.sees_bot_at(d) {
                mem.rejected.push(d);
            }
            mem.drop_at = None;
            mem.path.clear();
            dec.tally.bump(tally::RENEWALS);
        }
    }
    if mem.drop_at.is_none() {
        match choose(view, mem, plan, dec) {
            Some(d) => {
                dec.tally.bump(tally::CHOICES);
                mem.drop_at = Some(d);
                mem.path.clear();
            }
            None => {
                // Nothing droppable known (all taken by bots in view, or rejected): wait
                // off the shape, out of everyone's way, then look again.
                dec.tally.bump(tally::NOTHING_TO_DROP);
                mem.rejected.clear();
                mem.drop_at = None;
                mem.mode = Mode::Yield;
                if roomy(view, plan, view.at) {
                    mem.mode = Mode::Work;
                    mem.hold = hold(mem, view.arena);
                    return Action::Wait;
                }
                return to_roomy(view, mem, plan, dec);
            }
        }
    }
    let d = mem.drop_at.expect("chosen above");
    if view.arena.adjacent(view.at, d) {
        debug_assert!(may_drop(plan, mem, known, d, true));
        return Action::Drop(d);
    }
    let a = step_to(view, mem, plan, Goal::Beside(d), dec, false);
    if a == Action::Wait && mem.goal == Goal::None {
        // No way to the cell on the map any more: the cells round it became known filled
        // meanwhile. The safety invariant says no empty target is ever cut off, so the
        // cell is filled too, unseen; choose again next time.
        mem.drop_at = None;
        dec.tally.bump(tally::RENEWALS);
    }
    a
}

/// The drop rule with the gates of holes that bots start in: `T`'s rule
/// ([`Plan::droppable`], or with `round_open` its fallback
/// [`Plan::droppable_round_open`]), and the gates' ([`gates::Gates::allow`]).
fn may_drop(
    plan: &Plan,
    mem: &SafeMemory,
    known: &FixedBitSet,
    c: CellId,
    round_open: bool,
) -> bool {
    let tree = if round_open {
        plan.droppable_round_open(known, c)
    } else {
        plan.droppable(known, c)
    };
    tree && mem
        .gates
        .as_ref()
        .is_none_or(|g| g.allow(known, c, mem.duty))
}

/// The nearest droppable cell on the map, by the plain rule, else by its fallback
/// ([`Plan::droppable_round_open`]): the forest's order where it can be kept, and where
/// it cannot (every cell it allows holds a bot, was given up, or waits for a child that
/// something keeps empty), whatever safety still allows.
fn choose(
    view: &View<'_>,
    mem: &mut SafeMemory,
    plan: &Plan,
    dec: &mut Decision,
) -> Option<CellId> {
    choose_by(view, mem, plan, dec, false).or_else(|| choose_by(view, mem, plan, dec, true))
}

/// [`choose`] by one rule: a breadth-first search from the bot over cells it may walk,
/// ignoring bots; the first cell reached with a droppable, unrejected, bot-free neighbour
/// decides (ties by search order, so by the fixed neighbour order).
fn choose_by(
    view: &View<'_>,
    mem: &mut SafeMemory,
    plan: &Plan,
    dec: &mut Decision,
    round_open: bool,
) -> Option<CellId> {
    let (arena, known) = (view.arena, view.known_blocks);
    let n = arena.len() as usize;
    let mut seen = FixedBitSet::with_capacity(n);
    let mut queue = VecDeque::new();
    seen.insert(view.at as usize);
    queue.push_back(view.at);
    let mut deferred = false;
    while let Some(c) = queue.pop_front() {
        for m in arena.n4(c) {
            if arena.is_target(m) && !known.contains(m as usize) {
                if may_drop(plan, mem, known, m, round_open) {
                    if m != view.at && !view.sees_bot_at(m) && !mem.rejected.contains(&m) {
                        if deferred {
                            dec.tally.bump(tally::CHILD_WAITS);
                        }
                        return Some(m);
                    }
                } else {
                    deferred = true;
                }
            }
            if seen.contains(m as usize) || !plan.walkable(m) || !nav::open(arena, known, m) {
                continue;
            }
            seen.insert(m as usize);
            queue.push_back(m);
        }
    }
    None
}

/// A yield's walk to a roomy cell. Where the map shows none within reach (a tiny world
/// whose margin is all passages and cells beside targets), the bot steps aside to a free
/// neighbour and holds there, as it would on a roomy cell, and then looks for work again:
/// waiting for a roomy cell that is not there made both bots of a 10-cell ring give up
/// while one waited for the other's signal cell (docs/SAFE.md, "Holes with bots in
/// them"); holding where it stood boxed an empty bot in (below).
fn to_roomy(view: &View<'_>, mem: &mut SafeMemory, plan: &Plan, dec: &mut Decision) -> Action {
    let a = step_to(view, mem, plan, Goal::Roomy, dec, false);
    if a == Action::Wait && mem.goal == Goal::None && mem.path.is_empty() {
        // No roomy cell on the map: step aside as a yield does rather than hold where it
        // stands. Two loaded bots held so on either side of an empty bot in a one-cell
        // slot of the shape, out of each other's view at radius 1, until all three gave
        // up with the slot's cell left (`verify --fail-incomplete`, 3 bots on a line of
        // five targets: docs/SAFE.md).
        mem.mode = Mode::Work;
        let a = sidestep(view, mem, plan, dec, view.at);
        if a == Action::Wait {
            mem.hold = hold(mem, view.arena);
        }
        return a;
    }
    a
}

/// Off the shape and out of everyone's way: in `E`, not a loading cell, no target beside
/// it, and not a passage on the map (its open neighbours stay joined round it), so a bot
/// holding there blocks nobody's way. Whether a bot is seen on it is the goal test's
/// business (`reached`), not this one's: a cell is roomy whoever stands there now.
fn roomy(view: &View<'_>, plan: &Plan, c: CellId) -> bool {
    let arena = view.arena;
    plan.zone(c) == Zone::Exterior
        && !arena.is_loading(c)
        && !arena.n4(c).any(|m| arena.is_target(m))
        && nav::locally_simple(arena, view.known_blocks, c)
}

fn reached(view: &View<'_>, plan: &Plan, goal: Goal, c: CellId) -> bool {
    let arena = view.arena;
    match goal {
        Goal::Loading => arena.is_loading(c),
        Goal::Beside(d) => arena.adjacent(c, d),
        Goal::Roomy => roomy(view, plan, c) && !view.sees_bot_at(c),
        // Never the bot's own cell: `leave` stops there when it may, and when it may not
        // (see `clear_to_stop`), the bot looks for another.
        Goal::Park => plan.is_park(c) && !view.sees_bot_at(c) && c != view.at,
        Goal::Off => off_the_way(plan, c) && !view.sees_bot_at(c) && c != view.at,
        Goal::OutOfHole => plan.zone(c) != Zone::Hole,
        Goal::None => false,
    }
}

/// Where a bot that gave up and can reach no parking cell may finish: in `E`, in no lane
/// and at no lane's mouth (a bot finished there would shut the lane for good).
fn off_the_way(plan: &Plan, c: CellId) -> bool {
    plan.zone(c) == Zone::Exterior && plan.lane(c).is_none() && !plan.is_mouth(c)
}

/// Whether a bot may stop for good on `c` without cutting anyone's way, as far as its
/// window tells: the open N4 neighbours of `c` stay linked round it through the ring's
/// open cells, whichever of the bots it sees on the ring are there for good (crashed or
/// finished: a wall, and nothing to link) and whichever are passing (to link, and a way).
/// A bot cannot tell which, so every split is tried (at most 2^8, only when about to stop).
/// The parking cells keep `E` joined with a bot on every one of them (see [`Plan`]), but not
/// beside crashed bots: two crashed bots in a corridor's lobby and three bots parked round
/// them walled the passage off from the factories, and two loaded bots that could still
/// have finished the work gave up behind them (corridor, 16 bots, random faults).
/// The map is exact on the ring (it lies inside the window) unless the bot is blind.
fn clear_to_stop(view: &View<'_>, c: CellId) -> bool {
    let ring = nav::ring(view.arena, c);
    let (mut open_bits, mut bots) = (0u8, 0u8);
    for (i, r) in ring.iter().enumerate() {
        if let Some(n) = *r {
            if nav::open(view.arena, view.known_blocks, n) {
                open_bits |= 1 << i;
                if view.sees_bot_at(n) {
                    bots |= 1 << i;
                }
            }
        }
    }
    // Every subset of `bots`, as walls (the empty one last).
    let mut walls = bots;
    loop {
        if !nav::ring_simple(open_bits & !walls) {
            return false;
        }
        if walls == 0 {
            return true;
        }
        walls = (walls - 1) & bots;
    }
}

/// Whether a search towards `goal` from `at` keeps out of the lanes: a bot that gave up
/// parks on its own side of them. Leaving through a lane, the last bot of a corridor run
/// waited at the mouth for its direction's turn, a pause came on top, and the engine's
/// no-progress bound ran out (a deadlock under `lag:0.3` with random faults). A bot in a
/// lane walks out of it as before.
fn keeps_off_lanes(plan: &Plan, goal: Goal, at: CellId) -> bool {
    matches!(goal, Goal::Park | Goal::Off) && plan.lane(at).is_none()
}

/// Whether `c` is taken as far as this activation can tell: a bot seen on it, or the last
/// move bumped into it. A blind bot sees no bot, and kept stepping into the one in its
/// way: bumping for a whole stall bound at the mouth of a notch, it gave up and finished
/// there, and the empty bot inside, which waits for the way out as the pocket rule says,
/// never got out (u-trap under random faults). Taken for a bot, the bump lets the rules
/// for a bot on the next step act.
fn taken(view: &View<'_>, c: CellId) -> bool {
    view.sees_bot_at(c) || view.feedback == Feedback::Bumped(c)
}

/// Plans into `mem.path` a shortest path to `goal` on the map through walkable cells (and
/// hole cells when `holes`), round the bots in view when `round_bots`; never through a
/// lane when [`keeps_off_lanes`]. On success the path it replaced is left in
/// `mem.scratch.tmp` until the next search, so Rule 1 can keep it instead (see `step_to`).
fn plan_path(
    view: &View<'_>,
    mem: &mut SafeMemory,
    plan: &Plan,
    goal: Goal,
    holes: bool,
    round_bots: bool,
) -> bool {
    let mut tmp = std::mem::take(&mut mem.scratch.tmp);
    let off_lanes = keeps_off_lanes(plan, goal, view.at);
    let blockers = std::mem::take(&mut mem.blockers);
    // Round the remembered bots out of view where a way round them is known, else as if
    // they had gone.
    let mut found = false;
    for remember in [true, false] {
        if !remember && blockers.is_empty() {
            break;
        }
        found = nav::bfs_path_into(
            view.arena,
            view.known_blocks,
            view.at,
            |c| reached(view, plan, goal, c),
            |c| {
                !(plan.walkable(c) || holes)
                    || (round_bots && taken(view, c))
                    || (off_lanes && plan.lane(c).is_some())
                    || (remember && blockers.iter().any(|&(b, _)| b == c))
            },
            &mut mem.scratch,
            &mut tmp,
        ) && !tmp.is_empty();
        if found {
            break;
        }
    }
    mem.blockers = blockers;
    if found {
        std::mem::swap(&mut mem.path, &mut tmp);
        mem.goal = goal;
    }
    mem.scratch.tmp = tmp;
    found
}

/// One step towards `goal`: follow the stored path, plan when needed, detour round a bot
/// on the next step (rule 1), and when there is no detour wait, then yield.
fn step_to(
    view: &View<'_>,
    mem: &mut SafeMemory,
    plan: &Plan,
    goal: Goal,
    dec: &mut Decision,
    holes: bool,
) -> Action {
    let arena = view.arena;
    let at = view.at;
    if reached(view, plan, goal, at) {
        mem.path.clear();
        return Action::Wait;
    }
    let usable = mem.goal == goal
        && mem
            .path
            .last()
            .is_some_and(|&n| arena.adjacent(at, n) && view.passable(n));
    if !usable {
        if mem.goal == goal {
            dec.replans += 1;
        }
        if !plan_path(view, mem, plan, goal, holes, false) {
            mem.path.clear();
            mem.goal = Goal::None;
            return Action::Wait;
        }
    }
    let next = *mem.path.last().expect("a planned path has a step");
    let heading = plan.heading(at, next);
    if !taken(view, next) {
        let gate = approaching_gate(view, plan, &mem.path)
            .or_else(|| gated(view, plan, at, next).then_some(next));
        if gate.is_some_and(|e| mem.gate_waits < gate_patience(plan, e)) {
            // Not this direction's turn in the lane: wait at the mouth. A legitimate wait
            // is at most `2·half − window` ticks; a pause that takes the bot's window
            // makes it two cycles, and the last active bot of a corridor run, waiting
            // so with a crashed bot in view, outlasted the engine's no-progress bound. So
            // after half a cycle of activations in a row it goes in out of turn: the
            // lane's rules for a bot whose direction is not privileged still apply (it
            // backs out from any bot it meets).
            mem.gate_waits += 1;
            dec.tally.bump(tally::LANE_WAITS);
            mem.waits = 0;
            return Action::Wait;
        }
        mem.waits = 0;
        return arena.dir_to(at, next).map_or(Action::Wait, Action::Move);
    }
    // Rule 1: a bot on the next step; plan round the bots in view.
    dec.replans += 1;
    let before = mem.path.len();
    let blocker = next;
    if plan_path(view, mem, plan, goal, holes, true) {
        let next = *mem.path.last().expect("a planned path has a step");
        // Taken at once unless it turns back (against the replaced path's first step,
        // which `plan_path` left in the scratch) or adds more than `DETOUR_SLACK` steps;
        // see `DETOUR_PATIENCE`.
        let long = || {
            mem.path.len() > before + DETOUR_SLACK
                || mem
                    .scratch
                    .tmp
                    .last()
                    .and_then(|&o| arena.dir_to(at, o))
                    .zip(arena.dir_to(at, next))
                    .is_some_and(|(was, now)| now == was.opposite())
        };
        let long = long();
        if mem.waits < DETOUR_PATIENCE && view.bots_seen.len() <= DETOUR_FEW && long {
            // Keep the replaced path (`plan_path` left it in the scratch) and wait for the
            // bot in the way.
            std::mem::swap(&mut mem.path, &mut mem.scratch.tmp);
        } else if !gated(view, plan, at, next) {
            if long && mem.waits >= DETOUR_PATIENCE {
                remember_blocker(mem, blocker, limits(arena).0);
            }
            dec.tally.bump(tally::REROUTES);
            mem.waits = 0;
            return arena.dir_to(at, next).map_or(Action::Wait, Action::Move);
        }
    }
    // No way round: wait for the cell, and after a while yield.
    mem.waits += 1;
    dec.wants = Some(next);
    // The bot in the way is in a pocket of the map (no cell of `E` off the lanes beyond it
    // but through this bot's cell): this bot stands in its only way out, so it backs out at
    // once, and the deeper bot has the way (the bot in the pocket, seeing `E` beyond this
    // one, waits).
    // A bot that is itself in such a pocket has the way: it waits.
    let inside = pocket(view, plan, next, at);
    let yields = !inside
        && (pocket(view, plan, at, next)
            || match heading {
                // About to enter a lane whose first cell holds a bot: the lane is in use towards
                // this bot, or by one just ahead; out of the mouth at once, so whoever comes out
                // can.
                Some((_, _, true)) => true,
                // In a lane: the direction whose turn it is keeps on (waiting for the bot ahead,
                // or for the one in the way to back out), the other backs out at once. A step out
                // through the mouth waits for the bot there, which gives way as above.
                Some((l, dir, false)) => {
                    let lane = &plan.lanes()[l as usize];
                    if plan.lane(next).is_none() || lane.privileged(dir, view.tick) {
                        mem.waits >= EMPTY_PATIENCE && mem.rng.below(2) == 1
                    } else {
                        true
                    }
                }
                // A loaded bot yields at once (three waits tell a stand-off from a leader that is
                // merely slow to move on); an empty one, heading out, much later and on a coin
                // flip, which settles the rarer stand-offs of two empty bots.
                // Bumps in a row count as waits: see `SafeMemory::bumps`.
                None if view.carrying || mem.mode == Mode::Leave => {
                    mem.waits.max(mem.bumps) >= LOADED_PATIENCE
                }
                None => mem.waits >= EMPTY_PATIENCE && mem.rng.below(2) == 1,
            });
    if yields {
        mem.waits = 0;
        dec.wants = None;
        if let (Goal::Beside(d), None, true) = (goal, heading, view.carrying) {
            // No way to the drop cell it may take now (the bots in view cut every way on
            // the map, or the detour enters a lane out of its turn): give the cell up for
            // now, as if a bot stood on it, and take the next one after the yield. Kept,
            // a cell whose only approach a crashed bot holds drew every bot back to it, and
            // they gave up with other cells open elsewhere (a ring under `lag:0.3` with
            // random faults).
            mem.rejected.push(d);
            mem.drop_at = None;
        }
        return give_way(view, mem, plan, dec, next);
    }
    Action::Wait
}

/// Whether the cells joined to `next` on the map without passing `at` hold no cell of `E`
/// off the lanes and the dead ends ([`Plan::is_dead_end`]): a pocket whose only way out is
/// `at`. A breadth-first search over walkable cells not
/// known filled (bots are no walls), cut off after `64 + 2·(w + h)` cells (then: no pocket).
fn pocket(view: &View<'_>, plan: &Plan, at: CellId, next: CellId) -> bool {
    let (arena, known) = (view.arena, view.known_blocks);
    let open_exterior = |c: CellId| {
        plan.zone(c) == Zone::Exterior && plan.lane(c).is_none() && !plan.is_dead_end(c)
    };
    if open_exterior(next) {
        return false;
    }
    let budget = 64 + 2 * (arena.width() + arena.height()) as usize;
    let mut seen = FixedBitSet::with_capacity(arena.len() as usize);
    let mut queue = VecDeque::new();
    seen.insert(at as usize);
    seen.insert(next as usize);
    queue.push_back(next);
    let mut count = 1;
    while let Some(c) = queue.pop_front() {
        for m in arena.n4(c) {
            if seen.contains(m as usize) || !plan.walkable(m) || !nav::open(arena, known, m) {
                continue;
            }
            if open_exterior(m) {
                return false;
            }
            count += 1;
            if count > budget {
                return false;
            }
            seen.insert(m as usize);
            queue.push_back(m);
        }
    }
    true
}

/// Activations in a row a bot waits at a lane's mouth before it enters out of turn: half a
/// cycle of the lane `next` is in.
fn gate_patience(plan: &Plan, next: CellId) -> u32 {
    plan.lane(next).map_or(u32::MAX, |(_, l)| {
        u32::try_from(l.half()).unwrap_or(u32::MAX)
    })
}

/// The lane cell a bot two steps before a mouth would enter the lane by, if that is out of
/// its direction's turn and the bot sees another bot: such a bot waits where it is, off the
/// mouth's neighbours. Bots that waited for their turn next to the corridor's inner mouth
/// stood on every cell round it, and the loaded bots coming out of the passage had nowhere
/// to step: the direction's turn ran out, they backed out, and the work stalled for hundreds
/// of ticks (16 bots under `lag:0.3` with pauses and blindness).
fn approaching_gate(view: &View<'_>, plan: &Plan, path: &[CellId]) -> Option<CellId> {
    let [.., entry, mouth, next] = *path else {
        return None;
    };
    if view.bots_seen.is_empty()
        || !plan.is_mouth(mouth)
        || plan.is_mouth(view.at)
        || plan.is_mouth(next)
        || plan.lane(view.at).is_some()
        || plan.lane(next).is_some()
    {
        return None;
    }
    match plan.heading(mouth, entry) {
        Some((l, dir, true)) if !plan.lanes()[l as usize].open(dir, view.tick) => Some(entry),
        _ => None,
    }
}

/// Whether the step from `at` to `next` enters a lane out of its direction's turn, with
/// another bot in view (a bot that sees nobody goes in at any time: should it meet a bot
/// whose turn it is, it backs out, see `step_to`).
fn gated(view: &View<'_>, plan: &Plan, at: CellId, next: CellId) -> bool {
    !view.bots_seen.is_empty()
        && matches!(plan.heading(at, next), Some((l, dir, true))
            if !plan.lanes()[l as usize].open(dir, view.tick))
}

/// Remembers the cell of a bot this bot waited for and then went the long way round
/// ([`SafeMemory::blockers`]), for `stall` activations.
fn remember_blocker(mem: &mut SafeMemory, c: CellId, stall: u32) {
    mem.blockers.retain(|&(b, _)| b != c);
    if mem.blockers.len() == BLOCKERS_MAX {
        mem.blockers.remove(0);
    }
    mem.blockers.push((c, stall));
}

/// Object permanence for the bots this bot went the long way round. A crashed bot looks
/// like one that waits, and out of view like nothing at all: a loaded bot between two
/// crashed bots, each out of view from the other, went the long way round the one it saw,
/// met the other, and came back the short way to the first, until it gave up (cross 3631
/// with 4 bots, pentagram 4394 with 16, under random faults; 1,700 ticks and more without a
/// drop). So it plans round the cell of such a bot while that cell is out of view, for one
/// stall bound of activations. In view, sight decides: a cell seen empty is forgotten, one
/// seen taken is remembered afresh.
fn age_blockers(view: &View<'_>, mem: &mut SafeMemory, stall: u32) {
    if mem.blockers.is_empty() {
        return;
    }
    mem.blockers.retain_mut(|(c, left)| {
        if view.arena.chebyshev(view.at, *c) <= view.radius {
            if !view.sees_bot_at(*c) {
                return false;
            }
            *left = stall;
            return true;
        }
        *left -= 1;
        *left > 0
    });
}

/// Backs out of a stand-off: towards a roomy cell round the bots in view when one can be
/// reached, else one step to a random free neighbour; then holds.
fn give_way(
    view: &View<'_>,
    mem: &mut SafeMemory,
    plan: &Plan,
    dec: &mut Decision,
    blocked: CellId,
) -> Action {
    let arena = view.arena;
    if matches!(mem.mode, Mode::Work | Mode::Yield) {
        // A failed `plan_path` leaves the path and its goal as they were.
        if plan_path(view, mem, plan, Goal::Roomy, false, true) {
            dec.tally.bump(tally::YIELDS);
            mem.mode = Mode::Yield;
            let next = *mem.path.last().expect("a planned path has a step");
            return arena
                .dir_to(view.at, next)
                .map_or(Action::Wait, Action::Move);
        }
    }
    sidestep(view, mem, plan, dec, blocked)
}

/// One step to a random free neighbour other than `blocked`, then a hold (none where the
/// step ends in a lane or on a target); a wait where no neighbour is free.
fn sidestep(
    view: &View<'_>,
    mem: &mut SafeMemory,
    plan: &Plan,
    dec: &mut Decision,
    blocked: CellId,
) -> Action {
    let arena = view.arena;
    // Off the shape if it can: a bot on an empty target keeps that cell and the cells above
    // it in `T` from being filled, and a root at the mouth of a notch may be the last cell
    // left.
    let (mut free, mut off) = ([0 as CellId; 4], 0);
    let mut on = 4;
    for n in arena.n4(view.at) {
        if n != blocked && view.passable(n) && plan.walkable(n) && !view.sees_bot_at(n) {
            if arena.is_target(n) {
                on -= 1;
                free[on] = n;
            } else {
                free[off] = n;
                off += 1;
            }
        }
    }
    let choices = if off > 0 { &free[..off] } else { &free[on..] };
    if choices.is_empty() {
        return Action::Wait;
    }
    dec.tally.bump(tally::SIDESTEPS);
    let to = choices[mem.rng.below(choices.len() as u64) as usize];
    mem.path.clear();
    mem.goal = Goal::None;
    // Never hold inside a lane (the bots it backs away from need it to move on) nor on a
    // target (a bot holding there keeps it, and the cells above it in `T`, empty).
    mem.hold = if plan.lane(to).is_some() || arena.is_target(to) {
        0
    } else {
        hold(mem, view.arena)
    };
    arena.dir_to(view.at, to).map_or(Action::Wait, Action::Move)
}

/// Given up: walk to a parking cell and finish there. Where the map shows no parking cell
/// within reach, finish on the first cell of `E` reached (off the shape: no target is kept
/// from being filled); and a bot that cannot move on for an eighth as long again as it
/// took to give up, or for half as long once it has moved since, finishes where it
/// stands, before the engine's no-progress bound (in a lane, at its mouth or on a target
/// only once nothing has gone on round it for the bound less the longest random pause
/// and 8 ticks).
/// On a target cell that keeps the cell and the cells above it in `T` empty: the run may end
/// `incomplete` (never unsafe); keeping such a bot active instead turned those runs into
/// livelocks (docs/SAFE.md, "What is not proved").
fn leave(
    view: &View<'_>,
    mem: &mut SafeMemory,
    plan: &Plan,
    dec: &mut Decision,
    stall: u32,
) -> Action {
    // It stops only where its window shows that it cuts no way ([`clear_to_stop`]), for
    // half a stall bound of leaving; after that wherever the plan says it may. A window
    // cannot see a way round beyond it: refusing every cell, a bot beside a crashed bot on
    // a ring's row of parking cells finished in place 218 ticks later instead.
    let clear = mem.leaving >= stall / 2 || clear_to_stop(view, view.at);
    if plan.is_park(view.at) && clear {
        dec.tally.bump(tally::PARKED);
        return Action::Finish;
    }
    mem.leaving += 1;
    // `leaving > stalls`: it has moved since it gave up, and is stuck again. Then half the
    // stall bound is enough: counting the whole bound again from that move, with a pause
    // of 48 ticks in it, outlasted the engine's no-progress bound (a corridor under
    // `lag:0.3` with random faults).
    let stuck_again = mem.leaving > mem.stalls && mem.stalls >= stall / 2;
    let left_for = view.tick.saturating_sub(mem.clock.gave_up);
    // On a target, in a lane or at a lane's mouth, a bot that finishes keeps the work from
    // being done or walls the lane for good. There it stops only once nothing has gone on
    // round it for [`in_the_way`] ticks, so that a pause nearby is waited out: a loaded
    // convoy in the corridor's passage, its head paused for 46 ticks and its tail for as
    // long, gave up and walled the passage (corridor 2025, 7986), and an empty bot deep in
    // a notch of the cross, waiting for the bots at its mouth to back out, finished inside
    // it (cross 5548). `unstuck` is stamped before the progress it stands for, so before
    // the engine's last progress; the wait leaves the longest random pause and 8 ticks
    // more of the engine's no-progress bound `2·(w + h) + 64`, so that a bot paused just as
    // its wait runs out, the last one active, still finishes within it.
    let on_way =
        plan.lane(view.at).is_some() || plan.is_mouth(view.at) || view.arena.is_target(view.at);
    let wait = in_the_way(view.arena.width(), view.arena.height());
    let frozen = !on_way || view.tick.saturating_sub(mem.clock.unstuck) >= wait;
    if left_for > 4 * u64::from(stall)
        || (frozen && (mem.stalls >= stall + stall / 8 || stuck_again))
    {
        dec.tally.bump(tally::FINISHED_IN_PLACE);
        return Action::Finish;
    }
    if mem.hold > 0 {
        mem.hold -= 1;
        return Action::Wait;
    }
    let goal = if mem.goal == Goal::Off {
        Goal::Off
    } else {
        let off_lanes = keeps_off_lanes(plan, Goal::Park, view.at);
        let to_park = nav::bfs_path_into(
            view.arena,
            view.known_blocks,
            view.at,
            |c| plan.is_park(c) && c != view.at,
            |c| !plan.walkable(c) || (off_lanes && plan.lane(c).is_some()),
            &mut mem.scratch,
            &mut Vec::new(),
        );
        if to_park { Goal::Park } else { Goal::Off }
    };
    if goal == Goal::Off && off_the_way(plan, view.at) && clear {
        dec.tally.bump(tally::FINISHED_IN_PLACE);
        return Action::Finish;
    }
    step_to(view, mem, plan, goal, dec, false)
}

/// Whether a block appeared since the last activation where this bot looked then: the map
/// grew by more blocks than the cells that came into view since can hold (a step brings
/// in one line of the window; standing still, none). Such a block was dropped since the
/// bot's last look, so the work goes on round it and its give-up clock (`idle`) restarts;
/// a block first seen on a cell that just came into view may be old, and tells nothing.
/// A bot cannot tell a blind look from an empty one, and after a blindness of `k` ticks
/// the "last look" was up to `k` steps away: the old blocks on cells it walked past blind
/// would count as witnessed, and each blindness would restart the clock (two did, on a
/// cross under `lag:0.3` with random faults, and the run became a livelock). So only a
/// last look that saw some bot counts as a look (a blind one sees none). The bots that
/// wait beside the work, for whom this rule exists, see the crowd and the droppers; a
/// lone bot that misses a drop gives up sooner, which is safe. A pause at the last look
/// only moves "since" back by its length. O(window) when the map grew, which is rare.
fn witnessed_drop(view: &View<'_>, mem: &SafeMemory) -> bool {
    let arena = view.arena;
    let grew = view.known_count.saturating_sub(mem.known);
    // At the first look everything is new, and none of it was seen appear.
    if grew == 0 || mem.last.is_none() || !mem.saw_bots {
        return false;
    }
    let stepped = match (mem.last, view.feedback) {
        (Some(Action::Move(_)), Feedback::Bumped(_)) => None,
        (Some(Action::Move(d)), _) => Some(d),
        _ => None,
    };
    let Some(d) = stepped else {
        return true;
    };
    let (p, r) = (arena.pos(view.at), i64::from(view.radius));
    let (dx, dy) = match d {
        Dir::Up => (0, -1),
        Dir::Right => (1, 0),
        Dir::Down => (0, 1),
        Dir::Left => (-1, 0),
    };
    // The line of the window farthest in the step's direction: the cells that came into
    // view with the step.
    let fresh = (-r..=r)
        .filter(|&k| {
            let (x, y) = if dx != 0 {
                (i64::from(p.x) + dx * r, i64::from(p.y) + k)
            } else {
                (i64::from(p.x) + k, i64::from(p.y) + dy * r)
            };
            arena.contains(x, y)
                && view
                    .known_blocks
                    .contains((y as u32 * arena.width() + x as u32) as usize)
        })
        .count() as u32;
    grew > fresh
}

/// An order-free digest term of one cell (SplitMix64's finaliser).
fn mix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A random hold after a yield, a sidestep or finding nothing droppable: 1 to
/// `HOLD_MAX · 2^backoff` activations, but never more than a quarter of the give-up bound
/// `stall` (so that holding alone never makes a bot give up, and bots holding together stay
/// well inside the engine's no-progress bound); one more doubling for next time.
fn hold(mem: &mut SafeMemory, arena: &Arena) -> u32 {
    let cap = u64::from(limits(arena).0 / 4).max(HOLD_MAX);
    let max = (HOLD_MAX << mem.backoff.min(BACKOFF_MAX)).min(cap);
    mem.backoff = mem.backoff.saturating_add(1);
    mem.rng.below(max) as u32 + 1
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use crate::world::Pos;

    /// A block that appears where the bot looked last time is a drop it witnessed; one on
    /// the line that a step just brought into view may be old, and is not; nor is one seen
    /// after a look that saw no bot (it may have been blind).
    #[test]
    fn a_drop_is_witnessed_only_where_the_bot_looked_before() {
        let text = "[shape]\nmap = \"\"\"\nF......\n.......\n..###..\n.......\n\"\"\"\n";
        let s = Scenario::from_toml("w.toml", text, std::path::Path::new("."), "w".into()).unwrap();
        let a = &s.arena;
        let id = |x, y| a.id(Pos { x, y });
        let mut map = FixedBitSet::with_capacity(a.len() as usize);
        let mem = |known, last| SafeMemory {
            known,
            last,
            saw_bots: true,
            ..SafeMemory::default()
        };
        // Standing at (1, 1) at radius 1, (2, 2) fills: it was in view last time.
        map.insert(id(2, 2) as usize);
        let v = View {
            radius: 1,
            ..View::new(a, &map, 0, id(1, 1))
        };
        assert!(witnessed_drop(&v, &mem(0, Some(Action::Wait))));
        assert!(
            !witnessed_drop(&v, &mem(1, Some(Action::Wait))),
            "no growth"
        );
        // A last look that saw no bot may have been blind: it witnessed nothing.
        let blind = SafeMemory {
            saw_bots: false,
            ..mem(0, Some(Action::Wait))
        };
        assert!(!witnessed_drop(&v, &blind));
        // Stepped right from (0, 1) to (1, 1): (2, 2) is on the new line, maybe old.
        let stepped = Some(Action::Move(Dir::Right));
        assert!(!witnessed_drop(&v, &mem(0, stepped)));
        // A bumped step did not move the bot: the whole window was in view before.
        let bumped = View {
            feedback: Feedback::Bumped(id(2, 1)),
            ..v
        };
        assert!(witnessed_drop(&bumped, &mem(0, stepped)));
        // Two new blocks but only one on the new line: the other appeared under its eyes.
        map.insert(id(3, 2) as usize);
        let v = View {
            radius: 2,
            ..View::new(a, &map, 0, id(1, 1))
        };
        assert_eq!(v.known_count, 2);
        // Radius 2 from (1, 1) stepping right: the new line is x = 3, holding (3, 2).
        assert!(witnessed_drop(&v, &mem(0, stepped)));
        assert!(!witnessed_drop(&v, &mem(1, stepped)));
        // At the first look nothing was seen appear.
        assert!(!witnessed_drop(&v, &mem(0, None)));
        // Every direction: only the target (3, 2) is known, the bot at (2, 1), radius 1.
        // Stepping up brings row 0 into view, down row 2, left column 1, right column 3.
        let mut map = FixedBitSet::with_capacity(a.len() as usize);
        map.insert(id(3, 2) as usize);
        let v = View {
            radius: 1,
            ..View::new(a, &map, 0, id(2, 1))
        };
        let step = |d| mem(0, Some(Action::Move(d)));
        assert!(witnessed_drop(&v, &step(Dir::Up)));
        assert!(!witnessed_drop(&v, &step(Dir::Down)));
        assert!(witnessed_drop(&v, &step(Dir::Left)));
        assert!(!witnessed_drop(&v, &step(Dir::Right)));
        // On the last row, a step down brings nothing into view (the line lies outside).
        let v = View {
            radius: 1,
            ..View::new(a, &map, 0, id(3, 3))
        };
        assert!(witnessed_drop(&v, &step(Dir::Down)));
        assert!(witnessed_drop(&v, &step(Dir::Left)));
    }
    /// The corridor's lobby (5390): the passage's outer mouth at (5, 3), a crashed bot at
    /// (4, 4). A bot parked at (5, 2) leaves (4, 3) the mouth's way round; a second one
    /// may not stop there, since the bot on the mouth may be passing and (4, 4) may be
    /// crashed. On open ground with no bot beside, a cell is clear.
    #[test]
    fn a_bot_stops_only_where_its_ring_stays_joined_whoever_stays() {
        let text = "[shape]\nmap = \"\"\"\nF.....X...\n......X...\n......X...\n..........\n......X.##\n......X...\n\"\"\"\n";
        let s = Scenario::from_toml("w.toml", text, std::path::Path::new("."), "w".into()).unwrap();
        let a = &s.arena;
        let id = |x, y| a.id(Pos { x, y });
        let map = FixedBitSet::with_capacity(a.len() as usize);
        let clear = |at, bots: &[CellId]| {
            let v = View {
                bots_seen: bots,
                radius: 2,
                ..View::new(a, &map, 0, at)
            };
            clear_to_stop(&v, at)
        };
        // (4, 3) with bots on (5, 2), on the mouth (5, 3) and on (4, 4): the mouth is
        // joined to the rest only through (5, 2) or (4, 4), bots both.
        let mut bots = vec![id(5, 2), id(5, 3), id(4, 4)];
        bots.sort_unstable();
        assert!(!clear(id(4, 3), &bots));
        // Without the bot on (5, 2) the mouth has its way round through it.
        let mut bots = vec![id(5, 3), id(4, 4)];
        bots.sort_unstable();
        assert!(clear(id(4, 3), &bots));
        // No bot in view on open ground: clear; beside the wall with the mouth's cells on
        // both sides, (5, 3) itself would cut the passage off: never clear.
        assert!(clear(id(2, 2), &[]));
        assert!(!clear(id(6, 3), &[]));
    }
}
