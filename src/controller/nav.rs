//! Path search and local topology on a bot's own map. Everything here reads only a
//! [`View`](super::View)-like pair (arena + known blocks), never the global world.
//!
//! Breadth-first search visits neighbours in [`Dir::ALL`](crate::world::Dir::ALL) order, so
//! of several shortest paths the same one is always found.

use crate::world::{Arena, BITS, CellId, for_words};
use fixedbitset::FixedBitSet;
use std::collections::VecDeque;

const UNSEEN: u32 = u32::MAX;

/// Search buffers kept between activations, so that a search allocates nothing and costs
/// what it visits, not the size of the grid: cells are marked with a stamp that changes
/// per search instead of clearing an array.
///
/// A scratch never decides anything: every search reads only cells it has stamped in this
/// search, and what is kept across activations ([`Kept`], the failed-search records) is
/// read only under a key naming everything its answer depends on. So a copy of a bot's
/// memory may start with an empty scratch, and two memories that differ only in their
/// scratch are equal ([`PartialEq`], [`Hash`] and serde ignore it).
///
/// The keys name a map by its block count, which holds for one bot's map over one run (it
/// only grows). A scratch must not be carried to another bot's map, or to a map that
/// differs with the same count: a caller building its own [`crate::controller::View`]s
/// for [`crate::controller::paper::check_drop`] gives each map its own scratch.
#[derive(Default)]
pub struct Scratch {
    stamp: u32,
    /// Per cell, what a search knows of it: one record, so a neighbour costs one bounds
    /// check and one cache line rather than four.
    node: Vec<Node>,
    target: Vec<u32>,
    queue: VecDeque<CellId>,
    /// The open list of the goal-directed search: three stacks for the lowest estimate and
    /// the two above it (see [`search`]).
    buckets: [Vec<CellId>; 3],
    /// A second path buffer, for searches whose result is kept only if they succeed (after
    /// a success `safe` finds the path it replaced here, and may keep that instead).
    pub tmp: Vec<CellId>,
    /// Candidates for a tie in [`closest_of`].
    tmp_cells: Vec<CellId>,
    /// A piece of the map flooded by [`Scratch::closed_piece`].
    tmp_cells_piece: Vec<CellId>,
    /// Rule-1 searches that found no way round: (cell, map size, goal key, seen bots), so
    /// that the same failed search is not repeated while nothing it read has changed. One
    /// per kind of goal (the controller chooses the slot): a stuck bot asks for its way
    /// out and then for its way to work in one activation, and with a single record each
    /// search overwrote the other's, so that both were searched again every activation of a
    /// jam (in a stalled fuzz case, 3,958 of the run's 19,226 searches).
    pub failed: [Option<FailedSearch>; FAILED_SLOTS],
    /// The same for a plan that ignores bots: (cell, map size, goal key), which holds for
    /// every larger map of the same bot too (a map only gains blocks). A bot whose drop
    /// cell turned out walled in on its map waits for its patience to run out, asking every
    /// activation; each failed search covers everything it can reach.
    pub failed_plan: Option<(CellId, u32, u64)>,
    /// The extension's new-piece rule's last answer: (cell, map size, rejected cells, cell
    /// chosen). A bot left with no candidate asks it every activation, and the answer, a
    /// flood of its map, cannot change while those are the same (a map only grows, so its
    /// size names it).
    pub new_piece: Option<(CellId, u32, Vec<CellId>, Option<CellId>)>,
    /// [`Bound::Factories`] for every cell of the arena it was made for (cells, width,
    /// factories): the bound of every plan back to a factory, looked up instead of
    /// evaluated per neighbour. Made once per bot and arena.
    loading: LoadingBound,
    /// Placement's candidates, kept as blocks become known (see [`Frontier`]).
    pub frontier: Frontier,
    /// Placement's candidates by score level, reused.
    pub levels: [Vec<CellId>; 8],
    /// Step 1's centroid cell of the whole target, for the arena it was computed on
    /// (cells, width, target cells): it depends on nothing else.
    pub centroid: Option<((u32, u32, usize), Option<CellId>)>,
    /// Floods kept for as long as the map they were made on (see [`Kept`]).
    kept: Kept,
    /// Set by a search that failed with nothing in its way but the map's blocks: (the
    /// cell it started from, the map's block count). Its marks are then exactly the piece
    /// of the map that cell can reach, whatever its goal and bound, and a [`closest_of`]
    /// from there on the same map reads them instead of flooding the piece again. A bot
    /// whose drop cell is cut off waits where it stands (the failed plan is not searched
    /// again while nothing changes), until its patience rejects the cell and placement
    /// looks for another from the same cell: 19 of the 81 failed searches of a 16-bot
    /// pentagram run were such second floods. Cleared when a search begins.
    flooded: Option<(CellId, u32)>,
    /// How many `closest_of`s read those marks instead of searching (for the tests).
    #[cfg(test)]
    flood_reads: u32,
    /// How many searches and floods began (for the tests).
    #[cfg(test)]
    pub(crate) begun: u32,
}

/// How many failed rule-1 searches a [`Scratch`] remembers, one per kind of goal.
pub const FAILED_SLOTS: usize = 3;

/// A rule-1 search that found no way round: (the bot's cell, its map's block count, the
/// goal's key, the cells of the bots it saw).
pub type FailedSearch = (CellId, u32, u64, Vec<CellId>);

/// Floods of the map kept for as long as the map they were made on: a map only grows, so
/// its size names it. A bot that finds no drop cell its rules allow asks the same
/// questions every activation, up to eight candidates each time, without moving; every
/// question was a flood of the whole map (in a stalled fuzz case, about half of the run's
/// instructions). The sets are exactly those the floods mark, so no answer changes.
#[derive(Default)]
struct Kept {
    /// From the loading cells with one cell closed, keyed by (cells, the closed cell).
    loading: Slots<(u32, CellId), FixedBitSet>,
    /// From one cell: (cells, map size, the cell flooded from, reached).
    from: Option<(u32, u32, CellId, FixedBitSet)>,
    /// Rules 3 and 4's [`window_groups`], keyed by (cells, window centre, radius, drop cell).
    groups: Slots<(u32, CellId, u32, CellId), Groups>,
}

/// How many loading floods and window groupings [`Kept`] holds: the eight cells one
/// activation may try.
const KEPT_LOADING: usize = 8;

/// Answers in at most [`KEPT_LOADING`] slots, one per key, each for the map size it was
/// made on (`None` once forgotten); slots are reused round-robin once all are taken.
struct Slots<K, V> {
    slots: Vec<(K, Option<u32>, V)>,
    next: usize,
}

impl<K, V> Default for Slots<K, V> {
    fn default() -> Self {
        Slots {
            slots: Vec::new(),
            next: 0,
        }
    }
}

impl<K: PartialEq + Copy, V: Default> Slots<K, V> {
    /// The slot for `key` on a map of `count` blocks, and whether it already holds that
    /// map's answer; if not, the caller fills it (it is marked as holding it).
    fn slot(&mut self, key: K, count: u32) -> (&mut V, bool) {
        let i = match self.slots.iter().position(|s| s.0 == key) {
            Some(i) => i,
            None if self.slots.len() < KEPT_LOADING => {
                self.slots.push((key, None, V::default()));
                self.slots.len() - 1
            }
            None => {
                let i = self.next;
                self.next = (i + 1) % KEPT_LOADING;
                self.slots[i].0 = key;
                self.slots[i].1 = None;
                i
            }
        };
        let slot = &mut self.slots[i];
        let hit = slot.1 == Some(count);
        slot.1 = Some(count);
        (&mut slot.2, hit)
    }

    /// Forgets every answer, keeping the buffers.
    fn forget(&mut self) {
        for s in &mut self.slots {
            s.1 = None;
        }
    }
}

/// [`Bound::Factories`] tabulated by cell (see [`Scratch::loading_bound`]), and the arena it was
/// made for.
#[derive(Default)]
struct LoadingBound {
    /// Cells, width and factories of the arena.
    key: Option<(u32, u32, Vec<CellId>)>,
    table: Vec<u32>,
    /// Searches towards these factories so far: the table is made only once it is likely to
    /// pay for itself (a short run, such as a fuzz case, may make few).
    uses: u32,
}

