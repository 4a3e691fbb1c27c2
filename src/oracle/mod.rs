//! The oracle: global truth about a run (SPEC §7), independent of every controller.
//!
//! It reads a run only through [`Judged`] (the world, each bot's [`Body`], the block
//! counters) — never a bot's map, plan or memory — and imports neither the engine nor a
//! controller; the controller module never imports it. The engine calls it after every
//! action and every successful drop; its first finding ends the run.
//!
//! The per-drop check has a fast path that costs O(1): filling a cell whose 3×3
//! neighbourhood keeps its free cells in one piece (Yokoi's 4-connectivity number ≤ 1)
//! cannot disconnect anything, so if the world was sound before the drop it is sound after.
//! Otherwise, or before the oracle has seen a sound world (or been told of one,
//! [`Oracle::set_sound`]), it runs the full check: a
//! petgraph breadth-first search over the implicit grid graph of [`grid::Grid`].

pub mod grid;

use crate::body::{Body, EventKind, Judged, Status};
use crate::world::{BotId, CellId, World};
use grid::Grid;
use petgraph::visit::{Bfs, Visitable};
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// How drops are judged.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum CheckMode {
    /// The O(1) local test where it proves the drop safe, else the full search.
    #[default]
    Fast,
    /// The full search after every drop.
    Full,
}

impl std::str::FromStr for CheckMode {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "fast" => Ok(CheckMode::Fast),
            "full" => Ok(CheckMode::Full),
            o => Err(format!("unknown check mode {o:?}: expected fast or full")),
        }
    }
}

/// Counts of what the oracle did, for tests and benchmarks (not part of the run state).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OracleStats {
    /// Drops judged.
    pub drops: u64,
    /// Drops the local test proved safe.
    pub fast_accepts: u64,
    /// Full reachability searches run.
    pub full_checks: u64,
    /// Actions judged.
    pub actions: u64,
}

/// A broken invariant.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Finding {
    /// The SPEC §7 name: `no-enclosure`, `no-unreachable-hole`, `no-shared-cells`,
    /// `bots-on-passable`, `blocks-on-target`, `conservation`.
    pub invariant: &'static str,
    /// The bots it names.
    pub bots: Vec<BotId>,
    /// The cells it names.
    pub cells: Vec<CellId>,
    /// One line: what is wrong.
    pub detail: String,
}

/// The judge of one run.
#[derive(Clone, Debug, Default)]
pub struct Oracle {
    /// How drops are judged.
    pub mode: CheckMode,
    /// What it did (instrumentation, not run state).
    pub stats: OracleStats,
    /// A full check has passed (or the caller vouched for the world, [`Oracle::set_sound`]),
    /// so the fast path may reason from a sound world.
    verified: bool,
    wait_for: WaitFor,
}

/// Bit `k` of a ring mask is ring cell `k` around the centre, counter-clockwise from east
/// (Yokoi's x1..x8): E, NE, N, NW, W, SW, S, SE.
const RING: [(i64, i64); 8] = [
    (1, 0),
    (1, -1),
    (0, -1),
    (-1, -1),
    (-1, 0),
    (-1, 1),
    (0, 1),
    (1, 1),
];

/// Yokoi's connectivity number for 4-connected free space, for every ring mask:
/// `Σ_{k∈{1,3,5,7}} x_k − x_k·x_{k+1}·x_{k+2}` (indices mod 8). It counts the groups of free
/// side neighbours that the ring links, except that a fully free ring (one group) and a ring
/// with no free side (no group) both give 0. Filling the centre is locally harmless exactly
/// when the number is at most 1.
pub const C4: [u8; 256] = yokoi_table();

const fn yokoi_table() -> [u8; 256] {
    let mut t = [0u8; 256];
    let mut m = 0;
    while m < 256 {
        let mut n = 0;
        let mut k = 0;
        while k < 8 {
            n += bit(m, k) - bit(m, k) * bit(m, k + 1) * bit(m, k + 2);
            k += 2;
        }
        t[m] = n;
        m += 1;
    }
    t
}

const fn bit(mask: usize, k: usize) -> u8 {
    ((mask >> (k % 8)) & 1) as u8
}

