//! Where the next block goes (SPEC §5), computed on a bot's own map.
//!
//! Each of the six steps is a separate function so each can be tested on its own; the order
//! of candidates and every tie-break are exact integer comparisons.

use super::nav;
use crate::world::{Arena, CellId};
use fixedbitset::FixedBitSet;

/// The target cell nearest the mean of `cells` (squared Euclidean distance compared exactly
/// by scaling with the count; ties by smallest y, then smallest x). `None` for no cells.
pub fn centroid_cell(arena: &Arena, cells: &[CellId]) -> Option<CellId> {
    let n = cells.len() as i128;
    if n == 0 {
        return None;
    }
    let (mut sx, mut sy) = (0i128, 0i128);
    for &c in cells {
        let p = arena.pos(c);
        sx += i128::from(p.x);
        sy += i128::from(p.y);
    }
    // Cells are row-major, so `min_by_key` keeping the first minimum breaks ties by y, then x.
    cells.iter().copied().min_by_key(|&c| {
        let p = arena.pos(c);
        let dx = n * i128::from(p.x) - sx;
        let dy = n * i128::from(p.y) - sy;
        (dx * dx + dy * dy, p.y, p.x)
    })
}

/// [`centroid_cell`] of the whole target, searched outward from the mean in square rings
/// instead of scoring every target cell: the same cell (the same exact comparison), at a
/// cost that grows with how far the nearest target cell lies from the mean, not with the
/// shape's size. Ring `k` holds the cells at Chebyshev distance `k` from the cell `m` that
/// holds the mean; every cell of ring `k` is more than `k - 1` from the mean along one
/// axis, so once `(n (k - 1))^2` exceeds the best scaled squared distance found, nothing
/// further out can win or tie.
pub fn target_centroid(arena: &Arena) -> Option<CellId> {
    let cells = arena.targets();
    let n = cells.len() as i128;
    if n == 0 {
        return None;
    }
    let (mut sx, mut sy) = (0i128, 0i128);
    for &c in cells {
        let p = arena.pos(c);
        sx += i128::from(p.x);
        sy += i128::from(p.y);
    }
    let (mx, my) = ((sx / n) as i64, (sy / n) as i64);
    let (w, h) = (i64::from(arena.width()), i64::from(arena.height()));
    let score = |x: i64, y: i64| {
        let dx = n * i128::from(x) - sx;
        let dy = n * i128::from(y) - sy;
        (dx * dx + dy * dy, y, x)
    };
    let mut best: Option<(i128, i64, i64)> = None;
    for k in 0..=w.max(h) {
        if k > 0 && best.is_some_and(|(b, _, _)| (n * i128::from(k - 1)).pow(2) > b) {
            break;
        }
        let (x0, x1, y0, y1) = (mx - k, mx + k, my - k, my + k);
        for y in y0.max(0)..=y1.min(h - 1) {
            let edge = y == y0 || y == y1;
            let mut x = x0.max(0);
            while x <= x1.min(w - 1) {
                if arena.is_target((y * w + x) as CellId) {
                    let sc = score(x, y);
                    if best.is_none_or(|b| sc < b) {
                        best = Some(sc);
                    }
                }
                // Inside rows only the two ends belong to the ring.
                x = if edge || x == x1 { x + 1 } else { x1 };
            }
        }
    }
    best.map(|(_, y, x)| (y * w + x) as CellId)
}

/// Step 1's condition: the bot knows of no block in the target.
/// Blocks lie only on target cells, so any known block is in the target.
pub fn knows_no_block(known: &FixedBitSet) -> bool {
    known.is_clear()
}

/// Number of N4 neighbours of `c` holding a known block (step 5's score).
pub fn block_neighbours(arena: &Arena, known: &FixedBitSet, c: CellId) -> u32 {
    arena.n4(c).filter(|&n| known.contains(n as usize)).count() as u32
}

/// Step 2: after a drop at `d`, the empty target cells among its N4 neighbours.
pub fn remember_after_drop(arena: &Arena, known: &FixedBitSet, d: CellId, out: &mut Vec<CellId>) {
    out.clear();
    out.extend(
        arena
            .n4(d)
            .filter(|&n| arena.is_target(n) && !known.contains(n as usize)),
    );
}