/// A search's record of one cell. `seen` and `closed` hold the stamp of the search that
/// reached or settled it; `g` and `parent` are meaningful only under the current stamp.
#[derive(Clone, Copy, Default)]
struct Node {
    seen: u32,
    closed: u32,
    g: u32,
    parent: CellId,
}

/// Placement's step 3 kept incrementally: the empty target cells on the map with a known
/// block neighbour, updated from the sensing window as blocks become known, instead of a
/// scan of every target cell per placement (which grows with the shape, not with the
/// bot's surroundings).
///
/// A cache, never a decision: it is rebuilt from the map whenever it cannot account for
/// every known block (a fresh or cloned memory, blocks learnt outside the window), so the
/// candidates are always exactly those of [`crate::controller::placement::candidates`].
///
/// It also remembers candidates proven out of reach. That is permanent: blocks never go
/// away, so the bot's map only closes, and the bot only ever moves through cells open on
/// its map, so it never leaves the piece of the map it was in when the proof was made.
#[derive(Default)]
pub struct Frontier {
    /// Known blocks accounted for, and how many.
    blocks: FixedBitSet,
    count: u32,
    /// The candidates, unordered, without repeats; some may since have become known blocks.
    cells: Vec<CellId>,
    member: FixedBitSet,
    /// Candidates a search proved unreachable.
    dead: FixedBitSet,
    /// Forgotten ([`Frontier::forget`]): the next sync rebuilds, as a fresh one would.
    stale: bool,
}

impl Frontier {
    /// Brings the candidates up to date with the map, given that the bot at `at` has just
    /// sensed the window of radius `r` round it.
    #[inline]
    pub fn sync(
        &mut self,
        arena: &Arena,
        known: &FixedBitSet,
        known_count: u32,
        at: CellId,
        r: u32,
    ) {
        // Most activations learn nothing: that test stays inline, the work does not. A
        // frontier not kept (fresh, or forgotten as a copy's is) has nothing to bring up
        // to date: [`Frontier::ready`] builds it when placement first reads it. (`verify`
        // expands copies, whose first activation each rebuilt it: 6 % of sq4's
        // instructions, most of them for activations that place nothing.)
        if self.in_use(arena.len() as usize) && self.count != known_count {
            self.catch_up(arena, known, known_count, at, r);
        }
    }

    /// Makes the candidates ready to read: builds them where the frontier is not kept
    /// (fresh, or forgotten); a kept one is up to date ([`Frontier::sync`]). Built here
    /// or at the last activation, the candidates are the same (both are the target cells
    /// beside known blocks), and the cells buried since are only ever out of reach, so
    /// skipping them or searching them gives the same placement.
    pub fn ready(&mut self, arena: &Arena, known: &FixedBitSet, known_count: u32) {
        if !self.in_use(arena.len() as usize) || self.count != known_count {
            self.rebuild(arena, known, known_count);
        }
    }

    /// Forgets everything, as a fresh frontier knows nothing, but keeps the allocations
    /// (a memory copied into a spent one forgets its caches: `verify` does that for every
    /// successor, and dropping and allocating the sets again was most of the cost).
    pub fn forget(&mut self) {
        self.stale = true;
        self.dead.clear();
    }

    /// [`Frontier::sync`]'s work on a kept frontier: the blocks new in the window, and a
    /// rebuild if the map learnt others elsewhere.
    fn catch_up(
        &mut self,
        arena: &Arena,
        known: &FixedBitSet,
        known_count: u32,
        at: CellId,
        r: u32,
    ) {
        let mut found = 0;
        // Whether a candidate became a block: only then has the list anything to drop.
        let mut filled = false;
        // Row by row, as plain loops (the window's iterator costs more than the test), a
        // word of the map at a time: most of the window was in it last time.
        let (x0, y0, x1, y1) = arena.window_box(at, r);
        let w = arena.width();
        let words = known.as_slice();
        for y in y0..=y1 {
            let (lo, hi) = ((y * w + x0) as usize, (y * w + x1) as usize + 1);
            for_words(lo, hi, |word, mask| {
                let mut new = words[word] & !self.blocks.as_slice()[word] & mask;
                while new != 0 {
                    let c = (word * BITS + new.trailing_zeros() as usize) as CellId;
                    new &= new - 1;
                    self.blocks.insert(c as usize);
                    found += 1;
                    filled |= self.member.contains(c as usize);
                    for t in arena.n4(c) {
                        if arena.is_target(t)
                            && !known.contains(t as usize)
                            && !self.member.put(t as usize)
                        {
                            self.cells.push(t);
                        }
                    }
                }
            });
        }
        self.count += found;
        if self.count != known_count {
            self.rebuild(arena, known, known_count);
            filled = true;
        }
        if filled {
            self.cells.retain(|&c| !known.contains(c as usize));
        }
    }

    fn rebuild(&mut self, arena: &Arena, known: &FixedBitSet, known_count: u32) {
        let n = arena.len() as usize;
        self.blocks.clone_from(known);
        self.count = known_count;
        self.stale = false;
        if self.member.len() == n {
            self.member.clear();
        } else {
            self.member = FixedBitSet::with_capacity(n);
        }
        if self.dead.len() != n {
            self.dead = FixedBitSet::with_capacity(n);
        }
        self.cells.clear();
        // From the known blocks, not from every target cell: a fresh map holds none.
        for b in known.ones() {
            for t in arena.n4(b as CellId) {
                if arena.is_target(t) && !known.contains(t as usize) && !self.member.put(t as usize)
                {
                    self.cells.push(t);
                }
            }
        }
    }

    /// Whether the frontier is kept for a map of `n` cells: built since it was made or
    /// last forgotten (only then is there anything to bring up to date, and only then
    /// may a search bury cells in it).
    fn in_use(&self, n: usize) -> bool {
        !self.stale && self.dead.len() == n
    }

    /// The candidates not proven unreachable, unordered (none while forgotten, as in a
    /// fresh frontier).
    pub fn cells(&self) -> impl Iterator<Item = CellId> + '_ {
        let cells: &[CellId] = if self.stale { &[] } else { &self.cells };
        cells
            .iter()
            .copied()
            .filter(|&c| !self.dead.contains(c as usize))
    }

    /// Records that `cells` cannot be reached from where the bot stands.
    pub fn bury(&mut self, cells: &[CellId]) {
        for &c in cells {
            self.dead.insert(c as usize);
        }
    }

    /// Whether a search proved `c` unreachable (false before the first [`Frontier::sync`]).
    pub fn is_dead(&self, c: CellId) -> bool {
        self.dead.contains(c as usize)
    }
}

not_state!(Scratch);

/// A bot's [`Scratch`], boxed and made at its first use. A memory that holds none (a
/// clone's, or one `verify` shed) is one pointer wide instead of 824 bytes: `verify` copies
/// a state per successor and holds every state of a level, and with two bots of `paper`
/// a `State`'s bots were 2,400 bytes, two thirds of them empty buffers. Reading one that
/// holds none reads an empty scratch; writing makes one.
#[derive(Default)]
pub struct ScratchBox(Option<Box<Scratch>>);

not_state!(ScratchBox);

/// What a [`ScratchBox`] holding none reads as.
static EMPTY_SCRATCH: std::sync::LazyLock<Scratch> = std::sync::LazyLock::new(Scratch::default);

impl std::ops::Deref for ScratchBox {
    type Target = Scratch;
    fn deref(&self) -> &Scratch {
        self.0.as_deref().unwrap_or(&EMPTY_SCRATCH)
    }
}

impl std::ops::DerefMut for ScratchBox {
    fn deref_mut(&mut self) -> &mut Scratch {
        self.0.get_or_insert_with(Box::default)
    }
}

impl ScratchBox {
    /// Whether it holds no buffers that a search has grown (none at all, or a bare one).
    pub fn is_bare(&self) -> bool {
        self.0.as_ref().is_none_or(|s| s.is_bare())
    }

    /// Forgets the caches, keeping the buffers ([`Scratch::forget`]).
    pub fn forget(&mut self) {
        if let Some(s) = &mut self.0 {
            s.forget();
        }
    }

