//! The search: breadth-first by default (levels of ticks, so the first failure found is a
//! shortest one), depth-first for low memory. Both visit exactly the set of keys reachable
//! within the tick bound: the depth-first search re-expands a state reached again by a
//! shorter path, since a state's key does not hold the tick.
//!
//! Determinism: a level's states are expanded in parallel (rayon) but merged in frontier
//! order and, within a state, in the canonical decision order, so counts, verdicts and the
//! counterexample are the same at any thread count.

use super::model::{
    Canon, Key, Keyer, Node, Space, Spares, Work, each_successor, outcome_class, shed,
};
use crate::controller::Controller;
use crate::engine::Outcome;
use fixedbitset::FixedBitSet;
use rayon::prelude::*;
use std::collections::{BTreeMap, HashMap};
use std::hash::{BuildHasherDefault, Hasher};

/// Keys are already uniform hashes: the map's hasher just takes their low bits.
#[derive(Default)]
pub struct IdHasher(u64);

impl Hasher for IdHasher {
    fn finish(&self) -> u64 {
        self.0
    }
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 << 8) | u64::from(b);
        }
    }
    fn write_u64(&mut self, v: u64) {
        self.0 = v;
    }
    fn write_u128(&mut self, v: u128) {
        self.0 = v as u64 ^ (v >> 64) as u64;
    }
}

type IdMap<K, V> = HashMap<K, V, BuildHasherDefault<IdHasher>>;

/// A 128-bit key held as four 32-bit words: an entry of it and a `u32` index takes 20
/// bytes, where `(u128, u32)` takes 32 (a `u128` is 16-byte aligned). The visited set is
/// most of what a search stores per state.
#[derive(Clone, Copy, PartialEq, Eq)]
struct Packed([u32; 4]);

impl Packed {
    fn new(k: u128) -> Self {
        Packed([
            k as u32,
            (k >> 32) as u32,
            (k >> 64) as u32,
            (k >> 96) as u32,
        ])
    }

    fn get(self) -> u128 {
        self.0
            .iter()
            .rev()
            .fold(0u128, |k, &w| (k << 32) | u128::from(w))
    }
}

impl std::hash::Hash for Packed {
    /// The key is a uniform hash already: its low 64 bits are the map's hash.
    fn hash<H: Hasher>(&self, h: &mut H) {
        h.write_u64(u64::from(self.0[0]) | (u64::from(self.0[1]) << 32));
    }
}

/// What the search keeps per distinct state: how it was first (or most shortly) reached.
#[derive(Clone, Copy, Debug)]
pub struct Rec {
    /// The state this one was first reached from.
    pub parent: u32,
    /// Index of the decision in the parent's canonical successor list.
    pub decision: u32,
    /// Ticks from the start.
    pub depth: u32,
    /// Index of this state's core in the core graph (`u32::MAX` for terminal states).
    pub core: u32,
}

/// The parent of the start state.
pub const NO_PARENT: u32 = u32::MAX;

/// What a failure is.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum FailureKind {
    /// A terminal state whose outcome is a failure (violation, engine deadlock or livelock).
    Outcome(String),
    /// A state in which no decision changes anything (every successor has the same core)
    /// while work remains.
    StuckState,
}

