//! Traces: a run recorded so that anyone can get it back exactly.
//!
//! A trace is self-contained: the whole scenario (not a path), the controller's spec (its
//! name and options, [`Controller::spec`]), the seed, every tick's activation order and events, the
//! fault plan, the outcome, and a fingerprint of the run state after every tick.
//!
//! File layout (all integers little-endian):
//!
//! | bytes | content |
//! |---|---|
//! | 8 | magic `SWMCHK\x00\x01` |
//! | 4 | format version (`FORMAT_VERSION`) |
//! | 2 + n | crate version that wrote it, length-prefixed UTF-8 |
//! | 8 + n | payload length, then the payload: [`Trace`] in bincode 2 standard encoding |
//! | 8 | xxh3-64 of every byte before it |
//!
//! **Fingerprints** are xxh3-64 (a fixed, documented algorithm; never std's hasher) of a
//! canonical encoding of the state's dynamic part (see [`fingerprint_cached`]): tick,
//! counters, a digest of the blocks, then per bot its cell, block, status, blindness, a
//! digest of its map, feedback, declared wait, counters and controller memory, then the
//! wait-for cycle and the outcome. The arena is
//! static and lives in the scenario, and cell occupancy follows from the bots, so neither is
//! hashed again every tick.

pub mod jsonl;
pub mod replay;
pub mod spool;
pub mod validate;
pub mod wire;

use crate::controller::Controller;
use crate::engine::{Event, Outcome, Sim, State};
use crate::fault::FaultPlan;
use crate::oracle::CheckMode;
use crate::scenario::Scenario;
use crate::schedule::Schedule;
use crate::world::BotId;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use xxhash_rust::xxh3::xxh3_64;

/// The first bytes of every trace file.
pub const MAGIC: [u8; 8] = *b"SWMCHK\x00\x01";
/// Bumped whenever the payload's layout or the fingerprint changes; readers refuse both
/// newer and older files (version 2: controller specs with options, the scenario's
/// controller, rule counters in the fingerprint; version 3: each map in the fingerprint by
/// its kept digest, [`crate::engine::map_term`], and `paper`'s directed path search).
pub const FORMAT_VERSION: u32 = 3;
/// Largest payload a reader accepts, so a hostile length cannot make it allocate gigabytes.
pub const MAX_PAYLOAD: u64 = 1 << 32;

/// One tick as it happened, borrowed from a [`Ticks`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct TickRef<'a> {
    /// The schedule's decision: who acted, in order.
    pub order: &'a [BotId],
    /// What took effect, in order (faults first).
    pub events: &'a [Event],
    /// [`fingerprint`] of the state after the tick.
    pub fingerprint: u64,
}

/// Every tick of a run, stored flat (all orders in one list, all events in another, with
/// the end of each tick's slice), so recording a tick allocates nothing.
#[derive(Clone, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Ticks {
    orders: Vec<BotId>,
    order_ends: Vec<u32>,
    events: Vec<Event>,
    event_ends: Vec<u32>,
    fingerprints: Vec<u64>,
}

