//! The lockstep engine: a pure step over a plain state value, judged by the oracle.
//!
//! [`step`] advances a [`State`] by one tick from exactly three inputs: the fault events of
//! that tick, the schedule's activation order, and the controller (a pure function of each
//! bot's view and memory). Everything that later work records, replays, fingerprints or
//! branches on is in `State`; nothing lives in globals, clocks or thread-locals.
//!
//! Within a tick, actions take effect at once (SPEC §3): a bot later in the order sees the
//! effect of an earlier one, so two bots can never share a cell or swap.

use crate::body::{Body, Judged};
pub use crate::body::{Event, EventKind, Status};
use crate::controller::nav::Scratch;
use crate::controller::{Action, Controller, Feedback, View};
use crate::fault::{FaultEvent, FaultKind, FaultPlan};
use crate::oracle::{CheckMode, Finding, Oracle};
use crate::scenario::{Bounds, Scenario};
use crate::schedule::Schedule;
use crate::world::{BITS, BotId, CellId, Pos, World, for_words};
use fixedbitset::FixedBitSet;
use serde::{Deserialize, Serialize};

/// Per-bot counters.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct BotStats {
    /// Times the bot was activated (sensed and decided), whatever it then did.
    pub activations: u64,
    /// Moves that took effect; a refused move counts as a bump instead.
    pub moves: u64,
    /// Moves, loads and drops that could not succeed and changed nothing.
    pub bumps: u64,
    /// Blocks taken from a factory.
    pub loads: u64,
    /// Blocks placed on target cells.
    pub drops: u64,
    /// Path plans the controller computed beyond the first towards each goal, as it
    /// reported them in [`Decision::replans`](crate::controller::Decision::replans).
    pub replans: u64,
    /// Activations whose action was a wait (a bump is not a wait).
    pub waits: u64,
    /// The controller's named counters ([`Controller::tally_names`]), summed.
    pub tally: [u64; crate::controller::MAX_TALLIES],
}

/// One bot: body, senses and the controller's memory `M`.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Bot<M> {
    /// The cell the bot stands on. Two bots that are not removed never share one; a removed
    /// bot keeps here the cell it left.
    pub at: CellId,
    /// Whether it holds a block (at most one). Cleared by a drop, and by removal (the block
    /// is then lost); a crashed bot keeps its block.
    pub carrying: bool,
    /// Whether it acts, and if not, why (see [`Status`]).
    pub status: Status,
    /// Sensing returns nothing new before this tick.
    pub blind_until: u64,
    /// The local map: blocks this bot has seen. Kept by the engine because sensing is
    /// physics; the controller only reads it.
    pub known: FixedBitSet,
    /// How many cells `known` holds, kept by [`Bot::learn`] so that controllers need not
    /// count the bits; controllers compare it between activations to tell whether the map
    /// grew.
    pub known_count: u32,
    /// The map's digest for the trace fingerprint: the wrapping sum of [`map_term`] over
    /// the known cells. Maps only grow, so it is kept as they grow, and a fingerprint costs
    /// the same on any grid instead of hashing every map that changed.
    pub known_digest: u64,
    /// What became of its last action, handed to the controller at its next activation;
    /// the only way a bot learns of a bump.
    pub feedback: Feedback,
    /// The cell this bot said it waited for in its last activation (its declared intent,
    /// not its plan): the wait-for graph's edge goes to whoever stands there.
    pub waiting_for: Option<CellId>,
    /// Its counters; instrumentation that is also part of the state and the fingerprint.
    pub stats: BotStats,
    /// The controller's memory for this bot, created by `Controller::init` and changed only
    /// by `decide`. Kept in the state so that a run can be cloned, hashed and fingerprinted
    /// whole.
    pub mem: M,
    /// Where the bot last sensed and how many blocks the world held then: no part of the
    /// state (see [`SenseMark`]).
    #[serde(skip)]
    pub sensed: SenseMark,
}

/// Where a bot last sensed, and the world's block count then: every block of that window
/// was then in its map, and maps only grow, so while no block is placed a bot that stayed
/// has nothing new to see and one that stepped can see new blocks only in the line of
/// cells its step brought into the window. It lets sensing skip the rest. It says nothing
/// a full scan would not find, so it is no part of the state: equality and hashing ignore
/// it, serde skips it, and a clone starts without one (and scans in full).
#[derive(Default)]
pub struct SenseMark(Option<(CellId, u32)>);

not_state!(SenseMark);