    /// Takes the buffers out, leaving none.
    pub fn take(&mut self) -> Option<Box<Scratch>> {
        self.0.take()
    }

    /// [`crate::controller::Controller::refit_memory`] for a memory whose search buffers
    /// these are: takes `spare`, its caches forgotten, if these are bare (as a clone's
    /// are); else hands it back.
    pub fn refit(&mut self, mut spare: Box<Scratch>) -> Option<Box<Scratch>> {
        if !self.is_bare() {
            return Some(spare);
        }
        spare.forget();
        self.put(spare);
        None
    }

    /// Holds `s` from now on.
    pub fn put(&mut self, s: Box<Scratch>) {
        self.0 = Some(s);
    }
}

impl Scratch {
    /// Whether this is a fresh scratch that no search has used: a clone's, or what a
    /// memory is left with when `verify` takes its buffers for another.
    pub fn is_bare(&self) -> bool {
        self.node.is_empty()
    }

    /// Forgets every cache (what a clone starts without), keeping the buffers.
    pub fn forget(&mut self) {
        let Scratch {
            failed,
            failed_plan,
            new_piece,
            frontier,
            centroid,
            kept,
            ..
        } = self;
        // The seen bots' buffers stay; without their keys none is read again.
        for f in failed.iter_mut().flatten() {
            f.0 = CellId::MAX;
        }
        *failed_plan = None;
        *new_piece = None;
        frontier.forget();
        *centroid = None;
        // The sets' buffers stay; without their keys none is read again.
        kept.loading.forget();
        if let Some(f) = &mut kept.from {
            f.0 = u32::MAX;
        }
        kept.groups.forget();
        self.flooded = None;
    }

    /// Starts a search over `n` cells.
    fn begin(&mut self, n: usize) {
        #[cfg(test)]
        {
            self.begun += 1;
        }
        self.flooded = None;
        if self.node.len() != n {
            self.node = vec![Node::default(); n];
            self.target = vec![0; n];
            self.stamp = 0;
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.node.fill(Node::default());
            self.target.fill(0);
            self.stamp = 1;
        }
        self.queue.clear();
        for b in &mut self.buckets {
            b.clear();
        }
    }
}

/// A lower bound on the path length from a cell to a goal, used to direct `search`. Every
/// bound here changes by at most 1 between N4 neighbours (it is *consistent*), which is
/// what makes the first goal the search settles a nearest one.
#[derive(Clone, Copy, Debug)]
pub enum Bound<'a> {
    /// No information: the search is breadth-first.
    Zero,
    /// Manhattan distance to the nearest of these factories, less one (a loading cell is
    /// an N4 neighbour of a factory, so at least that far away).
    Factories(&'a [CellId]),
    /// Manhattan distance to this cell.
    Point(CellId),
    /// Manhattan distance to a cell next to this one: to the cell, less one.
    Beside(CellId),
    /// Manhattan distance to this box (`x0, y0, x1, y1`, inclusive), 0 inside it.
    Box(u32, u32, u32, u32),
}

/// More factories than this and [`Bound::Factories`] costs more to evaluate than it saves.
pub const MAX_FACTORY_BOUND: usize = 8;

impl Bound<'_> {
    /// The bound towards the loading cells: from the factories, unless there are many.
    pub fn loading(arena: &Arena) -> Bound<'_> {
        if arena.factories().len() <= MAX_FACTORY_BOUND {
            Bound::Factories(arena.factories())
        } else {
            Bound::Zero
        }
    }

    /// The box around `cells` (`Zero` for none).
    pub fn around(arena: &Arena, cells: &[CellId]) -> Bound<'static> {
        let mut it = cells.iter().map(|&c| arena.pos(c));
        let Some(p) = it.next() else {
            return Bound::Zero;
        };
        let (mut x0, mut y0, mut x1, mut y1) = (p.x, p.y, p.x, p.y);
        for p in it {
            x0 = x0.min(p.x);
            x1 = x1.max(p.x);
            y0 = y0.min(p.y);
            y1 = y1.max(p.y);
        }
        Bound::Box(x0, y0, x1, y1)
    }
}

/// A [`Bound`] prepared for one search: cells as coordinates, so that evaluating it at a
/// neighbour costs no division (the search knows each cell's coordinates).
#[derive(Clone, Copy)]
enum Est<'a> {
    Zero,
    /// Factory coordinates and how many there are.
    Factories([(u32, u32); MAX_FACTORY_BOUND], usize),
    /// More factories than fit above (not built by [`Bound::loading`]): cell ids and the
    /// grid's width.
    ManyFactories(&'a [CellId], u32),
    Point(u32, u32),
    Beside(u32, u32),
    Box(u32, u32, u32, u32),
}