/// The raw result of a search.
pub struct Search {
    /// Every state found, by index.
    pub recs: Vec<Rec>,
    /// The first failing state and how it failed.
    pub failure: Option<(u32, FailureKind)>,
    /// Transitions explored.
    pub transitions: u64,
    /// The deepest state's depth.
    pub max_depth: u32,
    /// How often each kind of terminal state was reached.
    pub terminals: BTreeMap<String, u64>,
    /// Target cells filled in some reachable state.
    pub covered: FixedBitSet,
    /// Whether a complete state is reachable.
    pub complete_reached: bool,
    /// Whether the search stopped at the state limit.
    pub hit_state_limit: bool,
    /// Whether it stopped at the memory limit (the estimate then, in bytes).
    pub hit_memory_limit: Option<u64>,
    /// Edges of the core graph (between non-terminal states whose cores differ).
    pub core_edges: Vec<(u32, u32)>,
    /// States in the core graph (for livelock cycles).
    pub cores: u32,
    /// A representative state index for each core.
    pub core_rep: Vec<u32>,
    /// Core digest to core index.
    pub core_of: HashMap<u64, u32>,
    /// Every state's key, when asked for (tests of the reductions).
    pub keys: Option<Vec<u128>>,
    /// With `collect_keys` in an unreduced search: the reached states' keys under each of
    /// [`Params::collect`], sorted (what a search reduced by it must reach exactly).
    pub canon_keys: Vec<Vec<u128>>,
    /// Bytes held by the visited set, the records and the core graph at the end.
    pub stored_bytes: u64,
    /// The largest frontier held at once.
    pub peak_frontier: usize,
    /// With `explore`: the graph recorded.
    pub graph: Option<super::explore::Graph>,
}

/// How to search.
pub struct Params {
    /// The successor space.
    pub space: Space,
    /// The symmetries keys are canonical under (none: exact keys).
    pub canon: Canon,
    /// With `collect_keys` in an unreduced search: symmetries to collect canonical keys
    /// under too (for the tests of the reductions).
    pub collect: Vec<Canon>,
    /// Depth-first instead of breadth-first.
    pub dfs: bool,
    /// Threads per breadth-first level.
    pub threads: usize,
    /// Stop after this many states.
    pub max_states: u64,
    /// Keep every state's key.
    pub collect_keys: bool,
    /// Record the graph (every state's picture, every transition) for `--explore`.
    pub explore: bool,
    /// Stop (inconclusive) once the estimate of what the search holds passes this many
    /// bytes: the stored records (from their capacities) and the states waiting to be
    /// expanded, each counted as `state_bytes`. An estimate, not a measurement, so that the
    /// same search stops at the same state on every machine.
    pub memory_limit: u64,
    /// The estimated bytes of one state held in the frontier ([`crate::limits::verify_state_bytes`]).
    pub state_bytes: u64,
    /// Count a terminal `incomplete` state (no bot left to work, work left) as a failure:
    /// for a controller that claims to finish, it is a run that gave up.
    pub fail_incomplete: bool,
    /// Print a line to standard error after each breadth-first level (and every 2^20
    /// depth-first expansions): a long search says how far it is and how much it holds.
    pub progress: bool,
}

struct Book {
    visited: IdMap<Packed, u32>,
    canon_seen: Vec<std::collections::HashSet<u128>>,
    graph: Option<super::explore::Graph>,
    core_ids: IdMap<u64, u32>,
    s: Search,
}

impl Book {
    /// Bytes held by the visited set, the records and the core graph, from their
    /// capacities (the same on every machine for the same search).
    fn stored_bytes(&self) -> u64 {
        (self.visited.capacity() * (std::mem::size_of::<(Packed, u32)>() + 1)
            + self.core_ids.capacity() * (std::mem::size_of::<(u64, u32)>() + 1)
            + self.s.recs.capacity() * std::mem::size_of::<Rec>()
            + self.s.core_rep.capacity() * 4
            + self.s.core_edges.capacity() * 8) as u64
    }

    /// Whether the search, holding `held` states still to expand, is over its memory
    /// limit; if so, records it (the search then stops, inconclusive).
    fn over_memory(&mut self, held: usize, p: &Params) -> bool {
        let est = self
            .stored_bytes()
            .saturating_add((held as u64).saturating_mul(p.state_bytes));
        if est > p.memory_limit {
            self.s.hit_memory_limit = Some(est);
        }
        self.s.hit_memory_limit.is_some()
    }

    /// One line of `--progress`: where the search is and what it holds (no clock, so the
    /// same search prints the same lines).
    fn progress(&self, what: std::fmt::Arguments<'_>, held: usize, p: &Params) {
        if p.progress {
            let est = self
                .stored_bytes()
                .saturating_add((held as u64).saturating_mul(p.state_bytes));
            eprintln!(
                "verify: {what}: {} states, {} transitions, {held} waiting, about {} held",
                self.s.recs.len(),
                self.s.transitions,
                crate::limits::show(est.into())
            );
        }
    }

