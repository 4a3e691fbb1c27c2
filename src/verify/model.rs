//! The state space: nodes are run states between ticks, transitions are one tick's
//! decision (fault events, then an activation order), and states are deduplicated by a
//! canonical key.
//!
//! The key is an encoding of everything in a [`State`] that can influence what happens
//! next, and nothing else:
//!
//! - absolute ticks are replaced by ticks *relative to now* (time since the last progress,
//!   since the last drop, since the wait-for cycle appeared; ticks left of a pause or a
//!   blindness; a memory's own ticks, through [`Controller::encode_memory_at`]), because
//!   nothing in the engine or the oracle reads the absolute tick, and a controller reads it
//!   only modulo its [`Controller::tick_period`] (`safe`'s lane timetables), which the key
//!   holds. States that differ only in the tick are therefore the same node, which is what
//!   makes cycles (livelocks) visible and the space finite;
//! - the per-bot counters ([`crate::engine::BotStats`]) are instrumentation that no
//!   controller, judge or oracle reads, and are left out;
//! - cell occupancy follows from the bots' cells and is not encoded again;
//! - a terminal state (outcome set) is keyed by its outcome's class alone (name and
//!   invariant): it has no successors, so nothing else about it matters to the search.
//!
//! The key is split in a *core* (world, bots, memories, fault budget) and the judge's
//! *timers*. "No decision changes anything" (a state-space deadlock) compares cores; so do
//! the livelock cycles (a cycle of cores is a run the progress judge can only end by its
//! bounds).

use crate::controller::{Controller, Feedback};
use crate::engine::{self, Bot, Event, Outcome, State, Status, TickSoFar};
use crate::fault::{FaultEvent, FaultKind};
use crate::oracle::{CheckMode, Oracle};
use crate::world::{Arena, BotId, CellId, Pos};
use fixedbitset::FixedBitSet;
use xxhash_rust::xxh3::xxh3_128;

/// Which activation orders a tick may have.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, serde::Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ScheduleSpace {
    /// Every active bot acts, in every order.
    Permutations,
    /// Every ordered subset of the active bots (bots may lag, the empty order included).
    Subsets,
}

impl std::str::FromStr for ScheduleSpace {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "permutations" => Ok(ScheduleSpace::Permutations),
            "subsets" => Ok(ScheduleSpace::Subsets),
            o => Err(format!(
                "unknown schedule space {o:?}: expected permutations or subsets"
            )),
        }
    }
}

/// The fault kinds `--faults K` places: crash, remove, pause 1, blind 1.
pub const FAULT_KINDS: [FaultKind; 4] = [
    FaultKind::Crash,
    FaultKind::Remove,
    FaultKind::Pause(1),
    FaultKind::Blind(1),
];

/// Which of [`FAULT_KINDS`] a search places (bit `i` for `FAULT_KINDS[i]`): all by
/// default; `--fault-kinds pause,blind` checks liveness under the faults after which a
/// run must still complete.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct FaultKinds(u8);

impl FaultKinds {
    /// Every kind: crash, remove, pause 1, blind 1.
    pub const ALL: FaultKinds = FaultKinds((1 << FAULT_KINDS.len()) - 1);

    /// Whether `k` is among them.
    pub fn allows(self, k: FaultKind) -> bool {
        FAULT_KINDS
            .iter()
            .position(|&f| f == k)
            .is_some_and(|i| self.0 & (1 << i) != 0)
    }

    /// Their names, in [`FAULT_KINDS`] order.
    pub fn names(self) -> Vec<&'static str> {
        FAULT_KINDS
            .iter()
            .filter(|&&k| self.allows(k))
            .map(|k| k.name())
            .collect()
    }
}

impl std::str::FromStr for FaultKinds {
    type Err = String;
    /// A comma-separated list of `crash`, `remove`, `pause` and `blind`.
    fn from_str(s: &str) -> Result<Self, String> {
        let mut bits = 0u8;
        for name in s.split(',').map(str::trim) {
            let i = FAULT_KINDS
                .iter()
                .position(|k| k.name() == name)
                .ok_or_else(|| {
                    format!("unknown fault kind {name:?}: expected a comma-separated list of crash, remove, pause, blind")
                })?;
            if bits & (1 << i) != 0 {
                return Err(format!("fault kind {name:?} named twice"));
            }
            bits |= 1 << i;
        }
        Ok(FaultKinds(bits))
    }
}

/// A state with the fault budget left.
#[derive(Clone, Debug)]
pub struct Node<M> {
    /// The run state, boxed: a search moves nodes from the successor function to the key,
    /// the merge, the frontier and the spares, and a `State` is a few hundred bytes
    /// (copying them was a sixth of sq4's instructions).
    pub state: Box<State<M>>,
    /// Fault events still to place.
    pub faults_left: u32,
}