impl<'a> Est<'a> {
    fn new(b: &Bound<'a>, w: u32) -> Est<'a> {
        match *b {
            Bound::Zero => Est::Zero,
            Bound::Factories(fs) if fs.len() <= MAX_FACTORY_BOUND => {
                let mut xy = [(0, 0); MAX_FACTORY_BOUND];
                for (o, &f) in xy.iter_mut().zip(fs) {
                    *o = (f % w, f / w);
                }
                Est::Factories(xy, fs.len())
            }
            Bound::Factories(fs) => Est::ManyFactories(fs, w),
            Bound::Point(d) => Est::Point(d % w, d / w),
            Bound::Beside(d) => Est::Beside(d % w, d / w),
            Bound::Box(x0, y0, x1, y1) => Est::Box(x0, y0, x1, y1),
        }
    }

    #[inline(always)]
    fn at(&self, x: u32, y: u32) -> u32 {
        match self {
            Est::Zero => 0,
            Est::Factories(fs, n) => fs[..*n]
                .iter()
                .map(|&(fx, fy)| fx.abs_diff(x) + fy.abs_diff(y))
                .min()
                .map_or(0, |m| m.saturating_sub(1)),
            Est::ManyFactories(fs, w) => fs
                .iter()
                .map(|&f| (f % w).abs_diff(x) + (f / w).abs_diff(y))
                .min()
                .map_or(0, |m| m.saturating_sub(1)),
            Est::Point(dx, dy) => dx.abs_diff(x) + dy.abs_diff(y),
            Est::Beside(dx, dy) => (dx.abs_diff(x) + dy.abs_diff(y)).saturating_sub(1),
            Est::Box(x0, y0, x1, y1) => {
                x0.saturating_sub(x)
                    + x.saturating_sub(*x1)
                    + y0.saturating_sub(y)
                    + y.saturating_sub(*y1)
            }
        }
    }
}

/// Goal-directed shortest-path search (A* with a consistent [`Bound`]) from `from` through
/// cells open on the map and not `blocked`, settling cells in order of `g + bound`, and
/// never further than `limit`.
///
/// With unit steps and a bound that changes by at most 1 per step, a successor's estimate
/// is the current lowest estimate or one of the two above it, so the open list is three
/// stacks rather than a heap. Within an estimate the last cell pushed is settled first:
/// that follows one path deep instead of widening a front of equal estimates, so on open
/// ground the search visits about as many cells as the path has. Everything is in a fixed
/// order, so the same inputs give the same path.
///
/// Each cell's neighbours are pushed in **reverse** [`Dir::ALL`](crate::world::Dir::ALL)
/// order (Left, Down, Right, Up): the stacks are LIFO, so they pop in the fixed neighbour
/// order Up, Right, Down, Left, and among equally short paths the search takes the one
/// whose steps come first in that order, as the breadth-first search it replaced did
/// (docs/CHOICES.md, "Which shortest path"; docs/FINDINGS.md, issue 9). Pushed in forward
/// order, ties went Left first, which lost completed runs on fig2, square and pentagram.
///
/// Returns the nearest goal; its path length is in its `node.g`, its path through `node.parent`.
#[allow(clippy::too_many_arguments)]
fn search(
    arena: &Arena,
    known: &FixedBitSet,
    from: CellId,
    goal: impl Fn(&Scratch, CellId) -> bool,
    bound: Bound<'_>,
    blocked: impl Fn(CellId) -> bool,
    limit: u32,
    s: &mut Scratch,
) -> Option<CellId> {
    match bound {
        Bound::Factories(fs) if fs.len() <= MAX_FACTORY_BOUND && s.loading_pays(arena, fs) => {
            let table = s.loading_bound(arena, fs);
            let est = |c: CellId, _, _| table[c as usize];
            let found = search_est(arena, known, from, goal, est, blocked, limit, s);
            s.loading.table = table;
            found
        }
        // One copy of the search per kind of bound that paths use, so that a neighbour's
        // bound is its arithmetic alone, not a dispatch on its kind (2 % of a 16-bot
        // pentagram run). The closures repeat `Est::at`'s arithmetic: written as calls to
        // it, they cost 0.2 % more. A test holds them to it.
        _ => match Est::new(&bound, arena.width()) {
            Est::Zero => search_est(arena, known, from, goal, |_, _, _| 0, blocked, limit, s),
            Est::Point(dx, dy) => {
                let est = move |_, x: u32, y: u32| dx.abs_diff(x) + dy.abs_diff(y);
                search_est(arena, known, from, goal, est, blocked, limit, s)
            }
            Est::Beside(dx, dy) => {
                let est =
                    move |_, x: u32, y: u32| (dx.abs_diff(x) + dy.abs_diff(y)).saturating_sub(1);
                search_est(arena, known, from, goal, est, blocked, limit, s)
            }
            Est::Box(x0, y0, x1, y1) => {
                let est = move |_, x: u32, y: u32| {
                    x0.saturating_sub(x)
                        + x.saturating_sub(x1)
                        + y0.saturating_sub(y)
                        + y.saturating_sub(y1)
                };
                search_est(arena, known, from, goal, est, blocked, limit, s)
            }
            // Factories without a table: rare (a bot's first few searches for a loading
            // cell on a small arena), so they keep the dispatch.
            e => {
                let est = move |_, x, y| e.at(x, y);
                search_est(arena, known, from, goal, est, blocked, limit, s)
            }
        },
    }
}

/// [`search`] with its bound prepared: `est(cell, x, y)`, the cell's bound.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn search_est(
    arena: &Arena,
    known: &FixedBitSet,
    from: CellId,
    goal: impl Fn(&Scratch, CellId) -> bool,
    est: impl Fn(CellId, u32, u32) -> u32,
    blocked: impl Fn(CellId) -> bool,
    limit: u32,
    s: &mut Scratch,
) -> Option<CellId> {
    s.begin(arena.len() as usize);
    let (w, h) = (arena.width(), arena.height());
    let stamp = s.stamp;
    s.node[from as usize].seen = stamp;
    s.node[from as usize].g = 0;
    let f0 = est(from, from % w, from / w);
    if f0 > limit {
        return None;
    }
    // `buckets[k]` holds the open cells whose estimate is `f + k`. A cell is pushed again
    // only with a shorter path, hence a lower estimate, so the first of its entries to pop
    // is its latest: its `g` is the node's, and later entries find it settled.
    s.buckets[0].push(from);
    let (mut f, mut open_count) = (f0, 1usize);
    while open_count > 0 {
        let Some(c) = s.buckets[0].pop() else {
            f += 1;
            // Rotate left by one (two swaps of the stacks' headers; `rotate_left` is a
            // call that costs more than the search step).
            s.buckets.swap(0, 1);
            s.buckets.swap(1, 2);
            continue;
        };
        open_count -= 1;
        let node = &mut s.node[c as usize];
        if node.closed == stamp {
            continue;
        }
        node.closed = stamp;
        let gc = node.g;
        if goal(s, c) {
            for b in &mut s.buckets {
                b.clear();
            }
            return Some(c);
        }
        let ng = gc + 1;
        let (x, y) = (c % w, c / w);
        // One neighbour `n` at (`nx`, `ny`): the coordinates are known here, so the bound
        // costs no division.
        macro_rules! relax {
            ($n:expr, $nx:expr, $ny:expr) => {{
                let n: CellId = $n;
                let node = &mut s.node[n as usize];
                if !(node.closed == stamp
                    || (node.seen == stamp && node.g <= ng)
                    || !open(arena, known, n)
                    || blocked(n))
                {
                    let fe = ng + est(n, $nx, $ny);
                    if fe <= limit {
                        node.seen = stamp;
                        node.g = ng;
                        node.parent = c;
                        // A consistent bound: `fe` is `f`, `f + 1` or `f + 2`.
                        s.buckets[(fe - f) as usize].push(n);
                        open_count += 1;
                    }
                }
            }};
        }
        // Reverse order onto the LIFO stacks (Left, Down, Right, Up), so ties pop Up,
        // Right, Down, Left (above).
        if x > 0 {
            relax!(c - 1, x - 1, y);
        }
        if y + 1 < h {
            relax!(c + w, x, y + 1);
        }
        if x + 1 < w {
            relax!(c + 1, x + 1, y);
        }
        if y > 0 {
            relax!(c - w, x, y - 1);
        }
    }
    None
}

/// A shortest path from `from` to the first cell satisfying `goal`, through cells open on
/// the map and not `blocked`, written into `out` **last step first** (the next step is
/// `out.last()`, following it is a `pop`), with no allocation once the buffers have grown.
/// `bound` must be a lower bound on the distance to the goals that changes by at most 1 per
/// step ([`Bound`]); it directs the search and decides which of several shortest paths is
/// found, never its length. Returns whether a goal was reached (`from` itself counts, with
/// an empty path).
#[allow(clippy::too_many_arguments)]
pub fn path_into(
    arena: &Arena,
    known: &FixedBitSet,
    from: CellId,
    goal: impl Fn(CellId) -> bool,
    bound: Bound<'_>,
    blocked: impl Fn(CellId) -> bool,
    s: &mut Scratch,
    out: &mut Vec<CellId>,
) -> bool {
    out.clear();
    if goal(from) {
        return true;
    }
    let Some(end) = search(
        arena,
        known,
        from,
        |_, c| goal(c),
        bound,
        blocked,
        u32::MAX,
        s,
    ) else {
        return false;
    };
    let mut p = end;
    while p != from {
        out.push(p);
        p = s.node[p as usize].parent;
    }
    true
}

/// [`path_into`] with nothing in the way but the map's blocks. A search that fails has
/// flooded everything reachable from `from`, and says so (`Scratch::flooded`) for a
/// [`closest_of`] that follows.
pub fn plan_into(
    arena: &Arena,
    known: &FixedBitSet,
    from: CellId,
    goal: impl Fn(CellId) -> bool,
    bound: Bound<'_>,
    s: &mut Scratch,
    out: &mut Vec<CellId>,
) -> bool {
    let found = path_into(arena, known, from, goal, bound, |_| false, s, out);
    if !found {
        s.flooded = Some((from, known.count_ones(..) as u32));
    }
    found
}

/// Breadth-first [`path_to`] on reused buffers: exactly its path (neighbours in
/// [`Dir::ALL`](crate::world::Dir::ALL) order), written into `out` last step first, with no
/// allocation once the buffers have grown. `safe` plans with it (it covers everything
/// within the path's length, so it costs more than [`path_into`] on open ground).
pub fn bfs_path_into(
    arena: &Arena,
    known: &FixedBitSet,
    from: CellId,
    goal: impl Fn(CellId) -> bool,
    blocked: impl Fn(CellId) -> bool,
    s: &mut Scratch,
    out: &mut Vec<CellId>,
) -> bool {
    out.clear();
    if goal(from) {
        return true;
    }
    s.begin(arena.len() as usize);
    let stamp = s.stamp;
    s.node[from as usize].seen = stamp;
    s.queue.push_back(from);
    while let Some(c) = s.queue.pop_front() {
        for n in arena.n4(c) {
            let ni = n as usize;
            if s.node[ni].seen == stamp || !open(arena, known, n) || blocked(n) {
                continue;
            }
            s.node[ni].seen = stamp;
            s.node[ni].parent = c;
            if goal(n) {
                out.push(n);
                let mut p = c;
                while p != from {
                    out.push(p);
                    p = s.node[p as usize].parent;
                }
                s.queue.clear();
                return true;
            }
            s.queue.push_back(n);
        }
    }
    false
}

