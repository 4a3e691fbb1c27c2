//! A recorder that keeps the recording on disk instead of in memory, for long runs.
//!
//! A [`super::Recorder`] holds every tick of a run: on a filled square of side 96 with 16
//! bots that is hundreds of thousands of ticks and hundreds of megabytes, most of it never
//! needed, since only a failing run (or one asked for with `--trace`) is written. A
//! [`Spool`] appends each tick's parts, already in their final encoding, to five anonymous
//! temporary files (one per list of [`super::Ticks`]), so the run's memory does not grow
//! with its length. At the end, [`Spooled`] writes the trace file by copying those parts
//! between the encoded fields before and after them: the same bytes, byte for byte, as
//! [`Trace::encode`] of the same run recorded in memory (a test holds it to that).
//!
//! The trace format is bincode 2's standard encoding of [`Trace`]; a list is its length as
//! a varint followed by its elements, which is what makes the parts concatenable.

use super::wire::{put_event, put_varint};
use super::{DigestCache, FORMAT_VERSION, MAGIC, Trace, fingerprint_cached};
use crate::controller::Controller;
use crate::engine::{Event, Outcome, Sim, State};
use crate::scenario::Scenario;
use crate::world::BotId;
use std::fs::File;
use std::io::{BufWriter, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use xxhash_rust::xxh3::Xxh3;

/// The lists of [`super::Ticks`], in their field order.
const PARTS: usize = 5;

/// Records a run's ticks into temporary files as they happen.
pub struct Spool {
    parts: [BufWriter<File>; PARTS],
    /// Elements written to each part.
    counts: [u64; PARTS],
    orders: u32,
    events: u32,
    initial: u64,
    buf: Vec<u8>,
    enc: Vec<u8>,
    cache: DigestCache,
}

fn encode_into<T: serde::Serialize>(v: &T, out: &mut Vec<u8>) {
    bincode::serde::encode_into_std_write(v, out, bincode::config::standard())
        .expect("writing to a Vec cannot fail");
}

impl Spool {
    /// Opens the temporary files (in the system's temporary folder) and fingerprints the
    /// state before tick 0.
    pub fn new<C: Controller>(ctrl: &C, start: &State<C::Memory>) -> std::io::Result<Self> {
        let open = || tempfile::tempfile().map(|f| BufWriter::with_capacity(1 << 16, f));
        let parts = [open()?, open()?, open()?, open()?, open()?];
        let mut buf = Vec::new();
        let mut cache = DigestCache::default();
        let initial = fingerprint_cached(ctrl, start, &mut buf, &mut cache);
        Ok(Spool {
            parts,
            counts: [0; PARTS],
            orders: 0,
            events: 0,
            initial,
            buf,
            enc: Vec::new(),
            cache,
        })
    }

    /// Appends one tick: the schedule's order, the events, and the state's fingerprint.
    pub fn tick<C: Controller>(
        &mut self,
        ctrl: &C,
        order: &[BotId],
        events: &[Event],
        after: &State<C::Memory>,
    ) -> std::io::Result<()> {
        let fingerprint = fingerprint_cached(ctrl, after, &mut self.buf, &mut self.cache);
        self.orders += order.len() as u32;
        self.events += events.len() as u32;
        let enc = &mut self.enc;
        let put = |part: usize, enc: &mut Vec<u8>, parts: &mut [BufWriter<File>]| {
            let r = parts[part].write_all(enc);
            enc.clear();
            r
        };
        for &o in order {
            put_varint(enc, u64::from(o));
        }
        put(0, enc, &mut self.parts)?;
        put_varint(enc, u64::from(self.orders));
        put(1, enc, &mut self.parts)?;
        for e in events {
            put_event(enc, e);
        }
        put(2, enc, &mut self.parts)?;
        put_varint(enc, u64::from(self.events));
        put(3, enc, &mut self.parts)?;
        put_varint(enc, fingerprint);
        put(4, enc, &mut self.parts)?;
        self.counts[0] += order.len() as u64;
        self.counts[1] += 1;
        self.counts[2] += events.len() as u64;
        self.counts[3] += 1;
        self.counts[4] += 1;
        Ok(())
    }

    /// Ends the recording; what [`super::Recorder::finish`] is for a recording in memory.
    pub fn finish<C: Controller>(
        self,
        sim: &Sim<'_, C>,
        scenario: &Scenario,
        seed: u64,
        schedule: String,
    ) -> std::io::Result<Spooled> {
        let mut head = Vec::new();
        let controller = sim.ctrl.spec();
        encode_into(
            &(
                scenario,
                &controller,
                seed,
                &schedule,
                sim.oracle.mode,
                &sim.faults,
                self.initial,
            ),
            &mut head,
        );
        let outcome = sim.state.outcome.clone().unwrap_or(Outcome::Timeout);
        let mut tail = Vec::new();
        encode_into(&outcome, &mut tail);
        let mut parts = Vec::with_capacity(PARTS);
        let mut payload = (head.len() + tail.len()) as u64;
        for (w, &n) in self.parts.into_iter().zip(&self.counts) {
            let mut f = w.into_inner().map_err(|e| e.into_error())?;
            let len = f.stream_position()?;
            let mut prefix = Vec::new();
            encode_into(&n, &mut prefix);
            payload += prefix.len() as u64 + len;
            parts.push((prefix, f, len));
        }
        Ok(Spooled {
            scenario_name: scenario.name.clone(),
            outcome,
            ticks: self.counts[4],
            head,
            parts,
            tail,
            payload,
        })
    }
}

/// A finished recording on disk, ready to be written as a trace file.
pub struct Spooled {
    scenario_name: String,
    outcome: Outcome,
    ticks: u64,
    head: Vec<u8>,
    /// Each list's length prefix, its file, and the file's length.
    parts: Vec<(Vec<u8>, File, u64)>,
    tail: Vec<u8>,
    payload: u64,
}

impl Spooled {
    /// Ticks recorded.
    pub fn ticks(&self) -> u64 {
        self.ticks
    }

    /// Writes the trace file's bytes to `w`; returns the xxh3-64 of everything written (the
    /// hash in a corpus file's name).
    pub fn write_to(&mut self, w: &mut impl Write) -> std::io::Result<u64> {
        let mut h = Xxh3::new();
        let mut out = |w: &mut dyn Write, bytes: &[u8]| -> std::io::Result<()> {
            h.update(bytes);
            w.write_all(bytes)
        };
        let version = env!("CARGO_PKG_VERSION").as_bytes();
        out(w, &MAGIC)?;
        out(w, &FORMAT_VERSION.to_le_bytes())?;
        out(w, &(version.len() as u16).to_le_bytes())?;
        out(w, version)?;
        out(w, &self.payload.to_le_bytes())?;
        out(w, &self.head)?;
        let mut chunk = vec![0u8; 1 << 16];
        for (prefix, f, len) in &mut self.parts {
            out(w, prefix)?;
            f.seek(SeekFrom::Start(0))?;
            let mut left = *len;
            while left > 0 {
                let n = (left as usize).min(chunk.len());
                f.read_exact(&mut chunk[..n])?;
                out(w, &chunk[..n])?;
                left -= n as u64;
            }
        }
        out(w, &self.tail)?;
        let sum = h.digest();
        w.write_all(&sum.to_le_bytes())?;
        h.update(&sum.to_le_bytes());
        Ok(h.digest())
    }

    /// Writes the trace to `path` atomically (see [`super::write_atomic`]).
    pub fn save_atomic(&mut self, path: &Path) -> std::io::Result<()> {
        self.save_in(path.parent(), false, |_| path.to_path_buf())
            .map(|_| ())
    }

    /// Saves the trace into a corpus folder under its content-addressed name, as
    /// [`super::save_to_corpus`] does (never overwriting). Returns the path.
    pub fn save_to_corpus(&mut self, dir: &Path) -> std::io::Result<PathBuf> {
        std::fs::create_dir_all(dir)?;
        let name = super::safe_name(&self.scenario_name);
        let outcome = self.outcome.name();
        self.save_in(Some(dir), true, |hash| {
            dir.join(format!("{name}-{outcome}-{hash:016x}.trace"))
        })
    }

    /// Writes into a temporary file in `dir`, flushes it to disk, and renames it to the
    /// path `name` gives for the file's hash (with `keep_existing`, an existing file of
    /// that name is left alone: a content-addressed name holds the same bytes).
    fn save_in(
        &mut self,
        dir: Option<&Path>,
        keep_existing: bool,
        name: impl FnOnce(u64) -> PathBuf,
    ) -> std::io::Result<PathBuf> {
        let mut w = BufWriter::with_capacity(1 << 16, super::temp_beside(dir)?);
        let hash = self.write_to(&mut w)?;
        let tmp = w.into_inner().map_err(|e| e.into_error())?;
        let path = name(hash);
        if !keep_existing || !path.exists() {
            super::seal(tmp, &path)?;
        }
        Ok(path)
    }

    /// The whole trace in memory (for the JSON Lines export, which needs every tick).
    pub fn load(&mut self) -> Result<Trace, String> {
        let mut bytes = Vec::new();
        self.write_to(&mut bytes)
            .map_err(|e| format!("reading the spooled recording: {e}"))?;
        Trace::decode(&bytes)
            .map(|(t, _)| t)
            .map_err(|e| format!("the spooled recording does not decode: {e}"))
    }
}
