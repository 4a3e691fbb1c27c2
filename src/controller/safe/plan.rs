//! The static part of `safe`: what every bot computes at `init` from the arena alone, so
//! that all bots hold the same plan without ever talking (docs/SAFE.md, "The plan").
//!
//! - The *exterior* `E`: non-target open cells joined, through non-target open cells, to a
//!   non-target loading cell. No block ever lands there (blocks go on targets only), so `E`
//!   stays joined to a loading cell for the whole run, whatever anyone does.
//! - *Holes*: the other non-target open cells. Once the shape is finished they are walled
//!   off; a bot standing in one then would be enclosed. Bots never enter them.
//! - A spanning forest `T` of the targets, by a multi-source breadth-first search from `E`
//!   in which each cell of `E` starts late by how far it lies inside a one-cell-wide part
//!   of `E` (see `forest`): each target's parent is the side neighbour it was reached from
//!   (or `None` for a target reached from `E`, a root), so roots touch open space where
//!   they can. The drop rule of `safe` (fill a cell only when every child is known
//!   filled, or as a fallback every child without `E` beside it) keeps every empty target
//!   joined to `E` through empty targets.

use crate::world::{Arena, CellId};
use fixedbitset::FixedBitSet;
use std::collections::VecDeque;

/// What a cell is to the plan.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Zone {
    /// Obstacle or factory.
    Closed,
    /// The exterior: never filled, always joined to a loading cell.
    Exterior,
    /// A target cell, a node of `T`.
    Target,
    /// A hole of the finished shape: a wall to the planner.
    Hole,
    /// A hole cell taken into `T` because some target can be reached only through holes
    /// (the fallback, see [`Plan::fallback`]): never filled, so its parent never is either
    /// (no cell of `E` is beside a hole cell), and bots may stand in it safely.
    HoleNode,
}

const NONE: u32 = u32::MAX;

/// The plan: zones, the forest `T`, depths, and the parking cells.
#[derive(Debug, PartialEq, Eq)]
pub struct Plan {
    /// The grid's width when the plan was made; with `height`, what [`Plan::fits`] compares
    /// (the terrain is not compared).
    pub width: u32,
    /// The grid's height when the plan was made.
    pub height: u32,
    zone: Vec<Zone>,
    parent: Vec<u32>,
    /// Children of cell `c`: `kids[start[c]..start[c + 1]]`, in cell order.
    start: Vec<u32>,
    kids: Vec<CellId>,
    /// Cells of `T` from each target up to its root (1 for a root), 0 off the targets.
    depth: Vec<u32>,
    /// Where a finished bot may stand for good: in `E`, no loading cell, no target beside
    /// it, and not a passage of the finished structure (its open neighbours stay joined
    /// round it when every target holds a block).
    park: FixedBitSet,
    /// Some target is reachable from `E` only through holes, so holes were taken into `T`
    /// and the targets above them can never be filled: the run ends `incomplete`, safely.
    pub fallback: bool,
    /// `E` is empty (every loading cell is a target, or joined to no free cell): once the
    /// shape is finished no loading cell is left, so no controller can finish it without
    /// enclosing every bot. `safe` then never drops.
    pub no_exterior: bool,
    /// The lane of each cell ([`Plan::lane`]), `NONE` off the lanes.
    lane_of: Vec<u32>,
    /// Each lane cell's place along its lane, from 0 at the end beside `mouth[0]`.
    lane_pos: Vec<u32>,
    /// The lanes: one-cell passages of `E` used one way at a time.
    lanes: Vec<Lane>,
    /// The lanes' mouths ([`Plan::is_mouth`]).
    mouths: FixedBitSet,
    /// The dead ends of `E` ([`Plan::is_dead_end`]).
    dead_end: FixedBitSet,
    /// The arena the plan was made for, so that bots share a plan only for an equal arena
    /// ([`Plan::made_for`]).
    arena: Arena,
}

/// A one-cell passage of the exterior (docs/SAFE.md, "Lanes"): a maximal chain of cells of
/// `E` each with exactly two walkable side neighbours that are not joined round it (a
/// straight piece or a bend of a corridor one cell wide), with a walkable cell off the
/// chain at each end, its mouths. Used one way at a time, by a static timetable.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Lane {
    /// Cells in the chain.
    pub len: u32,
    /// The cells just outside its two ends; direction 0 runs from `mouth[0]` to `mouth[1]`.
    pub mouth: [CellId; 2],
}