/// One cell's term of [`Bot::known_digest`]: SplitMix64's finaliser of the cell index, so
/// that sums over different sets of cells differ except by a 2^-64 chance. Part of the
/// trace fingerprint: changing it changes every recorded fingerprint.
pub fn map_term(c: CellId) -> u64 {
    let mut z = u64::from(c).wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

impl<M> Bot<M> {
    /// Puts a block into the bot's map (its count and digest kept with it). Returns whether
    /// it was new.
    pub fn learn(&mut self, c: CellId) -> bool {
        if self.known.put(c as usize) {
            return false;
        }
        self.known_count += 1;
        self.known_digest = self.known_digest.wrapping_add(map_term(c));
        true
    }
}

/// What the oracle sees of a bot: its body, not its map or memory.
impl<M> Body for Bot<M> {
    #[inline(always)]
    fn at(&self) -> CellId {
        self.at
    }
    #[inline(always)]
    fn status(&self) -> Status {
        self.status
    }
    #[inline(always)]
    fn carrying(&self) -> bool {
        self.carrying
    }
    #[inline(always)]
    fn waiting_for(&self) -> Option<CellId> {
        self.waiting_for
    }
}

/// The end of a run (SPEC §7).
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Outcome {
    /// Every target cell holds a block, except those a crashed bot stands on (judged first
    /// at the end of every tick).
    Complete,
    /// The first broken invariant; the run stopped in `tick`, right after the action.
    Violation {
        /// The oracle's name of the broken invariant: `no-enclosure`, `no-unreachable-hole`,
        /// `no-shared-cells`, `bots-on-passable`, `blocks-on-target` or `conservation`.
        invariant: String,
        /// The tick of the action (or fault) that broke it.
        tick: u64,
        /// The bot whose action (or fault) is to blame first (for a drop, the dropper), then
        /// the bots it walled in or now shares a cell with.
        bots: Vec<BotId>,
        /// The drop cell first (when a drop is to blame), then the walled-in bots' cells or the
        /// cut-off target cells; for a physical invariant, the cell concerned, or none for
        /// `conservation`.
        cells: Vec<Pos>,
        /// One human-readable sentence; not meant to be parsed.
        detail: String,
    },
    /// Declared in `tick`: a wait-for cycle among `bots`, or no progress by anyone.
    Deadlock {
        /// The tick at whose end the bound was reached.
        tick: u64,
        /// The bots of the wait-for cycle (sorted), or for no progress every bot still active.
        bots: Vec<BotId>,
        /// One sentence naming the kind: it contains `cycle` for a wait-for cycle and not for
        /// no progress. `explore::shrink` tells the two kinds apart by that word, so keep it.
        detail: String,
    },
    /// No block dropped for `bounds.livelock_ticks` ticks, while bots still moved or loaded
    /// (had they not, the no-progress deadlock, judged first, would have ended the run).
    Livelock,
    /// No bot is active or paused any more (all finished, crashed or removed) and work
    /// remains. Exit 0: the controller gave up, no invariant broke.
    Incomplete,
    /// The tick limit `max_ticks` was reached with none of the other outcomes (judged last).
    Timeout,
}

impl Outcome {
    /// The SPEC §8 name.
    pub fn name(&self) -> &'static str {
        match self {
            Outcome::Complete => "complete",
            Outcome::Violation { .. } => "violation",
            Outcome::Deadlock { .. } => "deadlock",
            Outcome::Livelock => "livelock",
            Outcome::Incomplete => "incomplete",
            Outcome::Timeout => "timeout",
        }
    }
    /// Whether a check found a failure (exit status 1, the run is worth keeping).
    pub fn is_failure(&self) -> bool {
        matches!(
            self,
            Outcome::Violation { .. } | Outcome::Deadlock { .. } | Outcome::Livelock
        )
    }
}

/// The whole run state.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct State<M> {
    /// The next tick to run (ticks run so far).
    pub tick: u64,
    /// Blocks and occupancy on the static arena: what the oracle judges.
    pub world: World,
    /// Every bot, indexed by its [`BotId`]; bots are never added or dropped from it.
    pub bots: Vec<Bot<M>>,
    /// The sensing radius (Chebyshev distance, in cells), the same for every bot.
    pub radius: u32,
    /// The tick limit: the run ends in `timeout` once `tick` reaches it.
    pub max_ticks: u64,
    /// The deadlock, livelock and wait-for-cycle bounds, in ticks.
    pub bounds: Bounds,
    /// Blocks taken from factories so far, and blocks lost with removed bots.
    pub loaded: u64,
    /// Blocks that left the arena with a removed bot. Conservation reads
    /// `loaded = placed + carried + lost`.
    pub lost: u64,
    /// The tick count at the end of the last tick in which a bot moved, loaded or dropped.
    pub last_progress: u64,
    /// The tick count at the end of the last tick with a successful drop.
    pub last_drop: u64,
    /// The wait-for cycle seen at the end of the last tick, and the tick it first appeared.
    pub cycle: Option<(Vec<BotId>, u64)>,
    /// `None` while the run goes on; set once, by the oracle's first finding or the end-of-tick
    /// judgement, after which stepping does nothing.
    pub outcome: Option<Outcome>,
    /// Buffers a tick reuses, so that a tick allocates nothing once they have grown.
    #[serde(skip)]
    pub buffers: Buffers,
    /// What the run's past says for its report, beyond the state.
    #[serde(skip)]
    pub history: History,
}

