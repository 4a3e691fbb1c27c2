//! Path search and local topology on a bot's own map. Everything here reads only a
//! [`View`]-like pair (arena + known blocks), never the global world.
//!
//! Breadth-first search visits neighbours in [`Dir::ALL`](crate::world::Dir::ALL) order, so
//! of several shortest paths the same one is always found.

use crate::world::{Arena, CellId};
use fixedbitset::FixedBitSet;
use std::collections::VecDeque;

const UNSEEN: u32 = u32::MAX;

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