impl Lane {
    /// Ticks of each half of the timetable: direction `d` has the lane in halves
    /// `d, d + 2, …`. Entries are allowed in the first [`Lane::window`] ticks of a half, and
    /// the rest (about twice the lane's length) lets the bots inside get out, even those
    /// acting in only 70 % of the ticks.
    pub fn half(&self) -> u64 {
        3 * u64::from(self.len) + 12
    }
    /// Ticks at the start of a half in which a bot may enter the lane in that half's
    /// direction.
    pub fn window(&self) -> u64 {
        u64::from(self.len) + 4
    }
    /// Whether direction `dir` has the lane at `tick` (the other direction gives way).
    pub fn privileged(&self, dir: u8, tick: u64) -> bool {
        (tick / self.half()) % 2 == u64::from(dir)
    }
    /// Whether a bot may enter the lane in direction `dir` at `tick`.
    pub fn open(&self, dir: u8, tick: u64) -> bool {
        self.privileged(dir, tick) && tick % self.half() < self.window()
    }
}

impl Plan {
    /// The plan of `arena`, from its terrain alone, so every bot computes the same one:
    /// zones (`E` by a flood from the non-target loading cells), the forest `T` (with holes
    /// taken in when some target needs them, [`Plan::fallback`]) and the parking cells.
    /// O(cells).
    pub fn new(arena: &Arena) -> Plan {
        let n = arena.len() as usize;
        let mut zone: Vec<Zone> = (0..arena.len())
            .map(|c| {
                if !arena.is_open(c) {
                    Zone::Closed
                } else if arena.is_target(c) {
                    Zone::Target
                } else {
                    Zone::Hole
                }
            })
            .collect();
        // E: a flood from the non-target loading cells through non-target open cells.
        let mut queue = VecDeque::new();
        for c in 0..arena.len() {
            if zone[c as usize] == Zone::Hole && arena.is_loading(c) {
                zone[c as usize] = Zone::Exterior;
                queue.push_back(c);
            }
        }
        while let Some(c) = queue.pop_front() {
            for m in arena.n4(c) {
                if zone[m as usize] == Zone::Hole {
                    zone[m as usize] = Zone::Exterior;
                    queue.push_back(m);
                }
            }
        }
        let no_exterior = !zone.contains(&Zone::Exterior);
        let (mut parent, mut depth) = forest(arena, &zone, false);
        let fallback = !no_exterior
            && arena
                .targets()
                .iter()
                .any(|&t| depth[t as usize] == 0 && parent[t as usize] == NONE);
        if fallback {
            (parent, depth) = forest(arena, &zone, true);
            for (c, z) in zone.iter_mut().enumerate() {
                if *z == Zone::Hole && depth[c] > 0 {
                    *z = Zone::HoleNode;
                }
            }
        }
        let mut count = vec![0u32; n + 1];
        for &p in &parent {
            if p != NONE {
                count[p as usize + 1] += 1;
            }
        }
        for i in 0..n {
            count[i + 1] += count[i];
        }
        let start = count;
        let mut fill = start.clone();
        let mut kids = vec![0; start[n] as usize];
        for (c, &p) in parent.iter().enumerate() {
            if p != NONE {
                kids[fill[p as usize] as usize] = c as CellId;
                fill[p as usize] += 1;
            }
        }
        let mut finished = FixedBitSet::with_capacity(n);
        for &t in arena.targets() {
            finished.insert(t as usize);
        }
        // Parking cells, taken in cell order, each locally simple among the finished
        // shape *and the parking cells taken before it*: removing a locally simple cell
        // keeps the others joined, so by induction bots parked on every parking cell at
        // once still leave `E` joined, to every loading cell and every root of `T`. Taken
        // one by one against the shape alone, three parking cells round a lane's mouth
        // walled the lane off from the factories (docs/SAFE.md, "Parking").
        let mut park = FixedBitSet::with_capacity(n);
        let mut walls = finished.clone();
        for c in 0..arena.len() {
            if zone[c as usize] == Zone::Exterior
                && !arena.is_loading(c)
                && !arena.n4(c).any(|m| arena.is_target(m))
                && super::super::nav::locally_simple(arena, &walls, c)
            {
                park.insert(c as usize);
                walls.insert(c as usize);
            }
        }
        let (lane_of, lane_pos, lanes) = lanes(arena, &zone);
        let mut mouths = FixedBitSet::with_capacity(arena.len() as usize);
        for l in &lanes {
            for &m in &l.mouth {
                mouths.insert(m as usize);
            }
        }
        let dead_end = dead_ends(arena, &zone, &lane_of, &mouths);
        Plan {
            dead_end,
            arena: arena.clone(),
            lane_of,
            lane_pos,
            lanes,
            mouths,
            width: arena.width(),
            height: arena.height(),
            zone,
            parent,
            start,
            kids,
            depth,
            park,
            fallback,
            no_exterior,
        }
    }