/// What a report says of a run's past that its state does not hold. No decision and no
/// outcome reads it, so it is no part of the run state: equality and hashing ignore it and
/// serde skips it; a clone copies it.
#[derive(Clone, Debug, Default)]
pub struct History {
    /// The tick of the last removal of a crashed bot that opened a way: after it, fewer
    /// empty target cells or bots were shut in behind crashed bots ([`State::shut_in`]), or
    /// fewer held bots were sealed ([`State::sealed`]: the finished shape no longer walls
    /// the removed bot in, so the last cells may be filled). Work that was out of every
    /// bot's reach, or not to be finished without walling a crashed bot in, until then
    /// tells how long the bots had for it (`report::LeftOver`).
    pub reopened: Option<u64>,
    /// Bots that finished while shut in behind crashed bots ([`State::is_held`]), in the
    /// order they finished. Such a bot sees only bots that do not move, and cannot tell
    /// them from a swarm that has stopped: it must finish before the engine's deadlock
    /// bound, and a later removal cannot move it. So to the report it holds its cell as a
    /// crashed bot does.
    pub stranded: Vec<BotId>,
}

outside_equality!(History);

/// What crashed bots shut in (see [`State::shut_in`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ShutIn {
    /// Empty target cells that count (no crashed bot on them) with no side neighbour that
    /// a bot could walk to from a loading cell, crashed bots being walls.
    pub cells: u32,
    /// Bots neither crashed nor removed standing where no bot could walk from a loading
    /// cell, crashed bots being walls.
    pub bots: u32,
}

/// The engine's per-tick lists (the bots a sensing window shows, the bots that have acted),
/// kept from tick to tick only to save their allocations. They hold nothing between ticks,
/// so they are no part of the run state: equality and hashing ignore them, serde skips
/// them, and a clone starts with empty ones.
#[derive(Default)]
pub struct Buffers {
    seen: Vec<CellId>,
    acted: FixedBitSet,
}

not_state!(Buffers);

impl Buffers {
    /// Whether no tick has used these yet (a clone's, or a state's that `verify` shed).
    pub fn is_bare(&self) -> bool {
        self.seen.capacity() == 0 && self.acted.is_empty()
    }
}

/// What the oracle judges of a run.
impl<M> Judged for State<M> {
    type Body = Bot<M>;
    #[inline(always)]
    fn world(&self) -> &World {
        &self.world
    }
    #[inline(always)]
    fn bots(&self) -> &[Bot<M>] {
        &self.bots
    }
    #[inline(always)]
    fn loaded(&self) -> u64 {
        self.loaded
    }
    #[inline(always)]
    fn lost(&self) -> u64 {
        self.lost
    }
}

impl<M> State<M> {
    /// The state at tick 0: bots on their starts, nothing seen yet, no blocks.
    pub fn new<C: Controller<Memory = M>>(ctrl: &C, scenario: &Scenario, seed: u64) -> Self {
        let mut world = World::new(scenario.arena.clone());
        let n = world.arena.len() as usize;
        let starts: Vec<CellId> = scenario.starts.iter().map(|&p| world.arena.id(p)).collect();
        let bots = starts
            .iter()
            .enumerate()
            .map(|(i, &at)| {
                world.set_occupant(at, i as BotId);
                Bot {
                    at,
                    carrying: false,
                    status: Status::Active,
                    blind_until: 0,
                    known: FixedBitSet::with_capacity(n),
                    known_count: 0,
                    known_digest: 0,
                    feedback: Feedback::None,
                    waiting_for: None,
                    stats: BotStats::default(),
                    mem: ctrl.init_deployed(&scenario.arena, i as BotId, at, &starts, seed),
                    sensed: SenseMark::default(),
                }
            })
            .collect();
        State::from_parts(
            world,
            bots,
            scenario.radius,
            scenario.max_ticks,
            scenario.bounds,
        )
    }

    /// A state at tick 0 from a world and bots built by hand (their cells must be marked
    /// occupied in `world`): for tests and tools that set up situations directly.
    pub fn from_parts(
        world: World,
        bots: Vec<Bot<M>>,
        radius: u32,
        max_ticks: u64,
        bounds: Bounds,
    ) -> Self {
        State {
            tick: 0,
            world,
            bots,
            radius,
            max_ticks,
            bounds,
            loaded: 0,
            lost: 0,
            last_progress: 0,
            last_drop: 0,
            cycle: None,
            outcome: None,
            buffers: Buffers::default(),
            history: History::default(),
        }
    }

    /// Whether bot `i` holds its cell for good: crashed, or finished while shut in behind
    /// crashed bots ([`History::stranded`]; removed since, it holds nothing).
    pub fn is_held(&self, i: usize) -> bool {
        match self.bots[i].status {
            Status::Crashed => true,
            Status::Finished => self.history.stranded.contains(&(i as BotId)),
            _ => false,
        }
    }

    /// Floods `reach` from the loading cells through the cells that are passable but for
    /// the bots, held bots ([`State::is_held`], and `extra`, one cell more taken for a
    /// crashed bot) being walls; returns those walls with the blocks. What it leaves
    /// unreached, crashed bots shut in. Other finished bots are no walls: they chose to
    /// stop. O(cells).
    pub fn flood_past_crashed(&self, extra: Option<CellId>, reach: &mut Scratch) -> FixedBitSet {
        let mut walls = self.world.blocks().clone();
        for (i, b) in self.bots.iter().enumerate() {
            if self.is_held(i) {
                walls.insert(b.at as usize);
            }
        }
        if let Some(c) = extra {
            walls.insert(c as usize);
        }
        reach.flood_from_loading(&self.world.arena, &walls, CellId::MAX);
        walls
    }