    fn core_id(&mut self, core: u64, rep: u32) -> u32 {
        let next = self.core_ids.len() as u32;
        let id = *self.core_ids.entry(core).or_insert(next);
        if id == next {
            self.s.core_rep.push(rep);
        }
        id
    }
}

/// A successor as the merge sees it: its key, and its state unless the expansion already
/// knew the key (a non-terminal state booked before its batch, or reached by an earlier
/// successor of the same state: only its key matters).
struct Item<M> {
    key: Key,
    node: Option<Node<M>>,
    /// With `collect_keys` in an unreduced search: its keys under [`Params::collect`].
    canon: Vec<u128>,
    /// With `explore`: the decision, as a line.
    label: Option<String>,
}

/// Keys one successor.
fn item<C: Controller>(
    ctrl: &C,
    keyer: &mut Keyer,
    node: Node<C::Memory>,
    p: &Params,
    decision: &super::model::Decision,
) -> Item<C::Memory> {
    let key = keyer.key(ctrl, &node, &p.canon);
    // Empty but for the reductions' tests: the collecting call alone cost 28 instructions
    // a successor.
    let canon = if p.collect.is_empty() {
        Vec::new()
    } else {
        p.collect
            .iter()
            .map(|c| keyer.key(ctrl, &node, c).full)
            .collect()
    };
    Item {
        key,
        node: Some(node),
        canon,
        label: p.explore.then(|| super::explore::decision_label(decision)),
    }
}

/// The successors of `node` as items, in canonical order (for the parallel expansion). A
/// successor whose key `known` holds, or an earlier successor of `node` has, is spent (not
/// a terminal state, whose blocks count for coverage): the merge, which books the earlier
/// one first, needs only its key. `siblings` and `hint` are buffers kept by the worker.
fn expand<C: Controller>(
    ctrl: &C,
    keyer: &mut Keyer,
    node: Node<C::Memory>,
    p: &Params,
    known: &IdMap<Packed, u32>,
    work: &mut Work<C::Memory>,
    (siblings, hint): (&mut Siblings, &mut usize),
) -> Vec<Item<C::Memory>> {
    // As many as the last state's (grown one by one: 24 M instructions of sq4's 2,811 M
    // with a fault, two threads).
    let mut out = Vec::with_capacity(*hint);
    // The keys of this state's successors so far that go on (not terminal, not known): the
    // merge books the first with a key before any later one, which it then drops.
    siblings.clear();
    each_successor(ctrl, node, &p.space, work, &mut |d, n, _, spares| {
        let mut it = item(ctrl, keyer, n, p, d);
        if it.node.as_ref().is_some_and(|n| n.state.outcome.is_none()) {
            let k = it.key.full;
            if known.contains_key(&Packed::new(k)) || siblings.contains(&k) {
                spares.spend(it.node.take().expect("just checked").state);
            } else {
                siblings.push(k);
            }
        }
        out.push(it);
        true
    });
    *hint = out.len();
    out
}