    /// Whether this plan was made for `arena`'s grid (a memory read back from a trace has
    /// none and builds it again).
    pub fn fits(&self, arena: &Arena) -> bool {
        self.width == arena.width() && self.height == arena.height()
    }

    /// Whether this plan was made for an arena equal to `arena` (terrain and all): O(cells),
    /// for sharing one plan between bots; [`Plan::fits`] is the O(1) check of a plan in use.
    pub fn made_for(&self, arena: &Arena) -> bool {
        self.arena == *arena
    }

    /// What `c` is to the plan. Static: a zone never changes during a run (a filled target is
    /// still `Target`; the map says whether it is filled).
    ///
    /// # Panics
    /// When `c` is not a cell of the plan's grid.
    pub fn zone(&self, c: CellId) -> Zone {
        self.zone[c as usize]
    }

    /// Whether a bot may stand on `c` as far as the plan goes (blocks are the map's).
    #[inline]
    pub fn walkable(&self, c: CellId) -> bool {
        matches!(
            self.zone[c as usize],
            Zone::Exterior | Zone::Target | Zone::HoleNode
        )
    }

    /// The parent of `c` in `T`, `None` for roots and cells off `T`.
    pub fn parent(&self, c: CellId) -> Option<CellId> {
        let p = self.parent[c as usize];
        (p != NONE).then_some(p)
    }

    /// The children of `c` in `T`, in cell order.
    pub fn children(&self, c: CellId) -> &[CellId] {
        &self.kids[self.start[c as usize] as usize..self.start[c as usize + 1] as usize]
    }

    /// The number of cells of `T` from `c` up to and including its root, so 1 for a root;
    /// 0 for cells off `T`, including targets `T` does not reach. Informational: the drop
    /// rule reads only children, and no choice prefers deeper cells (docs/SAFE.md).
    pub fn depth(&self, c: CellId) -> u32 {
        self.depth[c as usize]
    }

    /// Whether a bot may finish on `c` for good: in `E`, not a loading cell, no target beside
    /// it, and not a passage of the finished structure.
    pub fn is_park(&self, c: CellId) -> bool {
        self.park.contains(c as usize)
    }

    /// The drop rule: `c` may be filled on this map. A target not known filled whose
    /// children are all known filled (a map is never wrong, and blocks never go, so once
    /// true this stays true).
    pub fn droppable(&self, known: &FixedBitSet, c: CellId) -> bool {
        self.droppable_as(known, c, false)
    }

    /// The drop rule as safety needs it, the fallback of a bot that finds nothing
    /// [`Plan::droppable`]: a child with a cell of `E` beside it need not be known filled,
    /// since while it is empty it has its own way out, which nothing ever fills
    /// (docs/SAFE.md, "Invariant I"). The plain rule waits for such children all the same,
    /// because the forest hangs them from the open side on purpose (the slots' late
    /// starts); the fallback lets a bot crashed on one, or anything else holding one
    /// empty, keep only that cell empty instead of every cell above it.
    pub fn droppable_round_open(&self, known: &FixedBitSet, c: CellId) -> bool {
        self.droppable_as(known, c, true)
    }

    fn droppable_as(&self, known: &FixedBitSet, c: CellId, round_open: bool) -> bool {
        !self.no_exterior
            && self.zone[c as usize] == Zone::Target
            && !known.contains(c as usize)
            && self
                .children(c)
                .iter()
                .all(|&k| known.contains(k as usize) || (round_open && self.opens(k)))
    }

    /// Whether target `c` has a cell of `E` beside it: every root has, and so may other
    /// cells where the forest's late starts hung them from the open side.
    pub fn opens(&self, c: CellId) -> bool {
        self.arena
            .n4(c)
            .any(|m| self.zone[m as usize] == Zone::Exterior)
    }
}

impl Plan {
    /// The lane `c` belongs to, if any.
    pub fn lane(&self, c: CellId) -> Option<(u32, &Lane)> {
        let l = self.lane_of[c as usize];
        (l != NONE).then(|| (l, &self.lanes[l as usize]))
    }

    /// The lanes of the plan.
    pub fn lanes(&self) -> &[Lane] {
        &self.lanes
    }