    /// What crashed bots shut in, `extra` taken for one more (to tell what removing one
    /// opened: its own cell counts with it neither way). O(cells).
    pub fn shut_in(&self, extra: Option<CellId>, reach: &mut Scratch) -> ShutIn {
        let walls = self.flood_past_crashed(extra, reach);
        let a = &self.world.arena;
        let cells = a
            .targets()
            .iter()
            .filter(|&&t| {
                !walls.contains(t as usize)
                    && Some(t) != extra
                    && !a.n4(t).any(|m| reach.reached(m))
            })
            .count() as u32;
        let bots = (0..self.bots.len())
            .filter(|&i| {
                let b = &self.bots[i];
                b.status != Status::Removed && !self.is_held(i) && !reach.reached(b.at)
            })
            .count() as u32;
        ShutIn { cells, bots }
    }

    /// How many held bots ([`State::is_held`], and one more at `extra`, as in
    /// [`State::shut_in`]) the finished shape would wall in: with every empty target that
    /// counts filled (a held bot's own cell stays empty), none of its ways through the
    /// cells left (bots no walls) reaches a loading cell. No run with one can complete
    /// without walling a crashed bot in. O(cells).
    pub fn sealed(&self, extra: Option<CellId>, reach: &mut Scratch) -> u32 {
        let walls = self.flood_past_crashed(extra, reach);
        let a = &self.world.arena;
        let mut done = self.world.blocks().clone();
        for &t in a.targets() {
            if !walls.contains(t as usize) {
                done.insert(t as usize);
            }
        }
        reach.flood_from_loading(a, &done, CellId::MAX);
        let held = (0..self.bots.len())
            .filter(|&i| self.is_held(i))
            .map(|i| self.bots[i].at)
            .chain(extra);
        held.filter(|&c| !reach.reached(c)).count() as u32
    }

    /// Ids of the bots that can act in the current tick, ascending.
    pub fn active_ids(&self) -> Vec<BotId> {
        let mut v = Vec::new();
        self.active_ids_into(&mut v);
        v
    }

    /// [`State::active_ids`] into a buffer the caller keeps.
    pub fn active_ids_into(&self, out: &mut Vec<BotId>) {
        out.clear();
        out.extend(
            self.bots
                .iter()
                .enumerate()
                .filter(|(_, b)| matches!(b.status, Status::Active))
                .map(|(i, _)| i as BotId),
        );
    }

    /// Blocks carried right now.
    pub fn carried(&self) -> u64 {
        self.bots.iter().filter(|b| b.carrying).count() as u64
    }

    /// Run-wide totals of the per-bot counters.
    pub fn totals(&self) -> BotStats {
        let mut t = BotStats::default();
        for b in &self.bots {
            t.activations += b.stats.activations;
            t.moves += b.stats.moves;
            t.bumps += b.stats.bumps;
            t.loads += b.stats.loads;
            t.drops += b.stats.drops;
            t.replans += b.stats.replans;
            t.waits += b.stats.waits;
            for (s, v) in t.tally.iter_mut().zip(b.stats.tally) {
                *s += v;
            }
        }
        t
    }

    /// Every target cell holds a block, except cells where a crashed bot stands (SPEC §7).
    pub fn is_complete(&self) -> bool {
        let remaining = self.world.remaining() as usize;
        if remaining == 0 {
            return true;
        }
        let crashed_on_empty_target = self
            .bots
            .iter()
            .filter(|b| {
                b.status == Status::Crashed
                    && self.world.arena.is_target(b.at)
                    && !self.world.has_block(b.at)
            })
            .count();
        crashed_on_empty_target == remaining
    }
}

/// Applies the start-of-tick fault events and resumes paused bots whose pause is over.
/// Returns nothing; the events are appended to `events`.
pub fn begin_tick<M>(
    state: &mut State<M>,
    faults: &[FaultEvent],
    events: &mut Vec<Event>,
    oracle: &mut Oracle,
) {
    let t = state.tick;
    if state.outcome.is_some() {
        return;
    }
    for b in &mut state.bots {
        if let Status::Paused { until } = b.status {
            if until <= t {
                b.status = Status::Active;
            }
        }
    }
    for f in faults {
        let Some(bot) = state.bots.get_mut(f.bot as usize) else {
            continue;
        };
        if bot.status == Status::Removed {
            continue;
        }
        let mut freed = None;
        match f.kind {
            FaultKind::Crash => bot.status = Status::Crashed,
            FaultKind::Remove => {
                if bot.status == Status::Crashed {
                    freed = Some(bot.at);
                }
                bot.status = Status::Removed;
                state.world.clear_occupant(bot.at);
                if bot.carrying {
                    bot.carrying = false;
                    state.lost += 1;
                }
            }
            FaultKind::Pause(k) => {
                if bot.status == Status::Active {
                    bot.status = Status::Paused {
                        until: t + u64::from(k),
                    };
                }
            }
            FaultKind::Blind(k) => bot.blind_until = bot.blind_until.max(t + u64::from(k)),
        }
        // A crashed bot removed: did its cell shut anything in, or would the finished
        // shape have walled it in? Four floods, at most once per bot in a run.
        if let Some(c) = freed {
            let mut reach = Scratch::default();
            let before = state.shut_in(Some(c), &mut reach);
            let sealed_before = state.sealed(Some(c), &mut reach);
            let after = state.shut_in(None, &mut reach);
            let sealed_after = state.sealed(None, &mut reach);
            if after.cells + after.bots < before.cells + before.bots || sealed_after < sealed_before
            {
                state.history.reopened = Some(t);
            }
        }
        let kind = EventKind::Fault(f.kind);
        events.push(Event {
            tick: t,
            bot: f.bot,
            kind,
        });
        if let Some(found) = oracle.after_action(state, f.bot, &kind) {
            stop(state, t, found);
            return;
        }
    }
}

