//! Controllers: what a bot decides from what it knows. The engine owns the physics and the
//! bots' sensing; a controller sees only one bot's [`View`] and its own memory, so it can
//! never cheat by reading the global world, and the oracle can judge it independently.
//!
//! The memory is an associated type, so a plugged-in controller keeps whatever it needs and
//! the engine can still clone, compare, hash and serialize the whole run state.

pub mod nav;
pub mod paper;
pub mod placement;
pub mod safe;

use crate::world::{Arena, BotId, CellId, Dir};
use fixedbitset::FixedBitSet;
use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};
use std::fmt::Debug;
use std::hash::Hash;

pub use paper::{Baseline, Paper};
pub use safe::Safe;

/// The controllers this crate ships, as parsed from a spec (see [`builtin`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Builtin {
    /// `paper` or `paper-literal`, with options.
    Paper(Paper),
    /// `raster` or `random-order`.
    Baseline(Baseline),
    /// `safe` (docs/SAFE.md).
    Safe(Safe),
}

/// The specs [`builtin`] takes, for messages.
pub const BUILTIN_SPECS: &str = "paper, paper-literal (either with options, e.g. paper:give-way=off), raster, random-order or safe";

/// Parses a controller spec as recorded in traces and given on the command line.
pub fn builtin(spec: &str) -> Result<Builtin, String> {
    if let Some(p) = Paper::parse(spec) {
        return p
            .map(Builtin::Paper)
            .map_err(|e| format!("controller {spec:?}: {e}"));
    }
    match spec {
        "raster" => Ok(Builtin::Baseline(Baseline::Raster)),
        "random-order" => Ok(Builtin::Baseline(Baseline::RandomOrder)),
        "safe" => Ok(Builtin::Safe(Safe)),
        other => Err(format!(
            "unknown controller {other:?}: expected {BUILTIN_SPECS}"
        )),
    }
}

/// One action per activation (SPEC §3).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Action {
    /// Step one cell; fails (a bump) if the cell is taken.
    Move(Dir),
    /// Take a block from an adjacent factory.
    Load,
    /// Put the carried block into an N4-adjacent target cell.
    Drop(CellId),
    /// Do nothing this activation (with [`Decision::wants`], a declared wait).
    Wait,
    /// The bot believes the work is done and stops for good.
    Finish,
}

/// What became of the bot's previous action, so it can learn from a bump (SPEC §3).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Feedback {
    #[default]
    /// No previous action that could succeed or fail: the bot's first activation, or its
    /// last action was a wait. (Faults do not touch it: after a pause it is whatever the
    /// last action before the pause left.)
    None,
    /// The previous action took effect.
    Done,
    /// The move or drop into this cell failed: the cell was taken. For a failed load, or a
    /// move or drop off the grid, the cell is the bot's own.
    Bumped(CellId),
}

/// Everything a bot knows when it decides: the static arena, the blocks it has seen, the
/// bots it sees right now, and its own body.
pub struct View<'a> {
    /// The static arena: terrain, targets, factories, loading cells.
    pub arena: &'a Arena,
    /// Blocks this bot has seen (never wrong, maybe incomplete).
    pub known_blocks: &'a FixedBitSet,
    /// How many blocks the map holds (kept by the engine, so completeness is O(1)).
    pub known_count: u32,
    /// Cells of the other bots within sensing range this tick (empty while blind), in
    /// ascending order.
    pub bots_seen: &'a [CellId],
    /// This bot's id.
    pub id: BotId,
    /// The cell this bot stands on.
    pub at: CellId,
    /// Whether it carries a block.
    pub carrying: bool,
    /// What became of its previous action.
    pub feedback: Feedback,
    /// Sensing radius: the window around `at` that is exact right now.
    pub radius: u32,
    /// The current tick, from 0.
    pub tick: u64,
}

impl<'a> View<'a> {
    /// A view of bot `id` standing on `at` with the map `known_blocks`, empty-handed, at
    /// tick 0, seeing no other bot, with radius 1 and no feedback: for testing a
    /// controller's `decide` without an engine. Change the rest with struct update syntax.
    ///
    /// ```
    /// use fixedbitset::FixedBitSet;
    /// use swarmcheck::controller::{Action, Controller, View};
    /// use swarmcheck::Scenario;
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/square.toml");
    /// let s = Scenario::load(std::path::Path::new(path)).unwrap();
    /// let map = FixedBitSet::with_capacity(s.arena.len() as usize);
    /// let start = s.arena.id(s.starts[0]);
    /// let view = View { carrying: false, ..View::new(&s.arena, &map, 0, start) };
    /// let paper = swarmcheck::Paper::DEFAULT;
    /// let mut mem = paper.init(&s.arena, 0, start, 0);
    /// // A bot that starts next to a factory, empty-handed, loads.
    /// assert_eq!(paper.decide(&view, &mut mem).action, Action::Load);
    /// ```
    pub fn new(arena: &'a Arena, known_blocks: &'a FixedBitSet, id: BotId, at: CellId) -> Self {
        let known_count = arena
            .targets()
            .iter()
            .filter(|&&c| known_blocks.contains(c as usize))
            .count() as u32;
        View {
            arena,
            known_blocks,
            known_count,
            bots_seen: &[],
            id,
            at,
            carrying: false,
            feedback: Feedback::None,
            radius: 1,
            tick: 0,
        }
    }