/// Takes out what `node` holds only to save work: the engine's per-tick lists and each
/// memory's search buffers ([`Controller::shed_memory`]), into `spares`, whose next
/// expanded state gets them back ([`Spares::refit`]). For a state that waits in a
/// breadth-first level: it is expanded as the same state (clones start without them too),
/// and held in a fraction of the memory.
pub fn shed<C: Controller>(ctrl: &C, node: &mut Node<C::Memory>, spares: &mut Spares<C::Memory>) {
    let buffers = std::mem::take(&mut node.state.buffers);
    if spares.buffers.len() < spares.buffer_cap() && !buffers.is_bare() {
        spares.buffers.push(buffers);
    }
    for b in &mut node.state.bots {
        if let Some(s) = ctrl.shed_memory(&mut b.mem) {
            if spares.scratches.len() < spares.buffer_cap() && !s.is_bare() {
                spares.scratches.push(s);
            }
        }
    }
}

/// One tick's decision.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Decision {
    /// Fault events of this tick (bot, kind), in the order a [`crate::fault::FaultPlan`]
    /// applies them (by bot, then kind).
    pub faults: Vec<(BotId, FaultKind)>,
    /// The tick's activation order.
    pub order: Vec<BotId>,
}

/// The 128-bit key of a state and the 64-bit digests of its core.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Key {
    /// The key of the whole state (canonical under the search's symmetries).
    pub full: u128,
    /// The key of the state without the judge's timers, for the core graph (canonical).
    pub core: u64,
    /// The core of this very state, bots in id order and the grid as it is: "no decision
    /// changes anything" compares these, since a decision that moves the state to a
    /// symmetric image of itself does change it.
    pub exact: u64,
}