/// Ends the run in tick `t` with the oracle's finding.
fn stop<M>(state: &mut State<M>, t: u64, f: Finding) {
    let a = &state.world.arena;
    state.outcome = Some(Outcome::Violation {
        invariant: f.invariant.to_string(),
        tick: t,
        bots: f.bots,
        cells: f.cells.iter().map(|&c| a.pos(c)).collect(),
        detail: f.detail,
    });
    state.tick = t + 1;
}

/// Runs one tick's activations in `order` (ids not active, or repeated, are skipped), then
/// judges progress. Call after [`begin_tick`]. Each activation is four named steps:
/// `sense`, the controller's decision, `apply`, and the oracle's judgement; the first
/// finding ends the run in the middle of the tick. The same as [`activations`] and then
/// [`end_tick`].
pub fn act<C: Controller>(
    ctrl: &C,
    state: &mut State<C::Memory>,
    order: &[BotId],
    events: &mut Vec<Event>,
    oracle: &mut Oracle,
) {
    let mut so_far = TickSoFar::default();
    if activations(ctrl, state, order, events, oracle, &mut so_far) {
        end_tick(state, so_far, oracle);
    }
}

/// What the activations of a tick so far did that [`end_tick`] judges progress by. Part of
/// a tick in progress, so `verify`, which continues one tick's prefix of activations in
/// several ways, keeps one beside each state it continues.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct TickSoFar {
    progressed: bool,
    dropped: bool,
}

/// The activations of `order` in the current tick (ids not active, or repeated within
/// `order`, are skipped), after [`begin_tick`] and before [`end_tick`]. Returns `false` if
/// the run has ended: by the oracle's finding, which ends it in the middle of the tick, or
/// before (the tick must not be ended then). [`act`] is this and then [`end_tick`];
/// `verify` calls it for a part of an order at a time (up to the next state it keeps), so
/// that orders sharing a prefix share its activations. (One loop, not a call per
/// activation: out of line, an activation of a 16-bot pentagram run cost 43 instructions
/// more.)
pub fn activations<C: Controller>(
    ctrl: &C,
    state: &mut State<C::Memory>,
    order: &[BotId],
    events: &mut Vec<Event>,
    oracle: &mut Oracle,
    so_far: &mut TickSoFar,
) -> bool {
    let t = state.tick;
    if state.outcome.is_some() {
        return false;
    }
    // Taken out for the tick, since the oracle reads the whole state between activations.
    let mut buffers = std::mem::take(&mut state.buffers);
    let Buffers { seen, acted } = &mut buffers;
    acted.clear();
    acted.grow(state.bots.len());
    for &id in order {
        let i = id as usize;
        if i >= state.bots.len() || acted.put(i) || !matches!(state.bots[i].status, Status::Active)
        {
            continue;
        }
        let world = &mut state.world;
        // The window, once for both senses.
        let wbox = world.arena.window_box(state.bots[i].at, state.radius);
        sense_bots(world, &state.bots, id, t, wbox, seen);
        let bot = &mut state.bots[i];
        bot.stats.activations += 1;
        sense(world, bot, t, state.radius, wbox);
        let view = View {
            arena: &world.arena,
            known_blocks: &bot.known,
            known_count: bot.known_count,
            bots_seen: seen,
            id,
            at: bot.at,
            carrying: bot.carrying,
            feedback: bot.feedback,
            radius: state.radius,
            tick: t,
        };
        let decision = ctrl.decide(&view, &mut bot.mem);
        bot.stats.replans += u64::from(decision.replans);
        // Most decisions bump no counter: one comparison instead of a dozen additions.
        if !decision.tally.is_empty() {
            for (s, v) in bot.stats.tally.iter_mut().zip(decision.tally.0) {
                *s += u64::from(v);
            }
        }
        bot.waiting_for = match decision.action {
            Action::Wait => decision.wants,
            _ => None,
        };
        let Some(kind) = apply(world, bot, id, decision.action, &mut state.loaded) else {
            continue;
        };
        so_far.progressed |= matches!(
            kind,
            EventKind::Move { .. } | EventKind::Load { .. } | EventKind::Drop { .. }
        );
        so_far.dropped |= matches!(kind, EventKind::Drop { .. });
        if kind == EventKind::Finish {
            note_stranded(state, id);
        }
        events.push(Event {
            tick: t,
            bot: id,
            kind,
        });
        // The judge, after every action and every drop; its first finding ends the run.
        let found = oracle
            .after_action(state, id, &kind)
            .or_else(|| match kind {
                EventKind::Drop { at } => oracle.after_drop(state, id, at),
                _ => None,
            });
        if let Some(f) = found {
            stop(state, t, f);
            state.buffers = buffers;
            return false;
        }
    }
    state.buffers = buffers;
    true
}