/// The ring mask of passable cells around `c` (off-grid counts as blocked).
pub fn ring_mask(world: &World, c: CellId) -> u8 {
    let a = &world.arena;
    let p = a.pos(c);
    let mut mask = 0u8;
    for (k, (dx, dy)) in RING.iter().enumerate() {
        let (x, y) = (i64::from(p.x) + dx, i64::from(p.y) + dy);
        if a.contains(x, y) && world.passable(a.id(crate::world::Pos::new(x as u32, y as u32))) {
            mask |= 1 << k;
        }
    }
    mask
}

/// Whether filling `d` (already filled or not) provably disconnects nothing: it is not a
/// loading cell and its ring's connectivity number is at most 1.
pub fn locally_safe(world: &World, d: CellId) -> bool {
    !world.arena.is_loading(d) && C4[ring_mask(world, d) as usize] <= 1
}

/// Cells reachable through passable cells from any passable loading cell: a petgraph BFS
/// over the implicit grid, seeded with every loading cell.
pub fn reachable(world: &World) -> fixedbitset::FixedBitSet {
    let g = Grid::new(world);
    let mut bfs = Bfs {
        stack: VecDeque::new(),
        discovered: g.visit_map(),
    };
    for &f in world.arena.factories() {
        for n in world.arena.n4(f) {
            if world.passable(n) && !bfs.discovered.put(n as usize) {
                bfs.stack.push_back(n);
            }
        }
    }
    while bfs.next(&g).is_some() {}
    bfs.discovered
}

/// The full SPEC §7 drop invariants on a world: every bot not removed, and every empty
/// target cell, connects to a loading cell. `blame` names the drop being judged, if any.
pub fn full_check<J: Judged>(st: &J, blame: Option<(BotId, CellId)>) -> Option<Finding> {
    let world = st.world();
    let reach = reachable(world);
    let (who, lead) = match blame {
        Some((b, d)) => (vec![b], vec![d]),
        None => (vec![], vec![]),
    };
    let at = |d: &[CellId]| {
        d.first()
            .map(|&d| format!(" at {}", world.arena.pos(d)))
            .unwrap_or_default()
    };
    let walled: Vec<BotId> = st
        .bots()
        .iter()
        .enumerate()
        .filter(|(_, b)| b.status() != Status::Removed && !reach.contains(b.at() as usize))
        .map(|(i, _)| i as BotId)
        .collect();
    if !walled.is_empty() {
        let mut bots = who.clone();
        bots.extend(walled.iter().filter(|b| !who.contains(b)));
        let mut cells = lead.clone();
        cells.extend(walled.iter().map(|&b| st.bots()[b as usize].at()));
        let detail = format!(
            "the drop{} walls in bot(s) {:?}: no path to any loading cell",
            at(&lead),
            walled
        );
        return Some(Finding {
            invariant: "no-enclosure",
            bots,
            cells,
            detail,
        });
    }
    let cut: Vec<CellId> = world
        .arena
        .targets()
        .iter()
        .copied()
        .filter(|&c| !world.has_block(c) && !reach.contains(c as usize))
        .collect();
    if !cut.is_empty() {
        let detail = format!(
            "the drop{} cuts off {} empty target cell(s) from every loading cell",
            at(&lead),
            cut.len()
        );
        let mut cells = lead;
        cells.extend(cut);
        return Some(Finding {
            invariant: "no-unreachable-hole",
            bots: who,
            cells,
            detail,
        });
    }
    None
}

impl Oracle {
    /// A judge with no findings yet.
    pub fn new(mode: CheckMode) -> Self {
        Oracle {
            mode,
            stats: OracleStats::default(),
            verified: false,
            wait_for: WaitFor::default(),
        }
    }

    /// The judge of a new run in `mode`, as [`Oracle::new`] makes it, keeping the buffers of
    /// the wait-for graph (they hold nothing between ticks): `verify` judges every
    /// successor with one oracle instead of building one per successor.
    pub fn reset(&mut self, mode: CheckMode) {
        self.mode = mode;
        self.stats = OracleStats::default();
        self.verified = false;
    }