/// Step 3: empty target cells (on the map) with at least one N4 neighbour holding a block,
/// in row-major order, leaving out `excluded`.
pub fn candidates(arena: &Arena, known: &FixedBitSet, excluded: &[CellId]) -> Vec<CellId> {
    arena
        .targets()
        .iter()
        .copied()
        .filter(|&c| {
            !known.contains(c as usize)
                && !excluded.contains(&c)
                && block_neighbours(arena, known, c) > 0
        })
        .collect()
}

/// Step 4: keep the remembered candidates if there are any, else all.
pub fn prefer_remembered(cands: Vec<CellId>, remembered: &[CellId]) -> Vec<CellId> {
    let kept: Vec<CellId> = cands
        .iter()
        .copied()
        .filter(|c| remembered.contains(c))
        .collect();
    if kept.is_empty() { cands } else { kept }
}

/// Step 5: keep the candidates with the most block neighbours.
pub fn best_scored(arena: &Arena, known: &FixedBitSet, cands: Vec<CellId>) -> Vec<CellId> {
    let best = cands
        .iter()
        .map(|&c| block_neighbours(arena, known, c))
        .max()
        .unwrap_or(0);
    cands
        .into_iter()
        .filter(|&c| block_neighbours(arena, known, c) == best)
        .collect()
}

/// Step 6: the closest by path length on the map, ties by y then x. Unreachable candidates
/// are never chosen: a bot can only drop where it can get to. (`next_position` has already
/// left them out before steps 4–6; the filter here keeps the step correct on its own.)
pub fn closest(dist: &[u32], cands: &[CellId]) -> Option<CellId> {
    cands
        .iter()
        .copied()
        .filter(|&c| dist[c as usize] != u32::MAX)
        .min_by_key(|&c| (dist[c as usize], c))
}

/// The paper's placement with the project's extension for holes and several pieces: when
/// no candidate exists but empty target cells remain, start a new piece at the empty target
/// cell nearest the centroid of the remaining empty target cells (among those reachable).
///
/// `dist` is [`super::nav::distances`] from the bot (taken as an argument so that a bot trying
/// several positions in one activation searches its map once). `excluded` are cells the
/// rules rejected since the last drop. `None` when the bot knows of nothing left to fill
/// that it can reach.
pub fn next_position(
    arena: &Arena,
    known: &FixedBitSet,
    dist: &[u32],
    remembered: &[CellId],
    excluded: &[CellId],
) -> Option<CellId> {
    if knows_no_block(known) {
        if let Some(c) = centroid_cell(arena, arena.targets()) {
            if !excluded.contains(&c) && dist[c as usize] != u32::MAX {
                return Some(c);
            }
        }
    } else {
        // Unreachable candidates go before steps 4–6: a bot can see all four neighbours of
        // a cell without seeing the cell itself, so its map can hold cells it has never
        // seen, walled in by blocks. Left in, such a cell wins the score and then cannot be
        // reached, and the choice would fall back past steps 4–6.
        let mut all = candidates(arena, known, excluded);
        all.retain(|&c| dist[c as usize] != u32::MAX);
        let cands = prefer_remembered(all, remembered);
        let cands = best_scored(arena, known, cands);
        if let Some(c) = closest(dist, &cands) {
            return Some(c);
        }
    }
    new_piece(arena, known, dist, excluded)
}