/// The symmetries under which keys are canonical: a state's key is the least over its
/// images, a canonical representative of its orbit (no permutation of the search is
/// enumerated).
#[derive(Clone, Debug, Default)]
pub struct Canon {
    /// Bots are interchangeable: they are encoded sorted by their own encodings.
    pub bots: bool,
    /// The arena's symmetries other than the identity: name and cell permutation
    /// (`perm[c]` is the image of cell `c`).
    pub grid: Vec<(&'static str, Vec<CellId>)>,
}

impl Canon {
    /// No symmetry: keys are exact.
    pub fn none() -> Self {
        Canon::default()
    }
    /// Bot symmetry only.
    pub fn bots() -> Self {
        Canon {
            bots: true,
            grid: Vec::new(),
        }
    }
    /// Whether keys are exact.
    pub fn is_trivial(&self) -> bool {
        !self.bots && self.grid.is_empty()
    }
}

/// A rotation or reflection: its name and its map of (x, y).
type Transform = (&'static str, Box<dyn Fn(u32, u32) -> (u32, u32)>);

/// The rotations and reflections of a `w`×`h` grid, identity first: (name, map of x, y).
/// The quarter turns and the diagonal reflections exist only on square grids.
fn transforms(w: u32, h: u32) -> Vec<Transform> {
    let (mx, my) = (w - 1, h - 1);
    let mut v: Vec<Transform> = vec![
        ("identity", Box::new(|x, y| (x, y))),
        ("rotate-180", Box::new(move |x, y| (mx - x, my - y))),
        ("mirror-x", Box::new(move |x, y| (mx - x, y))),
        ("mirror-y", Box::new(move |x, y| (x, my - y))),
    ];
    if w == h {
        v.push(("rotate-90", Box::new(move |x, y| (my - y, x))));
        v.push(("rotate-270", Box::new(move |x, y| (y, mx - x))));
        v.push(("transpose", Box::new(|x, y| (y, x))));
        v.push(("anti-transpose", Box::new(move |x, y| (my - y, mx - x))));
    }
    v
}

/// The arena's symmetries other than the identity: the rotations and reflections of the
/// grid that map every cell to one of the same terrain (so loading cells, which follow
/// from the factories, map onto loading cells too). The bots' starts do not matter: a
/// symmetry of the transition relation is enough for the quotient search (docs/VERIFY.md).
pub fn arena_symmetries(arena: &Arena) -> Vec<(&'static str, Vec<CellId>)> {
    let (w, h) = (arena.width(), arena.height());
    let mut out = Vec::new();
    for (name, f) in transforms(w, h).into_iter().skip(1) {
        let perm: Vec<CellId> = (0..arena.len())
            .map(|c| {
                let p = arena.pos(c);
                let (x, y) = f(p.x, p.y);
                arena.id(Pos { x, y })
            })
            .collect();
        let invariant =
            (0..arena.len()).all(|c| arena.terrain(perm[c as usize]) == arena.terrain(c));
        if invariant {
            out.push((name, perm));
        }
    }
    out
}

/// Encodes keys; the buffers are scratch space.
#[derive(Default)]
pub struct Keyer {
    buf: Vec<u8>,
    bots: Vec<Vec<u8>>,
    bits: FixedBitSet,
    cells: Vec<u32>,
    /// The controller's [`Controller::tick_period`] on the search's arena, asked once.
    period: Option<Option<u64>>,
}

fn put_bits(out: &mut Vec<u8>, bits: &FixedBitSet) {
    for w in bits.as_slice() {
        out.extend_from_slice(&(*w as u64).to_le_bytes());
    }
}

/// `bits` moved by `perm` into `tmp`, encoded.
fn put_bits_mapped(
    out: &mut Vec<u8>,
    bits: &FixedBitSet,
    perm: Option<&[CellId]>,
    tmp: &mut FixedBitSet,
) {
    match perm {
        None => put_bits(out, bits),
        Some(p) => {
            tmp.clear();
            tmp.grow(bits.len());
            for c in bits.ones() {
                tmp.insert(p[c] as usize);
            }
            put_bits(out, tmp);
        }
    }
}

fn put_u64(out: &mut Vec<u8>, v: u64) {
    out.extend_from_slice(&v.to_le_bytes());
}

/// The outcome's class: what a terminal state is keyed by.
pub fn outcome_class(o: &Outcome) -> String {
    let mut out = Vec::new();
    put_outcome_class(&mut out, o);
    String::from_utf8(out).expect("an outcome's name and an invariant's are UTF-8")
}

/// Writes [`outcome_class`] into `out`: a terminal state's key is made without building
/// the string (one of every four successors on sq4 is terminal).
fn put_outcome_class(out: &mut Vec<u8>, o: &Outcome) {
    match o {
        Outcome::Violation { invariant, .. } => {
            out.extend_from_slice(b"violation:");
            out.extend_from_slice(invariant.as_bytes());
        }
        o => out.extend_from_slice(o.name().as_bytes()),
    }
}

impl Keyer {
    /// The key of `node`, canonical under `canon`: with bot symmetry, bots are encoded in a
    /// canonical order (sorted by their own encodings) and bot identities elsewhere are
    /// replaced by cells, so states that differ by a renaming of bots share a key; with grid
    /// symmetries, the key is the least over the state's images (see `reduce.rs`).
    pub fn key<C: Controller>(&mut self, ctrl: &C, node: &Node<C::Memory>, canon: &Canon) -> Key {
        let st = &node.state;
        if let Some(o) = &st.outcome {
            self.buf.clear();
            self.buf.push(0xff);
            put_outcome_class(&mut self.buf, o);
            let full = xxh3_128(&self.buf);
            return Key {
                full,
                core: full as u64,
                exact: full as u64,
            };
        }
        // The exact core (bots in place, no image) comes with the identity's encoding:
        // under bot symmetry the bots' encodings are made in place before they are sorted.
        let (core, mut full, exact) = self.encode(ctrl, node, None, canon.bots);
        let mut least_core = core;
        for (_, perm) in &canon.grid {
            let (c, f, _) = self.encode(ctrl, node, Some(perm), canon.bots);
            least_core = least_core.min(c);
            full = full.min(f);
        }
        Key {
            full,
            core: least_core,
            exact,
        }
    }

    /// (core digest, full key, exact core digest) of `node`'s image under `perm`, bots
    /// sorted if `sort`. The exact core digest is that of the image with its bots in place
    /// (the core digest itself when not `sort`).
    fn encode<C: Controller>(
        &mut self,
        ctrl: &C,
        node: &Node<C::Memory>,
        perm: Option<&[CellId]>,
        sort: bool,
    ) -> (u64, u128, u64) {
        let st = &node.state;
        let map = |c: CellId| perm.map_or(c, |p| p[c as usize]);
        let t = st.tick;
        let period = *self
            .period
            .get_or_insert_with(|| ctrl.tick_period(&st.world.arena));
        let buf = &mut self.buf;
        buf.clear();
        buf.extend_from_slice(&node.faults_left.to_le_bytes());
        // The tick as far as the controller reads it (its timetable's phase), nothing more.
        if let Some(p) = period {
            put_u64(buf, t % p);
        }
        put_bits_mapped(buf, st.world.blocks(), perm, &mut self.bits);
        put_u64(buf, st.loaded);
        put_u64(buf, st.lost);
        // Bots, each as its length and its encoding; sorted by their encodings under bot
        // symmetry, else written in place (the same bytes as through `self.bots`).
        let mut exact = None;
        if sort {
            self.bots.resize_with(st.bots.len(), Vec::new);
            for (i, b) in st.bots.iter().enumerate() {
                let out = &mut self.bots[i];
                out.clear();
                encode_bot(ctrl, b, t, perm, &mut self.bits, out);
            }
            let n = st.bots.len();
            let head = buf.len();
            for b in &self.bots[..n] {
                buf.extend_from_slice(&(b.len() as u32).to_le_bytes());
                buf.extend_from_slice(b);
            }
            exact = Some(xxh3_128(buf) as u64);
            buf.truncate(head);
            self.bots[..n].sort_unstable();
            for b in &self.bots[..n] {
                buf.extend_from_slice(&(b.len() as u32).to_le_bytes());
                buf.extend_from_slice(b);
            }
        } else {
            for b in &st.bots {
                let at = buf.len();
                buf.extend_from_slice(&[0; 4]);
                encode_bot(ctrl, b, t, perm, &mut self.bits, buf);
                let len = (buf.len() - at - 4) as u32;
                buf[at..at + 4].copy_from_slice(&len.to_le_bytes());
            }
        }
        // The full key hashes the core's 128-bit digest with the judge's timers, so that
        // the core's bytes are hashed once.
        let core = xxh3_128(buf);
        let exact = exact.unwrap_or(core as u64);
        buf.clear();
        buf.extend_from_slice(&core.to_le_bytes());
        // The judge's timers.
        put_u64(buf, t - st.last_progress);
        put_u64(buf, t - st.last_drop);
        match &st.cycle {
            None => buf.push(0),
            Some((bots, since)) => {
                buf.push(1);
                put_u64(buf, t - since);
                if sort {
                    self.cells.clear();
                    self.cells
                        .extend(bots.iter().map(|&b| map(st.bots[b as usize].at)));
                    self.cells.sort_unstable();
                    for c in &self.cells {
                        buf.extend_from_slice(&c.to_le_bytes());
                    }
                } else {
                    for b in bots {
                        buf.extend_from_slice(&b.to_le_bytes());
                    }
                }
            }
        }
        (core as u64, xxh3_128(buf), exact)
    }
}

/// One bot, relative to tick `t`, without its counters, its cells moved by `perm`.
fn encode_bot<C: Controller>(
    ctrl: &C,
    b: &Bot<C::Memory>,
    t: u64,
    perm: Option<&[CellId]>,
    tmp: &mut FixedBitSet,
    out: &mut Vec<u8>,
) {
    let map = |c: CellId| perm.map_or(c, |p| p[c as usize]);
    out.extend_from_slice(&map(b.at).to_le_bytes());
    out.push(u8::from(b.carrying));
    let (tag, left) = match b.status {
        Status::Active => (0u8, 0u64),
        Status::Finished => (1, 0),
        Status::Paused { until } => (2, until.saturating_sub(t)),
        Status::Crashed => (3, 0),
        Status::Removed => (4, 0),
    };
    out.push(tag);
    put_u64(out, left);
    put_u64(out, b.blind_until.saturating_sub(t));
    put_bits_mapped(out, &b.known, perm, tmp);
    match b.feedback {
        Feedback::None => out.push(0),
        Feedback::Done => out.push(1),
        Feedback::Bumped(c) => {
            out.push(2);
            out.extend_from_slice(&map(c).to_le_bytes());
        }
    }
    crate::trace::put_opt_cell(out, b.waiting_for.map(map));
    let decides = matches!(b.status, Status::Active | Status::Paused { .. });
    ctrl.encode_memory_at(&b.mem, decides.then_some(t), out);
}

/// The fault choices of a tick: every set of events on distinct bots, at most `budget` of
/// them, none a no-op (a crash of a crashed bot, a pause of a bot that is not active, any
/// fault of a removed bot). The empty set comes first.
pub fn fault_choices<M>(
    st: &State<M>,
    budget: u32,
    kinds: FaultKinds,
) -> Vec<Vec<(BotId, FaultKind)>> {
    let mut out = vec![Vec::new()];
    if budget == 0 {
        return out;
    }
    let singles: Vec<(BotId, FaultKind)> = st
        .bots
        .iter()
        .enumerate()
        .flat_map(|(i, b)| FAULT_KINDS.iter().map(move |&k| (i as BotId, b, k)))
        .filter(|&(_, _, k)| kinds.allows(k))
        .filter(|(_, b, k)| match (b.status, k) {
            (Status::Removed, _) => false,
            (Status::Crashed, FaultKind::Crash) => false,
            (s, FaultKind::Pause(_)) => s == Status::Active,
            _ => true,
        })
        .map(|(i, _, k)| (i, k))
        .collect();
    // Sets by increasing size, each in lexicographic order of (bot, kind) lists.
    let mut level: Vec<(usize, Vec<(BotId, FaultKind)>)> = vec![(0, Vec::new())];
    for _ in 0..budget {
        let mut next = Vec::new();
        for (from, set) in &level {
            for (j, &(b, k)) in singles.iter().enumerate().skip(*from) {
                if set.last().is_some_and(|&(lb, _)| lb >= b) {
                    continue;
                }
                let mut s = set.clone();
                s.push((b, k));
                next.push((j + 1, s));
            }
        }
        if next.is_empty() {
            break;
        }
        out.extend(next.iter().map(|(_, s)| s.clone()));
        level = next;
    }
    out
}

/// The activation orders of a tick over `active` (ascending ids), in lexicographic order;
/// with `independent`, only the lexicographically least order of each class of orders
/// that differ by swapping independent bots (see `reduce.rs`).
pub fn orders(
    active: &[BotId],
    space: ScheduleSpace,
    independent: Option<&dyn Fn(BotId, BotId) -> bool>,
) -> Vec<Vec<BotId>> {
    let mut out = Vec::new();
    let mut cur = Vec::with_capacity(active.len());
    let mut used = vec![false; active.len()];
    fn rec(
        active: &[BotId],
        space: ScheduleSpace,
        ind: Option<&dyn Fn(BotId, BotId) -> bool>,
        cur: &mut Vec<BotId>,
        used: &mut [bool],
        out: &mut Vec<Vec<BotId>>,
    ) {
        if space == ScheduleSpace::Subsets || cur.len() == active.len() {
            out.push(cur.clone());
        }
        if cur.len() == active.len() {
            return;
        }
        for (i, &b) in active.iter().enumerate() {
            if used[i] {
                continue;
            }
            // Canonical: b may not be moved before a larger bot it commutes with all the
            // way back (the lexicographic normal form of a trace).
            if let Some(ind) = ind {
                let mut bad = false;
                for &a in cur.iter().rev() {
                    if !ind(a, b) {
                        break;
                    }
                    if a > b {
                        bad = true;
                        break;
                    }
                }
                if bad {
                    continue;
                }
            }
            used[i] = true;
            cur.push(b);
            rec(active, space, ind, cur, used, out);
            cur.pop();
            used[i] = false;
        }
    }
    rec(active, space, independent, &mut cur, &mut used, &mut out);
    out
}

/// One successor: the decision, the state after it and what happened.
pub struct Succ<M> {
    /// The decision taken.
    pub decision: Decision,
    /// The state it leads to.
    pub node: Node<M>,
    /// The tick's events.
    pub events: Vec<Event>,
}

/// Options of the successor function.
#[derive(Clone, Copy, Debug)]
pub struct Space {
    /// The orders a tick may have.
    pub schedule: ScheduleSpace,
    /// Partial-order reduction.
    pub por: bool,
    /// How drops are judged.
    pub check: CheckMode,
    /// The fault kinds placed.
    pub kinds: FaultKinds,
    /// The initial state's world passed the oracle's full check: every state reached
    /// without a violation is then sound as well, and each successor is judged by an
    /// oracle that may take the fast path from its first drop ([`Oracle::set_sound`]).
    /// The verdicts are the same either way; only the cost differs.
    pub root_sound: bool,
}

/// Readies the judge of one successor: a new run's, and sound from the start if the
/// search's root was ([`Space::root_sound`]).
fn judge_afresh(oracle: &mut Oracle, space: &Space) {
    oracle.reset(space.check);
    oracle.set_sound(space.root_sound);
}

/// Every successor of `node`, in the canonical decision order (fault sets, then orders),
/// with the tick's events (for rebuilding traces).
pub fn successors<C: Controller>(
    ctrl: &C,
    node: &Node<C::Memory>,
    space: &Space,
) -> Vec<Succ<C::Memory>> {
    let mut out = Vec::new();
    let mut work = Work::default();
    each_successor(
        ctrl,
        node.clone(),
        space,
        &mut work,
        &mut |decision, node, events, _| {
            out.push(Succ {
                decision: decision.clone(),
                node,
                events: events.to_vec(),
            });
            true
        },
    );
    out
}

/// What [`each_successor`] calls with each successor: the decision, the state, the tick's
/// events, and the spare states (where a successor that is not kept may be put back, see
/// [`Spares::spend`]); it returns whether to go on.
pub type OnSuccessor<'a, M> = dyn FnMut(&Decision, Node<M>, &[Event], &mut Spares<M>) -> bool + 'a;

/// The most spent states kept for reuse. A breadth-first level spends its duplicates in
/// bursts and keeps its new states in bursts, so a small pool drops states that a fresh
/// clone then replaces: with 8, sq4 (`--schedule subsets --faults 1`) dropped 45,000 and
/// cloned 45,000 afresh (4.3 % of its instructions more than with 64; 256 saves 0.6 %
/// more, for a pool four times the size).
const SPARES: usize = 64;

/// The answers of a pure function of a small key, looked up once per expanded state and
/// never iterated (so the hasher decides nothing): foldhash with its fixed seed, since std's
/// SipHash cost 160 instructions a lookup, 1.7 % of sq4's.
type Memo<K, V> = std::collections::HashMap<K, V, foldhash::fast::FixedState>;

/// Scratch space of the successor function, one per search (per worker with threads): spent
/// states kept for their allocations, the activation orders of each set of active bots,
/// and the tick's buffers. None of it is part of any state: a successor made from a spare
/// equals the clone it replaces (checked in debug builds).
pub struct Work<M> {
    /// Spent states.
    pub spares: Spares<M>,
    /// Without partial-order reduction, the orders over a set of active bots depend on the
    /// set alone (and the schedule space, fixed per search): by bit mask of the set.
    orders: Memo<u64, Vec<Vec<BotId>>>,
    decision: Decision,
    plan: Vec<FaultEvent>,
    /// The tick's events: the faults', then each order's on top of its prefix's.
    ev: Vec<Event>,
    active: Vec<BotId>,
    /// With partial-order reduction, the orders depend on the set of active bots and on
    /// which pairs of them are independent this tick, nothing else: by (bit mask of the set,
    /// [`super::reduce::Regions::pair_mask`]).
    por_orders: Memo<(u64, u64), Vec<Vec<BotId>>>,
    /// The regions of the state being expanded (buffers reused from state to state).
    regions: super::reduce::Regions,
    /// The judge of every successor, reset before each (it keeps only buffers).
    oracle: Oracle,
    /// The fault choices depend only on the budget and on which bots are removed, crashed
    /// or active: by (budget, two bits per bot), for up to 32 bots.
    choices: Memo<(u32, u64), Vec<FaultSet>>,
    /// The states after the prefixes of a tick's order still to be continued (see
    /// [`each_successor`]), reused from tick to tick.
    path: Vec<Mid<M>>,
}

/// A state in the middle of a tick, after the first `depth` activations of an order.
struct Mid<M> {
    depth: usize,
    state: Box<State<M>>,
    so_far: TickSoFar,
    /// The judge's [`Oracle::sound`] after those activations.
    sound: bool,
    /// How many of the tick's events (faults included) there were then.
    events: usize,
}

/// Goes on from the state at the top of `path`: a copy of it if a later order still
/// needs it, else the state itself, taken off; with the tick's events and the judge put
/// back as they were after it.
fn resume<M: Clone + PartialEq + std::fmt::Debug>(
    path: &mut Vec<Mid<M>>,
    needed: impl Fn(usize) -> bool,
    spares: &mut Spares<M>,
    ev: &mut Vec<Event>,
    oracle: &mut Oracle,
) -> Mid<M> {
    let top = path.last().expect("the path holds a prefix of every order");
    let m = if needed(top.depth) {
        Mid {
            state: spares.copy(&top.state),
            ..*top
        }
    } else {
        path.pop().expect("not empty")
    };
    ev.truncate(m.events);
    oracle.set_sound(m.sound);
    m
}

/// How many leading activations two orders share.
fn shared_prefix(a: &[BotId], b: &[BotId]) -> usize {
    a.iter().zip(b).take_while(|(x, y)| x == y).count()
}

impl<M> Default for Work<M> {
    fn default() -> Self {
        Work {
            spares: Spares::default(),
            orders: Default::default(),
            por_orders: Default::default(),
            regions: Default::default(),
            decision: Decision {
                faults: Vec::new(),
                order: Vec::new(),
            },
            plan: Vec::new(),
            ev: Vec::new(),
            active: Vec::new(),
            oracle: Oracle::default(),
            choices: Default::default(),
            path: Vec::new(),
        }
    }
}

/// The most shed search buffers and tick buffers kept for reuse, of each kind.
const SPARE_BUFFERS: usize = 4 * SPARES;

/// States no longer needed, kept for their allocations (at most `SPARES` times the pool's
/// scale), and the buffers that [`shed`] took out of states waiting in a level (at most
/// `SPARE_BUFFERS` times the scale, of each kind), for the states expanded next.
pub struct Spares<M> {
    /// Boxed as nodes hold them, so that a state goes back into a node without a move.
    #[allow(clippy::vec_box)]
    states: Vec<Box<State<M>>>,
    #[allow(clippy::vec_box)]
    scratches: Vec<Box<crate::controller::nav::Scratch>>,
    buffers: Vec<engine::Buffers>,
    scale: usize,
}

impl<M> Default for Spares<M> {
    fn default() -> Self {
        Spares::scaled(1)
    }
}

impl<M> Spares<M> {
    /// A pool `scale` times the usual size, for the threaded search: its booking thread
    /// holds what a batch's bookings drop and shed until it hands them to the workers, and
    /// a worker gets them only after its batch.
    pub fn scaled(scale: usize) -> Self {
        Spares {
            states: Vec::new(),
            scratches: Vec::new(),
            buffers: Vec::new(),
            scale: scale.max(1),
        }
    }

    fn state_cap(&self) -> usize {
        SPARES * self.scale
    }

    fn buffer_cap(&self) -> usize {
        SPARE_BUFFERS * self.scale
    }

    /// Moves a `1/parts` share (rounded up) of these spares into `to`, as far as its caps
    /// allow: the threaded search hands what its booking thread was given back to the
    /// workers, which are the ones that copy states and run searches.
    pub fn share(&mut self, to: &mut Spares<M>, parts: usize) {
        fn take<T>(from: &mut Vec<T>, to: &mut Vec<T>, parts: usize, cap: usize) {
            let n = from
                .len()
                .div_ceil(parts.max(1))
                .min(cap.saturating_sub(to.len()));
            to.extend(from.drain(from.len() - n..));
        }
        let (states, buffers) = (to.state_cap(), to.buffer_cap());
        take(&mut self.states, &mut to.states, parts, states);
        take(&mut self.scratches, &mut to.scratches, parts, buffers);
        take(&mut self.buffers, &mut to.buffers, parts, buffers);
    }
}

impl<M: Clone> Spares<M> {
    /// Keeps a state that is no longer needed, for the allocations of its next use.
    pub fn spend(&mut self, st: Box<State<M>>) {
        if self.states.len() < self.state_cap() {
            self.states.push(st);
        }
    }

    /// Gives a state about to be expanded buffers that [`shed`] took from others, where it
    /// has none: its bots' next searches and its tick then allocate nothing. No decision
    /// reads them ([`Controller::refit_memory`]'s contract; the tick's buffers hold
    /// nothing between ticks).
    pub fn refit<C: Controller<Memory = M>>(&mut self, ctrl: &C, st: &mut State<M>) {
        if st.buffers.is_bare() {
            if let Some(b) = self.buffers.pop() {
                st.buffers = b;
            }
        }
        for b in &mut st.bots {
            let Some(s) = self.scratches.pop() else {
                return;
            };
            if let Some(back) = ctrl.refit_memory(&mut b.mem, s) {
                self.scratches.push(back);
            }
        }
    }

    /// A copy of `src`, in a spare state's allocations when there is one.
    fn copy(&mut self, src: &State<M>) -> Box<State<M>>
    where
        M: PartialEq + std::fmt::Debug,
    {
        match self.states.pop() {
            None => Box::new(src.clone()),
            Some(mut st) => {
                copy_state(&mut st, src);
                debug_assert_eq!(*st, *src, "a copied state differs from its source");
                st
            }
        }
    }
}

/// Makes `dst` equal to `src` as `src.clone()` would (the engine's buffers, which hold
/// nothing between ticks, are kept), reusing `dst`'s allocations where the fields allow
/// (`clone_from`). The destructuring names every field, so a field added to [`State`] or
/// [`Bot`] fails to compile here instead of going uncopied.
fn copy_state<M: Clone>(dst: &mut State<M>, src: &State<M>) {
    let State {
        tick,
        world,
        bots,
        radius,
        max_ticks,
        bounds,
        loaded,
        lost,
        last_progress,
        last_drop,
        cycle,
        outcome,
        buffers: _,
        history,
    } = src;
    dst.tick = *tick;
    dst.world.clone_from(world);
    if dst.bots.len() == bots.len() {
        for (d, s) in dst.bots.iter_mut().zip(bots) {
            copy_bot(d, s);
        }
    } else {
        dst.bots.clone_from(bots);
    }
    dst.radius = *radius;
    dst.max_ticks = *max_ticks;
    dst.bounds.clone_from(bounds);
    dst.loaded = *loaded;
    dst.lost = *lost;
    dst.last_progress = *last_progress;
    dst.last_drop = *last_drop;
    dst.cycle.clone_from(cycle);
    dst.outcome.clone_from(outcome);
    dst.history.clone_from(history);
}

fn copy_bot<M: Clone>(dst: &mut Bot<M>, src: &Bot<M>) {
    let Bot {
        at,
        carrying,
        status,
        blind_until,
        known,
        known_count,
        known_digest,
        feedback,
        waiting_for,
        stats,
        mem,
        sensed: _,
    } = src;
    dst.at = *at;
    dst.carrying = *carrying;
    dst.status = *status;
    dst.blind_until = *blind_until;
    dst.known.clone_from(known);
    dst.known_count = *known_count;
    dst.known_digest = *known_digest;
    dst.feedback = *feedback;
    dst.waiting_for = *waiting_for;
    dst.stats.clone_from(stats);
    dst.mem.clone_from(mem);
    // As a clone does: the copy senses in full once.
    dst.sensed = Default::default();
}

/// One tick's fault events (bot, kind).
type FaultSet = Vec<(BotId, FaultKind)>;

/// What [`fault_choices`] reads of a state: two bits per bot (removed, crashed, active,
/// other), if there are at most 32 bots.
fn fault_class<M>(st: &State<M>) -> Option<u64> {
    (st.bots.len() <= 32).then(|| {
        st.bots.iter().enumerate().fold(0u64, |m, (i, b)| {
            let c = match b.status {
                Status::Removed => 0u64,
                Status::Crashed => 1,
                Status::Active => 2,
                _ => 3,
            };
            m | c << (2 * i)
        })
    })
}

/// The bit mask of a set of bot ids, if every id is below 64.
fn mask(ids: &[BotId]) -> Option<u64> {
    ids.iter()
        .try_fold(0u64, |m, &b| (b < 64).then(|| m | 1 << b))
}

/// Calls `f` with every successor of `node` in the canonical decision order (fault sets,
/// then orders), handing over each successor state and its tick's events (a buffer reused
/// from one successor to the next). `f` returns whether to go on.
///
/// `node` is consumed: its state becomes the last successor instead of being copied once
/// more (the others are copies, made in spare states when `work` has some). That is the
/// same as the engine's own runs, where a bot's memory, search buffers included, goes on
/// from tick to tick; a clone starts with empty buffers, which decide nothing either way
/// (`nav::Scratch`). Returns the number of successors visited.
pub fn each_successor<C: Controller>(
    ctrl: &C,
    node: Node<C::Memory>,
    space: &Space,
    work: &mut Work<C::Memory>,
    f: &mut OnSuccessor<'_, C::Memory>,
) -> usize {
    if node.state.outcome.is_some() {
        return 0;
    }
    let t = node.state.tick;
    let computed;
    let choices: &[FaultSet] = match fault_class(&node.state) {
        Some(c) => work
            .choices
            .entry((node.faults_left, c))
            .or_insert_with(|| fault_choices(&node.state, node.faults_left, space.kinds)),
        None => {
            computed = fault_choices(&node.state, node.faults_left, space.kinds);
            &computed
        }
    };
    let last_choice = choices.len() - 1;
    let faults_left = node.faults_left;
    let mut state = node.state;
    work.spares.refit(ctrl, &mut state);
    let mut parent = Some(state);
    let mut ev = std::mem::take(&mut work.ev);
    let mut active = std::mem::take(&mut work.active);
    let mut plan = std::mem::take(&mut work.plan);
    let mut decision = std::mem::replace(
        &mut work.decision,
        Decision {
            faults: Vec::new(),
            order: Vec::new(),
        },
    );
    let mut n = 0;
    'choices: for (ci, faults) in choices.iter().enumerate() {
        plan.clear();
        plan.extend(
            faults
                .iter()
                .map(|&(bot, kind)| FaultEvent { tick: t, bot, kind }),
        );
        let mut after = if ci == last_choice {
            parent
                .take()
                .expect("the parent is taken by its last fault choice only")
        } else {
            work.spares.copy(parent.as_ref().expect("not yet taken"))
        };
        ev.clear();
        judge_afresh(&mut work.oracle, space);
        engine::begin_tick(&mut after, &plan, &mut ev, &mut work.oracle);
        let left = faults_left - faults.len() as u32;
        decision.faults.clone_from(faults);
        if after.outcome.is_some() {
            n += 1;
            decision.order.clear();
            let go = f(
                &decision,
                Node {
                    state: after,
                    faults_left: left,
                },
                &ev,
                &mut work.spares,
            );
            if !go {
                break 'choices;
            }
            continue;
        }
        after.active_ids_into(&mut active);
        let computed;
        let all: &[Vec<BotId>] = match (space.por, mask(&active)) {
            (false, Some(m)) => work
                .orders
                .entry(m)
                .or_insert_with(|| orders(&active, space.schedule, None)),
            (false, None) => {
                computed = orders(&active, space.schedule, None);
                &computed
            }
            (true, m) => {
                let r = &mut work.regions;
                r.refill(&after, &active);
                let ind = |a: BotId, b: BotId| r.independent(a, b);
                match m.zip(r.pair_mask(&active)) {
                    Some(k) => work
                        .por_orders
                        .entry(k)
                        .or_insert_with(|| orders(&active, space.schedule, Some(&ind))),
                    None => {
                        computed = orders(&active, space.schedule, Some(&ind));
                        &computed
                    }
                }
            }
        };
        // The orders come in lexicographic order, each prefix before its extensions
        // (`orders`): the preorder of a tree of activations. So a state after a prefix is
        // continued by every order that shares it, instead of each order activating its
        // bots from the start of the tick: under `subsets` with 3 bots, 15 activations
        // instead of 33. `path` holds the states after the prefixes of `order` that a
        // later order shares (each with its depth, what the tick had done, the judge's
        // soundness and how many of `ev` were its events); every other state is moved on
        // rather than copied. The successors, their states and their order are the same
        // as activating each order afresh: an activation reads only the state, the tick so
        // far and the judge's soundness, and copies decide as the originals do.
        let mut path = std::mem::take(&mut work.path);
        path.clear();
        // The judge goes on from the faults, as a run's does.
        path.push(Mid {
            depth: 0,
            state: after,
            so_far: TickSoFar::default(),
            sound: work.oracle.sound(),
            events: ev.len(),
        });
        for (oi, order) in all.iter().enumerate() {
            // How much of this order the next one shares; `None` if it shares nothing,
            // not even the start of the tick (there is no next).
            let keep = all.get(oi + 1).map(|next| shared_prefix(order, next));
            let needed = |depth: usize| keep.is_some_and(|k| depth <= k);
            while path.last().expect("a prefix of every order").depth < order.len() {
                let mut m = resume(
                    &mut path,
                    needed,
                    &mut work.spares,
                    &mut ev,
                    &mut work.oracle,
                );
                // The states after the prefixes no later order shares are not kept, so
                // the activations up to the next state that is (or to the order's end) run
                // in one go. (`needed` holds up to a depth and not beyond.)
                let end = if needed(m.depth + 1) {
                    m.depth + 1
                } else {
                    order.len()
                };
                engine::activations(
                    ctrl,
                    &mut m.state,
                    &order[m.depth..end],
                    &mut ev,
                    &mut work.oracle,
                    &mut m.so_far,
                );
                m.depth = end;
                m.sound = work.oracle.sound();
                m.events = ev.len();
                path.push(m);
            }
            let mut m = resume(
                &mut path,
                needed,
                &mut work.spares,
                &mut ev,
                &mut work.oracle,
            );
            if m.state.outcome.is_none() {
                engine::end_tick(&mut m.state, m.so_far, &mut work.oracle);
            }
            n += 1;
            decision.order.clone_from(order);
            let go = f(
                &decision,
                Node {
                    state: m.state,
                    faults_left: left,
                },
                &ev,
                &mut work.spares,
            );
            while path.last().is_some_and(|m| !needed(m.depth)) {
                work.spares.spend(path.pop().expect("not empty").state);
            }
            if !go {
                for m in path.drain(..) {
                    work.spares.spend(m.state);
                }
                work.path = path;
                break 'choices;
            }
        }
        work.path = path;
    }
    work.ev = ev;
    work.active = active;
    work.plan = plan;
    work.decision = decision;
    n
}