    /// Whether the fast path may judge the next drop: a full check has passed, or the
    /// caller said the world is sound ([`Oracle::set_sound`]). All a judge carries from one
    /// activation of a run to the next.
    pub fn sound(&self) -> bool {
        self.verified
    }

    /// Tells the judge whether the world is sound, so that with `true` the fast path judges
    /// drops at once, as after a passed full check. `true` only for a world that is: one a
    /// full check passed on, or reached from such a world by drops that were all judged.
    /// Between drops soundness lasts: only a drop changes which cells are passable, a move
    /// keeps its bot in its piece of free space, and no fault makes a cell impassable or
    /// moves a bot. `verify` judges each successor with a reset judge, told that the world
    /// is sound when the search's root was (without that, every successor's first drop paid
    /// for a full search even where the local test already proves that it would pass), and
    /// continues a prefix of a tick's activations with what [`Oracle::sound`] said after it.
    pub fn set_sound(&mut self, sound: bool) {
        self.verified = sound;
    }

    /// Judges a successful drop into `d` by `bot`.
    pub fn after_drop<J: Judged>(&mut self, st: &J, bot: BotId, d: CellId) -> Option<Finding> {
        self.stats.drops += 1;
        if self.mode == CheckMode::Fast && self.verified && locally_safe(st.world(), d) {
            self.stats.fast_accepts += 1;
            return None;
        }
        self.stats.full_checks += 1;
        let f = full_check(st, Some((bot, d)));
        self.verified = f.is_none();
        f
    }

    /// The physical invariants after an action by `bot` (or a fault on it): no shared
    /// cells, bots only on passable cells, blocks only on target cells, conservation of
    /// blocks. O(bots), independent of the grid size.
    pub fn after_action<J: Judged>(
        &mut self,
        st: &J,
        bot: BotId,
        kind: &EventKind,
    ) -> Option<Finding> {
        self.stats.actions += 1;
        let w = st.world();
        let b = &st.bots()[bot as usize];
        let (at, present) = (b.at(), !matches!(b.status(), Status::Removed));
        // One pass over the bots for both scans (the cells shared with this bot, the
        // blocks carried), without branches: at 16 bots the scans are most of the
        // oracle's cost. (`matches!` tests the variant alone; the derived `==` on a
        // status also compares a pause's end.)
        let (mut others_here, mut carried) = (0u32, 0u64);
        for o in st.bots() {
            let here = !matches!(o.status(), Status::Removed);
            carried += u64::from(here & o.carrying());
            others_here += u32::from(here & (o.at() == at));
        }
        // The bot itself is counted when present.
        let shared = present && others_here > 1;
        if present {
            if !w.passable(at) {
                let detail = format!(
                    "bot {bot} stands on {}, which is not passable",
                    w.arena.pos(at)
                );
                return Some(Finding {
                    invariant: "bots-on-passable",
                    bots: vec![bot],
                    cells: vec![at],
                    detail,
                });
            }
            if shared {
                let others = st
                    .bots()
                    .iter()
                    .enumerate()
                    .filter(|(i, o)| {
                        *i as BotId != bot && o.status() != Status::Removed && o.at() == at
                    })
                    .map(|(i, _)| i as BotId);
                let bots: Vec<BotId> = std::iter::once(bot).chain(others).collect();
                let detail = format!("bots {bots:?} share {}", w.arena.pos(at));
                return Some(Finding {
                    invariant: "no-shared-cells",
                    bots,
                    cells: vec![at],
                    detail,
                });
            }
        }
        if let EventKind::Drop { at } = *kind {
            if !w.arena.is_target(at) || !w.has_block(at) {
                let detail = format!(
                    "a block lies on {}, which is not a target cell",
                    w.arena.pos(at)
                );
                return Some(Finding {
                    invariant: "blocks-on-target",
                    bots: vec![bot],
                    cells: vec![at],
                    detail,
                });
            }
        }
        let placed = u64::from(w.placed());
        let (loaded, lost) = (st.loaded(), st.lost());
        if loaded != placed + carried + lost {
            let detail =
                format!("loaded {loaded} != dropped {placed} + carried {carried} + lost {lost}");
            return Some(Finding {
                invariant: "conservation",
                bots: vec![bot],
                cells: vec![],
                detail,
            });
        }
        None
    }
}

