//! Path search and local topology on a bot's own map. Everything here reads only a
//! [`View`](super::View)-like pair (arena + known blocks), never the global world.
//!
//! Breadth-first search visits neighbours in [`Dir::ALL`](crate::world::Dir::ALL) order, so
//! of several shortest paths the same one is always found.
#![allow(missing_docs)] // docs: written on the speed branch

use crate::world::{Arena, CellId};
use fixedbitset::FixedBitSet;
use std::collections::VecDeque;

const UNSEEN: u32 = u32::MAX;

/// Search buffers kept between activations, so that a search allocates nothing and costs
/// what it visits, not the size of the grid: cells are marked with a stamp that changes
/// per search instead of clearing an array.
///
/// A scratch never decides anything: every search reads only cells it has stamped in this
/// search. So a copy of a bot's memory may start with an empty scratch, and two memories
/// that differ only in their scratch are equal ([`PartialEq`], [`Hash`] and serde ignore it).
#[derive(Default)]
pub struct Scratch {
    stamp: u32,
    seen: Vec<u32>,
    g: Vec<u32>,
    parent: Vec<CellId>,
    target: Vec<u32>,
    queue: VecDeque<CellId>,
    /// A second path buffer, for searches whose result is kept only if they succeed.
    pub tmp: Vec<CellId>,
    /// A rule-1 search that found no way round: (cell, map size, goal key, seen bots), so
    /// that the same failed search is not repeated while nothing it read has changed.
    pub failed: Option<(CellId, u32, u64, Vec<CellId>)>,
}

impl Clone for Scratch {
    fn clone(&self) -> Self {
        Scratch::default()
    }
}
impl PartialEq for Scratch {
    fn eq(&self, _: &Self) -> bool {
        true
    }
}
impl Eq for Scratch {}
impl std::hash::Hash for Scratch {
    fn hash<H: std::hash::Hasher>(&self, _: &mut H) {}
}
impl std::fmt::Debug for Scratch {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Scratch")
    }
}

impl Scratch {
    /// Starts a search over `n` cells.
    fn begin(&mut self, n: usize) {
        if self.seen.len() != n {
            self.seen = vec![0; n];
            self.g = vec![0; n];
            self.parent = vec![0; n];
            self.target = vec![0; n];
            self.stamp = 0;
        }
        self.stamp = self.stamp.wrapping_add(1);
        if self.stamp == 0 {
            self.seen.fill(0);
            self.target.fill(0);
            self.stamp = 1;
        }
        self.queue.clear();
    }
}

/// [`path_to`] on reused buffers: the same path (breadth-first, neighbours in
/// [`Dir::ALL`](crate::world::Dir::ALL) order), written into `out` **last step first**,
/// with no allocation once the buffers have grown. Returns whether a goal was reached
/// (`from` itself counts, with an empty path).
pub fn path_into(
    arena: &Arena,
    known: &FixedBitSet,
    from: CellId,
    goal: impl Fn(CellId) -> bool,
    blocked: impl Fn(CellId) -> bool,
    s: &mut Scratch,
    out: &mut Vec<CellId>,
) -> bool {
    out.clear();
    if goal(from) {
        return true;
    }
    s.begin(arena.len() as usize);
    let stamp = s.stamp;
    s.seen[from as usize] = stamp;
    s.queue.push_back(from);
    while let Some(c) = s.queue.pop_front() {
        for n in arena.n4(c) {
            let ni = n as usize;
            if s.seen[ni] == stamp || !open(arena, known, n) || blocked(n) {
                continue;
            }
            s.seen[ni] = stamp;
            s.parent[ni] = c;
            if goal(n) {
                out.push(n);
                let mut p = c;
                while p != from {
                    out.push(p);
                    p = s.parent[p as usize];
                }
                s.queue.clear();
                return true;
            }
            s.queue.push_back(n);
        }
    }
    false
}