/// Ends the tick after its activations: the clock, progress, the wait-for cycle and the
/// engine's bounds. Not for a state whose run a finding ended.
pub fn end_tick<M>(state: &mut State<M>, so_far: TickSoFar, oracle: &mut Oracle) {
    let t = state.tick;
    state.tick = t + 1;
    if so_far.progressed {
        state.last_progress = state.tick;
    }
    if so_far.dropped {
        state.last_drop = state.tick;
    }
    let prev = state.cycle.take();
    state.cycle = match (oracle.wait_for_cycle(state), prev) {
        (Some(c), Some((prev, since))) if c == prev.as_slice() => Some((prev, since)),
        (Some(c), _) => Some((c.to_vec(), t)),
        (None, _) => None,
    };
    // Set only when there is one: most ticks there is none to drop or write.
    if let Some(o) = judge(state) {
        state.outcome = Some(o);
    }
}

/// A bot that finished: was it shut in behind crashed bots ([`History::stranded`])? One
/// flood, only while some bot is crashed, at most once per bot in a run.
fn note_stranded<M>(state: &mut State<M>, id: BotId) {
    if !state.bots.iter().any(|b| b.status == Status::Crashed) {
        return;
    }
    let mut reach = Scratch::default();
    state.flood_past_crashed(None, &mut reach);
    if !reach.reached(state.bots[id as usize].at) {
        state.history.stranded.push(id);
    }
}

/// Sensing is physics, so the engine does it for the bot: unless blind, its map learns
/// every block within Chebyshev distance `radius` ([`sense_bots`] gives it the cells of
/// the other bots there, not their ids, not whether they carry).
fn sense<M>(
    world: &World,
    bot: &mut Bot<M>,
    t: u64,
    radius: u32,
    (x0, y0, x1, y1): (u32, u32, u32, u32),
) {
    if t < bot.blind_until {
        return;
    }
    // A row of the window at a time, a word of bits at a time: what the bot learns is the
    // cell-by-cell scan's; only the cost differs.
    let arena = &*world.arena;
    let w = arena.width();
    let blocks = world.blocks().as_slice();
    let row = |y: u32, xa: u32, xb: u32| ((y * w + xa) as usize, (y * w + xb) as usize + 1);
    // The new blocks: the world's blocks the map lacks, looked for only where there can be
    // any (see [`SenseMark`]).
    let placed = world.placed();
    let learn = |bot: &mut Bot<M>, lo: usize, hi: usize| {
        for_words(lo, hi, |word, mask| {
            let mut new = blocks[word] & !bot.known.as_slice()[word] & mask;
            while new != 0 {
                let c = word * BITS + new.trailing_zeros() as usize;
                new &= new - 1;
                bot.learn(c as CellId);
            }
        });
    };
    match bot.sensed.0 {
        Some((prev, p)) if p == placed && prev == bot.at => {}
        Some((prev, p)) if p == placed && arena.adjacent(prev, bot.at) => {
            let (a, b) = (arena.pos(prev), arena.pos(bot.at));
            if a.y == b.y {
                // A step along the row: the column at the far side, if on the grid.
                let x = if b.x > a.x {
                    Some(b.x + radius).filter(|&x| x < w)
                } else {
                    b.x.checked_sub(radius)
                };
                if let Some(x) = x {
                    // One cell per row: a bit test each, no word loop.
                    for y in y0..=y1 {
                        let c = y * w + x;
                        if world.has_block(c) && !bot.known.contains(c as usize) {
                            bot.learn(c);
                        }
                    }
                }
            } else {
                let y = if b.y > a.y {
                    Some(b.y + radius).filter(|&y| y < arena.height())
                } else {
                    b.y.checked_sub(radius)
                };
                if let Some(y) = y {
                    let (lo, hi) = row(y, x0, x1);
                    learn(bot, lo, hi);
                }
            }
        }
        _ => {
            for y in y0..=y1 {
                let (lo, hi) = row(y, x0, x1);
                learn(bot, lo, hi);
            }
        }
    }
    bot.sensed.0 = Some((bot.at, placed));
    // Checked cell by cell, independently of the word loop above (over the same box,
    // which `Arena::window_box` made for this bot's cell), in builds with debug assertions
    // (the tests' and the fuzzers'). A row at a time: the window as an iterator of cells
    // cost a fuzzing build 11 % of its time.
    #[cfg(debug_assertions)]
    for y in y0..=y1 {
        for c in y * w + x0..=y * w + x1 {
            assert!(
                !world.has_block(c) || bot.known.contains(c as usize),
                "sensing left a block of the window out of the map"
            );
        }
    }
}

/// The bots bot `id` sees (SPEC §2): the cells of its window with another bot on them and
/// no block, in row-major order (ascending cell ids); nothing while it is blind. Found from
/// whichever is shorter, the bots' cells or the window's, so that a tick costs at most
/// bots × window cells however large the swarm.
fn sense_bots<M>(
    world: &World,
    bots: &[Bot<M>],
    id: BotId,
    t: u64,
    (x0, y0, x1, y1): (u32, u32, u32, u32),
    seen: &mut Vec<CellId>,
) {
    seen.clear();
    if t < bots[id as usize].blind_until || bots.len() == 1 {
        return;
    }
    let cells = (x1 - x0 + 1) as usize * (y1 - y0 + 1) as usize;
    if bots.len() > cells {
        bots_by_window(world, id, (x0, y0, x1, y1), seen);
    } else {
        bots_by_cells(world, bots, id, (x0, y0, x1, y1), seen);
    }
}

