//! `ant`: a small builder for testing `verify`'s grid symmetry reduction, equivariant under
//! the grid's rotations and reflections by construction. It is not registered with the CLI
//! and is no model of the paper.
//!
//! Every choice is made by quantities that a rotation or reflection of the whole view
//! carries along unchanged: breadth-first distances on the bot's map (blocks it knows,
//! bots it sees), counts of neighbours of a kind. It never breaks a tie by a direction
//! order or by cell ids: when candidates stay tied, it waits (without declaring a cell).
//! Its memory is empty, so it holds no cell or direction either. It never reads
//! `View::id`, so it is identity-free too.
//!
//! - Work done on its map: finish.
//! - Empty-handed on a loading cell: load.
//! - Carrying, beside empty target cells: drop into the one with the most known blocks
//!   beside it, then the fewest empty target cells beside it (a unique best only).
//! - Otherwise step to the neighbour nearest its goal (loading cells empty-handed, cells
//!   beside an empty target cell when carrying), ties broken by the neighbour's open
//!   neighbours (more first), then by the sum of its distances to every open cell it
//!   reaches (smaller first); a unique best only, and only if it is nearer than here.

use crate::controller::{Action, Controller, Decision, View};
use crate::world::{Arena, BotId, CellId};
use std::collections::VecDeque;

/// The equivariant test builder (see the module's documentation).
#[derive(Clone, Copy, Debug, Default)]
pub struct Ant;

const FAR: u32 = u32::MAX;

/// Distances from `sources` through cells where `open` holds.
fn distances(
    a: &Arena,
    sources: impl Iterator<Item = CellId>,
    open: &dyn Fn(CellId) -> bool,
) -> Vec<u32> {
    let mut d = vec![FAR; a.len() as usize];
    let mut q = VecDeque::new();
    for s in sources {
        if d[s as usize] == FAR {
            d[s as usize] = 0;
            q.push_back(s);
        }
    }
    while let Some(c) = q.pop_front() {
        for n in a.n4(c) {
            if d[n as usize] == FAR && open(n) {
                d[n as usize] = d[c as usize] + 1;
                q.push_back(n);
            }
        }
    }
    d
}

/// The unique element of `cands` with the least `key`, if there is one.
fn unique_min<K: Ord + Copy>(cands: &[CellId], key: impl Fn(CellId) -> K) -> Option<CellId> {
    let best = cands.iter().map(|&c| key(c)).min()?;
    let mut it = cands.iter().filter(|&&c| key(c) == best);
    let first = *it.next()?;
    it.next().is_none().then_some(first)
}

impl Controller for Ant {
    type Memory = ();

    fn name(&self) -> &'static str {
        "ant"
    }

    fn identity_free(&self) -> bool {
        true
    }

    fn grid_equivariant(&self) -> bool {
        true
    }

    fn init(&self, _: &Arena, _: BotId, _: CellId, _: u64) {}

    fn decide(&self, v: &View<'_>, _: &mut ()) -> Decision {
        if v.known_complete() {
            return Decision::new(Action::Finish);
        }
        let a = v.arena;
        let empty_target = |c: CellId| a.is_target(c) && !v.known_blocks.contains(c as usize);
        let free = |c: CellId| c == v.at || (v.passable(c) && !v.sees_bot_at(c));
        if !v.carrying && a.is_loading(v.at) && !v.known_blocks.contains(v.at as usize) {
            return Decision::new(Action::Load);
        }
        if v.carrying {
            let cands: Vec<CellId> = a
                .n4(v.at)
                .filter(|&n| empty_target(n) && !v.sees_bot_at(n))
                .collect();
            let score = |n: CellId| {
                let blocks = a
                    .n4(n)
                    .filter(|&m| v.known_blocks.contains(m as usize))
                    .count();
                let empties = a.n4(n).filter(|&m| empty_target(m)).count();
                (std::cmp::Reverse(blocks), empties)
            };
            if let Some(d) = unique_min(&cands, score) {
                return Decision::new(Action::Drop(d));
            }
        }
        let goals: Vec<CellId> = (0..a.len())
            .filter(|&c| free(c))
            .filter(|&c| {
                if v.carrying {
                    a.n4(c).any(empty_target)
                } else {
                    a.is_loading(c)
                }
            })
            .collect();
        let dist = distances(a, goals.iter().copied(), &free);
        let here = dist[v.at as usize];
        let steps: Vec<CellId> = a
            .n4(v.at)
            .filter(|&n| free(n) && dist[n as usize] < here)
            .collect();
        let open_around = |n: CellId| a.n4(n).filter(|&m| free(m) && m != v.at).count();
        let spread = |n: CellId| -> u64 {
            distances(a, std::iter::once(n), &free)
                .iter()
                .filter(|&&d| d != FAR)
                .map(|&d| u64::from(d))
                .sum()
        };
        let key = |n: CellId| {
            (
                dist[n as usize],
                std::cmp::Reverse(open_around(n)),
                spread(n),
            )
        };
        match unique_min(&steps, key).and_then(|n| a.dir_to(v.at, n)) {
            Some(d) => Decision::new(Action::Move(d)),
            None => Decision::new(Action::Wait),
        }
    }
}
