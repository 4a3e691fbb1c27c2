//! The world's passable cells as an implicit petgraph graph, without copying the grid.
//!
//! Nodes are all cell indices `0..w·h` (a compact index space, so visit maps are plain bit
//! sets and every petgraph algorithm that wants `NodeCompactIndexable` works), and edges
//! join N4 neighbours that are both passable (SPEC §1: not an obstacle, not a factory, no
//! block; bots never count). Impassable cells are isolated nodes: they are never an
//! articulation point and never on a path, but `connected_components` counts each of them.

use crate::world::{CellId, N4, World};
use fixedbitset::FixedBitSet;
use petgraph::Undirected;
use petgraph::visit::{
    Data, GraphBase, GraphProp, IntoEdgeReferences, IntoEdges, IntoNeighbors, IntoNodeIdentifiers,
    IntoNodeReferences, NodeCompactIndexable, NodeCount, NodeIndexable, Visitable,
};

/// A read-only view of a world's free space.
#[derive(Clone, Copy)]
pub struct Grid<'a> {
    /// The world whose free space is walked.
    pub world: &'a World,
}

impl<'a> Grid<'a> {
    /// The free space of `world`, borrowed.
    pub fn new(world: &'a World) -> Self {
        Grid { world }
    }
    #[inline]
    fn open(&self, c: CellId) -> bool {
        self.world.passable(c)
    }
}

impl GraphBase for Grid<'_> {
    type NodeId = CellId;
    type EdgeId = (CellId, CellId);
}

impl Data for Grid<'_> {
    type NodeWeight = ();
    type EdgeWeight = ();
}

impl GraphProp for Grid<'_> {
    type EdgeType = Undirected;
}

impl NodeIndexable for Grid<'_> {
    fn node_bound(&self) -> usize {
        self.world.arena.len() as usize
    }
    fn to_index(&self, a: CellId) -> usize {
        a as usize
    }
    fn from_index(&self, i: usize) -> CellId {
        i as CellId
    }
}

impl NodeCount for Grid<'_> {
    fn node_count(&self) -> usize {
        self.world.arena.len() as usize
    }
}

impl Visitable for Grid<'_> {
    type Map = FixedBitSet;
    fn visit_map(&self) -> FixedBitSet {
        FixedBitSet::with_capacity(self.node_bound())
    }
    fn reset_map(&self, map: &mut FixedBitSet) {
        map.clear();
        map.grow(self.node_bound());
    }
}

/// Passable neighbours of a passable cell (none for an impassable one).
pub struct Neighbors<'a> {
    grid: Grid<'a>,
    inner: N4,
    from_open: bool,
}

impl Iterator for Neighbors<'_> {
    type Item = CellId;
    #[inline]
    fn next(&mut self) -> Option<CellId> {
        if !self.from_open {
            return None;
        }
        self.inner.by_ref().find(|&n| self.grid.open(n))
    }
}

impl<'a> IntoNeighbors for &Grid<'a> {
    type Neighbors = Neighbors<'a>;
    fn neighbors(self, a: CellId) -> Neighbors<'a> {
        Neighbors {
            grid: *self,
            inner: self.world.arena.n4(a),
            from_open: self.open(a),
        }
    }
}

impl IntoNodeIdentifiers for &Grid<'_> {
    type NodeIdentifiers = std::ops::Range<CellId>;
    fn node_identifiers(self) -> Self::NodeIdentifiers {
        0..self.world.arena.len()
    }
}

impl IntoNodeReferences for &Grid<'_> {
    type NodeRef = (CellId, ());
    type NodeReferences = std::iter::Map<std::ops::Range<CellId>, fn(CellId) -> (CellId, ())>;
    fn node_references(self) -> Self::NodeReferences {
        self.node_identifiers().map(|c| (c, ()))
    }
}

impl NodeCompactIndexable for Grid<'_> {}

static UNIT: () = ();

/// Every edge once, as (cell, right or lower neighbour), in index order.
pub struct EdgeRefs<'a> {
    grid: Grid<'a>,
    cell: CellId,
    /// 0: the right neighbour of `cell` is next, 1: the lower one.
    side: u8,
}

impl<'a> Iterator for EdgeRefs<'a> {
    type Item = (CellId, CellId, &'static ());
    fn next(&mut self) -> Option<Self::Item> {
        let a = &self.grid.world.arena;
        while self.cell < a.len() {
            let c = self.cell;
            let side = self.side;
            if side == 0 {
                self.side = 1;
            } else {
                self.side = 0;
                self.cell += 1;
            }
            if !self.grid.open(c) {
                continue;
            }
            let d = if side == 0 {
                crate::world::Dir::Right
            } else {
                crate::world::Dir::Down
            };
            if let Some(n) = a.step(c, d).filter(|&n| self.grid.open(n)) {
                return Some((c, n, &UNIT));
            }
        }
        None
    }
}

impl<'a> IntoEdgeReferences for &Grid<'a> {
    type EdgeRef = (CellId, CellId, &'static ());
    type EdgeReferences = EdgeRefs<'a>;
    fn edge_references(self) -> EdgeRefs<'a> {
        EdgeRefs {
            grid: *self,
            cell: 0,
            side: 0,
        }
    }
}

impl<'a> IntoEdges for &Grid<'a> {
    type Edges = std::iter::Map<
        std::iter::Zip<std::iter::Repeat<CellId>, Neighbors<'a>>,
        fn((CellId, CellId)) -> (CellId, CellId, &'static ()),
    >;
    fn edges(self, a: CellId) -> Self::Edges {
        std::iter::repeat(a)
            .zip(self.neighbors(a))
            .map(|(a, n)| (a, n, &UNIT))
    }
}