/// The cell of `targets` nearest `from` by path length on the map, ties by cell index:
/// exactly `min_by_key(|c| (distances(..)[c], c))` over the reachable targets, but the
/// search stops at the distance of the nearest target instead of covering the whole map.
/// `None` when none is reachable.
pub fn closest_of(
    arena: &Arena,
    known: &FixedBitSet,
    from: CellId,
    targets: &[CellId],
    s: &mut Scratch,
) -> Option<CellId> {
    if targets.is_empty() {
        return None;
    }
    if targets.contains(&from) {
        return Some(from);
    }
    s.begin(arena.len() as usize);
    let stamp = s.stamp;
    for &t in targets {
        s.target[t as usize] = stamp;
    }
    s.seen[from as usize] = stamp;
    s.g[from as usize] = 0;
    s.queue.push_back(from);
    let mut best: Option<(u32, CellId)> = None;
    while let Some(c) = s.queue.pop_front() {
        let d = s.g[c as usize] + 1;
        if best.is_some_and(|(bd, _)| d > bd) {
            break;
        }
        for n in arena.n4(c) {
            let ni = n as usize;
            if s.seen[ni] == stamp || !open(arena, known, n) {
                continue;
            }
            s.seen[ni] = stamp;
            s.g[ni] = d;
            if s.target[ni] == stamp {
                best = match best {
                    Some((bd, b)) if b < n => Some((bd, b)),
                    _ => Some((d, n)),
                };
            }
            s.queue.push_back(n);
        }
    }
    s.queue.clear();
    best.map(|(_, c)| c)
}

/// Passable on a bot's map: open terrain with no known block.
#[inline]
pub fn open(arena: &Arena, known: &FixedBitSet, c: CellId) -> bool {
    arena.is_open(c) && !known.contains(c as usize)
}

/// The shortest path from `from` to the first cell satisfying `goal`, through cells open on
/// the map and not `blocked`. Returned as the cells to step into, **last step first** (so the
/// next step is `path.last()` and following it is a `pop`). `None` when no goal is reachable.
/// The start itself counts as reached when it satisfies `goal` (an empty path).
pub fn path_to(
    arena: &Arena,
    known: &FixedBitSet,
    from: CellId,
    goal: impl Fn(CellId) -> bool,
    blocked: impl Fn(CellId) -> bool,
) -> Option<Vec<CellId>> {
    if goal(from) {
        return Some(Vec::new());
    }
    let mut parent = vec![UNSEEN; arena.len() as usize];
    parent[from as usize] = from;
    let mut queue = VecDeque::new();
    queue.push_back(from);
    while let Some(c) = queue.pop_front() {
        for n in arena.n4(c) {
            if parent[n as usize] != UNSEEN || !open(arena, known, n) || blocked(n) {
                continue;
            }
            parent[n as usize] = c;
            if goal(n) {
                let mut path = vec![n];
                let mut p = c;
                while p != from {
                    path.push(p);
                    p = parent[p as usize];
                }
                return Some(path);
            }
            queue.push_back(n);
        }
    }
    None
}

/// Path lengths from `from` to every cell reachable through open cells (`u32::MAX` where
/// unreachable). `from` itself need not be open.
pub fn distances(arena: &Arena, known: &FixedBitSet, from: CellId) -> Vec<u32> {
    let mut dist = vec![UNSEEN; arena.len() as usize];
    dist[from as usize] = 0;
    let mut queue = VecDeque::new();
    queue.push_back(from);
    while let Some(c) = queue.pop_front() {
        let d = dist[c as usize] + 1;
        for n in arena.n4(c) {
            if dist[n as usize] == UNSEEN && open(arena, known, n) {
                dist[n as usize] = d;
                queue.push_back(n);
            }
        }
    }
    dist
}

/// Cells reachable from any loading cell through open cells, with `extra` treated as a block.
pub fn reachable_from_loading(arena: &Arena, known: &FixedBitSet, extra: CellId) -> FixedBitSet {
    let mut seen = FixedBitSet::with_capacity(arena.len() as usize);
    let mut queue = VecDeque::new();
    let usable = |c: CellId| c != extra && open(arena, known, c);
    for &f in arena.factories() {
        for n in arena.n4(f) {
            if usable(n) && !seen.put(n as usize) {
                queue.push_back(n);
            }
        }
    }
    while let Some(c) = queue.pop_front() {
        for n in arena.n4(c) {
            if usable(n) && !seen.put(n as usize) {
                queue.push_back(n);
            }
        }
    }
    seen
}