    /// Whether `c` is a mouth of some lane: a cell just outside one of its ends.
    pub fn is_mouth(&self, c: CellId) -> bool {
        self.mouths.contains(c as usize)
    }

    /// Whether `c` is a cell of `E` in a dead end of the finished shape: once every target
    /// holds a block, some other single cell of `E` that is no loading cell, lane cell or
    /// mouth stands between `c` and all of those. A room of `E` that the shape closes round
    /// but for a slot one cell wide is such a dead end, slot and all (the cut is the cell in
    /// front of the slot), and so is a notch of `E` one cell wide. Lanes are found on the
    /// empty shape, where the slot's sides are targets a bot can walk on, so no timetable
    /// covers the slot: a bot met in it from the room's side is in a pocket and has the way
    /// (see `pocket` in the controller). Told apart from the map round a bot, the room
    /// looked like open exterior to the bots on both sides of the slot, and 16 bots under
    /// `lag:0.3` yielded to each other there until all gave up (docs/SAFE.md, "Dead ends").
    pub fn is_dead_end(&self, c: CellId) -> bool {
        self.dead_end.contains(c as usize)
    }

    /// Which lane a step from `at` to the side neighbour `next` runs along, and in which
    /// direction (0 towards `mouth[1]`), with whether it enters the lane from outside: for a
    /// step into, along or out of a lane; `None` for a step touching no lane.
    pub fn heading(&self, at: CellId, next: CellId) -> Option<(u32, u8, bool)> {
        let (la, ln) = (self.lane_of[at as usize], self.lane_of[next as usize]);
        if ln != NONE {
            let lane = &self.lanes[ln as usize];
            if la == ln {
                let fwd = self.lane_pos[next as usize] > self.lane_pos[at as usize];
                return Some((ln, u8::from(!fwd), false));
            }
            // Entering: from mouth 0 runs forwards, from mouth 1 backwards.
            let dir = if lane.len == 1 {
                u8::from(at != lane.mouth[0])
            } else {
                u8::from(self.lane_pos[next as usize] != 0)
            };
            return Some((ln, dir, true));
        }
        if la != NONE {
            let lane = &self.lanes[la as usize];
            // Leaving through mouth 1 runs forwards.
            return Some((la, u8::from(next != lane.mouth[1]), false));
        }
        None
    }
}

/// The lanes of the exterior: candidate cells (in `E`, two walkable side neighbours not
/// joined through their shared corner) chained along their side neighbours; a chain that
/// closes on itself has no mouths and is no lane.
fn lanes(arena: &Arena, zone: &[Zone]) -> (Vec<u32>, Vec<u32>, Vec<Lane>) {
    let n = arena.len() as usize;
    let walk = |c: CellId| {
        matches!(
            zone[c as usize],
            Zone::Exterior | Zone::Target | Zone::HoleNode
        )
    };
    let nbrs = |c: CellId| -> Vec<CellId> { arena.n4(c).filter(|&m| walk(m)).collect() };
    let candidate = |c: CellId| -> bool {
        if zone[c as usize] != Zone::Exterior {
            return false;
        }
        let ns = nbrs(c);
        if ns.len() != 2 {
            return false;
        }
        let (p, a, b) = (arena.pos(c), arena.pos(ns[0]), arena.pos(ns[1]));
        if a.x == b.x || a.y == b.y {
            return true; // straight
        }
        // A bend: a passage only if the shared corner is no way round.
        let (x, y) = (
            i64::from(a.x) + i64::from(b.x) - i64::from(p.x),
            i64::from(a.y) + i64::from(b.y) - i64::from(p.y),
        );
        !(arena.contains(x, y)
            && walk(arena.id(crate::world::Pos {
                x: x as u32,
                y: y as u32,
            })))
    };
    let cand: Vec<bool> = (0..arena.len()).map(candidate).collect();
    // Waiting at a mouth for the timetable lasts up to `2·half − window` = 5·len + 20 ticks;
    // lanes longer than that bound allows stay out, so that bots all waiting for lanes stay
    // inside the engine's no-progress bound `2·(w + h) + 64`.
    let longest = (2 * (arena.width() + arena.height()) + 12) / 5;
    let mut lane_of = vec![NONE; n];
    let mut lane_pos = vec![0u32; n];
    let mut lanes = Vec::new();
    let mut done = vec![false; n];
    let step = |cur: CellId, prev: CellId| -> Option<CellId> {
        nbrs(cur)
            .into_iter()
            .find(|&m| cand[m as usize] && m != prev)
    };
    for c in 0..arena.len() {
        if !cand[c as usize] || done[c as usize] {
            continue;
        }
        // Walk to one end of the chain; a ring comes back to `c`.
        let (mut prev, mut cur) = (NONE, c);
        let mut ring = false;
        while let Some(m) = step(cur, prev) {
            if m == c {
                ring = true;
                break;
            }
            (prev, cur) = (cur, m);
        }
        let mut chain = vec![cur];
        let mut p = NONE;
        let mut k = cur;
        while let Some(m) = step(k, p) {
            if m == chain[0] {
                break;
            }
            chain.push(m);
            (p, k) = (k, m);
        }
        for &x in &chain {
            done[x as usize] = true;
        }
        let len = chain.len() as u32;
        if ring || len > longest {
            continue;
        }
        let outside = |end: CellId, inner: Option<CellId>| -> Vec<CellId> {
            nbrs(end)
                .into_iter()
                .filter(|&m| Some(m) != inner)
                .collect()
        };
        let mouth = if len == 1 {
            let ns = outside(chain[0], None);
            [ns[0], ns[1]]
        } else {
            let a = outside(chain[0], Some(chain[1]));
            let b = outside(chain[len as usize - 1], Some(chain[len as usize - 2]));
            [a[0], b[0]]
        };
        if mouth[0] == mouth[1] {
            continue;
        }
        let id = lanes.len() as u32;
        for (i, &x) in chain.iter().enumerate() {
            lane_of[x as usize] = id;
            lane_pos[x as usize] = i as u32;
        }
        lanes.push(Lane { len, mouth });
    }
    (lane_of, lane_pos, lanes)
}