impl Ticks {
    /// Ticks recorded.
    pub fn len(&self) -> usize {
        self.fingerprints.len()
    }
    /// Whether no tick is recorded.
    pub fn is_empty(&self) -> bool {
        self.fingerprints.is_empty()
    }
    /// Appends one tick.
    pub fn push(&mut self, order: &[BotId], events: &[Event], fingerprint: u64) {
        self.orders.extend_from_slice(order);
        self.order_ends.push(self.orders.len() as u32);
        self.events.extend_from_slice(events);
        self.event_ends.push(self.events.len() as u32);
        self.fingerprints.push(fingerprint);
    }
    fn range(ends: &[u32], t: usize) -> std::ops::Range<usize> {
        let start = if t == 0 { 0 } else { ends[t - 1] as usize };
        start..ends[t] as usize
    }
    /// Tick `t`, if recorded.
    pub fn get(&self, t: usize) -> Option<TickRef<'_>> {
        (t < self.len()).then(|| TickRef {
            order: &self.orders[Self::range(&self.order_ends, t)],
            events: &self.events[Self::range(&self.event_ends, t)],
            fingerprint: self.fingerprints[t],
        })
    }
    /// Every tick, in order.
    pub fn iter(&self) -> impl Iterator<Item = TickRef<'_>> + '_ {
        (0..self.len()).map(|t| self.get(t).expect("in range"))
    }
    /// Keeps the first `n` ticks.
    pub fn truncate(&mut self, n: usize) {
        if n >= self.len() {
            return;
        }
        self.orders.truncate(Self::range(&self.order_ends, n).start);
        self.events.truncate(Self::range(&self.event_ends, n).start);
        self.order_ends.truncate(n);
        self.event_ends.truncate(n);
        self.fingerprints.truncate(n);
    }
    /// Tick `t`'s order, to edit (tests of divergence, shrinking).
    pub fn order_mut(&mut self, t: usize) -> &mut [BotId] {
        let r = Self::range(&self.order_ends, t);
        &mut self.orders[r]
    }
    /// Tick `t`'s fingerprint, to change (tests of divergence).
    pub fn fingerprint_mut(&mut self, t: usize) -> &mut u64 {
        &mut self.fingerprints[t]
    }
    /// Whether the stored slices are consistent (a decoded file could say otherwise).
    fn well_formed(&self) -> bool {
        let n = self.fingerprints.len();
        let monotone = |ends: &[u32], len: usize| {
            ends.windows(2).all(|w| w[0] <= w[1])
                && ends.last().map_or(len == 0, |&e| e as usize == len)
        };
        self.order_ends.len() == n
            && self.event_ends.len() == n
            && monotone(&self.order_ends, self.orders.len())
            && monotone(&self.event_ends, self.events.len())
    }
}

/// A recorded run.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Trace {
    /// The whole scenario.
    pub scenario: Scenario,
    /// The controller's spec, as the registry parses it back.
    pub controller: String,
    /// The run's seed.
    pub seed: u64,
    /// How the schedule was made (for people; replay uses the recorded orders).
    pub schedule: String,
    /// How drops were judged.
    pub check: CheckMode,
    /// The fault plan.
    pub faults: FaultPlan,
    /// Fingerprint of the state at tick 0, before anything happened.
    pub initial: u64,
    /// Every tick: order, events, fingerprint.
    pub ticks: Ticks,
    /// How the run ended.
    pub outcome: Outcome,
}

/// Appends a bit set as its length and its words, each a little-endian u64.
fn put_bits(out: &mut Vec<u8>, bits: &fixedbitset::FixedBitSet) {
    out.extend_from_slice(&(bits.len() as u64).to_le_bytes());
    let words = bits.as_slice();
    // On 64-bit little-endian machines the words already are that encoding: copy them.
    #[cfg(all(target_endian = "little", target_pointer_width = "64"))]
    out.extend_from_slice(bytemuck::cast_slice::<usize, u8>(words));
    #[cfg(not(all(target_endian = "little", target_pointer_width = "64")))]
    for &w in words {
        out.extend_from_slice(&(w as u64).to_le_bytes());
    }
}

/// Appends cells as a u32 count and little-endian u32s.
pub fn put_cells(out: &mut Vec<u8>, cells: &[crate::world::CellId]) {
    out.extend_from_slice(&(cells.len() as u32).to_le_bytes());
    #[cfg(target_endian = "little")]
    out.extend_from_slice(bytemuck::cast_slice::<u32, u8>(cells));
    #[cfg(not(target_endian = "little"))]
    for c in cells {
        out.extend_from_slice(&c.to_le_bytes());
    }
}

/// Appends an optional cell as a tag byte and, if present, a little-endian u32.
pub fn put_opt_cell(out: &mut Vec<u8>, c: Option<crate::world::CellId>) {
    match c {
        None => out.push(0),
        Some(c) => {
            out.push(1);
            out.extend_from_slice(&c.to_le_bytes());
        }
    }
}