/// Runs the search from `init`. `bound` is the tick limit (the state's own `max_ticks`).
pub fn search<C: Controller>(ctrl: &C, init: Node<C::Memory>, p: &Params) -> Search {
    let targets = init.state.world.arena.len() as usize;
    let mut keyer = Keyer::default();
    let k0 = keyer.key(ctrl, &init, &p.canon);
    let mut book = Book {
        visited: IdMap::default(),
        canon_seen: vec![Default::default(); p.collect.len()],
        graph: p.explore.then(super::explore::Graph::default),
        core_ids: IdMap::default(),
        s: Search {
            recs: Vec::new(),
            failure: None,
            transitions: 0,
            max_depth: 0,
            terminals: BTreeMap::new(),
            covered: FixedBitSet::with_capacity(targets),
            complete_reached: false,
            hit_state_limit: false,
            hit_memory_limit: None,
            core_edges: Vec::new(),
            cores: 0,
            core_rep: Vec::new(),
            core_of: HashMap::new(),
            keys: None,
            canon_keys: Vec::new(),
            stored_bytes: 0,
            peak_frontier: 1,
            graph: None,
        },
    };
    book.visited.insert(Packed::new(k0.full), 0);
    for (seen, c) in book.canon_seen.iter_mut().zip(&p.collect) {
        seen.insert(keyer.key(ctrl, &init, c).full);
    }
    let c0 = book.core_id(k0.core, 0);
    book.s.recs.push(Rec {
        parent: NO_PARENT,
        decision: 0,
        depth: 0,
        core: c0,
    });
    book.s.covered.union_with(init.state.world.blocks());
    if let Some(g) = &mut book.graph {
        super::explore::record_state(g, 0, &init);
    }
    if p.dfs {
        dfs(ctrl, init, p, &mut book);
    } else {
        bfs(ctrl, init, p, &mut book);
    }
    let stored = book.stored_bytes();
    let mut s = book.s;
    s.graph = book.graph;
    s.cores = book.core_ids.len() as u32;
    s.core_of = book.core_ids.iter().map(|(&k, &v)| (k, v)).collect();
    s.stored_bytes = stored;
    if p.collect_keys {
        let mut keys: Vec<u128> = book.visited.keys().map(|k| k.get()).collect();
        keys.sort_unstable();
        s.keys = Some(keys);
        for seen in &book.canon_seen {
            let mut sk: Vec<u128> = seen.iter().copied().collect();
            sk.sort_unstable();
            s.canon_keys.push(sk);
        }
    }
    s
}

/// The booking of one expanded state's successors, one at a time in canonical order.
struct Merge {
    idx: u32,
    depth: u32,
    parent_core: u32,
    /// The next successor's index in the canonical order.
    dec: u32,
    /// Every successor so far has the parent's core (no decision changes anything).
    all_same: bool,
    /// A failure or the state limit stopped the search: later successors are counted only.
    stopped: bool,
    /// Where this state's core edges start in `core_edges`.
    edges_from: usize,
    /// Under a symmetry reduction, the parent's exact core (see [`Key::exact`]).
    parent_exact: Option<u64>,
}

impl Merge {
    fn new(book: &Book, idx: u32, depth: u32, parent_exact: Option<u64>) -> Self {
        Merge {
            idx,
            depth,
            parent_core: book.s.recs[idx as usize].core,
            dec: 0,
            all_same: true,
            stopped: false,
            edges_from: book.s.core_edges.len(),
            parent_exact,
        }
    }

    /// A non-terminal successor with canonical core `c` and exact core `exact`. Without a
    /// reduction, it changed the state exactly when its core differs; under one, when its
    /// exact core does: a successor that is a symmetric image of its parent (same
    /// canonical core) is a real step, kept as a self-loop of the core graph, since
    /// repeating it returns to the parent (the symmetries form a finite group) without a
    /// drop: a possible livelock.
    fn edge(&mut self, book: &mut Book, c: u32, exact: u64) {
        let moved = match self.parent_exact {
            None => c != self.parent_core,
            Some(pe) => exact != pe,
        };
        if moved {
            self.all_same = false;
            book.s.core_edges.push((self.parent_core, c));
        }
    }

    /// Books one successor; a new non-terminal state (or, depth-first, one reached again
    /// by a shorter path) goes to `out`, any other state to `spares`.
    fn push<M: Clone>(
        &mut self,
        book: &mut Book,
        mut item: Item<M>,
        p: &Params,
        dfs: bool,
        out: &mut Vec<Job<M>>,
        spares: &mut Spares<M>,
    ) {
        if let Some(node) = self.book(book, &mut item, p, dfs, out) {
            spares.spend(node.state);
        }
    }

