//! The grid (SPEC §1): static terrain that every bot knows from the start, and the dynamic
//! layer of blocks and bot positions that only the engine sees whole.
//!
//! Cells are addressed internally by a dense index `y * width + x` ([`CellId`]) because every
//! hot loop (sensing, path search, checks) walks neighbours by index arithmetic; [`Pos`] is the
//! `(x, y)` form used at the edges (scenarios, rendering, JSON).

use fixedbitset::FixedBitSet;
use serde::{Deserialize, Serialize};
use std::fmt;

/// Dense cell index, `y * width + x`.
pub type CellId = u32;
/// Bot identifier, `0..n`.
pub type BotId = u32;

/// A cell as `(x, y)`: x the column, y the row, `(0, 0)` the top-left corner.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct Pos {
    /// The column, counted from the left edge (0).
    pub x: u32,
    /// The row, counted from the top edge (0); `y` grows downwards.
    pub y: u32,
}

impl Pos {
    /// The cell in column `x`, row `y`. Nothing is checked: whether it lies on a grid is
    /// [`Arena::contains`]'s question.
    pub const fn new(x: u32, y: u32) -> Self {
        Pos { x, y }
    }
}

impl fmt::Display for Pos {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "({},{})", self.x, self.y)
    }
}

/// The four moves. The declaration order is the neighbour order used everywhere a search
/// must break ties, so it is part of the deterministic contract: up, right, down, left.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum Dir {
    /// Towards row 0 (`y − 1`).
    Up,
    /// Towards the last column (`x + 1`).
    Right,
    /// Towards the last row (`y + 1`).
    Down,
    /// Towards column 0 (`x − 1`).
    Left,
}

impl Dir {
    /// Every direction in the fixed neighbour order (docs/CHOICES.md, "Neighbour order"):
    /// iterate this, never a hash set, wherever the order can decide a tie.
    pub const ALL: [Dir; 4] = [Dir::Up, Dir::Right, Dir::Down, Dir::Left];

    /// The move that undoes this one.
    pub fn opposite(self) -> Dir {
        match self {
            Dir::Up => Dir::Down,
            Dir::Right => Dir::Left,
            Dir::Down => Dir::Up,
            Dir::Left => Dir::Right,
        }
    }
}

/// What a cell is for the whole run. Blocks and bots are dynamic and live in [`World`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Terrain {
    /// Open ground: passable, never holds a block. A bot may stand on it for good without
    /// making the shape incomplete.
    Free,
    /// A cell of the shape to build: passable until it holds its block (placed once, never
    /// removed), impassable after.
    Target,
    /// An unlimited source of blocks; never passable. The open N4 neighbours of a factory are
    /// its loading cells.
    Factory,
    /// Never passable and never holds a block.
    Obstacle,
}

/// The static part of the world: grid size, terrain, and the derived loading cells.
/// Every bot is given this at the start (SPEC §2); it never changes during a run.
#[derive(Clone, Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Arena {
    width: u32,
    height: u32,
    terrain: Vec<Terrain>,
    /// Cells next to a factory that are not themselves obstacles or factories. A loading cell
    /// can hold a block when it is a target cell; then it stops being one (SPEC §1).
    #[serde(deserialize_with = "checked_bits::deserialize")]
    loading: FixedBitSet,
    target_cells: Vec<CellId>,
    factories: Vec<CellId>,
}

impl Arena {
    /// Builds an arena from a terrain vector in row-major order.
    ///
    /// # Panics
    /// When `terrain.len() != width * height`; scenario loading checks this first.
    pub fn new(width: u32, height: u32, terrain: Vec<Terrain>) -> Self {
        assert_eq!(terrain.len(), (width as usize) * (height as usize));
        let mut a = Arena {
            width,
            height,
            terrain,
            loading: FixedBitSet::with_capacity((width * height) as usize),
            target_cells: Vec::new(),
            factories: Vec::new(),
        };
        for c in 0..a.len() {
            match a.terrain[c as usize] {
                Terrain::Target => a.target_cells.push(c),
                Terrain::Factory => a.factories.push(c),
                _ => {}
            }
        }
        let loading: Vec<CellId> = a
            .factories
            .iter()
            .flat_map(|&f| a.n4(f))
            .filter(|&n| matches!(a.terrain[n as usize], Terrain::Free | Terrain::Target))
            .collect();
        for n in loading {
            a.loading.insert(n as usize);
        }
        a
    }