/// xxh3-64 of a bit set's encoding (its length and its words as little-endian u64s).
fn bits_digest(bits: &fixedbitset::FixedBitSet, scratch: &mut Vec<u8>) -> u64 {
    scratch.clear();
    put_bits(scratch, bits);
    xxh3_64(scratch)
}

/// The digest of the blocks, a bit set that only grows during a run, keyed by its
/// population count: within one run a count names one content, so a digest can be reused
/// until the count changes. Only a recorder uses it; replay recomputes every digest, so it
/// checks the recording without trusting this. (Each bot's map needs no cache: the engine
/// keeps its digest as it grows.)
#[derive(Default)]
pub struct DigestCache {
    blocks: Option<(u32, u64)>,
    scratch: Vec<u8>,
}

/// The fingerprint of a run state (see the module docs for what it covers), without a cache.
pub fn fingerprint<C: Controller>(ctrl: &C, st: &State<C::Memory>, buf: &mut Vec<u8>) -> u64 {
    fingerprint_cached(ctrl, st, buf, &mut DigestCache::default())
}

/// The fingerprint, reusing digests of unchanged bit sets from `cache`. The encoding is
/// written by hand — fixed-width little-endian integers; the blocks and each map as the
/// xxh3-64 digest of their words; the controller's memory by [`Controller::encode_memory`]
/// — because it runs after every tick of every recorded run and must cost little next to
/// the tick itself. `buf` is scratch space reused across calls.
pub fn fingerprint_cached<C: Controller>(
    ctrl: &C,
    st: &State<C::Memory>,
    buf: &mut Vec<u8>,
    cache: &mut DigestCache,
) -> u64 {
    use crate::controller::Feedback;
    use crate::engine::Status;
    buf.clear();
    for v in [st.tick, st.loaded, st.lost, st.last_progress, st.last_drop] {
        buf.extend_from_slice(&v.to_le_bytes());
    }
    let placed = st.world.placed();
    let blocks = match cache.blocks {
        Some((n, d)) if n == placed => d,
        _ => bits_digest(st.world.blocks(), &mut cache.scratch),
    };
    cache.blocks = Some((placed, blocks));
    buf.extend_from_slice(&blocks.to_le_bytes());
    buf.extend_from_slice(&(st.bots.len() as u64).to_le_bytes());
    for b in &st.bots {
        // The fixed-width part in a stack array, appended at once: one capacity check
        // instead of forty (this runs for every bot after every recorded tick).
        let mut fixed = [0u8; BOT_FIXED_MAX];
        let mut at = 0;
        let mut put = |bytes: &[u8]| {
            fixed[at..at + bytes.len()].copy_from_slice(bytes);
            at += bytes.len();
        };
        put(&b.at.to_le_bytes());
        let (tag, until) = match b.status {
            Status::Active => (0u8, 0u64),
            Status::Finished => (1, 0),
            Status::Paused { until } => (2, until),
            Status::Crashed => (3, 0),
            Status::Removed => (4, 0),
        };
        put(&[u8::from(b.carrying), tag]);
        put(&until.to_le_bytes());
        put(&b.blind_until.to_le_bytes());
        put(&b.known_count.to_le_bytes());
        put(&b.known_digest.to_le_bytes());
        match b.feedback {
            Feedback::None => put(&[0]),
            Feedback::Done => put(&[1]),
            Feedback::Bumped(c) => {
                put(&[2]);
                put(&c.to_le_bytes());
            }
        }
        match b.waiting_for {
            None => put(&[0]),
            Some(c) => {
                put(&[1]);
                put(&c.to_le_bytes());
            }
        }
        let s = &b.stats;
        for v in [
            s.activations,
            s.moves,
            s.bumps,
            s.loads,
            s.drops,
            s.replans,
            s.waits,
        ] {
            put(&v.to_le_bytes());
        }
        for v in s.tally {
            put(&v.to_le_bytes());
        }
        buf.extend_from_slice(&fixed[..at]);
        ctrl.encode_memory(&b.mem, buf);
    }
    // Rare and small: the wait-for cycle and the outcome, through serde.
    let cfg = bincode::config::standard();
    bincode::serde::encode_into_std_write((&st.cycle, &st.outcome), buf, cfg)
        .expect("writing to a Vec cannot fail");
    xxh3_64(buf)
}