/// The cell of `targets` nearest `from` by path length on the map, ties by cell index:
/// exactly `min_by_key(|c| (distances(..)[c], c))` over the reachable targets, without a
/// search of the whole map. `None` when none is reachable.
///
/// A search directed at the box round the targets finds the nearest distance `d` and one
/// target at it. A tie can only be a target with a smaller index within Manhattan distance
/// `d`; those are tried in index order, each by a search directed at it alone that gives up
/// beyond `d`, and the first that is `d` away wins. (Settling every cell whose estimate is
/// `d` instead would cost the whole rectangle between the bot and the targets on open
/// ground: every cell of every shortest path.) A tie is first flooded from its own side
/// for a few cells: most ties that fail sit in a small pocket closed off on the map, and
/// that is proved for the pocket's cost, not the cost of everything within `d` of `from`.
///
/// `from` must be where the bot that owns `s` stands: a pocket proved closed off from it is
/// buried in its [`Frontier`], which holds for good only for the bot's own cell.
pub fn closest_of(
    arena: &Arena,
    known: &FixedBitSet,
    from: CellId,
    targets: &[CellId],
    s: &mut Scratch,
) -> Option<CellId> {
    if targets.is_empty() {
        return None;
    }
    if targets.contains(&from) {
        return Some(from);
    }
    // What the search below would settle if it found nothing is marked already: no target
    // in that piece, and the answer, burials included, is the search's. (Checked before
    // the targets are marked: a mark left for a search that never ran would be read by
    // the next one.)
    let blocks = || known.count_ones(..) as u32;
    if s.flooded.is_some_and(|(f, b)| f == from && b == blocks())
        && targets
            .iter()
            .all(|&t| s.node[t as usize].closed != s.stamp)
    {
        s.bury_unreached();
        #[cfg(test)]
        {
            s.flood_reads += 1;
        }
        return None;
    }
    // Marked under the stamp the search is about to take.
    let n = arena.len() as usize;
    if s.target.len() != n || s.stamp == u32::MAX {
        s.begin(n);
    }
    let next = s.stamp + 1;
    for &t in targets {
        s.target[t as usize] = next;
    }
    let Some(first) = search(
        arena,
        known,
        from,
        |s, c| s.target[c as usize] == s.stamp,
        Bound::around(arena, targets),
        |_| false,
        u32::MAX,
        s,
    ) else {
        // The search settled everything the bot can reach: a candidate it missed is out of
        // reach for good.
        s.bury_unreached();
        s.flooded = Some((from, blocks()));
        return None;
    };
    let d = s.node[first as usize].g;
    let mut ties = std::mem::take(&mut s.tmp_cells);
    ties.clear();
    ties.extend(
        targets
            .iter()
            .copied()
            .filter(|&t| t < first && arena.manhattan(from, t) <= d),
    );
    ties.sort_unstable();
    let mut best = first;
    for &t in &ties {
        // Most ties that fail lie in a small piece of the map that the bot cannot reach
        // at all (a pocket closed on its map). Flooding that piece from its side costs the
        // pocket; the bounded search from the bot costs everything within `d` on the way.
        // The proof is permanent (see [`Frontier`]), so the piece is buried.
        if s.frontier.is_dead(t) || s.closed_piece(arena, known, t, from, pocket_budget(d)) {
            continue;
        }
        let hit = search(
            arena,
            known,
            from,
            |_, c| c == t,
            Bound::Point(t),
            |_| false,
            d,
            s,
        );
        if hit.is_some() {
            best = t;
            break;
        }
    }
    s.tmp_cells = ties;
    Some(best)
}

/// Searches towards the factories a bot makes before it tabulates their bound: at least
/// this many, and one per [`TABLE_CELLS_PER_SEARCH`] cells of the arena. Making the table
/// costs about 80 instructions a cell; a search saves a few thousand. (A 192-side square
/// cut at 5,000 ticks, about 13 such searches per bot, paid 12 % more for its tables.)
const TABLE_AFTER: u32 = 4;

/// See [`TABLE_AFTER`].
const TABLE_CELLS_PER_SEARCH: u32 = 256;

/// How far [`closest_of`] floods a tie's piece of the map to prove it closed off from the
/// bot before it searches from the bot instead: at most 256 cells, and no more than a
/// search within `d` is likely to cost (on a small map a tie in reach would otherwise
/// flood the bot's whole piece for nothing).
fn pocket_budget(d: u32) -> usize {
    (2 * (d as usize + 1)).min(256)
}

/// Passable on a bot's map: open terrain with no known block.
#[inline]
pub fn open(arena: &Arena, known: &FixedBitSet, c: CellId) -> bool {
    arena.is_open(c) && !known.contains(c as usize)
}

/// The shortest path from `from` to the first cell satisfying `goal`, through cells open on
/// the map and not `blocked`. Returned as the cells to step into, **last step first** (so the
/// next step is `path.last()` and following it is a `pop`). `None` when no goal is reachable.
/// The start itself counts as reached when it satisfies `goal` (an empty path).
pub fn path_to(
    arena: &Arena,
    known: &FixedBitSet,
    from: CellId,
    goal: impl Fn(CellId) -> bool,
    blocked: impl Fn(CellId) -> bool,
) -> Option<Vec<CellId>> {
    if goal(from) {
        return Some(Vec::new());
    }
    let mut parent = vec![UNSEEN; arena.len() as usize];
    parent[from as usize] = from;
    let mut queue = VecDeque::new();
    queue.push_back(from);
    while let Some(c) = queue.pop_front() {
        for n in arena.n4(c) {
            if parent[n as usize] != UNSEEN || !open(arena, known, n) || blocked(n) {
                continue;
            }
            parent[n as usize] = c;
            if goal(n) {
                let mut path = vec![n];
                let mut p = c;
                while p != from {
                    path.push(p);
                    p = parent[p as usize];
                }
                return Some(path);
            }
            queue.push_back(n);
        }
    }
    None
}

/// Path lengths from `from` to every cell reachable through open cells (`u32::MAX` where
/// unreachable). `from` itself need not be open.
pub fn distances(arena: &Arena, known: &FixedBitSet, from: CellId) -> Vec<u32> {
    let mut dist = vec![UNSEEN; arena.len() as usize];
    dist[from as usize] = 0;
    let mut queue = VecDeque::new();
    queue.push_back(from);
    while let Some(c) = queue.pop_front() {
        let d = dist[c as usize] + 1;
        for n in arena.n4(c) {
            if dist[n as usize] == UNSEEN && open(arena, known, n) {
                dist[n as usize] = d;
                queue.push_back(n);
            }
        }
    }
    dist
}

impl Scratch {
    /// Floods the map from the loading cells through open cells, treating `extra` as filled
    /// (rules 3 and 4 ask what a drop on `extra` would cut off). Afterwards
    /// [`Scratch::reached`] answers for every cell, until the next search.
    pub fn flood_from_loading(&mut self, arena: &Arena, known: &FixedBitSet, extra: CellId) {
        self.begin(arena.len() as usize);
        let st = self.stamp;
        let usable = |c: CellId| c != extra && open(arena, known, c);
        for &f in arena.factories() {
            for n in arena.n4(f) {
                if usable(n) && self.node[n as usize].seen != st {
                    self.node[n as usize].seen = st;
                    self.queue.push_back(n);
                }
            }
        }
        self.flood(arena, usable);
    }

    /// The cells [`Scratch::flood_from_loading`] reaches with `extra` closed, on a map of
    /// `known_count` blocks: kept, and flooded again only when the map has grown.
    pub fn reached_from_loading(
        &mut self,
        arena: &Arena,
        known: &FixedBitSet,
        known_count: u32,
        extra: CellId,
    ) -> &FixedBitSet {
        let n = arena.len();
        let (reached, hit) = self.kept.loading.slot((n, extra), known_count);
        if !hit {
            reached.clear();
            reached.grow(n as usize);
            let usable = |c: CellId| c != extra && open(arena, known, c);
            let queue = &mut self.queue;
            queue.clear();
            for &f in arena.factories() {
                for c in arena.n4(f) {
                    if usable(c) && !reached.put(c as usize) {
                        queue.push_back(c);
                    }
                }
            }
            flood_bits(arena, queue, reached, usable);
        }
        reached
    }