    /// Passable on this bot's map: open terrain and no known block.
    #[inline]
    pub fn passable(&self, c: CellId) -> bool {
        self.arena.is_open(c) && !self.known_blocks.contains(c as usize)
    }
    /// The map shows every target cell filled: since maps are never wrong, the work is done.
    pub fn known_complete(&self) -> bool {
        self.known_count as usize == self.arena.targets().len()
    }
    /// Whether this bot sees another bot on `c` this tick.
    pub fn sees_bot_at(&self, c: CellId) -> bool {
        // The list is ascending: a path search asks about many cells outside its range.
        match (self.bots_seen.first(), self.bots_seen.last()) {
            (Some(&lo), Some(&hi)) if (lo..=hi).contains(&c) => self.bots_seen.contains(&c),
            _ => false,
        }
    }
}

/// How many named counters a controller may keep (see [`Controller::tally_names`]).
pub const MAX_TALLIES: usize = 12;

/// Counts of the controller's named rules acting, per activation in a [`Decision`] and
/// summed per bot by the engine. Slot `i` counts [`Controller::tally_names`]`()[i]`; which
/// rule did the work is what a user needs to read an outcome table, so it is recorded
/// beside the action rather than inferred afterwards.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Tally(pub [u32; MAX_TALLIES]);

impl Tally {
    /// Counts one more firing of counter `i`.
    #[inline]
    pub fn bump(&mut self, i: usize) {
        self.0[i] += 1;
    }

    /// Whether no counter moved: most activations, so the engine adds a tally only when
    /// this is false.
    #[inline]
    pub fn is_empty(&self) -> bool {
        // Compiled, the comparison is a call to `bcmp`, which is the cheapest form
        // natively, but which a libFuzzer build intercepts and records on every activation
        // (3 % of the `schedule` target's time). Built for fuzzing, the slots are ORed.
        #[cfg(not(fuzzing))]
        return self.0 == [0; MAX_TALLIES];
        #[cfg(fuzzing)]
        return self.0.iter().fold(0, |a, &v| a | v) == 0;
    }
}

/// What the controller decided, with what it cost, for the metrics.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Decision {
    /// What the bot does.
    pub action: Action,
    /// Path plans computed in this activation beyond the first plan towards a goal.
    pub replans: u32,
    /// With [`Action::Wait`]: the N4-adjacent cell the bot waits to enter, because another
    /// bot stands there. The oracle's wait-for graph is built from these declarations.
    pub wants: Option<CellId>,
    /// Which named rules acted in this activation.
    pub tally: Tally,
}

impl Decision {
    /// A decision with no replans, no declared wait and no rule counted.
    pub fn new(action: Action) -> Self {
        Decision {
            action,
            replans: 0,
            wants: None,
            tally: Tally::default(),
        }
    }
}

/// A bot's decision procedure. Implementations must be deterministic functions of the view
/// and memory: no clocks, no global state, no iteration over hash containers.
pub trait Controller: Sync {
    /// A bot's memory. The bounds let the engine clone, compare, hash and serialize whole run states (for fingerprints, verification and traces).
    type Memory: Clone + Debug + PartialEq + Eq + Hash + Serialize + DeserializeOwned + Send + Sync;

    /// A stable name of the controller's family.
    fn name(&self) -> &'static str;

    /// The controller with its options, as recorded in traces and reports, in a form the
    /// CLI parses back (`paper`, `paper-literal`, `paper:give-way=off`): replaying a trace
    /// must rebuild the same variant, not merely one of the same name.
    fn spec(&self) -> String {
        self.name().to_string()
    }

