//! Where the next block goes (SPEC §5), computed on a bot's own map.
//!
//! Each of the six steps is a separate function so each can be tested on its own; the order
//! of candidates and every tie-break are exact integer comparisons.
#![allow(missing_docs)] // docs: written on the speed branch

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
pub fn remember_after_drop(arena: &Arena, known: &FixedBitSet, d: CellId) -> Vec<CellId> {
    arena
        .n4(d)
        .filter(|&n| arena.is_target(n) && !known.contains(n as usize))
        .collect()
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
pub fn next_position_searched(
    arena: &Arena,
    known: &FixedBitSet,
    from: CellId,
    remembered: &[CellId],
    excluded: &[CellId],
    s: &mut nav::Scratch,
) -> Option<CellId> {
    if knows_no_block(known) {
        if let Some(c) = centroid_cell(arena, arena.targets()) {
            if !excluded.contains(&c) && nav::closest_of(arena, known, from, &[c], s).is_some() {
                return Some(c);
            }
        }
    } else {
        let mut all = candidates(arena, known, excluded);
        all.retain(|&c| c == from || arena.n4(c).any(|n| nav::open(arena, known, n)));
        let rem: Vec<CellId> = all
            .iter()
            .copied()
            .filter(|c| remembered.contains(c))
            .collect();
        if let Some(c) = best_reachable(arena, known, from, &rem, s) {
            return Some(c);
        }
        if let Some(c) = best_reachable(arena, known, from, &all, s) {
            return Some(c);
        }
    }
    new_piece(arena, known, &nav::distances(arena, known, from), excluded)
}

/// Steps 5–6 over the reachable cells of `cands`: the highest score holding a reachable
/// cell, and the closest cell of that score.
fn best_reachable(
    arena: &Arena,
    known: &FixedBitSet,
    from: CellId,
    cands: &[CellId],
    s: &mut nav::Scratch,
) -> Option<CellId> {
    let mut level: Vec<CellId> = Vec::with_capacity(cands.len());
    for score in (1..=4).rev() {
        level.clear();
        level.extend(
            cands
                .iter()
                .copied()
                .filter(|&c| block_neighbours(arena, known, c) == score),
        );
        if let Some(c) = nav::closest_of(arena, known, from, &level, s) {
            return Some(c);
        }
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
        let r = remember_after_drop(&a, &k, at(&a, 2, 2));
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
        let mut s = nav::Scratch::default();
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
            let searched = next_position_searched(&a, &known, from, &rem, &ex, &mut s);
            assert_eq!(searched, reference, "placement from {from} on {w}x{h}");
            let bots: Vec<CellId> = (0..rng.below(4))
                .map(|_| open[rng.below(open.len() as u64) as usize])
                .collect();
            let goal = |c: CellId| a.is_loading(c);
            let blocked = |c: CellId| bots.contains(&c);
            let p = nav::path_to(&a, &known, from, goal, blocked);
            let found = nav::path_into(&a, &known, from, goal, blocked, &mut s, &mut out);
            assert_eq!(p.is_some(), found);
            assert_eq!(p.unwrap_or_default(), out);
            checked += 1;
        }
        assert!(checked > 2500);
    }
}