    /// Whether a decoded arena is one [`Arena::new`] would build: a grid of at least one
    /// cell and at most `scenario::MAX_CELLS`, one terrain per cell, and the derived lists
    /// and loading cells consistent with the terrain. Anything deserialized must pass this
    /// before use: every index below trusts it.
    pub fn validate(&self) -> Result<(), String> {
        let cells = u64::from(self.width) * u64::from(self.height);
        if self.width == 0 || self.height == 0 || cells > crate::scenario::MAX_CELLS {
            return Err(format!(
                "grid {}x{} is empty or larger than {} cells",
                self.width,
                self.height,
                crate::scenario::MAX_CELLS
            ));
        }
        if self.terrain.len() as u64 != cells {
            return Err(format!(
                "{} terrain cells for a {}x{} grid",
                self.terrain.len(),
                self.width,
                self.height
            ));
        }
        if self.loading.len() as u64 != cells {
            return Err(format!(
                "loading-cell set of length {} for {cells} cells",
                self.loading.len()
            ));
        }
        if *self != Arena::new(self.width, self.height, self.terrain.clone()) {
            return Err(
                "the arena's targets, factories or loading cells contradict its terrain".into(),
            );
        }
        Ok(())
    }

    /// Columns; at least 1 in any arena that passed [`Arena::validate`].
    pub fn width(&self) -> u32 {
        self.width
    }
    /// Rows; at least 1 in any arena that passed [`Arena::validate`].
    pub fn height(&self) -> u32 {
        self.height
    }
    /// Number of cells.
    pub fn len(&self) -> u32 {
        self.width * self.height
    }
    /// Whether the grid has no cell. Never true of an arena that passed
    /// [`Arena::validate`] or came from a scenario; it exists beside [`Arena::len`] for
    /// completeness.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// The static kind of cell `c` (blocks are not terrain: see [`World::has_block`]).
    ///
    /// # Panics
    /// When `c` is not a cell of the grid (`c >= len()`).
    pub fn terrain(&self, c: CellId) -> Terrain {
        self.terrain[c as usize]
    }
    /// Whether `c` belongs to the shape, whether or not it holds its block yet.
    ///
    /// # Panics
    /// When `c` is not a cell of the grid.
    pub fn is_target(&self, c: CellId) -> bool {
        self.terrain[c as usize] == Terrain::Target
    }
    /// Passable as far as terrain goes (blocks are checked separately).
    pub fn is_open(&self, c: CellId) -> bool {
        matches!(self.terrain[c as usize], Terrain::Free | Terrain::Target)
    }
    /// Next to a factory; whether it is passable now depends on blocks.
    pub fn is_loading(&self, c: CellId) -> bool {
        self.loading.contains(c as usize)
    }
    /// Target cells in increasing index order (row-major).
    pub fn targets(&self) -> &[CellId] {
        &self.target_cells
    }
    /// Factory cells in increasing index order (row-major). Loading takes from the first
    /// factory in neighbour order, not from this list's order.
    pub fn factories(&self) -> &[CellId] {
        &self.factories
    }
    /// The dense index of `p`, `y · width + x`. Not checked: a position off the grid gives
    /// the index of another cell, or one past the last, so check with [`Arena::contains`]
    /// first when `p` comes from outside.
    pub fn id(&self, p: Pos) -> CellId {
        p.y * self.width + p.x
    }
    /// The `(x, y)` form of index `c`, for output and input at the edges (scenarios,
    /// pictures, JSON). Not checked against the height.
    pub fn pos(&self, c: CellId) -> Pos {
        Pos::new(c % self.width, c / self.width)
    }
    /// Whether `(x, y)` lies on the grid. Signed, so that a caller can test `x − 1` or
    /// `y + dy` of a border cell without wrapping.
    pub fn contains(&self, x: i64, y: i64) -> bool {
        x >= 0 && y >= 0 && x < self.width as i64 && y < self.height as i64
    }

    /// The neighbour in a direction, if it is on the grid.
    #[inline]
    pub fn step(&self, c: CellId, d: Dir) -> Option<CellId> {
        let (x, y) = (c % self.width, c / self.width);
        match d {
            Dir::Up if y > 0 => Some(c - self.width),
            Dir::Right if x + 1 < self.width => Some(c + 1),
            Dir::Down if y + 1 < self.height => Some(c + self.width),
            Dir::Left if x > 0 => Some(c - 1),
            _ => None,
        }
    }