    /// [`Merge::push`], returning the state when it is not kept.
    fn book<M>(
        &mut self,
        book: &mut Book,
        item: &mut Item<M>,
        p: &Params,
        dfs: bool,
        out: &mut Vec<Job<M>>,
    ) -> Option<Node<M>> {
        book.s.transitions += 1;
        for (seen, &k) in book.canon_seen.iter_mut().zip(&item.canon) {
            seen.insert(k);
        }
        let dec = self.dec;
        self.dec += 1;
        if self.stopped {
            return item.node.take();
        }
        let key = item.key;
        let found = book.visited.get(&Packed::new(key.full)).copied();
        if let (Some(g), Some(j)) = (&mut book.graph, found) {
            g.edges
                .push((self.idx, j, item.label.clone().unwrap_or_default()));
        }
        let Some(node) = item.node.take() else {
            // A non-terminal state booked before (or by an earlier successor of the same
            // state): only its core edge is new.
            let j = found.expect("a key the expansion knew is in the visited set");
            let c = book.s.recs[j as usize].core;
            self.edge(book, c, key.exact);
            return None;
        };
        let st = &node.state;
        let terminal = st.outcome.is_some();
        // A state booked before had its blocks covered then; terminal states share a key
        // per outcome class whatever their blocks, so each of them counts.
        if terminal || found.is_none() {
            book.s.covered.union_with(st.world.blocks());
        }
        if terminal {
            self.all_same = false;
        }
        let d = self.depth + 1;
        let new_idx = match found {
            Some(j) => {
                if dfs && !terminal && book.s.recs[j as usize].depth > d {
                    let r = &mut book.s.recs[j as usize];
                    r.parent = self.idx;
                    r.decision = dec;
                    r.depth = d;
                    let c = r.core;
                    self.edge(book, c, key.exact);
                    out.push((j, key.exact, node));
                    return None;
                }
                if !terminal {
                    let c = book.s.recs[j as usize].core;
                    self.edge(book, c, key.exact);
                }
                return Some(node);
            }
            None => {
                let j = book.s.recs.len() as u32;
                book.visited.insert(Packed::new(key.full), j);
                let core = if terminal {
                    u32::MAX
                } else {
                    book.core_id(key.core, j)
                };
                book.s.recs.push(Rec {
                    parent: self.idx,
                    decision: dec,
                    depth: d,
                    core,
                });
                book.s.max_depth = book.s.max_depth.max(d);
                if let Some(g) = &mut book.graph {
                    super::explore::record_state(g, j, &node);
                    g.edges
                        .push((self.idx, j, item.label.take().unwrap_or_default()));
                }
                j
            }
        };
        if let Some(o) = &st.outcome {
            *book.s.terminals.entry(outcome_class(o)).or_insert(0) += 1;
            if *o == Outcome::Complete {
                book.s.complete_reached = true;
            }
            if counts_as_failure(o, p) && book.s.failure.is_none() {
                book.s.failure = Some((new_idx, FailureKind::Outcome(outcome_class(o))));
                self.stopped = true;
            }
            return Some(node);
        }
        let c = book.s.recs[new_idx as usize].core;
        self.edge(book, c, key.exact);
        if book.s.recs.len() as u64 >= p.max_states {
            book.s.hit_state_limit = true;
            self.stopped = true;
            return Some(node);
        }
        out.push((new_idx, key.exact, node));
        None
    }

    /// After the last successor: a state whose every successor has its core is stuck.
    /// Returns whether the search must stop.
    fn finish(self, book: &mut Book) -> bool {
        // Several decisions often lead to the same core: keep each edge once (the cycle
        // search dedups them anyway; this only saves memory).
        let mine = &mut book.s.core_edges[self.edges_from..];
        mine.sort_unstable();
        let mut kept = 0;
        for i in 0..mine.len() {
            if i == 0 || mine[i] != mine[kept - 1] {
                mine[kept] = mine[i];
                kept += 1;
            }
        }
        book.s.core_edges.truncate(self.edges_from + kept);
        if !self.stopped && self.dec > 0 && self.all_same && book.s.failure.is_none() {
            book.s.failure = Some((self.idx, FailureKind::StuckState));
        }
        book.s.failure.is_some() || book.s.hit_state_limit
    }
}