/// The most bytes of a bot's fixed-width part of the fingerprint: cell, carrying, status tag,
/// pause end, blind end, map count, map digest, feedback, waiting-for, seven counters and
/// the tallies.
const BOT_FIXED_MAX: usize =
    4 + 1 + 1 + 8 + 8 + 4 + 8 + 5 + 5 + 7 * 8 + 8 * crate::controller::MAX_TALLIES;

/// Records the ticks of a run as they happen.
pub struct Recorder {
    /// The ticks recorded so far.
    pub ticks: Ticks,
    initial: u64,
    buf: Vec<u8>,
    cache: DigestCache,
}

impl Recorder {
    /// Starts recording from the initial state.
    pub fn new<C: Controller>(ctrl: &C, start: &State<C::Memory>) -> Self {
        let mut buf = Vec::new();
        let mut cache = DigestCache::default();
        let initial = fingerprint_cached(ctrl, start, &mut buf, &mut cache);
        Recorder {
            ticks: Ticks::default(),
            initial,
            buf,
            cache,
        }
    }

    /// Records one tick.
    pub fn tick<C: Controller>(
        &mut self,
        ctrl: &C,
        order: &[BotId],
        events: &[Event],
        after: &State<C::Memory>,
    ) {
        let fingerprint = fingerprint_cached(ctrl, after, &mut self.buf, &mut self.cache);
        self.ticks.push(order, events, fingerprint);
    }

    /// The finished trace.
    pub fn finish<C: Controller>(
        self,
        sim: &Sim<'_, C>,
        scenario: &Scenario,
        seed: u64,
        schedule: String,
    ) -> Trace {
        Trace {
            scenario: scenario.clone(),
            controller: sim.ctrl.spec(),
            seed,
            schedule,
            check: sim.oracle.mode,
            faults: sim.faults.clone(),
            initial: self.initial,
            ticks: self.ticks,
            outcome: sim.state.outcome.clone().unwrap_or(Outcome::Timeout),
        }
    }
}

/// Runs a scenario to its end while recording it.
pub fn record<'a, C: Controller>(
    ctrl: &'a C,
    scenario: &Scenario,
    schedule: Box<dyn Schedule + 'a>,
    faults: FaultPlan,
    seed: u64,
    check: CheckMode,
) -> (State<C::Memory>, Trace) {
    let name = schedule.name();
    let mut sim = Sim::new(ctrl, scenario, schedule, faults, seed);
    sim.oracle = crate::oracle::Oracle::new(check);
    let mut rec = Recorder::new(ctrl, &sim.state);
    let mut events = Vec::new();
    while sim.state.outcome.is_none() {
        events.clear();
        let order = sim.tick(&mut events).to_vec();
        rec.tick(ctrl, &order, &events, &sim.state);
    }
    let trace = rec.finish(&sim, scenario, seed, name);
    (sim.state, trace)
}

/// Runs a scenario to its end and records it only if it failed: what a campaign needs,
/// which saves failing runs and throws the others away. Fingerprinting every tick costs a
/// recorded run about a quarter to a third of its instructions, so the first run records
/// nothing; a failing one is run again from the start with the recorder. A run is a
/// function of its inputs, so the second run is the first; its end state must equal the
/// first's, else this is an error saying the run was not deterministic, never a trace of
/// some other run. `schedule` makes the same schedule afresh for each run.
pub fn record_failing<C: Controller>(
    ctrl: &C,
    scenario: &Scenario,
    schedule: &dyn Fn() -> Box<dyn Schedule>,
    faults: FaultPlan,
    seed: u64,
    check: CheckMode,
) -> Result<(State<C::Memory>, Option<Trace>), String> {
    let mut sim = Sim::new(ctrl, scenario, schedule(), faults.clone(), seed);
    sim.oracle = crate::oracle::Oracle::new(check);
    if !sim.run(|_, _| {}).is_failure() {
        return Ok((sim.state, None));
    }
    let (again, trace) = record(ctrl, scenario, schedule(), faults, seed, check);
    if again != sim.state {
        return Err(not_deterministic(&scenario.name, seed, &sim.state, &again));
    }
    Ok((again, Some(trace)))
}