    /// N4 neighbours on the grid, in [`Dir::ALL`] order.
    #[inline]
    pub fn n4(&self, c: CellId) -> N4 {
        let (x, y) = (c % self.width, c / self.width);
        let mut cells = [0; 4];
        let mut n = 0;
        if y > 0 {
            cells[n] = c - self.width;
            n += 1;
        }
        if x + 1 < self.width {
            cells[n] = c + 1;
            n += 1;
        }
        if y + 1 < self.height {
            cells[n] = c + self.width;
            n += 1;
        }
        if x > 0 {
            cells[n] = c - 1;
            n += 1;
        }
        N4 {
            cells,
            len: n as u8,
            next: 0,
        }
    }

    /// The direction from `a` to an N4-adjacent `b` (`None` when they are not adjacent).
    /// Computed from the index difference: planners call this for every cell they visit.
    #[inline]
    pub fn dir_to(&self, a: CellId, b: CellId) -> Option<Dir> {
        let w = self.width;
        if b.checked_add(w) == Some(a) {
            Some(Dir::Up)
        } else if a.checked_add(w) == Some(b) {
            Some(Dir::Down)
        } else if a.checked_add(1) == Some(b) && b % w != 0 {
            Some(Dir::Right)
        } else if b.checked_add(1) == Some(a) && a % w != 0 {
            Some(Dir::Left)
        } else {
            None
        }
    }

    /// Whether `a` and `b` are N4 neighbours (the relation a move and a drop need). A cell
    /// is not adjacent to itself, and the last cell of a row is not adjacent to the first cell
    /// of the next.
    #[inline]
    pub fn adjacent(&self, a: CellId, b: CellId) -> bool {
        self.dir_to(a, b).is_some()
    }

    /// Manhattan distance, used only as a deterministic tie-break key.
    pub fn manhattan(&self, a: CellId, b: CellId) -> u32 {
        let (pa, pb) = (self.pos(a), self.pos(b));
        pa.x.abs_diff(pb.x) + pa.y.abs_diff(pb.y)
    }

    /// Chebyshev distance: `b` lies in the sensing window of radius `r` round `a` exactly
    /// when this is at most `r`.
    pub fn chebyshev(&self, a: CellId, b: CellId) -> u32 {
        let (pa, pb) = (self.pos(a), self.pos(b));
        pa.x.abs_diff(pb.x).max(pa.y.abs_diff(pb.y))
    }

    /// The sensing window's rectangle round `c`, clipped to the grid: `(x0, y0, x1, y1)`,
    /// inclusive.
    pub fn window_box(&self, c: CellId, r: u32) -> (u32, u32, u32, u32) {
        let p = self.pos(c);
        (
            p.x.saturating_sub(r),
            p.y.saturating_sub(r),
            p.x.saturating_add(r).min(self.width - 1),
            p.y.saturating_add(r).min(self.height - 1),
        )
    }

    /// Cells within Chebyshev distance `r` of `c`, in row-major order (the sensing window).
    pub fn window(&self, c: CellId, r: u32) -> impl Iterator<Item = CellId> + '_ {
        let (x0, y0, x1, y1) = self.window_box(c, r);
        (y0..=y1).flat_map(move |y| (x0..=x1).map(move |x| y * self.width + x))
    }
}

/// A bit set decoded through a checked path: fixedbitset's own `Deserialize` panics on a
/// byte string whose length is not a whole number of words and allocates whatever length it
/// is told, so a hostile trace could crash or exhaust memory. This reads the same encoding
/// (`length` as u64, then the words' bytes, little-endian) and refuses any length that does
/// not match the bytes given.
pub(crate) mod checked_bits {
    use fixedbitset::FixedBitSet;
    use serde::de::{self, Deserializer, SeqAccess, Visitor};
    use std::fmt;

    struct Bytes(Vec<u8>);