/// Whether a terminal outcome is a failure of the controller. Under `subsets` the engine's
/// progress bounds (deadlock, livelock) are not: a schedule that activates nobody reaches
/// them on every world, so they say nothing about the controller; they are counted among
/// the terminal states. Invariant violations always are; `incomplete` is when asked for
/// ([`Params::fail_incomplete`]).
fn counts_as_failure(o: &Outcome, p: &Params) -> bool {
    match o {
        Outcome::Violation { .. } => true,
        Outcome::Incomplete => p.fail_incomplete,
        _ => o.is_failure() && p.space.schedule == super::model::ScheduleSpace::Permutations,
    }
}

/// Under a symmetry reduction, the exact core of a state about to be expanded (the one
/// its booking kept).
fn parent_exact(exact: u64, p: &Params) -> Option<u64> {
    (!p.canon.is_trivial()).then_some(exact)
}

/// The initial state as a job: index 0, its exact core (its key's, as a booked state's).
fn init_job<C: Controller>(
    ctrl: &C,
    keyer: &mut Keyer,
    init: Node<C::Memory>,
    p: &Params,
) -> Job<C::Memory> {
    let exact = keyer.key(ctrl, &init, &p.canon).exact;
    (0, exact, init)
}

/// A state to expand: its index, its exact core (see [`Key::exact`]; what its successors'
/// cores are compared with under a symmetry reduction, kept from its own booking so that
/// it is not encoded again) and the state.
type Job<M> = (u32, u64, Node<M>);

/// The keys of a state's successors, for [`expand`]. A list, searched from the start: a
/// state has tens of successors, and a hash set (foldhash) cost line5 0.7 % more.
type Siblings = Vec<u128>;

/// How many of a level's states are expanded between checks of the memory limit.
const CHUNK: usize = 4096;

/// Frontier states expanded in parallel before their successors are booked (a divisor of
/// [`CHUNK`]). Small, so that the workers' states are seldom new allocations: a worker drops
/// into its own spares a successor booked before its batch (or reached by an earlier
/// successor of the same state), and what the bookings drop or shed comes back to the
/// workers after each batch. With the whole chunk as a batch, most successors were booked
/// after it and so dropped by the booking thread: two threads on sq4 (`--schedule subsets
/// --faults 1`, one run each) took 1.36 s, with batches of 256 0.54 s, against one
/// thread's 0.35 s.
const BATCH: usize = 64;
const _: () = assert!(CHUNK % BATCH == 0);

/// The scale of each worker's pool of spares in the threaded search, and of the booking
/// thread's (`Spares::scaled`). A worker gets back only after its batch what the bookings
/// drop and shed, so it holds more than the one-thread search needs, and the booking
/// thread holds a batch's worth until it hands them over. Callgrind, two threads, whole
/// process (one thread: sq4 `--schedule subsets --faults 1` 2,407 M, line5 `--controller
/// safe --symmetry on --por on` 5,544 M): booking 16 and workers 4, 2,666 M and 5,611 M;
/// workers 1, 3,194 M and 5,892 M; booking 4 and workers 4, 2,770 M (sq4); booking 1 and
/// workers 1, 3,319 M (sq4); workers 8, 2,607 M (sq4). The pools are not counted against
/// `--memory-limit` (nor is the one-thread search's).
const WORKER_SPARES: usize = 4;
/// See [`WORKER_SPARES`].
const BOOKING_SPARES: usize = 16;

/// Expands `node` and books its successors as they come. Returns whether to stop.
#[allow(clippy::too_many_arguments)]
fn expand_and_merge<C: Controller>(
    ctrl: &C,
    keyer: &mut Keyer,
    work: &mut Work<C::Memory>,
    book: &mut Book,
    (idx, exact, node): Job<C::Memory>,
    p: &Params,
    dfs: bool,
    out: &mut Vec<Job<C::Memory>>,
) -> bool {
    let depth = book.s.recs[idx as usize].depth;
    let mut m = Merge::new(book, idx, depth, parent_exact(exact, p));
    each_successor(ctrl, node, &p.space, work, &mut |d, n, _, spares| {
        let it = item(ctrl, keyer, n, p, d);
        let held = out.len();
        m.push(book, it, p, dfs, out, spares);
        if !dfs && out.len() > held {
            shed(ctrl, &mut out[held].2, spares);
        }
        true
    });
    m.finish(book)
}