/// The error of a failing run whose re-run, to record it, ended elsewhere.
pub fn not_deterministic<M>(name: &str, seed: u64, first: &State<M>, again: &State<M>) -> String {
    let end = |s: &State<M>| {
        format!(
            "{} at tick {}",
            s.outcome.as_ref().map_or("none", |o| o.name()),
            s.tick
        )
    };
    format!(
        "{name} seed {seed}: the run is not deterministic: it failed ({}), and its re-run to \
         record it ended in another state ({}); please report this with the scenario",
        end(first),
        end(again)
    )
}

/// Why bytes are not a trace. Each renders as one line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DecodeError {
    /// Not a trace file at all.
    NotATrace(String),
    /// Written by a newer swarmcheck.
    NewerFormat(u32),
    /// Written by an older swarmcheck whose format this one no longer reads.
    OlderFormat(u32),
    /// The file ends early.
    Truncated {
        /// Bytes the content needs.
        need: u64,
        /// Bytes there are.
        have: u64,
    },
    /// The checksum does not match: the file is damaged.
    Checksum,
    /// The checksum is right but the content is inconsistent.
    Corrupt(String),
}

impl std::fmt::Display for DecodeError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            DecodeError::NotATrace(why) => write!(f, "not a swarmcheck trace: {why}"),
            DecodeError::NewerFormat(v) => write!(
                f,
                "trace format version {v} is newer than this swarmcheck reads (up to {FORMAT_VERSION}); use a newer swarmcheck"
            ),
            DecodeError::OlderFormat(v) => write!(
                f,
                "trace format version {v} was written by an older swarmcheck (this one reads version {FORMAT_VERSION}); re-record the run"
            ),
            DecodeError::Truncated { need, have } => {
                write!(f, "truncated trace: needs {need} bytes, has {have}")
            }
            DecodeError::Checksum => write!(f, "checksum mismatch: the trace is corrupt"),
            DecodeError::Corrupt(why) => write!(f, "corrupt trace payload: {why}"),
        }
    }
}

impl Trace {
    /// The file bytes (see the module docs for the layout).
    pub fn encode(&self) -> Vec<u8> {
        let payload = bincode::serde::encode_to_vec(self, bincode::config::standard())
            .expect("traces encode");
        let version = env!("CARGO_PKG_VERSION").as_bytes();
        let mut out = Vec::with_capacity(payload.len() + 40);
        out.extend_from_slice(&MAGIC);
        out.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
        out.extend_from_slice(&(version.len() as u16).to_le_bytes());
        out.extend_from_slice(version);
        out.extend_from_slice(&(payload.len() as u64).to_le_bytes());
        out.extend_from_slice(&payload);
        let sum = xxh3_64(&out);
        out.extend_from_slice(&sum.to_le_bytes());
        out
    }

