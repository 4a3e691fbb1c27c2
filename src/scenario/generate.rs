//! Random shapes of the kinds that break naive controllers, for the tests and campaigns of
//! the `safe` controller (issue 11): 20–40 cells a side, several pieces, holes wider than
//! the sensing window (some closed, some opening to the outside through a one-cell slot),
//! one-cell zigzag corridors of target cells leading off a piece, and thin notches cut
//! into the pieces' sides. (The corridors lie in free margin, so a bot can reach them from
//! either side: they test one-cell passages, not an order forced from the inside out.)
//!
//! A shape is a pure function of its seed (the project's documented stream,
//! [`crate::schedule::rng`]), so a failing generated world is reproduced from its number;
//! `examples/shapes.rs` writes them as ordinary scenario files.

use crate::scenario::Scenario;
use crate::schedule::rng::Rng;
use std::path::Path;

/// The free margin round the shape, with a factory in each corner of the grid.
pub const MARGIN: usize = 3;

/// What a generated shape holds, for the tests to check the generator really makes them.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct Features {
    /// Separate pieces of target cells (1–3): side by side, three free columns apart, the
    /// corridor (if any) joined to the last one.
    pub pieces: usize,
    /// Holes (closed or slotted), each at least `HOLE_MIN` cells a side.
    pub holes: usize,
    /// Holes opened to the outside by a one-cell slot.
    pub slots: usize,
    /// Zigzag corridors (0 or 1): a one-cell-wide path of target cells leaving the last
    /// (rightmost) piece's right side into a margin widened by 8 columns to hold it.
    pub corridors: usize,
    /// Notches cut: one cell wide, 2–4 cells deep into a piece's bottom side, 0–2 a piece.
    /// Counted as cut, so two that fall on the same column count twice.
    pub notches: usize,
}

/// The smallest side of a hole: wider than the sensing window at radius 2 (5 cells).
pub const HOLE_MIN: usize = 6;

struct Canvas {
    w: usize,
    h: usize,
    /// b'#' target, b'.' free.
    cells: Vec<u8>,
}

impl Canvas {
    fn set(&mut self, x: usize, y: usize, v: u8) {
        if x < self.w && y < self.h {
            self.cells[y * self.w + x] = v;
        }
    }
    fn get(&self, x: usize, y: usize) -> u8 {
        self.cells[y * self.w + x]
    }
    fn rect(&mut self, x0: usize, y0: usize, w: usize, h: usize, v: u8) {
        for y in y0..(y0 + h).min(self.h) {
            for x in x0..(x0 + w).min(self.w) {
                self.set(x, y, v);
            }
        }
    }
}