    impl<'de> serde::Deserialize<'de> for Bytes {
        fn deserialize<D: Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
            struct V;
            impl<'de> Visitor<'de> for V {
                type Value = Bytes;
                fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                    f.write_str("bytes")
                }
                fn visit_bytes<E: de::Error>(self, v: &[u8]) -> Result<Bytes, E> {
                    Ok(Bytes(v.to_vec()))
                }
                fn visit_byte_buf<E: de::Error>(self, v: Vec<u8>) -> Result<Bytes, E> {
                    Ok(Bytes(v))
                }
                fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<Bytes, A::Error> {
                    let mut v = Vec::new();
                    while let Some(b) = seq.next_element::<u8>()? {
                        v.push(b);
                    }
                    Ok(Bytes(v))
                }
            }
            d.deserialize_bytes(V)
        }
    }

    /// Bits from their length and bytes; `None` when they do not agree.
    pub fn from_parts(length: u64, bytes: &[u8]) -> Option<FixedBitSet> {
        const W: usize = std::mem::size_of::<usize>();
        let words = usize::try_from(length).ok()?.div_ceil(usize::BITS as usize);
        if bytes.len() != words.checked_mul(W)? {
            return None;
        }
        let blocks: Vec<usize> = bytes
            .chunks_exact(W)
            .map(|c| usize::from_le_bytes(c.try_into().expect("a whole word")))
            .collect();
        let bits = FixedBitSet::with_capacity_and_blocks(length as usize, blocks);
        // Bits past the length must be clear, as in every set this crate writes.
        let tail = (length as usize) % (usize::BITS as usize);
        if tail != 0 && bits.as_slice().last().is_some_and(|&w| w >> tail != 0) {
            return None;
        }
        Some(bits)
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<FixedBitSet, D::Error> {
        struct V;
        impl<'de> Visitor<'de> for V {
            type Value = FixedBitSet;
            fn expecting(&self, f: &mut fmt::Formatter) -> fmt::Result {
                f.write_str("a bit set (length and words)")
            }
            fn visit_seq<A: SeqAccess<'de>>(self, mut seq: A) -> Result<FixedBitSet, A::Error> {
                let length: u64 = seq
                    .next_element()?
                    .ok_or_else(|| de::Error::invalid_length(0, &self))?;
                let data: Bytes = seq
                    .next_element()?
                    .ok_or_else(|| de::Error::invalid_length(1, &self))?;
                from_parts(length, &data.0).ok_or_else(|| {
                    de::Error::custom(format!(
                        "a bit set of {length} bits with {} bytes of words",
                        data.0.len()
                    ))
                })
            }
        }
        d.deserialize_struct("FixedBitset", &["length", "data"], V)
    }
}

/// The N4 neighbours of a cell: a small array, so the hot searches pay no iterator-adapter
/// overhead per neighbour.
#[derive(Clone, Copy, Debug)]
pub struct N4 {
    cells: [CellId; 4],
    len: u8,
    next: u8,
}

impl Iterator for N4 {
    type Item = CellId;
    #[inline]
    fn next(&mut self) -> Option<CellId> {
        if self.next < self.len {
            self.next += 1;
            Some(self.cells[self.next as usize - 1])
        } else {
            None
        }
    }
}

/// Marks "no bot here" in the occupancy array.
pub const NO_BOT: BotId = BotId::MAX;

/// The dynamic world: which target cells hold blocks and which cell each bot occupies.
/// Only the engine writes it; bots read only the window their sensing gives them.
#[derive(Debug, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct World {
    /// The static part, the same that every bot is given. Public because it never changes
    /// during a run; the dynamic layer is private, changed by the engine (and by
    /// [`World::put_block`] in worlds built by hand).
    /// Shared, not copied: a cloned world (every state `verify` explores) costs only its
    /// dynamic layer.
    pub arena: std::sync::Arc<Arena>,
    blocks: FixedBitSet,
    occupant: Vec<BotId>,
    placed: u32,
}

/// By hand for `clone_from`, which reuses the destination's bit set and occupancy array:
/// `verify` makes most successors in the allocations of spent states.
impl Clone for World {
    fn clone(&self) -> Self {
        let World {
            arena,
            blocks,
            occupant,
            placed,
        } = self;
        World {
            arena: arena.clone(),
            blocks: blocks.clone(),
            occupant: occupant.clone(),
            placed: *placed,
        }
    }

    fn clone_from(&mut self, src: &Self) {
        let World {
            arena,
            blocks,
            occupant,
            placed,
        } = src;
        self.arena.clone_from(arena);
        self.blocks.clone_from(blocks);
        self.occupant.clone_from(occupant);
        self.placed = *placed;
    }
}