/// The dead ends of `E` ([`Plan::is_dead_end`]): cells of `E` that some articulation point
/// of the finished free space cuts off from every loading cell, lane cell and mouth. Those
/// *anchors* are contracted into one node, the root of one depth-first search (Tarjan's
/// low points, iterative so a large grid cannot overflow the stack); a cell is a dead end
/// when some proper ancestor other than the root is an articulation point for the subtree
/// holding it. Only the cells of `E` count: targets are blocks once the shape is finished,
/// and no hole is beside `E`. O(cells).
fn dead_ends(arena: &Arena, zone: &[Zone], lane_of: &[u32], mouths: &FixedBitSet) -> FixedBitSet {
    let n = arena.len() as usize;
    let ext = |c: CellId| zone[c as usize] == Zone::Exterior;
    let anchor = |c: CellId| {
        ext(c)
            && (arena.is_loading(c) || lane_of[c as usize] != NONE || mouths.contains(c as usize))
    };
    // Node `n` stands for every anchor.
    let root = n;
    let nbrs = |c: CellId| -> ([usize; 4], usize) {
        let mut out = [0; 4];
        let mut len = 0;
        for m in arena.n4(c) {
            if ext(m) {
                out[len] = if anchor(m) { root } else { m as usize };
                len += 1;
            }
        }
        (out, len)
    };
    const UNSEEN: u32 = u32::MAX;
    let mut disc = vec![UNSEEN; n + 1];
    let mut low = vec![0u32; n + 1];
    let mut parent = vec![root; n + 1];
    let mut order: Vec<usize> = Vec::new();
    disc[root] = 0;
    let mut clock = 1;
    let mut stack: Vec<(usize, [usize; 4], usize, usize)> = Vec::new();
    for c in 0..arena.len() {
        if !ext(c) || anchor(c) || disc[c as usize] != UNSEEN || !arena.n4(c).any(anchor) {
            continue;
        }
        // Each tree edge is followed by discovering its far end at the top of the loop.
        let mut next = Some((c as usize, root));
        loop {
            if let Some((w, p)) = next.take() {
                parent[w] = p;
                disc[w] = clock;
                low[w] = clock;
                clock += 1;
                order.push(w);
                let (ns, len) = nbrs(w as CellId);
                stack.push((w, ns, len, 0));
            }
            let Some(top) = stack.last_mut() else {
                break;
            };
            let (v, ns, len, i) = *top;
            if i < len {
                top.3 += 1;
                let w = ns[i];
                if disc[w] == UNSEEN {
                    next = Some((w, v));
                } else {
                    low[v] = low[v].min(disc[w]);
                }
            } else {
                stack.pop();
                let p = parent[v];
                if p != root {
                    low[p] = low[p].min(low[v]);
                }
            }
        }
    }
    let mut dead = FixedBitSet::with_capacity(n);
    for &w in &order {
        let p = parent[w];
        if p != root && (dead[p] || low[w] >= disc[p]) {
            dead.insert(w);
        }
    }
    dead
}