    /// [`window_groups`] of `d` in the window of radius `r` round `centre`, on a map of
    /// `known_count` blocks: kept, and grouped again only when the map has grown.
    pub fn kept_window_groups(
        &mut self,
        arena: &Arena,
        known: &FixedBitSet,
        known_count: u32,
        centre: CellId,
        r: u32,
        d: CellId,
    ) -> &Groups {
        let (groups, hit) = self
            .kept
            .groups
            .slot((arena.len(), centre, r, d), known_count);
        if !hit {
            window_groups(arena, known, centre, r, d, groups);
        }
        groups
    }

    /// The cells [`Scratch::flood_from`] reaches from `from` on a map of `known_count`
    /// blocks: kept, and flooded again only when the map has grown or `from` is outside
    /// the kept piece. A flood from an open cell is the whole open piece it lies in, so
    /// every open cell of that piece, where a walking bot asks next, has the same answer.
    pub fn reached_from(
        &mut self,
        arena: &Arena,
        known: &FixedBitSet,
        known_count: u32,
        from: CellId,
    ) -> &FixedBitSet {
        let n = arena.len();
        let fresh = matches!(&self.kept.from, Some((kn, kc, kf, set))
            if *kn == n && *kc == known_count
                && (*kf == from
                    || (open(arena, known, *kf) && open(arena, known, from)
                        && set.contains(from as usize))));
        let slot = self
            .kept
            .from
            .get_or_insert_with(|| (n, known_count, from, FixedBitSet::new()));
        if !fresh {
            *slot = (n, known_count, from, std::mem::take(&mut slot.3));
            let reached = &mut slot.3;
            reached.clear();
            reached.grow(n as usize);
            reached.insert(from as usize);
            self.queue.clear();
            self.queue.push_back(from);
            flood_bits(arena, &mut self.queue, reached, |c| open(arena, known, c));
        }
        &slot.3
    }

    /// Floods the map from `from` through open cells (`from` itself need not be open):
    /// afterwards [`Scratch::reached`] answers exactly where [`distances`] is finite, with
    /// no allocation once the buffers have grown.
    pub fn flood_from(&mut self, arena: &Arena, known: &FixedBitSet, from: CellId) {
        self.begin(arena.len() as usize);
        self.node[from as usize].seen = self.stamp;
        self.queue.push_back(from);
        self.flood(arena, |c| open(arena, known, c));
    }

    /// Empties the queue breadth-first through `usable` cells, marking each under the
    /// current stamp: the part the floods share once they have marked their seeds.
    fn flood(&mut self, arena: &Arena, usable: impl Fn(CellId) -> bool) {
        let st = self.stamp;
        while let Some(c) = self.queue.pop_front() {
            for n in arena.n4(c) {
                if self.node[n as usize].seen != st && usable(n) {
                    self.node[n as usize].seen = st;
                    self.queue.push_back(n);
                }
            }
        }
    }

    /// Whether to search towards `factories` with the table: once this bot has searched
    /// towards them often enough on this arena to pay for it ([`TABLE_AFTER`]).
    fn loading_pays(&mut self, arena: &Arena, factories: &[CellId]) -> bool {
        let same = matches!(&self.loading.key, Some((kn, kw, kf))
            if *kn == arena.len() && *kw == arena.width() && kf.as_slice() == factories);
        if !same {
            self.loading.key = Some((arena.len(), arena.width(), factories.to_vec()));
            self.loading.table.clear();
            self.loading.uses = 0;
        }
        self.loading.uses = self.loading.uses.saturating_add(1);
        self.loading.uses >= TABLE_AFTER.max(arena.len() / TABLE_CELLS_PER_SEARCH)
    }

    /// The table of [`Bound::Factories`] for `factories` on `arena`, taken out of the
    /// scratch (the caller puts it back), made if it is not the one kept.
    fn loading_bound(&mut self, arena: &Arena, factories: &[CellId]) -> Vec<u32> {
        let (n, w) = (arena.len(), arena.width());
        // `loading_pays` has keyed the table to this arena (and emptied it if it was
        // another's).
        let mut table = std::mem::take(&mut self.loading.table);
        if table.len() != n as usize {
            let est = Est::new(&Bound::Factories(factories), w);
            table.clear();
            table.extend((0..n).map(|c| est.at(c % w, c / w)));
        }
        table
    }

    /// Buries every candidate of the frontier (if it is in use) that the last search did
    /// not settle. Sound only after a search from the bot's own cell that ran out of cells.
    fn bury_unreached(&mut self) {
        if !self.frontier.in_use(self.node.len()) {
            return;
        }
        let st = self.stamp;
        let f = &mut self.frontier;
        for &c in &f.cells {
            if self.node[c as usize].closed != st {
                f.dead.insert(c as usize);
            }
        }
    }

    /// Whether `t` lies in a piece of the map (open cells joined N4) of at most `budget`
    /// cells that `from` cannot step into: flooded from `t`, giving up past `budget`
    /// cells (then false: unknown). When true, the piece is buried in the frontier, if it
    /// is in use: its cells are unreachable from `from`, the bot's own cell, for good.
    fn closed_piece(
        &mut self,
        arena: &Arena,
        known: &FixedBitSet,
        t: CellId,
        from: CellId,
        budget: usize,
    ) -> bool {
        self.begin(arena.len() as usize);
        let st = self.stamp;
        self.node[t as usize].seen = st;
        let mut piece = std::mem::take(&mut self.tmp_cells_piece);
        piece.clear();
        piece.push(t);
        let mut at = 0;
        let closed = loop {
            let Some(&c) = piece.get(at) else {
                break true;
            };
            at += 1;
            let mut into_from = false;
            for n in arena.n4(c) {
                if n == from {
                    into_from = true;
                } else if self.node[n as usize].seen != st && open(arena, known, n) {
                    self.node[n as usize].seen = st;
                    piece.push(n);
                }
            }
            if into_from || piece.len() > budget {
                break false;
            }
        };
        if closed && self.frontier.in_use(arena.len() as usize) {
            self.frontier.bury(&piece);
        }
        self.tmp_cells_piece = piece;
        closed
    }

    /// Whether the last [`Scratch::flood_from_loading`] or [`Scratch::flood_from`] reached
    /// `c`.
    pub fn reached(&self, c: CellId) -> bool {
        self.node.get(c as usize).map(|n| n.seen) == Some(self.stamp)
    }
}

/// Empties `queue` breadth-first through `usable` cells, marking each in `reached`: the
/// flood of [`Scratch::flood`], into a set that outlives the next search.
fn flood_bits(
    arena: &Arena,
    queue: &mut VecDeque<CellId>,
    reached: &mut FixedBitSet,
    usable: impl Fn(CellId) -> bool,
) {
    while let Some(c) = queue.pop_front() {
        for n in arena.n4(c) {
            if !reached.contains(n as usize) && usable(n) {
                reached.insert(n as usize);
                queue.push_back(n);
            }
        }
    }
}

/// Whether filling `c` can change which open cells are connected to which, judged from its
/// 3×3 neighbourhood alone: true when the open N4 neighbours of `c` form at most one group
/// linked through open cells of the ring around `c`. Then every path through `c` can go
/// round it instead. (Off-grid cells count as closed.)
pub fn locally_simple(arena: &Arena, known: &FixedBitSet, c: CellId) -> bool {
    let ring = ring(arena, c);
    let mut open_bits = 0u8;
    for (i, r) in ring.iter().enumerate() {
        if r.is_some_and(|n| open(arena, known, n)) {
            open_bits |= 1 << i;
        }
    }
    ring_simple(open_bits)
}

