//! Holes that bots start in (docs/SAFE.md, "Holes with bots in them"). No bot ever steps
//! into a hole from outside, so a hole no bot starts in is empty whenever it closes. A bot
//! that starts in one walks out first, but may crash or be paused before it is out, and
//! the bots outside cannot see into a hole wider than their window, nor tell a blind look
//! from an empty one. So the hole's ring waits for a sign that every bot that started
//! inside is out, and the only sign that lasts and needs no talking is a block:
//!
//! - every bot that starts in a hole is given a *signal cell*: a leaf of `T` (no cell
//!   waits for it under the drop rule, so it may be filled at any time), its own, which
//!   no other bot fills;
//! - a bot fills its signal cell with its first block, after it has walked out;
//! - no bot fills a target beside the hole (its *ring*) before its map shows every signal
//!   cell of the hole's starters filled.
//!
//! A map never shows a block that is not there, and a starter fills its signal only once
//! out, never to go back (holes are walls to every search but the one out of them); so
//! when a ring cell is filled, every bot that started in the hole is out, and the drop
//! that closes it walls nobody in. A starter that crashes or is removed before it has
//! signalled keeps the ring open for good: the run ends `incomplete` (and safe).
//!
//! The gates are a function of the arena and of where the bots start (the deployment,
//! static like the arena and known to every bot), computed alike by every bot.

use super::plan::{Plan, Zone};
use crate::world::{Arena, CellId};
use fixedbitset::FixedBitSet;
use serde::{Deserialize, Serialize};
use std::collections::VecDeque;

/// The gates of a run whose bots start in holes: which cells are signals, and which ring
/// cells wait for which signals.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct Gates {
    /// Each starter's cell and its signal cell, by start cell.
    duties: Vec<(CellId, CellId)>,
    /// The signal cells, sorted.
    signals: Vec<CellId>,
    /// Ring cells, sorted, each with the index of its hole in `waits` (a cell beside two
    /// such holes is listed once for each).
    ring: Vec<(CellId, u32)>,
    /// For each hole that bots start in: the cells its ring waits for. A hole with more
    /// starters than there are leaves to give them waits for one of its own cells, which is
    /// never filled: it never closes.
    waits: Vec<Vec<CellId>>,
}

impl Gates {
    /// Appends every field, length-prefixed (`verify`'s key of a memory holds its gates).
    pub fn encode(&self, out: &mut Vec<u8>) {
        let Gates {
            duties,
            signals,
            ring,
            waits,
        } = self;
        let pairs = |out: &mut Vec<u8>, v: &[(CellId, CellId)]| {
            out.extend_from_slice(&(v.len() as u32).to_le_bytes());
            for (a, b) in v {
                out.extend_from_slice(&a.to_le_bytes());
                out.extend_from_slice(&b.to_le_bytes());
            }
        };
        pairs(out, duties);
        crate::trace::put_cells(out, signals);
        pairs(out, ring);
        out.extend_from_slice(&(waits.len() as u32).to_le_bytes());
        for w in waits {
            crate::trace::put_cells(out, w);
        }
    }

    /// The gates for bots starting on `starts` (all of them; those outside holes are
    /// ignored). `None` when no bot starts in a hole: then nothing is gated.
    pub fn new(arena: &Arena, plan: &Plan, starts: &[CellId]) -> Option<Gates> {
        let mut inside: Vec<CellId> = starts
            .iter()
            .copied()
            .filter(|&s| plan.zone(s) == Zone::Hole)
            .collect();
        if inside.is_empty() {
            return None;
        }
        inside.sort_unstable();
        inside.dedup();
        let n = arena.len() as usize;
        // The holes' components, numbered by their smallest cell's order of discovery.
        let mut comp = vec![u32::MAX; n];
        let mut holes: Vec<Vec<CellId>> = Vec::new();
        for &s in &inside {
            if comp[s as usize] != u32::MAX {
                continue;
            }
            let id = holes.len() as u32;
            let mut cells = vec![s];
            comp[s as usize] = id;
            let mut i = 0;
            while i < cells.len() {
                let c = cells[i];
                i += 1;
                for m in arena.n4(c) {
                    if plan.zone(m) == Zone::Hole && comp[m as usize] == u32::MAX {
                        comp[m as usize] = id;
                        cells.push(m);
                    }
                }
            }
            holes.push(cells);
        }
        let mut ring = Vec::new();
        for (h, cells) in holes.iter().enumerate() {
            for &c in cells {
                for m in arena.n4(c) {
                    if plan.zone(m) == Zone::Target {
                        ring.push((m, h as u32));
                    }
                }
            }
        }
        ring.sort_unstable();
        ring.dedup();
        let in_ring = |c: CellId| ring.binary_search_by_key(&c, |&(r, _)| r).is_ok();
        // Signal cells: leaves of `T` off every gated ring, nearest the loading cells first
        // (a starter's first block goes there), by a breadth-first search over the cells a
        // bot may walk, neighbours in the fixed order.
        let mut seen = FixedBitSet::with_capacity(n);
        let mut queue = VecDeque::new();
        for c in 0..arena.len() {
            if arena.is_loading(c) && plan.walkable(c) {
                seen.insert(c as usize);
                queue.push_back(c);
            }
        }
        let mut leaves = Vec::new();
        while let Some(c) = queue.pop_front() {
            if plan.zone(c) == Zone::Target && plan.children(c).is_empty() && !in_ring(c) {
                leaves.push(c);
            }
            for m in arena.n4(c) {
                if plan.walkable(m) && !seen.contains(m as usize) {
                    seen.insert(m as usize);
                    queue.push_back(m);
                }
            }
        }
        let mut leaves = leaves.into_iter();
        let mut duties = Vec::new();
        let mut waits = vec![Vec::new(); holes.len()];
        for &s in &inside {
            let h = comp[s as usize] as usize;
            match leaves.next() {
                Some(l) => {
                    duties.push((s, l));
                    waits[h].push(l);
                }
                // No leaf left: the hole waits for a cell of its own, which no block
                // ever fills.
                None => waits[h].push(s),
            }
        }
        let mut signals: Vec<CellId> = duties.iter().map(|&(_, l)| l).collect();
        signals.sort_unstable();
        Some(Gates {
            duties,
            signals,
            ring,
            waits,
        })
    }

    /// The signal cell of the bot that starts on `start`, if it starts in a hole.
    pub fn duty(&self, start: CellId) -> Option<CellId> {
        self.duties
            .binary_search_by_key(&start, |&(s, _)| s)
            .ok()
            .map(|i| self.duties[i].1)
    }

    /// Whether the gates let a bot whose signal cell is still `duty` fill `c` on this map
    /// (the drop rule of `T` aside): a signal cell only by its own bot, a ring cell only
    /// once every signal its hole waits for is known filled. Like the drop rule, once true
    /// this stays true, but for a bot's own signal, which it fills once.
    pub fn allow(&self, known: &FixedBitSet, c: CellId, duty: Option<CellId>) -> bool {
        if let Some(d) = duty {
            // A starter's first block goes to its signal cell, and nowhere else.
            return c == d;
        }
        if self.signals.binary_search(&c).is_ok() {
            return false;
        }
        let from = self.ring.partition_point(|&(r, _)| r < c);
        self.ring[from..]
            .iter()
            .take_while(|&&(r, _)| r == c)
            .all(|&(_, h)| {
                self.waits[h as usize]
                    .iter()
                    .all(|&w| known.contains(w as usize))
            })
    }
}