/// [`next_position`] found by goal-directed searches instead of a distance field over the
/// whole map: the same cell in every case (the reference stays for tests), at a cost that
/// grows with how far the bot is from its candidates rather than with the grid.
///
/// Steps 4–6 over the reachable candidates become: among the remembered candidates, then
/// among all, the highest score level holding a reachable cell, and its closest cell
/// ([`nav::closest_of`]). Cells whose every open side is closed on the map are left out
/// without a search (the usual unreachable candidate: four known block neighbours).
///
/// The candidates come from the scratch's [`nav::Frontier`], which the caller has brought
/// up to date ([`nav::Frontier::sync`]) after sensing; `known_count` is the map's size
/// (the engine keeps it as the map grows).
#[allow(clippy::too_many_arguments)]
pub fn next_position_searched(
    arena: &Arena,
    known: &FixedBitSet,
    known_count: u32,
    from: CellId,
    remembered: &[CellId],
    excluded: &[CellId],
    s: &mut nav::Scratch,
) -> Option<CellId> {
    s.frontier.ready(arena, known, known_count);
    if knows_no_block(known) {
        let key = (arena.len(), arena.width(), arena.targets().len());
        let centre = match s.centroid {
            Some((k, c)) if k == key => c,
            _ => {
                let c = target_centroid(arena);
                s.centroid = Some((key, c));
                c
            }
        };
        if let Some(c) = centre {
            if !excluded.contains(&c) && nav::closest_of(arena, known, from, &[c], s).is_some() {
                return Some(c);
            }
        }
    } else {
        let mut levels = std::mem::take(&mut s.levels);
        // Scores 1..=4 in slots 0..=3, the remembered ones in 4..=7.
        for l in &mut levels {
            l.clear();
        }
        for c in s.frontier.cells() {
            if excluded.contains(&c)
                || !(c == from || arena.n4(c).any(|n| nav::open(arena, known, n)))
            {
                continue;
            }
            let score = block_neighbours(arena, known, c) as usize;
            let slot = if remembered.contains(&c) {
                3 + score
            } else {
                score - 1
            };
            levels[slot].push(c);
        }
        let found = best_reachable(arena, known, from, &mut levels, 4, s).or_else(|| {
            // Step 4's fallback: all candidates, remembered ones included.
            for i in 0..4 {
                let (lo, hi) = levels.split_at_mut(4);
                lo[i].extend_from_slice(&hi[i]);
            }
            best_reachable(arena, known, from, &mut levels, 0, s)
        });
        s.levels = levels;
        if found.is_some() {
            return found;
        }
    }
    if let Some((c, k, ex, found)) = &s.new_piece {
        if *c == from && *k == known_count && ex.as_slice() == excluded {
            return *found;
        }
    }
    let found = new_piece_searched(arena, known, known_count, from, excluded, s);
    let mut ex = s.new_piece.take().map(|m| m.2).unwrap_or_default();
    ex.clear();
    ex.extend_from_slice(excluded);
    s.new_piece = Some((from, known_count, ex, found));
    found
}

/// [`new_piece`] on the scratch: a flood instead of a distance field (only reachability
/// counts), and no allocation once the buffers have grown. Where no candidate is left
/// (everything reachable rejected, or the rest of the shape out of reach) a waiting bot
/// asks this every activation.
fn new_piece_searched(
    arena: &Arena,
    known: &FixedBitSet,
    known_count: u32,
    from: CellId,
    excluded: &[CellId],
    s: &mut nav::Scratch,
) -> Option<CellId> {
    let mut empty = std::mem::take(&mut s.tmp);
    let reached = s.reached_from(arena, known, known_count, from);
    empty.clear();
    empty.extend(arena.targets().iter().copied().filter(|&c| {
        !known.contains(c as usize) && !excluded.contains(&c) && reached.contains(c as usize)
    }));
    let found = centroid_cell(arena, &empty);
    s.tmp = empty;
    found
}

/// Steps 5–6 over the score levels `levels[first..first + 4]` (score 1 first): the
/// highest score holding a reachable cell, and the closest cell of that score. A level
/// found unreachable is remembered as such (see [`nav::Frontier`]).
fn best_reachable(
    arena: &Arena,
    known: &FixedBitSet,
    from: CellId,
    levels: &mut [Vec<CellId>; 8],
    first: usize,
    s: &mut nav::Scratch,
) -> Option<CellId> {
    for slot in (first..first + 4).rev() {
        let level = &levels[slot];
        if level.is_empty() {
            continue;
        }
        if let Some(c) = nav::closest_of(arena, known, from, level, s) {
            return Some(c);
        }
        s.frontier.bury(level);
    }
    None
}

/// The baselines' placement: the reachable empty target cell (on the map, not excluded)
/// with the smallest `key` — row order for `raster`, a seeded random order for
/// `random-order`. No centroid, no scores, no memory of the last drop.
pub fn next_in_order(
    arena: &Arena,
    known: &FixedBitSet,
    dist: &[u32],
    excluded: &[CellId],
    key: impl Fn(CellId) -> u64,
) -> Option<CellId> {
    arena
        .targets()
        .iter()
        .copied()
        .filter(|&c| {
            !known.contains(c as usize) && !excluded.contains(&c) && dist[c as usize] != u32::MAX
        })
        .min_by_key(|&c| (key(c), c))
}