/// [`sense_bots`] by scanning the window's cells, row by row.
fn bots_by_window(
    world: &World,
    id: BotId,
    (x0, y0, x1, y1): (u32, u32, u32, u32),
    seen: &mut Vec<CellId>,
) {
    let (w, occupants) = (world.arena.width(), world.occupants());
    for y in y0..=y1 {
        for c in y * w + x0..=y * w + x1 {
            let o = occupants[c as usize];
            if o != crate::world::NO_BOT && o != id && !world.has_block(c) {
                seen.push(c);
            }
        }
    }
}

/// [`sense_bots`] from the bots' cells, sorted into the window's order. Out of line, so that
/// `sense_bots` is small enough to be inlined into the activation loop: a lone bot, which
/// sees no other, then pays no call (a 1-bot pentagram run 50.34 M -> 49.49 M instructions).
#[inline(never)]
fn bots_by_cells<M>(
    world: &World,
    bots: &[Bot<M>],
    id: BotId,
    (x0, y0, x1, y1): (u32, u32, u32, u32),
    seen: &mut Vec<CellId>,
) {
    let (w, occupants) = (world.arena.width(), world.occupants());
    // The window's cells lie between its corners' ids: most bots fail that test, with no
    // division.
    let (first, last) = (y0 * w + x0, y1 * w + x1);
    for (j, b) in bots.iter().enumerate() {
        let c = b.at;
        // The occupant test leaves out this bot and removed bots (which stand nowhere).
        if (first..=last).contains(&c)
            && (x0..=x1).contains(&(c % w))
            && j != id as usize
            && occupants[c as usize] as usize == j
            && !world.has_block(c)
        {
            seen.push(c);
        }
    }
    seen.sort_unstable();
}

/// Carries out an action at once (SPEC §3) and sets the bot's feedback for its next
/// activation. Returns the event, or `None` for a wait. An action that cannot succeed is a
/// bump: it changes nothing but the counters and the feedback.
fn apply<M>(
    world: &mut World,
    bot: &mut Bot<M>,
    id: BotId,
    action: Action,
    loaded: &mut u64,
) -> Option<EventKind> {
    let kind = match action {
        Action::Move(d) => match world.arena.step(bot.at, d) {
            Some(n) if world.passable(n) && world.occupant(n).is_none() => {
                world.clear_occupant(bot.at);
                world.set_occupant(n, id);
                bot.at = n;
                bot.stats.moves += 1;
                Some(EventKind::Move { to: n })
            }
            other => Some(EventKind::Bump {
                at: other.unwrap_or(bot.at),
            }),
        },
        Action::Load => {
            let factory = world
                .arena
                .n4(bot.at)
                .find(|&n| world.arena.terrain(n) == crate::world::Terrain::Factory);
            match factory {
                Some(f) if !bot.carrying => {
                    bot.carrying = true;
                    bot.stats.loads += 1;
                    *loaded += 1;
                    Some(EventKind::Load { factory: f })
                }
                _ => Some(EventKind::Bump { at: bot.at }),
            }
        }
        Action::Drop(c) => {
            let ok = bot.carrying
                && c < world.arena.len()
                && world.arena.adjacent(bot.at, c)
                && world.arena.is_target(c)
                && !world.has_block(c)
                && world.occupant(c).is_none();
            if ok {
                world.put_block(c);
                bot.carrying = false;
                bot.learn(c);
                bot.stats.drops += 1;
                Some(EventKind::Drop { at: c })
            } else {
                let at = if c < world.arena.len() { c } else { bot.at };
                Some(EventKind::Bump { at })
            }
        }
        Action::Wait => {
            bot.stats.waits += 1;
            None
        }
        Action::Finish => {
            bot.status = Status::Finished;
            Some(EventKind::Finish)
        }
    };
    bot.feedback = match kind {
        Some(EventKind::Bump { at }) => {
            bot.stats.bumps += 1;
            Feedback::Bumped(at)
        }
        Some(_) => Feedback::Done,
        None => Feedback::None,
    };
    kind
}

/// The simple progress judge (SPEC §7 outcomes other than violations).
fn judge<M>(state: &State<M>) -> Option<Outcome> {
    if state.is_complete() {
        return Some(Outcome::Complete);
    }
    if !state
        .bots
        .iter()
        .any(|b| matches!(b.status, Status::Active | Status::Paused { .. }))
    {
        return Some(Outcome::Incomplete);
    }
    let t = state.tick - 1;
    if let Some((bots, since)) = &state.cycle {
        if state.tick - since >= state.bounds.cycle_ticks {
            let detail = format!("bots {bots:?} wait on each other in a cycle since tick {since}");
            return Some(Outcome::Deadlock {
                tick: t,
                bots: bots.clone(),
                detail,
            });
        }
    }
    if state.tick - state.last_progress >= state.bounds.deadlock_ticks {
        let bots = state
            .bots
            .iter()
            .enumerate()
            .filter(|(_, b)| b.status == Status::Active)
            .map(|(i, _)| i as BotId)
            .collect();
        let detail = format!(
            "no bot moved, loaded or dropped for {} ticks",
            state.tick - state.last_progress
        );
        return Some(Outcome::Deadlock {
            tick: t,
            bots,
            detail,
        });
    }
    if state.tick - state.last_drop >= state.bounds.livelock_ticks {
        return Some(Outcome::Livelock);
    }
    if state.tick >= state.max_ticks {
        return Some(Outcome::Timeout);
    }
    None
}