impl World {
    /// The world at the start of a run: no blocks and no bots placed. The engine marks the
    /// bots' cells when it builds a [`State`](crate::engine::State).
    pub fn new(arena: impl Into<std::sync::Arc<Arena>>) -> Self {
        let arena = arena.into();
        let n = arena.len() as usize;
        World {
            arena,
            blocks: FixedBitSet::with_capacity(n),
            occupant: vec![NO_BOT; n],
            placed: 0,
        }
    }
    /// Whether target cell `c` holds its block now. Blocks are never removed, so once true
    /// it stays true for the rest of the run.
    #[inline]
    pub fn has_block(&self, c: CellId) -> bool {
        self.blocks.contains(c as usize)
    }
    /// Every block, as a bit per cell.
    pub fn blocks(&self) -> &FixedBitSet {
        &self.blocks
    }
    /// Not an obstacle, not a factory, no block (SPEC §1). Bots do not matter here.
    #[inline]
    pub fn passable(&self, c: CellId) -> bool {
        self.arena.is_open(c) && !self.has_block(c)
    }
    /// The bot standing on `c`, if any. Removed bots stand nowhere; crashed and finished
    /// bots keep their cell and are returned here.
    #[inline]
    pub fn occupant(&self, c: CellId) -> Option<BotId> {
        let b = self.occupant[c as usize];
        (b != NO_BOT).then_some(b)
    }
    /// The bot on each cell, [`NO_BOT`] where none stands: the engine's sensing reads a
    /// window's rows at once.
    pub fn occupants(&self) -> &[BotId] {
        &self.occupant
    }
    /// Blocks on the grid so far (successful drops plus any put by hand with
    /// [`World::put_block`]); never decreases.
    pub fn placed(&self) -> u32 {
        self.placed
    }
    /// Target cells still without a block.
    pub fn remaining(&self) -> u32 {
        self.arena.targets().len() as u32 - self.placed
    }
    /// Places a block on an empty target cell. During a run only the engine calls this;
    /// it is public so that tests and benchmarks can build worlds by hand.
    pub fn put_block(&mut self, c: CellId) {
        debug_assert!(self.arena.is_target(c) && !self.has_block(c));
        self.blocks.insert(c as usize);
        self.placed += 1;
    }
    pub(crate) fn set_occupant(&mut self, c: CellId, b: BotId) {
        self.occupant[c as usize] = b;
    }
    pub(crate) fn clear_occupant(&mut self, c: CellId) {
        self.occupant[c as usize] = NO_BOT;
    }
    /// A loading cell that is passable now.
    pub fn is_loading_now(&self, c: CellId) -> bool {
        self.arena.is_loading(c) && !self.has_block(c)
    }
}

/// Bits in a word of a [`FixedBitSet`].
pub(crate) const BITS: usize = usize::BITS as usize;

/// Calls `each(word, mask)` for each word of the bits `lo..hi` of a [`FixedBitSet`], `mask`
/// selecting the range: for scanning a row of the grid a word at a time (sensing, and a
/// bot's candidate frontier catching up with what it sensed).
#[inline(always)]
pub(crate) fn for_words(lo: usize, hi: usize, mut each: impl FnMut(usize, usize)) {
    let mut i = lo;
    while i < hi {
        let (word, bit) = (i / BITS, i % BITS);
        let end = hi.min((word + 1) * BITS);
        let span = end - i;
        let mask = if span == BITS {
            usize::MAX
        } else {
            ((1usize << span) - 1) << bit
        };
        each(word, mask);
        i = end;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn neighbours_follow_dir_order_and_stay_on_grid() {
        let a = Arena::new(3, 2, vec![Terrain::Free; 6]);
        assert_eq!(a.n4(0).collect::<Vec<_>>(), vec![1, 3]);
        assert_eq!(a.n4(4).collect::<Vec<_>>(), vec![1, 5, 3]);
        assert_eq!(a.window(0, 1).collect::<Vec<_>>(), vec![0, 1, 3, 4]);
    }

    /// `dir_to` is computed from index arithmetic; it must agree with `step` on every pair,
    /// including the wrap from one row's end to the next row's start.
    #[test]
    fn dir_to_agrees_with_step_on_every_pair() {
        for (w, h) in [(1, 1), (1, 4), (4, 1), (3, 2), (5, 4)] {
            let a = Arena::new(w, h, vec![Terrain::Free; (w * h) as usize]);
            for c in 0..a.len() {
                for b in 0..a.len() {
                    let by_step = Dir::ALL.into_iter().find(|&d| a.step(c, d) == Some(b));
                    assert_eq!(a.dir_to(c, b), by_step, "{c} -> {b} on {w}x{h}");
                }
            }
        }
    }

    #[test]
    fn loading_cells_are_open_neighbours_of_factories() {
        let mut t = vec![Terrain::Free; 9];
        t[0] = Terrain::Factory;
        t[1] = Terrain::Obstacle;
        let a = Arena::new(3, 3, t);
        assert!(!a.is_loading(1));
        assert!(a.is_loading(3));
        assert!(!a.is_loading(4));
    }
}