    /// Parses file bytes, checking magic, version, length and checksum before decoding.
    pub fn decode(bytes: &[u8]) -> Result<(Trace, String), DecodeError> {
        let have = bytes.len() as u64;
        if bytes.len() < 8 || bytes[..8] != MAGIC {
            let first = bytes.iter().find(|b| !b.is_ascii_whitespace());
            return Err(DecodeError::NotATrace(match first {
                Some(b'{') | Some(b'[') => "it is JSON (an exported .jsonl trace?); binary traces start with the swarmcheck magic".into(),
                None => "the file is empty".into(),
                _ => "wrong magic bytes".into(),
            }));
        }
        let need = |n: u64| DecodeError::Truncated { need: n, have };
        let get = |at: usize, n: usize| bytes.get(at..at + n).ok_or(need((at + n) as u64));
        let version = u32::from_le_bytes(get(8, 4)?.try_into().expect("4 bytes"));
        if version > FORMAT_VERSION {
            return Err(DecodeError::NewerFormat(version));
        }
        if version == 0 {
            return Err(DecodeError::Corrupt("format version 0".into()));
        }
        if version < FORMAT_VERSION {
            return Err(DecodeError::OlderFormat(version));
        }
        let vlen = u16::from_le_bytes(get(12, 2)?.try_into().expect("2 bytes")) as usize;
        let writer = String::from_utf8_lossy(get(14, vlen)?).into_owned();
        let at = 14 + vlen;
        let plen = u64::from_le_bytes(get(at, 8)?.try_into().expect("8 bytes"));
        if plen > MAX_PAYLOAD {
            return Err(DecodeError::Corrupt(format!(
                "payload length {plen} is implausible"
            )));
        }
        let total = at as u64 + 8 + plen + 8;
        if have < total {
            return Err(need(total));
        }
        let body_end = (at as u64 + 8 + plen) as usize;
        let sum = u64::from_le_bytes(bytes[body_end..body_end + 8].try_into().expect("8 bytes"));
        if xxh3_64(&bytes[..body_end]) != sum {
            return Err(DecodeError::Checksum);
        }
        if have > total {
            return Err(DecodeError::Corrupt(format!(
                "{} bytes after the checksum",
                have - total
            )));
        }
        let payload = &bytes[at + 8..body_end];
        let config = bincode::config::standard().with_limit::<{ 1 << 32 }>();
        let (trace, used): (Trace, usize) = bincode::serde::decode_from_slice(payload, config)
            .map_err(|e| DecodeError::Corrupt(e.to_string()))?;
        if used != payload.len() {
            return Err(DecodeError::Corrupt("payload has trailing bytes".into()));
        }
        // One encoding per trace: a payload that decodes but is not what this trace
        // encodes to (a non-minimal integer, say) is not one a swarmcheck wrote.
        let canonical = bincode::serde::encode_to_vec(&trace, bincode::config::standard())
            .map_err(|e| DecodeError::Corrupt(e.to_string()))?;
        if canonical != payload {
            return Err(DecodeError::Corrupt(
                "the payload is not in canonical encoding".into(),
            ));
        }
        trace.validate().map_err(DecodeError::Corrupt)?;
        Ok((trace, writer))
    }

    /// Reads a trace file; errors name the file (SPEC §9).
    pub fn load(path: &Path) -> Result<Trace, crate::error::InputError> {
        let file = path.display().to_string();
        let bytes = std::fs::read(path)
            .map_err(|e| crate::error::InputError::new(&file, format!("cannot read: {e}")))?;
        Trace::decode(&bytes)
            .map(|(t, _)| t)
            .map_err(|e| crate::error::InputError::new(&file, e.to_string()))
    }

    /// A content-addressed file name: `<scenario>-<outcome>-<hash>.trace`, where the hash is
    /// xxh3-64 of the file's bytes, so the same run always gets the same name.
    pub fn file_name(&self, bytes: &[u8]) -> String {
        format!(
            "{}-{}-{:016x}.trace",
            safe_name(&self.scenario.name),
            self.outcome.name(),
            xxh3_64(bytes)
        )
    }

    /// Fingerprints in order: before tick 0, then after each tick.
    pub fn fingerprints(&self) -> impl Iterator<Item = u64> + '_ {
        std::iter::once(self.initial).chain(self.ticks.iter().map(|t| t.fingerprint))
    }
}

