//! The reductions, and why each is sound. `docs/VERIFY.md` gives the full arguments; in
//! brief:
//!
//! **Bot symmetry** (`--symmetry on`). If a controller's decision never reads
//! `View::id` ([`crate::controller::Controller::identity_free`]), renaming the bots of a
//! state (permuting the `bots` vector with their memories, the occupancy and the ids in the
//! wait-for cycle alike) commutes with the tick: the successor of the renamed state under
//! the renamed order is the renamed successor. The set of orders explored per tick is
//! closed under renaming, so a state and its renamings have the same futures up to
//! renaming, and the invariants (and the outcome classes the key keeps) do not name bots.
//! One key for all renamings (bots sorted by their own encodings; the cycle by its bots'
//! cells) is therefore a sound canonical representative. The cycle is one set only while
//! at most one wait-for cycle can exist (fewer than four bots); with four or more bots the
//! engine's choice of the cycle with the smallest ids is not invariant under renaming, so
//! the reduction is refused there.
//!
//! **Grid symmetry** (`--symmetry on`, where the controller declares
//! [`crate::controller::Controller::grid_equivariant`]). A rotation or reflection `g` of the
//! grid that maps the arena's terrain onto itself ([`super::model::arena_symmetries`])
//! commutes with a tick when the controller is equivariant: the engine's sensing window,
//! moves, loads, drops, bumps, wait-for graph and the oracle's connectivity invariants are
//! all carried along by `g`, and orders and fault sets name bots, not cells. The key is the
//! least over the group of the images' keys (with bot symmetry, over the product group), a
//! canonical representative. "Stuck" compares exact cores, since a step to a symmetric
//! image of the state changes it; such a step is kept as a self-loop of the core graph (a
//! possible livelock: repeating it returns to the state without a drop).
//!
//! **Partial-order reduction** (`--por on`). Within a tick, bot `a` reads its sensing window
//! (and its N4 neighbours, which the window holds at radius ≥ 1) and writes at most its own
//! cell and one N4 neighbour (a move or a drop). Bots' cells do not change before their own
//! activation, so these regions are known at the start of the tick. If `a`'s writes miss
//! `b`'s reads and writes and vice versa, activating `a` then `b` gives the same state as
//! `b` then `a`: each sees the same view and its action meets the same cells. The oracle's
//! findings after either action depend on the world only through connectivity of open
//! cells, which a move between two adjacent open cells outside the other's writes does not
//! change. So orders that differ by swapping adjacent independent bots reach the same state;
//! the checker keeps one order per class, the lexicographically least (an order is kept
//! unless some bot could move back past a larger bot it commutes with, and with everything
//! in between). The end-of-tick judge sees only the final state.

use crate::engine::State;
use crate::world::BotId;
use fixedbitset::FixedBitSet;

/// The read and write regions of the active bots at the start of a tick.
#[derive(Default)]
pub struct Regions {
    reads: Vec<FixedBitSet>,
    writes: Vec<FixedBitSet>,
    index: Vec<Option<usize>>,
}

impl Regions {
    /// The bots of `active` whose actions this tick are independent of each other.
    pub fn new<M>(st: &State<M>, active: &[BotId]) -> Self {
        let mut r = Regions::default();
        r.refill(st, active);
        r
    }

    /// [`Regions::new`] into this one's allocations (a search refills one per worker for
    /// every state it expands).
    pub fn refill<M>(&mut self, st: &State<M>, active: &[BotId]) {
        let a = &st.world.arena;
        let n = a.len() as usize;
        self.index.clear();
        self.index.resize(st.bots.len(), None);
        let k = active.len();
        self.reads
            .resize_with(k.max(self.reads.len()), FixedBitSet::new);
        self.writes
            .resize_with(k.max(self.writes.len()), FixedBitSet::new);
        for (k, &id) in active.iter().enumerate() {
            self.index[id as usize] = Some(k);
            let at = st.bots[id as usize].at;
            let w = &mut self.writes[k];
            w.clear();
            w.grow(n);
            w.insert(at as usize);
            for c in a.n4(at) {
                w.insert(c as usize);
            }
            let r = &mut self.reads[k];
            r.clone_from(w);
            for c in a.window(at, st.radius) {
                r.insert(c as usize);
            }
        }
    }

    /// The independence relation over `active` (the list this was filled for) as a bit
    /// per pair `(i, j)`, `i < j`, of positions in it, in lexicographic order of pairs:
    /// what the reduced orders depend on besides the list. `None` for more than 11 bots
    /// (more pairs than bits).
    pub fn pair_mask(&self, active: &[BotId]) -> Option<u64> {
        if active.len() > 11 {
            return None;
        }
        let mut m = 0u64;
        let mut bit = 0;
        for (i, &a) in active.iter().enumerate() {
            for &b in &active[i + 1..] {
                if self.independent(a, b) {
                    m |= 1 << bit;
                }
                bit += 1;
            }
        }
        Some(m)
    }

    /// Whether activations of `a` and `b` commute in this tick.
    pub fn independent(&self, a: BotId, b: BotId) -> bool {
        let (Some(i), Some(j)) = (self.index[a as usize], self.index[b as usize]) else {
            return true;
        };
        self.writes[i].is_disjoint(&self.reads[j]) && self.writes[j].is_disjoint(&self.reads[i])
    }
}
