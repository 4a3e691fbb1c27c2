//! Traces: a run recorded so that anyone can get it back exactly.
//!
//! A trace is self-contained: the whole scenario (not a path), the controller's name (its
//! parameters are the scenario's), the seed, every tick's activation order and events, the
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
//! **Fingerprints** are xxh3-64 (a fixed, documented algorithm; never std's hasher) of the
//! bincode 2 standard encoding of the state's dynamic part — tick, blocks, bots (cell,
//! block, status, blindness, map, feedback, declared wait, counters, controller memory),
//! counters, wait-for cycle and outcome. The arena is static and lives in the scenario, and
//! cell occupancy follows from the bots, so neither is hashed again every tick.

pub mod jsonl;
pub mod replay;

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

pub const MAGIC: [u8; 8] = *b"SWMCHK\x00\x01";
/// Bumped whenever the payload's layout changes; older readers refuse newer files.
pub const FORMAT_VERSION: u32 = 1;
/// Largest payload a reader accepts, so a hostile length cannot make it allocate gigabytes.
pub const MAX_PAYLOAD: u64 = 1 << 32;

/// One tick as it happened.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct TickRecord {
    /// The schedule's decision: who acted, in order.
    pub order: Vec<BotId>,
    /// What took effect, in order (faults first).
    pub events: Vec<Event>,
    /// [`fingerprint`] of the state after the tick.
    pub fingerprint: u64,
}

/// A recorded run.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Trace {
    pub scenario: Scenario,
    pub controller: String,
    pub seed: u64,
    /// How the schedule was made (for people; replay uses the recorded orders).
    pub schedule: String,
    pub check: CheckMode,
    pub faults: FaultPlan,
    /// Fingerprint of the state at tick 0, before anything happened.
    pub initial: u64,
    pub ticks: Vec<TickRecord>,
    pub outcome: Outcome,
}

/// The dynamic part of a state, borrowed, in the order it is fingerprinted.
#[derive(Serialize)]
struct Dynamic<'a, M> {
    tick: u64,
    blocks: &'a fixedbitset::FixedBitSet,
    bots: &'a [crate::engine::Bot<M>],
    loaded: u64,
    lost: u64,
    last_progress: u64,
    last_drop: u64,
    cycle: &'a Option<(Vec<BotId>, u64)>,
    outcome: &'a Option<Outcome>,
}

/// The fingerprint of a run state (see the module docs). `buf` is scratch space, reused
/// across calls so that recording allocates nothing per tick.
pub fn fingerprint<M: Serialize>(st: &State<M>, buf: &mut Vec<u8>) -> u64 {
    buf.clear();
    let d = Dynamic {
        tick: st.tick,
        blocks: st.world.blocks(),
        bots: &st.bots,
        loaded: st.loaded,
        lost: st.lost,
        last_progress: st.last_progress,
        last_drop: st.last_drop,
        cycle: &st.cycle,
        outcome: &st.outcome,
    };
    bincode::serde::encode_into_std_write(&d, buf, bincode::config::standard())
        .expect("writing to a Vec cannot fail");
    xxh3_64(buf)
}

/// Records the ticks of a run as they happen.
pub struct Recorder {
    pub ticks: Vec<TickRecord>,
    initial: u64,
    buf: Vec<u8>,
}

impl Recorder {
    pub fn new<M: Serialize>(start: &State<M>) -> Self {
        let mut buf = Vec::new();
        let initial = fingerprint(start, &mut buf);
        Recorder {
            ticks: Vec::new(),
            initial,
            buf,
        }
    }

    pub fn tick<M: Serialize>(&mut self, order: &[BotId], events: &[Event], after: &State<M>) {
        let fingerprint = fingerprint(after, &mut self.buf);
        self.ticks.push(TickRecord {
            order: order.to_vec(),
            events: events.to_vec(),
            fingerprint,
        });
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
            controller: sim.ctrl.name().to_string(),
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
    let mut rec = Recorder::new(&sim.state);
    let mut events = Vec::new();
    while sim.state.outcome.is_none() {
        events.clear();
        let order = sim.tick(&mut events).to_vec();
        rec.tick(&order, &events, &sim.state);
    }
    let trace = rec.finish(&sim, scenario, seed, name);
    (sim.state, trace)
}

/// Why bytes are not a trace. Each renders as one line.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum DecodeError {
    NotATrace(String),
    NewerFormat(u32),
    Truncated { need: u64, have: u64 },
    Checksum,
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
        let name: String = self
            .scenario
            .name
            .chars()
            .map(|c| {
                if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                    c
                } else {
                    '_'
                }
            })
            .collect();
        format!(
            "{name}-{}-{:016x}.trace",
            self.outcome.name(),
            xxh3_64(bytes)
        )
    }

    /// Fingerprints in order: before tick 0, then after each tick.
    pub fn fingerprints(&self) -> impl Iterator<Item = u64> + '_ {
        std::iter::once(self.initial).chain(self.ticks.iter().map(|t| t.fingerprint))
    }
}

/// Writes `bytes` to `path` atomically: a temporary file in the same folder, flushed to
/// disk, then renamed over. A killed writer leaves at most a stray temporary file (named
/// `.tmp-*`), never a half-written trace.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let dir = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    std::fs::create_dir_all(dir)?;
    let mut tmp = tempfile::Builder::new().prefix(".tmp-").tempfile_in(dir)?;
    tmp.write_all(bytes)?;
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
    for rec in &trace.ticks[..end] {
        for e in &rec.events {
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

/// One line per event, for diffs: `tick bot kind details`.
pub fn event_lines(trace: &Trace, from: u64, to: u64) -> String {
    let a = &trace.scenario.arena;
    let mut out = String::new();
    for (t, rec) in trace.ticks.iter().enumerate() {
        let t = t as u64;
        if t < from || t > to {
            continue;
        }
        out.push_str(&format!("tick {t} order {:?}\n", rec.order));
        for e in &rec.events {
            use crate::engine::EventKind::*;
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
    }
    out
}