/// Whether filling `c` can change which open cells are connected to which, judged from its
/// 3×3 neighbourhood alone: true when the open N4 neighbours of `c` form at most one group
/// linked through open cells of the ring around `c`. Then every path through `c` can go
/// round it instead. (Off-grid cells count as closed.)
pub fn locally_simple(arena: &Arena, known: &FixedBitSet, c: CellId) -> bool {
    let p = arena.pos(c);
    let (x, y) = (i64::from(p.x), i64::from(p.y));
    // Ring clockwise from north: N, NE, E, SE, S, SW, W, NW.
    const RING: [(i64, i64); 8] = [
        (0, -1),
        (1, -1),
        (1, 0),
        (1, 1),
        (0, 1),
        (-1, 1),
        (-1, 0),
        (-1, -1),
    ];
    let mut bits = [false; 8];
    for (i, (dx, dy)) in RING.iter().enumerate() {
        let (nx, ny) = (x + dx, y + dy);
        bits[i] =
            arena.contains(nx, ny) && open(arena, known, (ny as u32) * arena.width() + nx as u32);
    }
    let sides = [0usize, 2, 4, 6].iter().filter(|&&k| bits[k]).count();
    let links = [0usize, 2, 4, 6]
        .iter()
        .filter(|&&k| bits[k] && bits[(k + 1) % 8] && bits[(k + 2) % 8])
        .count();
    let groups = if sides > 0 && links == 4 {
        1
    } else {
        sides - links
    };
    groups <= 1
}

/// The groups that `d`'s open N4 neighbours fall into when `d` is filled, counting only paths
/// through open cells within Chebyshev distance `r` of `centre` (the part of the map the bot
/// has just sensed, so exact). Each group lists all its cells in the window.
pub fn window_groups(
    arena: &Arena,
    known: &FixedBitSet,
    centre: CellId,
    r: u32,
    d: CellId,
) -> Vec<Vec<CellId>> {
    let inside = |c: CellId| {
        let (p, q) = (arena.pos(c), arena.pos(centre));
        p.x.abs_diff(q.x) <= r && p.y.abs_diff(q.y) <= r
    };
    let mut groups: Vec<Vec<CellId>> = Vec::new();
    for start in arena.n4(d) {
        if !open(arena, known, start) || !inside(start) || groups.iter().any(|g| g.contains(&start))
        {
            continue;
        }
        let mut group = vec![start];
        let mut i = 0;
        while i < group.len() {
            let c = group[i];
            i += 1;
            for n in arena.n4(c) {
                if n != d && inside(n) && open(arena, known, n) && !group.contains(&n) {
                    group.push(n);
                }
            }
        }
        groups.push(group);
    }
    groups
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::world::Terrain;

    fn arena(rows: &[&str]) -> Arena {
        let w = rows[0].len() as u32;
        let t = rows
            .iter()
            .flat_map(|r| r.chars())
            .map(|ch| match ch {
                'X' => Terrain::Obstacle,
                'F' => Terrain::Factory,
                '#' => Terrain::Target,
                _ => Terrain::Free,
            })
            .collect();
        Arena::new(w, rows.len() as u32, t)
    }

    #[test]
    fn path_is_shortest_and_reversed() {
        let a = arena(&["....", ".XX.", "...."]);
        let known = FixedBitSet::with_capacity(12);
        let p = path_to(&a, &known, 4, |c| c == 7, |_| false).unwrap();
        assert_eq!(p.len(), 5);
        assert_eq!(*p.first().unwrap(), 7);
        assert!(a.adjacent(4, *p.last().unwrap()));
        assert!(path_to(&a, &known, 4, |c| c == 5, |_| false).is_none());
    }

    #[test]
    fn local_simplicity() {
        let a = arena(&["...", "...", "..."]);
        let mut known = FixedBitSet::with_capacity(9);
        assert!(locally_simple(&a, &known, 4));
        // A wall left and right: north and south are separated.
        known.insert(3);
        known.insert(5);
        assert!(!locally_simple(&a, &known, 4));
        known.clear();
        // An L-corner of blocks: still one group.
        known.insert(3);
        known.insert(7);
        assert!(locally_simple(&a, &known, 4));
    }
}
