//! Text pictures of a world, for people (the terminal) and for diffs (trace replay and diff
//! compare pictures line by line, so one picture is one line per grid row).

pub mod svg;

use crate::engine::{State, Status};
use crate::world::{Arena, CellId, Pos, Terrain};
use fixedbitset::FixedBitSet;

/// The legend printed under every picture.
pub const LEGEND: &str = "legend: # block  o empty target  F factory  X obstacle  . free  b bot  B bot carrying  c crashed bot  ! marked cell";

/// What a picture shows of one bot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct BotMark {
    /// Its cell.
    pub at: CellId,
    /// Whether it carries a block (`B`).
    pub carrying: bool,
    /// Crashed bots are drawn `c`; removed ones not at all.
    pub status: Status,
}

/// A run state's picture. Bots are drawn over their cells; `marks` (e.g. the cells of a
/// violation) are drawn as `!` over everything.
pub fn ascii<M>(state: &State<M>, marks: &[Pos]) -> String {
    let bots: Vec<BotMark> = state
        .bots
        .iter()
        .map(|b| BotMark {
            at: b.at,
            carrying: b.carrying,
            status: b.status,
        })
        .collect();
    paint(&state.world.arena, state.world.blocks(), &bots, marks)
}

/// The picture of any world given as terrain, blocks and bots (also one rebuilt from a
/// trace's events).
pub fn paint(a: &Arena, blocks: &FixedBitSet, bots: &[BotMark], marks: &[Pos]) -> String {
    let (w, h) = (a.width() as usize, a.height() as usize);
    let mut grid: Vec<Vec<u8>> = vec![vec![b'.'; w]; h];
    for c in 0..a.len() {
        let p = a.pos(c);
        grid[p.y as usize][p.x as usize] = match a.terrain(c) {
            Terrain::Free => b'.',
            Terrain::Target if blocks.contains(c as usize) => b'#',
            Terrain::Target => b'o',
            Terrain::Factory => b'F',
            Terrain::Obstacle => b'X',
        };
    }
    for b in bots {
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