/// How far each cell of `E` lies inside a one-cell-wide part of `E`: 0 for a cell in some
/// 2×2 block of four cells of `E` (room for bots to pass), else one more than its nearest
/// neighbour in `E`, by a breadth-first search within `E` (cells of `E` that reach no such
/// block keep `NONE`). A bot standing on such a cell to drop blocks everyone behind it.
fn narrowness(arena: &Arena, zone: &[Zone]) -> Vec<u32> {
    let n = arena.len() as usize;
    let ext = |x: i64, y: i64| {
        arena.contains(x, y)
            && zone[arena.id(crate::world::Pos {
                x: x as u32,
                y: y as u32,
            }) as usize]
                == Zone::Exterior
    };
    let mut far = vec![NONE; n];
    let mut queue = VecDeque::new();
    for c in 0..arena.len() {
        if zone[c as usize] != Zone::Exterior {
            continue;
        }
        let p = arena.pos(c);
        let (x, y) = (i64::from(p.x), i64::from(p.y));
        let roomy = [(-1, -1), (-1, 1), (1, -1), (1, 1)]
            .iter()
            .any(|&(dx, dy)| ext(x + dx, y) && ext(x, y + dy) && ext(x + dx, y + dy));
        if roomy {
            far[c as usize] = 0;
            queue.push_back(c);
        }
    }
    while let Some(c) = queue.pop_front() {
        for m in arena.n4(c) {
            if zone[m as usize] == Zone::Exterior && far[m as usize] == NONE {
                far[m as usize] = far[c as usize] + 1;
                queue.push_back(m);
            }
        }
    }
    far
}

/// The forest from `E` over the targets (and, with `holes`, the hole cells): parents and
/// depths (depth 0 and no parent where not reached). A breadth-first search in which each
/// cell of `E` starts late by its [`narrowness`] (cells settled in order of that start plus
/// their distance; at equal times cells of `E` first, in cell order, then targets in the
/// order they were reached; neighbours in `Dir::ALL` order), so that a target beside a
/// one-cell slot of `E` hangs from the open side where it can: the cells filled last (the
/// roots) are then those bots reach through open space, not from the bottom of a slot.
/// Where every cell of `E` has room this is the plain breadth-first forest from all of `E`.
/// Any forest whose roots touch `E` and whose edges join side neighbours keeps the
/// argument of docs/SAFE.md; this choice is about speed only.
fn forest(arena: &Arena, zone: &[Zone], holes: bool) -> (Vec<u32>, Vec<u32>) {
    let n = arena.len() as usize;
    let mut parent = vec![NONE; n];
    let mut depth = vec![0u32; n];
    let mut seen = FixedBitSet::with_capacity(n);
    let far = narrowness(arena, zone);
    // The cells of `E` by start (those that reach no room last), then cell order; the
    // targets in the order they are reached, which is by time too (each is one after the
    // cell it is reached from). Merging the two settles cells in order of time, a cell of
    // `E` before a target of the same time.
    let mut sources: Vec<CellId> = (0..arena.len())
        .filter(|&c| zone[c as usize] == Zone::Exterior)
        .collect();
    sources.sort_by_key(|&c| far[c as usize]);
    let mut time = vec![0u32; n];
    for &c in &sources {
        seen.insert(c as usize);
        time[c as usize] = far[c as usize];
    }
    let node = |c: CellId| match zone[c as usize] {
        Zone::Target => true,
        Zone::Hole | Zone::HoleNode => holes,
        _ => false,
    };
    let mut queue = VecDeque::new();
    let mut next_source = 0;
    loop {
        let c = match (sources.get(next_source), queue.front()) {
            (Some(&e), Some(&t)) if time[e as usize] > time[t as usize] => {
                queue.pop_front();
                t
            }
            (Some(&e), _) => {
                next_source += 1;
                e
            }
            (None, Some(_)) => queue.pop_front().expect("a front"),
            (None, None) => break,
        };
        for m in arena.n4(c) {
            if seen.contains(m as usize) || !node(m) {
                continue;
            }
            seen.insert(m as usize);
            if zone[c as usize] != Zone::Exterior {
                parent[m as usize] = c;
            }
            depth[m as usize] = depth[c as usize] + 1;
            time[m as usize] = time[c as usize].saturating_add(1);
            queue.push_back(m);
        }
    }
    (parent, depth)
}