fn bfs<C: Controller>(ctrl: &C, init: Node<C::Memory>, p: &Params, book: &mut Book) {
    let pool = (p.threads > 1)
        .then(|| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(p.threads)
                .build()
                .ok()
        })
        .flatten();
    let mut keyer = Keyer::default();
    let mut work = Work::default();
    // Each worker's key buffers, memos, spent states and search buffers, kept for the whole
    // search (and its sibling keys and list size, see `expand`). Made afresh for every
    // piece rayon split a chunk into (`map_init`), with what the booking thread dropped
    // and shed never handed back, and whole chunks as batches, they kept almost nothing:
    // nearly every successor was a new allocation freed by another thread, and two threads
    // took three times one's wall time on sq4 (`--schedule subsets --faults 1`: 5,057 M
    // instructions against 2,407 M, most of the difference in malloc and free).
    type Slot<M> = (Keyer, Work<M>, Siblings, usize);
    let mut slots: Vec<std::sync::Mutex<Slot<C::Memory>>> = Vec::new();
    if pool.is_some() {
        work.spares = Spares::scaled(BOOKING_SPARES);
        slots = (0..p.threads)
            .map(|_| {
                let mut slot = Slot::default();
                slot.1.spares = Spares::scaled(WORKER_SPARES);
                std::sync::Mutex::new(slot)
            })
            .collect();
    }
    let mut frontier = vec![init_job(ctrl, &mut keyer, init, p)];
    let mut depth = 0u32;
    while !frontier.is_empty() {
        book.s.peak_frontier = book.s.peak_frontier.max(frontier.len());
        let mut next = Vec::new();
        match &pool {
            None => {
                // Memory is checked where the threaded search checks it, after each chunk
                // of the level, so that both stop at the same state.
                let level = frontier.len();
                for (i, job) in frontier.into_iter().enumerate() {
                    let chunk_done = (i + 1) % CHUNK == 0 || i + 1 == level;
                    if expand_and_merge(ctrl, &mut keyer, &mut work, book, job, p, false, &mut next)
                        || (chunk_done && book.over_memory(level - i - 1 + next.len(), p))
                    {
                        return;
                    }
                }
            }
            Some(pool) => {
                // Expanded in parallel a few states at a time, booked in frontier order:
                // the same bookings as one thread makes. A successor whose key was booked
                // before its batch, or that an earlier successor of the same state reached,
                // is dropped by the worker (the merge would drop it too).
                let level = frontier.len();
                let mut left = level;
                let mut jobs = frontier.into_iter();
                loop {
                    let chunk: Vec<Job<C::Memory>> = jobs.by_ref().take(BATCH).collect();
                    if chunk.is_empty() {
                        break;
                    }
                    left -= chunk.len();
                    let known = &book.visited;
                    type Exp<M> = (u32, Option<u64>, Vec<Item<M>>);
                    let exps: Vec<Exp<C::Memory>> = pool.install(|| {
                        chunk
                            .into_par_iter()
                            .map(|(idx, exact, node)| {
                                // The pool's thread `i` alone takes slot `i`, one job at a
                                // time, so the lock is never contended. Were it ever held
                                // (a job that waits inside rayon and is handed another), a
                                // slot of its own serves: what a slot holds decides nothing.
                                let i = rayon::current_thread_index().unwrap_or(0);
                                let exact = parent_exact(exact, p);
                                let mut held = slots[i % slots.len()].try_lock().ok();
                                let mut own = None;
                                let (k, w, sib, hint) = match held.as_deref_mut() {
                                    Some(slot) => slot,
                                    None => own.insert(Slot::default()),
                                };
                                (idx, exact, expand(ctrl, k, node, p, known, w, (sib, hint)))
                            })
                            .collect()
                    });
                    for (idx, exact, items) in exps {
                        let mut m = Merge::new(book, idx, depth, exact);
                        for it in items {
                            let held = next.len();
                            m.push(book, it, p, false, &mut next, &mut work.spares);
                            if next.len() > held {
                                shed(ctrl, &mut next[held].2, &mut work.spares);
                            }
                        }
                        if m.finish(book) {
                            return;
                        }
                    }
                    // What the bookings dropped, and the buffers they shed from the
                    // frontier's states, go back to the workers.
                    for (i, slot) in slots.iter().enumerate() {
                        let mut slot = slot
                            .lock()
                            .unwrap_or_else(std::sync::PoisonError::into_inner);
                        work.spares.share(&mut slot.1.spares, slots.len() - i);
                    }
                    // Where the one-thread search checks: after each chunk of the level.
                    let done = level - left;
                    if (done % CHUNK == 0 || left == 0) && book.over_memory(left + next.len(), p) {
                        return;
                    }
                }
            }
        }
        depth += 1;
        book.progress(format_args!("depth {depth} done"), next.len(), p);
        frontier = next;
    }
}