    /// Names of the counters this controller reports in [`Decision::tally`] (at most
    /// [`MAX_TALLIES`]), in slot order.
    fn tally_names(&self) -> &'static [&'static str] {
        &[]
    }

    /// Whether decisions never depend on the bot's identity: `decide` does not read
    /// [`View::id`], so renaming the bots of a state (with their memories) renames its
    /// successors. `swarmcheck verify --symmetry on` reduces by bot symmetry only where this
    /// holds. The default is `false`; the built-in controllers keep it, since their memories
    /// hold per-bot random streams seeded by id, which leave nothing to reduce.
    fn identity_free(&self) -> bool {
        false
    }

    /// Whether decisions commute with the grid's rotations and reflections: for every
    /// symmetry `g` of the arena (a rotation or reflection that maps its terrain onto
    /// itself), deciding on the view moved by `g` gives the decision moved by `g` (cells
    /// and directions mapped, waits and loads alike), and the memory's encoding
    /// ([`Controller::encode_memory`]) holds no cell or direction, so it is the same for a
    /// state and its images. A controller that breaks a tie by a fixed direction order or
    /// by cell ids does not qualify. `swarmcheck verify --symmetry on` reduces by the
    /// arena's symmetries only where this holds (docs/VERIFY.md). The default is `false`,
    /// and every built-in controller keeps it.
    fn grid_equivariant(&self) -> bool {
        false
    }

    /// The memory of a bot at the start of a run. `seed` is the run's seed, for controllers
    /// that make random choices (drawn from it deterministically).
    fn init(&self, arena: &Arena, id: BotId, start: CellId, seed: u64) -> Self::Memory;

    /// [`Controller::init`] for a bot that also knows where every bot of the run starts
    /// (`starts`, by bot id): the deployment, static and known to every bot like the arena
    /// (docs/MODEL.md). The engine calls this one; the default ignores `starts`.
    fn init_deployed(
        &self,
        arena: &Arena,
        id: BotId,
        start: CellId,
        starts: &[CellId],
        seed: u64,
    ) -> Self::Memory {
        let _ = starts;
        self.init(arena, id, start, seed)
    }

    /// One pass of the decision loop for one bot.
    fn decide(&self, view: &View<'_>, mem: &mut Self::Memory) -> Decision;

    /// Appends a canonical encoding of a memory to `out`, for the state fingerprint that a
    /// trace records after every tick. Two memories must encode alike exactly when they are
    /// equal, on every machine. The default is bincode 2's standard encoding; a controller
    /// whose memory is large may write a faster one by hand.
    fn encode_memory(&self, mem: &Self::Memory, out: &mut Vec<u8>) {
        bincode::serde::encode_into_std_write(mem, out, bincode::config::standard())
            .expect("writing to a Vec cannot fail");
    }

    /// [`Controller::encode_memory`] for `verify`'s state key at tick `now`: two memories
    /// must encode alike exactly when they decide alike from every later tick on, as seen
    /// from `now`. A memory that holds absolute ticks (read from [`View::tick`]) writes
    /// them relative to `now` here, so that states differing only in when they happened
    /// are one node; `now` is `None` for a bot that never decides again (finished, crashed
    /// or removed), whose ticks nothing reads. The default is
    /// [`Controller::encode_memory`], for memories without absolute ticks.
    fn encode_memory_at(&self, mem: &Self::Memory, now: Option<u64>, out: &mut Vec<u8>) {
        let _ = now;
        self.encode_memory(mem, out);
    }

    /// Takes out what a memory holds only to save work (search buffers, caches), for a
    /// state that `verify` keeps waiting in a breadth-first level, where such buffers would
    /// take most of the memory; returns the search buffers for
    /// [`Controller::refit_memory`] to give to a memory that has none (which forgets
    /// their caches: they were the shed memory's). The contract: a shed
    /// memory decides as a clone of it does, at every later activation. The default sheds
    /// nothing.
    fn shed_memory(&self, mem: &mut Self::Memory) -> Option<Box<nav::Scratch>> {
        let _ = mem;
        None
    }

    /// Gives a memory that holds no search buffers (shed, or a fresh clone) the buffers
    /// another memory shed, so that its next searches do not allocate them again; hands
    /// `spare` back untouched if the memory has buffers of its own. The contract: the
    /// memory decides as before (the buffers' caches are forgotten, so nothing of the
    /// memory they came from is read). The default takes nothing.
    fn refit_memory(
        &self,
        mem: &mut Self::Memory,
        spare: Box<nav::Scratch>,
    ) -> Option<Box<nav::Scratch>> {
        let _ = mem;
        Some(spare)
    }

    /// How the decisions read the absolute tick ([`View::tick`]), for `verify`'s state
    /// key: `None`, not at all (the default); `Some(p)`, only modulo `p` (a timetable of
    /// period `p`), so that equal views and memories decide alike at ticks `t` and `t + p`.
    /// `verify` keys states by the tick modulo `p`; `Some(u64::MAX)` keeps ticks apart.
    fn tick_period(&self, arena: &Arena) -> Option<u64> {
        let _ = arena;
        None
    }
}