/// The generated map (ASCII, `'#'` target, `'.'` free, `'F'` factory) and what it holds.
pub fn shape(seed: u64) -> (String, Features) {
    let mut rng = Rng::new(Rng::derive(seed, 0x5a_fe));
    let mut r = |lo: usize, hi: usize| lo + rng.below((hi - lo + 1) as u64) as usize;
    let (w, h) = (r(20, 40), r(20, 40));
    let mut c = Canvas {
        w,
        h,
        cells: vec![b'.'; w * h],
    };
    let mut f = Features::default();
    // Pieces: one big block, sometimes split by a free gap into two or three pieces.
    let pieces = r(1, 3);
    let gap = 3;
    let band = (w - gap * (pieces - 1)) / pieces;
    let mut boxes = Vec::new();
    for i in 0..pieces {
        let x0 = i * (band + gap);
        let (bw, bh) = (band, r(h * 2 / 3, h));
        let y0 = r(0, h - bh);
        c.rect(x0, y0, bw, bh, b'#');
        boxes.push((x0, y0, bw, bh));
    }
    f.pieces = pieces;
    // Holes: inside the pieces that have room, at least HOLE_MIN a side, a ring of at least
    // two target cells round them; half of them get a one-cell slot to the outside.
    for &(x0, y0, bw, bh) in &boxes {
        if bw < HOLE_MIN + 4 || bh < HOLE_MIN + 4 {
            continue;
        }
        let n = if bw >= 2 * HOLE_MIN + 6 { r(1, 2) } else { 1 };
        let cols = bw / n;
        for k in 0..n {
            let hw = r(HOLE_MIN, (cols - 4).clamp(HOLE_MIN, 10));
            let hh = r(HOLE_MIN, (bh - 4).min(10));
            if hw + 4 > cols || hh + 4 > bh {
                continue;
            }
            let hx = x0 + k * cols + r(2, cols - hw - 2);
            let hy = y0 + r(2, bh - hh - 2);
            c.rect(hx, hy, hw, hh, b'.');
            f.holes += 1;
            if r(0, 1) == 1 {
                // A one-cell slot straight up from the hole's middle to the piece's top.
                let sx = hx + hw / 2;
                for y in y0..hy {
                    c.set(sx, y, b'.');
                }
                f.slots += 1;
            }
        }
    }
    // Notches: one-cell cuts 2–4 deep into a piece's bottom side.
    for &(x0, y0, bw, bh) in &boxes {
        let k = r(0, 2);
        for _ in 0..k {
            let nx = x0 + r(1, bw - 2);
            let depth = r(2, 4);
            let bottom = y0 + bh;
            for y in bottom.saturating_sub(depth)..bottom {
                c.set(nx, y, b'.');
            }
            f.notches += 1;
        }
    }
    let mut map = c;
    // Corridors: a one-cell zigzag of target cells leaving the last (rightmost) piece's right side
    // into the margin, on a grid wide enough to hold it.
    let corridors = r(0, 1);
    let (mut gw, gh) = (w + 2 * MARGIN, h + 2 * MARGIN);
    let extra = if corridors > 0 { 8 } else { 0 };
    gw += extra;
    let mut grid = vec![b'.'; gw * gh];
    for y in 0..h {
        for x in 0..w {
            grid[(y + MARGIN) * gw + x + MARGIN] = map.get(x, y);
        }
    }
    if corridors > 0 {
        let (x0, y0, bw, bh) = boxes[boxes.len() - 1];
        let mut x = x0 + bw + MARGIN;
        let mut y = y0 + MARGIN + r(1, bh.saturating_sub(2).max(1));
        // Right 2, down/up 2, right 2, ... within the extra columns.
        let mut down = y + 6 < gh - 1;
        for step in 0..4 {
            for _ in 0..2 {
                if x + 1 < gw - 1 {
                    grid[y * gw + x] = b'#';
                    x += 1;
                }
            }
            if step < 3 {
                for _ in 0..2 {
                    grid[y * gw + x] = b'#';
                    y = if down { y + 1 } else { y - 1 };
                }
                down = !down;
            }
        }
        f.corridors = 1;
    }
    map.w = gw;
    map.h = gh;
    map.cells = grid;
    for (x, y) in [(0, 0), (gw - 1, 0), (0, gh - 1), (gw - 1, gh - 1)] {
        map.set(x, y, b'F');
    }
    let mut text = String::with_capacity(gw * gh + gh);
    for y in 0..gh {
        text.push_str(std::str::from_utf8(&map.cells[y * gw..(y + 1) * gw]).expect("ASCII"));
        text.push('\n');
    }
    (text, f)
}

/// The generated shape as a scenario file's text.
pub fn toml(seed: u64, bots: u32) -> String {
    let (map, _) = shape(seed);
    format!("name = \"gen-{seed}\"\nbots = {bots}\n[shape]\nmap = \"\"\"\n{map}\"\"\"\n")
}

/// The generated shape as a scenario.
pub fn scenario(seed: u64, bots: u32) -> Result<Scenario, String> {
    let name = format!("gen-{seed}");
    Scenario::from_toml(
        &format!("{name}.toml"),
        &toml(seed, bots),
        Path::new("."),
        name.clone(),
    )
    .map_err(|e| e.to_string())
}