fn dfs<C: Controller>(ctrl: &C, init: Node<C::Memory>, p: &Params, book: &mut Book) {
    let mut keyer = Keyer::default();
    let mut work = Work::default();
    let mut stack = vec![init_job(ctrl, &mut keyer, init, p)];
    let mut next = Vec::new();
    let mut expanded = 0u64;
    while let Some(job) = stack.pop() {
        book.s.peak_frontier = book.s.peak_frontier.max(stack.len() + 1);
        next.clear();
        expanded += 1;
        if expand_and_merge(ctrl, &mut keyer, &mut work, book, job, p, true, &mut next)
            || (expanded % 1024 == 0 && book.over_memory(stack.len() + next.len(), p))
        {
            return;
        }
        // Explore in canonical order: the first successor on top.
        stack.extend(next.drain(..).rev());
        if expanded % (1 << 20) == 0 {
            book.progress(format_args!("{expanded} expansions"), stack.len(), p);
        }
    }
}

/// The path of decision indices from the initial state to state `idx`.
pub fn path(recs: &[Rec], mut idx: u32) -> Vec<u32> {
    let mut out = Vec::new();
    while recs[idx as usize].parent != NO_PARENT {
        out.push(recs[idx as usize].decision);
        idx = recs[idx as usize].parent;
    }
    out.reverse();
    out
}

/// Non-trivial strongly connected components of the core graph: cycles of states along
/// which the world and every bot return to where they were without a drop ever being
/// made (a drop adds a block, which no decision takes back, so no cycle holds one).
pub fn core_cycles(s: &Search) -> Vec<Vec<u32>> {
    let mut g = petgraph::graph::DiGraph::<(), ()>::with_capacity(s.cores as usize, 0);
    for _ in 0..s.cores {
        g.add_node(());
    }
    // Repeated edges (from different parents) change no component, and the components
    // are sorted below: no sort of the edges is needed.
    g.extend_with_edges(&s.core_edges);
    let looped: std::collections::BTreeSet<u32> = s
        .core_edges
        .iter()
        .filter(|e| e.0 == e.1)
        .map(|e| e.0)
        .collect();
    let mut out: Vec<Vec<u32>> = petgraph::algo::tarjan_scc(&g)
        .into_iter()
        .filter(|c| c.len() > 1 || looped.contains(&(c[0].index() as u32)))
        .map(|c| {
            let mut v: Vec<u32> = c.into_iter().map(|n| n.index() as u32).collect();
            v.sort_unstable();
            v
        })
        .collect();
    out.sort();
    out
}

#[cfg(test)]
mod tests {
    use super::Packed;

    #[test]
    fn a_packed_key_is_the_key() {
        for k in [
            0u128,
            1,
            u128::MAX,
            0x0123_4567_89ab_cdef_fedc_ba98_7654_3210,
        ] {
            assert_eq!(Packed::new(k).get(), k);
        }
        assert_eq!(std::mem::size_of::<(Packed, u32)>(), 20);
    }
}