/// The ring of 8 cells round `c`, clockwise from north (N, NE, E, SE, S, SW, W, NW); `None`
/// off the grid. Consecutive cells of the ring (the last and the first too) are N4
/// neighbours of each other.
pub fn ring(arena: &Arena, c: CellId) -> [Option<CellId>; 8] {
    const RING: [(i64, i64); 8] = [
        (0, -1),
        (1, -1),
        (1, 0),
        (1, 1),
        (0, 1),
        (-1, 1),
        (-1, 0),
        (-1, -1),
    ];
    let p = arena.pos(c);
    let (x, y) = (i64::from(p.x), i64::from(p.y));
    RING.map(|(dx, dy)| {
        let (nx, ny) = (x + dx, y + dy);
        arena
            .contains(nx, ny)
            .then(|| (ny as u32) * arena.width() + nx as u32)
    })
}

/// [`locally_simple`] on the ring's open cells as a mask (bit `i` for the ring's cell `i`,
/// [`ring`]'s order): whether its open sides (bits 0, 2, 4, 6) form at most one group
/// linked through open cells of the ring.
pub fn ring_simple(open_bits: u8) -> bool {
    let bit = |k: usize| open_bits & (1 << (k % 8)) != 0;
    let sides = [0usize, 2, 4, 6].iter().filter(|&&k| bit(k)).count();
    let links = [0usize, 2, 4, 6]
        .iter()
        .filter(|&&k| bit(k) && bit(k + 1) && bit(k + 2))
        .count();
    let groups = if sides > 0 && links == 4 {
        1
    } else {
        sides - links
    };
    groups <= 1
}

/// The groups that `d`'s open N4 neighbours fall into when `d` is filled, counting only paths
/// through open cells within Chebyshev distance `r` of `centre` (the part of the map the bot
/// has just sensed, so exact). Each group lists all its cells in the window; `out` is a
/// buffer kept by the caller, so that judging a drop allocates nothing.
pub fn window_groups(
    arena: &Arena,
    known: &FixedBitSet,
    centre: CellId,
    r: u32,
    d: CellId,
    out: &mut Groups,
) {
    let inside = |c: CellId| arena.chebyshev(c, centre) <= r;
    // The groups are disjoint (a cell of an earlier group next to this one would have
    // brought this group's cells into that one), so one set of every group's cells tells
    // both whether a start is taken and whether a neighbour is already in its group.
    for &c in &out.cells {
        out.member.remove(c as usize);
    }
    out.member.grow(arena.len() as usize);
    out.cells.clear();
    out.ends.clear();
    for start in arena.n4(d) {
        if !open(arena, known, start) || !inside(start) || out.member.contains(start as usize) {
            continue;
        }
        out.member.insert(start as usize);
        out.cells.push(start);
        let mut i = out.cells.len() - 1;
        while i < out.cells.len() {
            let c = out.cells[i];
            i += 1;
            for n in arena.n4(c) {
                if n != d && inside(n) && open(arena, known, n) && !out.member.put(n as usize) {
                    out.cells.push(n);
                }
            }
        }
        out.ends.push(out.cells.len());
    }
}

/// Groups of cells, stored flat: [`window_groups`]'s answer.
#[derive(Default)]
pub struct Groups {
    cells: Vec<CellId>,
    ends: Vec<usize>,
    /// Exactly the cells of `cells`, as a set over the arena.
    member: FixedBitSet,
}

