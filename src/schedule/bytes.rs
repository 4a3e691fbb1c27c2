//! Decisions read from a byte string, for fuzzers and property tests: every byte sequence
//! is a valid schedule, and small changes to the bytes make small changes to the run.
//!
//! Per tick: one byte `b`; if `b < 32` (one in eight), bot `active[b mod n]` lags this tick.
//! Then the active bots are permuted by Fisher–Yates, one byte per swap (`j = byte mod
//! (i + 1)`). When the bytes run out, every later tick is round-robin.

use super::{RoundRobin, Schedule};
use crate::world::BotId;

#[derive(Clone, Debug)]
/// A schedule driven by bytes (the fuzz targets'): each tick's order is drawn from them, round-robin when they run out.
pub struct Bytes {
    data: Vec<u8>,
    at: usize,
}

impl Bytes {
    /// A schedule over `data`.
    pub fn new(data: Vec<u8>) -> Self {
        Bytes { data, at: 0 }
    }
    fn next(&mut self) -> Option<u8> {
        let b = self.data.get(self.at).copied();
        self.at += 1;
        b
    }
}

impl Schedule for Bytes {
    fn name(&self) -> String {
        format!("bytes(len={})", self.data.len())
    }

    fn order(&mut self, tick: u64, active: &[BotId], out: &mut Vec<BotId>) {
        if self.at >= self.data.len() {
            return RoundRobin.order(tick, active, out);
        }
        out.clear();
        out.extend_from_slice(active);
        let lag = self
            .next()
            .filter(|&b| b < 32 && !active.is_empty())
            .map(|b| active[b as usize % active.len()]);
        for i in (1..out.len()).rev() {
            let j = self.next().map_or(i, |b| b as usize % (i + 1));
            out.swap(i, j);
        }
        if let Some(l) = lag {
            out.retain(|&b| b != l);
        }
    }
}
