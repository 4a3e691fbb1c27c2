//! The static part of `safe`: what every bot computes at `init` from the arena alone, so
//! that all bots hold the same plan without ever talking (docs/SAFE.md, "The plan").
//!
//! - The *exterior* `E`: non-target open cells joined, through non-target open cells, to a
//!   non-target loading cell. No block ever lands there (blocks go on targets only), so `E`
//!   stays joined to a loading cell for the whole run, whatever anyone does.
//! - *Holes*: the other non-target open cells. Once the shape is finished they are walled
//!   off; a bot standing in one then would be enclosed. Bots never enter them.
//! - A spanning forest `T` of the targets, by a multi-source breadth-first search from `E`
//!   (every cell of `E` at distance 0, queued in cell order, neighbours in `Dir::ALL`
//!   order): each target's parent is a neighbour one step nearer to `E` (or `None` for a
//!   target next to `E`, a root). The drop rule of `safe` (fill a cell only when every
//!   child is known filled) keeps every empty target joined to `E` through empty targets.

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
    /// (the fallback, see [`Plan::fallback`]): never filled, so its ancestors never are
    /// either, and bots may stand in it safely.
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
    /// Distance from `E` in `T` (1 for a root), 0 off the targets.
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
        let mut park = FixedBitSet::with_capacity(n);
        for c in 0..arena.len() {
            if zone[c as usize] == Zone::Exterior
                && !arena.is_loading(c)
                && !arena.n4(c).any(|m| arena.is_target(m))
                && super::super::nav::locally_simple(arena, &finished, c)
            {
                park.insert(c as usize);
            }
        }
        Plan {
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
        !self.no_exterior
            && self.zone[c as usize] == Zone::Target
            && !known.contains(c as usize)
            && self.children(c).iter().all(|&k| known.contains(k as usize))
    }
}

/// The breadth-first forest from `E` over the targets (and, with `holes`, the hole cells):
/// parents and depths (depth 0 and no parent where not reached).
fn forest(arena: &Arena, zone: &[Zone], holes: bool) -> (Vec<u32>, Vec<u32>) {
    let n = arena.len() as usize;
    let mut parent = vec![NONE; n];
    let mut depth = vec![0u32; n];
    let mut seen = FixedBitSet::with_capacity(n);
    let mut queue = VecDeque::new();
    for c in 0..arena.len() {
        if zone[c as usize] == Zone::Exterior {
            seen.insert(c as usize);
            queue.push_back(c);
        }
    }
    let node = |c: CellId| match zone[c as usize] {
        Zone::Target => true,
        Zone::Hole | Zone::HoleNode => holes,
        _ => false,
    };
    while let Some(c) = queue.pop_front() {
        for m in arena.n4(c) {
            if seen.contains(m as usize) || !node(m) {
                continue;
            }
            seen.insert(m as usize);
            if zone[c as usize] != Zone::Exterior {
                parent[m as usize] = c;
            }
            depth[m as usize] = depth[c as usize] + 1;
            queue.push_back(m);
        }
    }
    (parent, depth)
}