/// One whole tick: faults, then the activations in `order`.
pub fn step<C: Controller>(
    ctrl: &C,
    state: &mut State<C::Memory>,
    faults: &[FaultEvent],
    order: &[BotId],
    events: &mut Vec<Event>,
    oracle: &mut Oracle,
) {
    begin_tick(state, faults, events, oracle);
    act(ctrl, state, order, events, oracle);
}

/// A run in progress: the state plus the inputs that drive it.
pub struct Sim<'a, C: Controller> {
    /// The controller every bot runs.
    pub ctrl: &'a C,
    /// Everything the run has come to so far.
    pub state: State<C::Memory>,
    /// Asked once a tick for the order of the active bots (a subset in some order);
    /// the order it gives is what a trace records.
    pub schedule: Box<dyn Schedule + 'a>,
    /// The fault events, applied at the start of their ticks.
    pub faults: FaultPlan,
    /// The judge. Its counters are instrumentation, not run state.
    pub oracle: Oracle,
    order: Vec<BotId>,
    active: Vec<BotId>,
}

impl<'a, C: Controller> Sim<'a, C> {
    /// A run at tick 0 of `scenario`, with the memory of each bot seeded from `seed`. The
    /// oracle starts in [`CheckMode::Fast`]; set `oracle` to another before the first tick to
    /// check every drop in full.
    pub fn new(
        ctrl: &'a C,
        scenario: &Scenario,
        schedule: Box<dyn Schedule + 'a>,
        faults: FaultPlan,
        seed: u64,
    ) -> Self {
        Sim {
            ctrl,
            state: State::new(ctrl, scenario, seed),
            schedule,
            faults,
            oracle: Oracle::new(CheckMode::Fast),
            order: Vec::new(),
            active: Vec::new(),
        }
    }

    /// Runs one tick; returns the order the schedule chose. Does nothing once the run ended.
    pub fn tick(&mut self, events: &mut Vec<Event>) -> &[BotId] {
        self.order.clear();
        if self.state.outcome.is_some() {
            return &self.order;
        }
        let t = self.state.tick;
        begin_tick(&mut self.state, self.faults.at(t), events, &mut self.oracle);
        if self.state.outcome.is_some() {
            return &self.order;
        }
        self.state.active_ids_into(&mut self.active);
        self.schedule.order(t, &self.active, &mut self.order);
        act(
            self.ctrl,
            &mut self.state,
            &self.order,
            events,
            &mut self.oracle,
        );
        &self.order
    }

    /// Runs to the end, calling `observe` after every tick with the state and its events.
    pub fn run(&mut self, mut observe: impl FnMut(&State<C::Memory>, &[Event])) -> &Outcome {
        let mut events = Vec::new();
        while self.state.outcome.is_none() {
            events.clear();
            self.tick(&mut events);
            observe(&self.state, &events);
        }
        self.state
            .outcome
            .as_ref()
            .expect("loop ends with an outcome")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two ways of finding the bots in view give the same list, for every bot after
    /// every tick of runs with crowds, removals, crashes and blindness, at radius 1 to 3.
    #[test]
    fn bots_in_view_from_their_cells_or_from_the_window_agree() {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/pentagram.toml");
        let (mut compared, mut found) = (0u64, 0u64);
        for radius in 1..=3 {
            let mut s = Scenario::load(std::path::Path::new(path)).unwrap();
            s.set_bots(16).unwrap();
            s.radius = radius;
            let faults = crate::fault::random_plan(7, 2000, 16, 3000);
            let ctrl = crate::controller::Paper::DEFAULT;
            let sched = Box::new(crate::schedule::Shuffle::new(radius.into()));
            let mut sim = Sim::new(&ctrl, &s, sched, faults, 7);
            let (mut events, mut a, mut b) = (Vec::new(), Vec::new(), Vec::new());
            while sim.state.outcome.is_none() && sim.state.tick < 3000 {
                events.clear();
                sim.tick(&mut events);
                let st = &sim.state;
                for id in 0..st.bots.len() as BotId {
                    let bx = st.world.arena.window_box(st.bots[id as usize].at, radius);
                    a.clear();
                    b.clear();
                    bots_by_window(&st.world, id, bx, &mut a);
                    bots_by_cells(&st.world, &st.bots, id, bx, &mut b);
                    assert_eq!(a, b, "radius {radius} tick {} bot {id}", st.tick);
                    compared += 1;
                    found += a.len() as u64;
                }
            }
        }
        assert!(
            compared > 10_000 && found > 1_000,
            "{compared} windows, {found} bots seen"
        );
    }
}
