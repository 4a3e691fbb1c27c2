//! Text pictures of a world, for people (the terminal) and for diffs (later: trace replay).

use crate::engine::{State, Status};
use crate::world::{Pos, Terrain};

/// The legend printed under every picture.
pub const LEGEND: &str = "legend: # block  o empty target  F factory  X obstacle  . free  b bot  B bot carrying  c crashed bot  ! marked cell";

/// One line per grid row. Bots are drawn over the cell they stand on; `marks` (e.g. the
/// cells of a violation) are drawn as `!` over everything.
pub fn ascii<M>(state: &State<M>, marks: &[Pos]) -> String {
    let a = &state.world.arena;
    let (w, h) = (a.width() as usize, a.height() as usize);
    let mut grid: Vec<Vec<u8>> = vec![vec![b'.'; w]; h];
    for c in 0..a.len() {
        let p = a.pos(c);
        grid[p.y as usize][p.x as usize] = match a.terrain(c) {
            Terrain::Free => b'.',
            Terrain::Target if state.world.has_block(c) => b'#',
            Terrain::Target => b'o',
            Terrain::Factory => b'F',
            Terrain::Obstacle => b'X',
        };
    }
    for b in &state.bots {
        let p = a.pos(b.at);
        let ch = match (b.status, b.carrying) {
            (Status::Removed, _) => continue,
            (Status::Crashed, _) => b'c',
            (_, true) => b'B',
            (_, false) => b'b',
        };
        grid[p.y as usize][p.x as usize] = ch;
    }
    for m in marks {
        if (m.x as usize) < w && (m.y as usize) < h {
            grid[m.y as usize][m.x as usize] = b'!';
        }
    }
    let mut out = String::with_capacity((w + 1) * h);
    for row in grid {
        out.push_str(std::str::from_utf8(&row).expect("ASCII"));
        out.push('\n');
    }
    out
}