/// The wait-for graph's buffers, kept by the [`Oracle`] from tick to tick so that looking
/// for a cycle allocates nothing once they have grown. They hold nothing between calls, so
/// a clone starts with empty ones.
#[derive(Debug, Default)]
struct WaitFor {
    edges: Vec<(u32, u32)>,
    graph: petgraph::graph::DiGraph<(), ()>,
    scc: Option<petgraph::algo::TarjanScc<petgraph::graph::NodeIndex>>,
    tmp: Vec<BotId>,
    best: Vec<BotId>,
}

impl Clone for WaitFor {
    fn clone(&self) -> Self {
        WaitFor::default()
    }
}

impl Oracle {
    /// The bots that wait on each other in a cycle right now, if any: the wait-for graph
    /// has an edge from each active bot that waited for a cell to the bot standing on that
    /// cell, and petgraph's strongly connected components find the cycle. The smallest such
    /// cycle (sorted, compared as a list of ids) is returned, sorted.
    ///
    /// Inlined into the end of every tick: a cycle needs two edges, and most ticks fewer
    /// than two bots wait on anybody, so a count comes first, and the graph only out of line
    /// (left to the compiler, whether it inlined the whole moved 34 instructions a tick).
    #[inline(always)]
    pub fn wait_for_cycle<J: Judged>(&mut self, st: &J) -> Option<&[BotId]> {
        let waiting = st
            .bots()
            .iter()
            .filter(|b| b.waiting_for().is_some() && matches!(b.status(), Status::Active))
            .take(2)
            .count();
        if waiting < 2 {
            return None;
        }
        self.wait_for_graph(st)
    }

    /// [`Oracle::wait_for_cycle`] where two bots or more wait.
    #[inline(never)]
    fn wait_for_graph<J: Judged>(&mut self, st: &J) -> Option<&[BotId]> {
        let w = &mut self.wait_for;
        // Sized for the worst case at once (each bot waits on at most one other), so that
        // no later tick allocates when more bots wait than ever before.
        let n = st.bots().len();
        w.edges.clear();
        w.tmp.clear();
        w.best.clear();
        w.edges.reserve(n);
        w.tmp.reserve(n);
        w.best.reserve(n);
        // Most ticks nobody waits on anybody: find the edges first, build a graph only if any.
        w.edges.extend(
            st.bots()
                .iter()
                .enumerate()
                .filter(|(_, b)| matches!(b.status(), Status::Active))
                .filter_map(|(i, b)| {
                    let o = b.waiting_for().and_then(|c| st.world().occupant(c))?;
                    (o as usize != i).then_some((i as u32, o))
                }),
        );
        if w.edges.len() < 2 {
            return None;
        }
        w.graph.clear();
        w.graph.reserve_nodes(n);
        w.graph.reserve_edges(n);
        for _ in 0..n {
            w.graph.add_node(());
        }
        w.graph.extend_with_edges(&w.edges);
        let scc = w.scc.get_or_insert_with(petgraph::algo::TarjanScc::new);
        let (tmp, best) = (&mut w.tmp, &mut w.best);
        best.clear();
        scc.run(&w.graph, |c| {
            if c.len() < 2 {
                return;
            }
            tmp.clear();
            tmp.extend(c.iter().map(|x| x.index() as BotId));
            tmp.sort_unstable();
            if best.is_empty() || *tmp < *best {
                std::mem::swap(tmp, best);
            }
        });
        (!w.best.is_empty()).then_some(w.best.as_slice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yokoi_numbers() {
        assert_eq!(C4[0], 0, "isolated");
        assert_eq!(C4[0xff], 0, "interior");
        // E and W free, everything else blocked: two groups.
        assert_eq!(C4[0b0001_0001], 2);
        // E, NE, N free: one group.
        assert_eq!(C4[0b0000_0111], 1);
        // E and N free without NE: two groups.
        assert_eq!(C4[0b0000_0101], 2);
        // All four sides free, no corner: four groups.
        assert_eq!(C4[0b0101_0101], 4);
    }
}

#[cfg(test)]
mod props;