impl Groups {
    /// How many groups.
    pub fn len(&self) -> usize {
        self.ends.len()
    }
    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.ends.is_empty()
    }
    /// Each group's cells.
    pub fn iter(&self) -> impl Iterator<Item = &[CellId]> {
        let starts = std::iter::once(0).chain(self.ends.iter().copied());
        starts.zip(&self.ends).map(|(a, &b)| &self.cells[a..b])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Terrain;

    fn arena(rows: &[&str]) -> Arena {
        let w = rows[0].len() as u32;
        let t = rows
            .iter()
            .flat_map(|r| r.chars())
            .map(|ch| match ch {
                'X' => Terrain::Obstacle,
                'F' => Terrain::Factory,
                '#' => Terrain::Target,
                _ => Terrain::Free,
            })
            .collect();
        Arena::new(w, rows.len() as u32, t)
    }

    #[test]
    fn path_is_shortest_and_reversed() {
        let a = arena(&["....", ".XX.", "...."]);
        let known = FixedBitSet::with_capacity(12);
        let p = path_to(&a, &known, 4, |c| c == 7, |_| false).unwrap();
        assert_eq!(p.len(), 5);
        assert_eq!(*p.first().unwrap(), 7);
        assert!(a.adjacent(4, *p.last().unwrap()));
        assert!(path_to(&a, &known, 4, |c| c == 5, |_| false).is_none());
    }

    /// `search` evaluates the bounds of paths by closures of their own (for speed); they
    /// must be `Est::at`'s arithmetic, which the rest of the searches use: every goal from
    /// every cell, directed by each kind of bound at every cell, settles the same cells with
    /// the same parents and finds the same goal as a search that asks `Est::at`.
    #[test]
    fn each_kind_of_bound_searches_as_est_at_does() {
        let a = arena(&["F......", ".XX.#..", "...#X..", ".X....X", "...X..."]);
        let mut known = FixedBitSet::with_capacity(a.len() as usize);
        known.insert(a.id(crate::world::Pos::new(3, 2)) as usize);
        let n = a.len();
        let settled = |s: &Scratch| -> Vec<(CellId, u32, CellId)> {
            (0..n)
                .filter(|&c| s.node[c as usize].closed == s.stamp)
                .map(|c| (c, s.node[c as usize].g, s.node[c as usize].parent))
                .collect()
        };
        let (mut fast, mut slow) = (Scratch::default(), Scratch::default());
        let mut compared = 0;
        for goal in 0..n {
            let bounds = [
                Bound::Point(goal),
                Bound::Beside(goal),
                Bound::around(&a, &[goal, (goal * 7) % n]),
                Bound::Zero,
            ];
            for b in bounds {
                for from in (0..n).filter(|&c| open(&a, &known, c)) {
                    let is_goal = |_: &Scratch, c: CellId| match b {
                        Bound::Beside(d) => a.adjacent(c, d),
                        _ => c == goal,
                    };
                    let found =
                        search(&a, &known, from, is_goal, b, |_| false, u32::MAX, &mut fast);
                    let est = Est::new(&b, a.width());
                    let want = search_est(
                        &a,
                        &known,
                        from,
                        is_goal,
                        |_, x, y| est.at(x, y),
                        |_| false,
                        u32::MAX,
                        &mut slow,
                    );
                    assert_eq!(found, want, "{b:?} from {from} to {goal}");
                    assert_eq!(
                        settled(&fast),
                        settled(&slow),
                        "{b:?} from {from} to {goal}"
                    );
                    compared += 1;
                }
            }
        }
        assert!(compared > 500, "{compared} searches compared");
    }

    #[test]
    fn local_simplicity() {
        let a = arena(&["...", "...", "..."]);
        let mut known = FixedBitSet::with_capacity(9);
        assert!(locally_simple(&a, &known, 4));
        // A wall left and right: north and south are separated.
        known.insert(3);
        known.insert(5);
        assert!(!locally_simple(&a, &known, 4));
        known.clear();
        // An L-corner of blocks: still one group.
        known.insert(3);
        known.insert(7);
        assert!(locally_simple(&a, &known, 4));
    }

    /// `window_groups` as it was before its membership set: each group's own list scanned.
    fn groups_by_lists(
        arena: &Arena,
        known: &FixedBitSet,
        centre: CellId,
        r: u32,
        d: CellId,
    ) -> Vec<Vec<CellId>> {
        let inside = |c: CellId| arena.chebyshev(c, centre) <= r;
        let mut groups: Vec<Vec<CellId>> = Vec::new();
        for start in arena.n4(d) {
            if !open(arena, known, start)
                || !inside(start)
                || groups.iter().flatten().any(|&c| c == start)
            {
                continue;
            }
            let mut g = vec![start];
            let mut i = 0;
            while i < g.len() {
                let c = g[i];
                i += 1;
                for n in arena.n4(c) {
                    if n != d && inside(n) && open(arena, known, n) && !g.contains(&n) {
                        g.push(n);
                    }
                }
            }
            groups.push(g);
        }
        groups
    }

    /// A ring of target cells round a pocket, beside a factory; its target cells in an
    /// order shuffled by a small generator seeded with `seed`, and the generator, for
    /// tests that fill the ring block by block.
    fn ring_walk(seed: u64) -> (Arena, Vec<CellId>, impl FnMut() -> u32) {
        let a = arena(&[
            "F.........",
            "..######..",
            "..#....#..",
            "..#.##.#..",
            "..######..",
        ]);
        let mut x = seed;
        let mut next = move || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 33) as u32
        };
        let mut order: Vec<CellId> = a.targets().to_vec();
        for i in (1..order.len()).rev() {
            order.swap(i, next() as usize % (i + 1));
        }
        (a, order, next)
    }

    /// The kept floods answer exactly as fresh floods do, through a map growing block by
    /// block, other searches in between, the same question asked twice, and more closed
    /// cells asked about than there are slots.
    #[test]
    fn kept_floods_are_the_floods_they_stand_for() {
        let (a, order, mut next) = ring_walk(7);
        let n = a.len();
        let mut known = FixedBitSet::with_capacity(n as usize);
        let (mut kept, mut fresh) = (Scratch::default(), Scratch::default());
        for (count, &b) in order.iter().enumerate() {
            let count = count as u32;
            for _ in 0..12 {
                let extra = next() % n;
                for _ in 0..2 {
                    fresh.flood_from_loading(&a, &known, extra);
                    let want: Vec<bool> = (0..n).map(|c| fresh.reached(c)).collect();
                    let got = kept.reached_from_loading(&a, &known, count, extra);
                    let got: Vec<bool> = (0..n).map(|c| got.contains(c as usize)).collect();
                    assert_eq!(
                        got, want,
                        "from the loading cells, {extra} closed, {count} blocks"
                    );
                    kept.flood_from(&a, &known, next() % n);
                }
                for _ in 0..3 {
                    let from = next() % n;
                    fresh.flood_from(&a, &known, from);
                    let want: Vec<bool> = (0..n).map(|c| fresh.reached(c)).collect();
                    let got = kept.reached_from(&a, &known, count, from);
                    let got: Vec<bool> = (0..n).map(|c| got.contains(c as usize)).collect();
                    assert_eq!(got, want, "from {from}, {count} blocks");
                    kept.flood_from_loading(&a, &known, next() % n);
                }
                // From few keys, so that the same one comes back after the map has grown,
                // and more of them than there are slots.
                let centre = [23, 25][next() as usize % 2];
                let d = [13, 22, 33, 24][next() as usize % 4];
                let r = 1 + next() % 2;
                for _ in 0..2 {
                    let want = groups_by_lists(&a, &known, centre, r, d);
                    let got = kept.kept_window_groups(&a, &known, count, centre, r, d);
                    let got: Vec<Vec<CellId>> = got.iter().map(<[CellId]>::to_vec).collect();
                    assert_eq!(got, want, "groups of {d} round {centre}, radius {r}");
                }
            }
            known.insert(b as usize);
        }
    }

    /// A [`closest_of`] that reads the marks of a failed search instead of searching
    /// (`Scratch::flooded`) answers as one that searches, and buries the same candidates:
    /// after failed and successful plans from the same cell and from others, searches with
    /// a bot in the way, and none, as the map fills a ring round a pocket. Its twin forgets
    /// the marks before each `closest_of`, and so always searches. Each call's burials are
    /// compared alone (both frontiers forgotten before it), three calls from one cell in a
    /// row (as placement asks level after level), and the first activation after a block
    /// is learnt keeps the marks made before it.
    #[test]
    fn a_failed_plan_s_marks_answer_as_a_search_would() {
        let (a, order, mut next) = ring_walk(11);
        let n = a.len();
        let mut known = FixedBitSet::with_capacity(n as usize);
        let (mut s, mut twin) = (Scratch::default(), Scratch::default());
        let (mut count, mut out) = (0, Vec::new());
        let mut from = 0;
        for &b in &order {
            for i in 0..80 {
                let open_cells: Vec<CellId> = (0..n).filter(|&c| open(&a, &known, c)).collect();
                let pick = |r: u32| open_cells[r as usize % open_cells.len()];
                // Kept from before the block at the first activation after it.
                if i > 0 || !open(&a, &known, from) {
                    from = pick(next());
                }
                // Often inside the ring, which the bot outside cannot reach once it is shut.
                let inside = [23, 24, 25, 26, 33, 34, 35, 36];
                let goal = if next() % 2 == 0 {
                    inside[next() as usize % inside.len()]
                } else {
                    next() % n
                };
                let other = pick(next());
                let (blocked, prior) = (pick(next()), if i == 0 { 0 } else { next() % 4 });
                for sc in [&mut s, &mut twin] {
                    match prior {
                        0 => {}
                        1 => {
                            plan_into(
                                &a,
                                &known,
                                from,
                                |c| c == goal,
                                Bound::Point(goal),
                                sc,
                                &mut out,
                            );
                        }
                        2 => {
                            plan_into(&a, &known, other, |c| c == goal, Bound::Zero, sc, &mut out);
                        }
                        _ => {
                            let goal = |c| c == goal;
                            path_into(
                                &a,
                                &known,
                                from,
                                goal,
                                Bound::Zero,
                                |c| c == blocked,
                                sc,
                                &mut out,
                            );
                        }
                    }
                }
                for _ in 0..3 {
                    let all_targets = next() % 2 == 0;
                    let targets: Vec<CellId> = a
                        .targets()
                        .iter()
                        .copied()
                        .filter(|&t| open(&a, &known, t) && next() % 3 == 0)
                        .filter(|t| all_targets || inside.contains(t))
                        .collect();
                    twin.flooded = None;
                    for sc in [&mut s, &mut twin] {
                        sc.frontier.forget();
                        sc.frontier.ready(&a, &known, count);
                    }
                    let (got, want) = (
                        closest_of(&a, &known, from, &targets, &mut s),
                        closest_of(&a, &known, from, &targets, &mut twin),
                    );
                    assert_eq!(got, want, "from {from} to {targets:?}, {count} blocks");
                    let dead =
                        |sc: &Scratch| (0..n).map(|c| sc.frontier.is_dead(c)).collect::<Vec<_>>();
                    assert_eq!(dead(&s), dead(&twin), "burials from {from}, {count} blocks");
                }
            }
            known.insert(b as usize);
            count += 1;
        }
        assert_eq!(twin.flood_reads, 0);
        assert!(
            s.flood_reads >= 50,
            "only {} answers were read from a failed plan's marks",
            s.flood_reads
        );
    }

    /// The marks are read only on the map they were made on: a block learnt since may
    /// have cut off cells that the failed search reached, which a search now buries.
    /// Two rings of target cells: the left one shut, the right one open at its top; a plan
    /// into the left one fails, then a block shuts the right one.
    #[test]
    fn a_failed_plan_s_marks_are_not_read_on_a_grown_map() {
        let a = arena(&["F.........", "..###.###.", "..###.###.", "..###.###."]);
        let n = a.len();
        let id = |x, y| a.id(crate::world::Pos::new(x, y));
        let mut known = FixedBitSet::with_capacity(n as usize);
        for (x0, gap) in [(2, None), (6, Some(id(7, 1)))] {
            for y in 1..=3 {
                for x in x0..x0 + 3 {
                    let c = id(x, y);
                    if (x, y) != (x0 + 1, 2) && Some(c) != gap {
                        known.insert(c as usize);
                    }
                }
            }
        }
        let (left, right) = (id(3, 2), id(7, 2));
        let (from, mut out) = (id(5, 0), Vec::new());
        let (mut s, mut fresh) = (Scratch::default(), Scratch::default());
        assert!(!plan_into(
            &a,
            &known,
            from,
            |c| c == left,
            Bound::Point(left),
            &mut s,
            &mut out
        ));
        known.insert(id(7, 1) as usize);
        let count = known.count_ones(..) as u32;
        for sc in [&mut s, &mut fresh] {
            sc.frontier.ready(&a, &known, count);
            assert_eq!(closest_of(&a, &known, from, &[left], sc), None);
        }
        assert_eq!(s.flood_reads, 0, "marks of the smaller map were read");
        assert!(
            s.frontier.is_dead(right),
            "the shut ring's cell was not buried"
        );
        assert!(fresh.frontier.is_dead(right));
    }
}