/// The extension's new-piece rule.
pub fn new_piece(
    arena: &Arena,
    known: &FixedBitSet,
    dist: &[u32],
    excluded: &[CellId],
) -> Option<CellId> {
    let empty: Vec<CellId> = arena
        .targets()
        .iter()
        .copied()
        .filter(|&c| {
            !known.contains(c as usize) && !excluded.contains(&c) && dist[c as usize] != u32::MAX
        })
        .collect();
    centroid_cell(arena, &empty)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::controller::nav;
    use crate::world::{Pos, Terrain};

    /// `#` target, `o` target holding a known block, `X` obstacle, `F` factory.
    fn world(rows: &[&str]) -> (Arena, FixedBitSet) {
        let w = rows[0].len() as u32;
        let mut known = FixedBitSet::with_capacity(w as usize * rows.len());
        let mut t = Vec::new();
        for (i, ch) in rows.iter().flat_map(|r| r.chars()).enumerate() {
            t.push(match ch {
                '#' => Terrain::Target,
                'o' => {
                    known.insert(i);
                    Terrain::Target
                }
                'X' => Terrain::Obstacle,
                'F' => Terrain::Factory,
                _ => Terrain::Free,
            });
        }
        (Arena::new(w, rows.len() as u32, t), known)
    }

    /// Placement from a bot standing at `from`.
    fn place(
        a: &Arena,
        k: &FixedBitSet,
        from: CellId,
        rem: &[CellId],
        excl: &[CellId],
    ) -> Option<CellId> {
        next_position(a, k, &nav::distances(a, k, from), rem, excl)
    }

    fn at(a: &Arena, x: u32, y: u32) -> CellId {
        a.id(Pos::new(x, y))
    }

    #[test]
    fn step1_centroid_cell_when_no_block_is_known() {
        let (a, k) = world(&["F.......", ".###....", ".###....", ".###....", "........"]);
        assert_eq!(place(&a, &k, at(&a, 7, 4), &[], &[]), Some(at(&a, 2, 2)));
        // An even-sized shape: the mean falls between cells, ties go to smallest y then x.
        let (a, k) = world(&["F.....", ".##...", ".##...", "......"]);
        assert_eq!(place(&a, &k, at(&a, 5, 3), &[], &[]), Some(at(&a, 1, 1)));
    }

    #[test]
    fn step2_remembers_empty_target_neighbours_of_the_drop() {
        let (a, k) = world(&["F....", ".###.", ".#o#.", ".###.", "....."]);
        let mut r = vec![at(&a, 0, 0)];
        remember_after_drop(&a, &k, at(&a, 2, 2), &mut r);
        assert_eq!(
            r,
            vec![at(&a, 2, 1), at(&a, 3, 2), at(&a, 2, 3), at(&a, 1, 2)]
        );
    }

    #[test]
    fn step3_candidates_touch_a_block() {
        let (a, k) = world(&["F.....", ".####.", ".#o##.", ".####.", "......"]);
        let c = candidates(&a, &k, &[]);
        assert_eq!(
            c,
            vec![at(&a, 2, 1), at(&a, 1, 2), at(&a, 3, 2), at(&a, 2, 3)]
        );
        assert_eq!(candidates(&a, &k, &[at(&a, 2, 1)]).len(), 3);
    }

    #[test]
    fn step4_remembered_candidates_win_over_better_scored_ones() {
        // (1,1) has two block neighbours but is not remembered; (4,2) has one and is.
        let (a, k) = world(&["F......", ".#o....", ".o##o#.", "..##...", "......."]);
        let rem = vec![at(&a, 5, 2)];
        assert_eq!(place(&a, &k, at(&a, 0, 4), &rem, &[]), Some(at(&a, 5, 2)));
        // Without memory the best-scored cell wins.
        assert_eq!(place(&a, &k, at(&a, 0, 4), &[], &[]), Some(at(&a, 1, 1)));
        // Remembered cells that are no longer candidates fall back to all.
        assert_eq!(prefer_remembered(vec![1, 2], &[9]), vec![1, 2]);
    }

    #[test]
    fn step5_u_trap_cell_with_three_block_neighbours_wins() {
        // Fig. 2: a U of blocks; the cell inside it has three block neighbours.
        let (a, k) = world(&[
            "F.......", ".######.", ".#o#o##.", ".#ooo##.", ".######.", "........",
        ]);
        let inside = at(&a, 3, 2);
        assert_eq!(block_neighbours(&a, &k, inside), 3);
        // A bot standing right next to another candidate still picks the trap cell.
        assert_eq!(place(&a, &k, at(&a, 6, 4), &[], &[]), Some(inside));
    }

    #[test]
    fn step6_closest_by_path_then_y_then_x() {
        let (a, k) = world(&["F.......", ".#####..", ".##o##..", ".#####..", "........"]);
        // All four candidates score 1; from the right the east one is closest.
        assert_eq!(place(&a, &k, at(&a, 7, 2), &[], &[]), Some(at(&a, 4, 2)));
        // From the top-left corner north (3,1) and west (2,2) tie at 3 steps: y wins.
        assert_eq!(place(&a, &k, at(&a, 1, 0), &[], &[]), Some(at(&a, 3, 1)));
        // Path length, not straight-line distance: a wall makes the nearer cell far.
        let (a, k) = world(&["F.X...", "#.X...", "o.X...", "..X...", "..X..#", ".....o"]);
        let (near, far) = (at(&a, 0, 1), at(&a, 5, 4));
        let from = at(&a, 3, 1);
        assert!(a.manhattan(from, near) < a.manhattan(from, far));
        assert_eq!(
            closest(&nav::distances(&a, &k, from), &[near, far]),
            Some(far)
        );
    }

    #[test]
    fn extension_starts_a_new_piece_when_no_candidate_remains() {
        let (a, k) = world(&["F.........", ".oo....##.", ".oo....##.", ".........."]);
        assert_eq!(place(&a, &k, at(&a, 0, 3), &[], &[]), Some(at(&a, 7, 1)));
        // And returns None when the map is complete.
        let (a, k) = world(&["F...", ".oo.", "...."]);
        assert_eq!(place(&a, &k, at(&a, 0, 2), &[], &[]), None);
    }

    /// The searched placement and the reused-buffer path search decide exactly as the
    /// reference (a distance field over the whole map, a fresh breadth-first search) on
    /// random maps, random knowledge and random positions.
    #[test]
    fn searched_placement_and_paths_match_the_reference() {
        use crate::schedule::rng::SplitMix64;
        let mut rng = SplitMix64(12345);
        let mut out = Vec::new();
        let mut checked = 0;
        for _ in 0..3000 {
            let (w, h) = (3 + rng.below(10) as u32, 3 + rng.below(9) as u32);
            let mut t = Vec::new();
            for _ in 0..w * h {
                t.push(match rng.below(10) {
                    0 => Terrain::Obstacle,
                    1..=5 => Terrain::Target,
                    _ => Terrain::Free,
                });
            }
            t[0] = Terrain::Factory;
            if rng.below(2) == 0 {
                t[(w * h - 1) as usize] = Terrain::Factory;
            }
            let a = Arena::new(w, h, t);
            let mut known = FixedBitSet::with_capacity(a.len() as usize);
            for &c in a.targets() {
                if rng.below(3) == 0 {
                    known.insert(c as usize);
                }
            }
            let open: Vec<CellId> = (0..a.len()).filter(|&c| nav::open(&a, &known, c)).collect();
            if open.is_empty() {
                continue;
            }
            let from = open[rng.below(open.len() as u64) as usize];
            let rem: Vec<CellId> = (0..rng.below(4))
                .map(|_| open[rng.below(open.len() as u64) as usize])
                .collect();
            let ex: Vec<CellId> = (0..rng.below(3))
                .map(|_| open[rng.below(open.len() as u64) as usize])
                .collect();
            let reference = next_position(&a, &known, &nav::distances(&a, &known, from), &rem, &ex);
            // A fresh cache per world: what it proved unreachable holds only for this bot.
            let mut s = nav::Scratch::default();
            let count = known.count_ones(..) as u32;
            s.frontier.sync(&a, &known, count, from, 2);
            let searched = next_position_searched(&a, &known, count, from, &rem, &ex, &mut s);
            assert_eq!(searched, reference, "placement from {from} on {w}x{h}");
            let bots: Vec<CellId> = (0..rng.below(4))
                .map(|_| open[rng.below(open.len() as u64) as usize])
                .collect();
            let goal = |c: CellId| a.is_loading(c);
            let blocked = |c: CellId| bots.contains(&c);
            let p = nav::path_to(&a, &known, from, goal, blocked);
            let found = nav::path_into(
                &a,
                &known,
                from,
                goal,
                nav::Bound::loading(&a),
                blocked,
                &mut s,
                &mut out,
            );
            assert_eq!(p.is_some(), found);
            let mut bfs = Vec::new();
            let found_bfs = nav::bfs_path_into(&a, &known, from, goal, blocked, &mut s, &mut bfs);
            assert_eq!(p.is_some(), found_bfs);
            assert_eq!(
                p.as_deref().unwrap_or_default(),
                bfs.as_slice(),
                "breadth-first: the same path"
            );
            // The directed search may take another of the shortest paths: same length, and
            // a real path on the map round the bots, ending at a goal.
            let p = p.unwrap_or_default();
            assert_eq!(p.len(), out.len());
            let mut prev = from;
            for &c in out.iter().rev() {
                assert!(a.adjacent(prev, c) && nav::open(&a, &known, c) && !blocked(c));
                prev = c;
            }
            assert!(out.first().is_none_or(|&g| goal(g)));
            checked += 1;
        }
        assert!(checked > 2500);
    }
    /// The frontier kept across activations decides as the reference does at every step of
    /// a walk: the bot moves through open cells of its map, learns blocks in its window
    /// (and now and then, as a cloned memory would, starts from an empty cache or learns a
    /// block outside the window), and every placement matches a fresh distance field's.
    #[test]
    fn the_kept_frontier_matches_the_reference_along_a_walk() {
        use crate::schedule::rng::SplitMix64;
        let mut rng = SplitMix64(777);
        let mut compared = 0;
        for _ in 0..60 {
            let (w, h) = (6 + rng.below(14) as u32, 6 + rng.below(12) as u32);
            let mut t = Vec::new();
            for _ in 0..w * h {
                t.push(match rng.below(12) {
                    0 => Terrain::Obstacle,
                    1..=7 => Terrain::Target,
                    _ => Terrain::Free,
                });
            }
            t[0] = Terrain::Factory;
            let a = Arena::new(w, h, t);
            let mut known = FixedBitSet::with_capacity(a.len() as usize);
            let mut at = match (0..a.len()).find(|&c| a.is_loading(c)) {
                Some(c) => c,
                None => continue,
            };
            let mut s = nav::Scratch::default();
            let mut count = 0u32;
            let r = 1 + rng.below(2) as u32;
            for _ in 0..150 {
                // Blocks appear round the bot (never under it), sometimes far away.
                for c in a.window(at, r).collect::<Vec<_>>() {
                    if c != at && a.is_target(c) && rng.below(4) == 0 && !known.put(c as usize) {
                        count += 1;
                    }
                }
                if rng.below(20) == 0 {
                    let c = a.targets()[rng.below(a.targets().len() as u64) as usize];
                    if c != at && !known.put(c as usize) {
                        count += 1;
                    }
                }
                if rng.below(30) == 0 {
                    s = nav::Scratch::default();
                }
                s.frontier.sync(&a, &known, count, at, r);
                let mut rem = Vec::new();
                remember_after_drop(&a, &known, at, &mut rem);
                let reference =
                    next_position(&a, &known, &nav::distances(&a, &known, at), &rem, &[]);
                let searched = next_position_searched(&a, &known, count, at, &rem, &[], &mut s);
                assert_eq!(searched, reference, "placement from {at} on {w}x{h}");
                compared += 1;
                let steps: Vec<CellId> = a.n4(at).filter(|&n| nav::open(&a, &known, n)).collect();
                if steps.is_empty() {
                    break;
                }
                at = steps[rng.below(steps.len() as u64) as usize];
            }
        }
        assert!(compared > 3000, "{compared}");
    }

    /// The ring search finds exactly the cell the full scan does, on random shapes
    /// (scattered, in pieces, with the mean outside the shape).
    #[test]
    fn ring_search_centroid_matches_the_full_scan() {
        use crate::schedule::rng::SplitMix64;
        let mut rng = SplitMix64(99);
        for i in 0..2000 {
            let (w, h) = (1 + rng.below(30) as u32, 1 + rng.below(30) as u32);
            let density = 1 + rng.below(20);
            let t: Vec<Terrain> = (0..w * h)
                .map(|_| {
                    if rng.below(density) == 0 {
                        Terrain::Target
                    } else {
                        Terrain::Free
                    }
                })
                .collect();
            let a = Arena::new(w, h, t);
            assert_eq!(
                target_centroid(&a),
                centroid_cell(&a, a.targets()),
                "case {i}"
            );
        }
    }
}