/// A scenario name as it appears in a corpus file name: anything but ASCII letters, digits,
/// `-` and `_` becomes `_`.
pub(crate) fn safe_name(name: &str) -> String {
    name.chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder (which must
/// exist: nothing is created silently), flushed to disk, then renamed over. A killed writer leaves at most a stray temporary file (named
/// `.tmp-*`), never a half-written trace.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let mut tmp = temp_beside(path.parent())?;
    tmp.write_all(bytes)?;
    seal(tmp, path)
}

/// A temporary file (`.tmp-*`) in `dir` (the current folder for none), to be [`seal`]ed
/// into its final name there: a rename within one folder is atomic.
pub(crate) fn temp_beside(dir: Option<&Path>) -> std::io::Result<tempfile::NamedTempFile> {
    let dir = dir
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    tempfile::Builder::new().prefix(".tmp-").tempfile_in(dir)
}

/// Makes a written temporary file readable by all, flushes it to disk and renames it to
/// `path`.
pub(crate) fn seal(tmp: tempfile::NamedTempFile, path: &Path) -> std::io::Result<()> {
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        tmp.as_file()
            .set_permissions(std::fs::Permissions::from_mode(0o644))?;
    }
    tmp.as_file().sync_all()?;
    tmp.persist(path).map_err(|e| e.error)?;
    Ok(())
}

/// Saves a trace into a corpus folder under its content-addressed name. Never overwrites: a
/// file of that name already holds these very bytes. Returns the path.
pub fn save_to_corpus(trace: &Trace, dir: &Path) -> std::io::Result<PathBuf> {
    let bytes = trace.encode();
    let path = dir.join(trace.file_name(&bytes));
    if !path.exists() {
        std::fs::create_dir_all(dir)?;
        write_atomic(&path, &bytes)?;
    }
    Ok(path)
}

/// The picture of a recorded run after tick `upto` (or at tick 0 with `None`), rebuilt from
/// the recorded events alone, with no controller: what the recording says happened.
pub fn picture_from_events(trace: &Trace, upto: Option<u64>) -> String {
    use crate::engine::{EventKind, Status};
    use crate::fault::FaultKind;
    use crate::render::{BotMark, paint};
    let a = &trace.scenario.arena;
    let mut blocks = fixedbitset::FixedBitSet::with_capacity(a.len() as usize);
    let mut bots: Vec<BotMark> = trace
        .scenario
        .starts
        .iter()
        .map(|&p| BotMark {
            at: a.id(p),
            carrying: false,
            status: Status::Active,
        })
        .collect();
    let end = upto.map_or(0, |t| (t + 1) as usize).min(trace.ticks.len());
    for rec in trace.ticks.iter().take(end) {
        for e in rec.events {
            let Some(b) = bots.get_mut(e.bot as usize) else {
                continue;
            };
            match e.kind {
                EventKind::Move { to } => b.at = to,
                EventKind::Load { .. } => b.carrying = true,
                EventKind::Drop { at } => {
                    b.carrying = false;
                    blocks.insert(at as usize);
                }
                EventKind::Fault(FaultKind::Crash) => b.status = Status::Crashed,
                EventKind::Fault(FaultKind::Remove) => {
                    b.status = Status::Removed;
                    b.carrying = false;
                }
                _ => {}
            }
        }
    }
    paint(a, &blocks, &bots, &[])
}

/// The recorded ticks `from..=to` as text, one line per decision and event, for diffs.
pub fn event_lines(trace: &Trace, from: u64, to: u64) -> String {
    let a = &trace.scenario.arena;
    let mut out = String::new();
    for (t, rec) in trace.ticks.iter().enumerate() {
        if (from..=to).contains(&(t as u64)) {
            out.push_str(&tick_lines(a, t as u64, rec.order, rec.events));
        }
    }
    out
}

/// One tick as text: `tick T order [...]`, then `  bot B what` per event.
pub fn tick_lines(a: &crate::world::Arena, t: u64, order: &[BotId], events: &[Event]) -> String {
    use crate::engine::EventKind::*;
    let mut out = format!("tick {t} order {order:?}\n");
    for e in events {
        let what = match e.kind {
            Move { to } => format!("move to {}", a.pos(to)),
            Load { factory } => format!("load from {}", a.pos(factory)),
            Drop { at } => format!("drop at {}", a.pos(at)),
            Bump { at } => format!("bump at {}", a.pos(at)),
            Finish => "finish".into(),
            Fault(k) => format!("fault {}", k.name()),
        };
        out.push_str(&format!("  bot {} {what}\n", e.bot));
    }
    out
}
