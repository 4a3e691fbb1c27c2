//! One frame of a recorded run as SVG (`swarmcheck render TRACE --svg OUT.svg --at T`),
//! rebuilt from the trace's events alone (numbering and meanings: [`crate::view::frame`]).
//!
//! Drawn: the grid with coordinates, target cells (pale), blocks (`class="block"`, one
//! element per block), factories, obstacles, every bot not removed as a coloured disc with
//! its id (a small square on it when it carries a block, grey with a cross when crashed,
//! dashed when paused, pale when finished), each bot's path ahead from the recording as a
//! line in its colour and its next recorded drop cell as a dashed square, and — from the
//! failure's own frame on — the cells and bots it names in red and, for a deadlock, the
//! wait-for arrows of [`crate::view::frame::wait_arrows`].

use crate::engine::Status;
use crate::trace::Trace;
use crate::view::frame::{self, Frame};
use crate::world::{CellId, Terrain};
use std::fmt::Write;

/// How far ahead (in ticks) paths and goals are looked up.
pub const HORIZON: u64 = 2000;

/// A bot's colour: hues spread by the golden angle (the viewer uses the same formula).
pub fn bot_colour(id: u32) -> String {
    let hue = (f64::from(id) * 137.508) % 360.0;
    format!("hsl({},70%,42%)", hue.round() as u32)
}

fn xml(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Frame `k` of `trace` as a standalone SVG document. `k` must be at most the tick count.
pub fn frame_svg(trace: &Trace, k: u64) -> String {
    let a = &trace.scenario.arena;
    let (w, h) = (a.width(), a.height());
    let f = Frame::at(trace, k);
    let fail = frame::failure(trace);
    let failing = fail.tick.is_some_and(|t| k >= t);
    let s: u32 = (1200 / w.max(h).max(1)).clamp(4, 24);
    let (ox, oy) = (36u32, 48u32);
    let (gw, gh) = (w * s, h * s);
    let legend_h = 76;
    let (tw, th) = (ox + gw + 16, oy + gh + legend_h);
    let cx = |c: CellId| f64::from(ox) + (f64::from(a.pos(c).x) + 0.5) * f64::from(s);
    let cy = |c: CellId| f64::from(oy) + (f64::from(a.pos(c).y) + 0.5) * f64::from(s);
    let rx = |c: CellId| ox + a.pos(c).x * s;
    let ry = |c: CellId| oy + a.pos(c).y * s;
    let mut o = String::new();
    let _ = writeln!(
        o,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{tw}" height="{th}" viewBox="0 0 {tw} {th}" font-family="sans-serif">"#
    );
    o.push_str(
        r##"<defs><marker id="arrow" viewBox="0 0 10 10" refX="9" refY="5" markerWidth="6" markerHeight="6" orient="auto-start-reverse"><path d="M0,0 L10,5 L0,10 z" fill="#d00"/></marker></defs>
"##,
    );
    let _ = writeln!(
        o,
        r##"<rect x="0" y="0" width="{tw}" height="{th}" fill="#fff"/>"##
    );
    let n = trace.ticks.len();
    let _ = writeln!(
        o,
        r#"<text x="{ox}" y="16" font-size="13" font-weight="bold">{} — {} seed {} — frame {k} of {n} (state after {k} ticks) — outcome {}</text>"#,
        xml(&trace.scenario.name),
        xml(&trace.controller),
        trace.seed,
        trace.outcome.name()
    );
    let _ = writeln!(
        o,
        r#"<text x="{ox}" y="32" font-size="11">placed {}/{} blocks, {} carried, {} loaded, {} lost</text>"#,
        f.placed,
        a.targets().len(),
        f.carried(),
        f.loaded,
        f.lost
    );
    // Terrain.
    let _ = writeln!(
        o,
        r##"<rect class="grid" x="{ox}" y="{oy}" width="{gw}" height="{gh}" fill="#fafafa" stroke="#999"/>"##
    );
    for c in 0..a.len() {
        let (fill, class) = match a.terrain(c) {
            Terrain::Free => continue,
            Terrain::Target => ("#dfe9f7", "target"),
            Terrain::Factory => ("#2e7d32", "factory"),
            Terrain::Obstacle => ("#444", "obstacle"),
        };
        let _ = writeln!(
            o,
            r#"<rect class="{class}" x="{}" y="{}" width="{s}" height="{s}" fill="{fill}"/>"#,
            rx(c),
            ry(c)
        );
    }
    // Grid lines and coordinates.
    let step = if s >= 14 {
        1
    } else if s >= 8 {
        5
    } else {
        10
    };
    let _ = write!(o, r##"<g stroke="#e2e2e2" stroke-width="0.5">"##);
    for x in 1..w {
        let _ = write!(
            o,
            r#"<line x1="{0}" y1="{oy}" x2="{0}" y2="{1}"/>"#,
            ox + x * s,
            oy + gh
        );
    }
    for y in 1..h {
        let _ = write!(
            o,
            r#"<line x1="{ox}" y1="{0}" x2="{1}" y2="{0}"/>"#,
            oy + y * s,
            ox + gw
        );
    }
    o.push_str("</g>\n");
    let _ = write!(
        o,
        r##"<g class="coords" font-size="{}" fill="#555" text-anchor="middle">"##,
        (s as f64 * 0.5).clamp(7.0, 10.0)
    );
    for x in (0..w).step_by(step) {
        let _ = write!(
            o,
            r#"<text x="{}" y="{}">{x}</text>"#,
            ox + x * s + s / 2,
            oy - 4
        );
    }
    for y in (0..h).step_by(step) {
        let _ = write!(
            o,
            r#"<text x="{}" y="{}">{y}</text>"#,
            ox / 2,
            oy + y * s + s / 2 + 3
        );
    }
    o.push_str("</g>\n");
    // Blocks.
    for c in f.blocks.ones() {
        let c = c as CellId;
        let _ = writeln!(
            o,
            r##"<rect class="block" x="{}" y="{}" width="{s}" height="{s}" fill="#8d5a2b" stroke="#5d3a1b" stroke-width="0.5"/>"##,
            rx(c),
            ry(c)
        );
    }
    // Paths ahead and goals, from the recording.
    let ahead = frame::ahead(trace, k, f.bots.len(), HORIZON);
    for (i, (b, ah)) in f.bots.iter().zip(&ahead).enumerate() {
        if b.status == Status::Removed || b.at >= a.len() {
            continue;
        }
        let col = bot_colour(i as u32);
        if !ah.path.is_empty() {
            let mut pts = format!("{:.1},{:.1}", cx(b.at), cy(b.at));
            for &c in ah.path.iter().filter(|&&c| c < a.len()) {
                let _ = write!(pts, " {:.1},{:.1}", cx(c), cy(c));
            }
            let _ = writeln!(
                o,
                r#"<polyline class="plan" data-bot="{i}" points="{pts}" fill="none" stroke="{col}" stroke-width="{:.1}" stroke-opacity="0.7"/>"#,
                (f64::from(s) / 8.0).max(1.0)
            );
        }
        if let Some(g) = ah.goal.filter(|&g| g < a.len()) {
            let _ = writeln!(
                o,
                r#"<rect class="goal" data-bot="{i}" x="{}" y="{}" width="{}" height="{}" fill="none" stroke="{col}" stroke-width="1.5" stroke-dasharray="3,2"/>"#,
                rx(g) + 1,
                ry(g) + 1,
                s.saturating_sub(2),
                s.saturating_sub(2)
            );
        }
    }
    // Failure highlights (under the bots, so ids stay readable).
    if failing {
        for &c in &fail.cells {
            let _ = writeln!(
                o,
                r##"<rect class="named-cell" x="{}" y="{}" width="{s}" height="{s}" fill="#f00" fill-opacity="0.25" stroke="#d00" stroke-width="2.5"/>"##,
                rx(c),
                ry(c)
            );
        }
        for &b in &fail.bots {
            if let Some(bf) = f.bots.get(b as usize).filter(|bf| bf.at < a.len()) {
                let _ = writeln!(
                    o,
                    r##"<circle class="named-bot" data-bot="{b}" cx="{:.1}" cy="{:.1}" r="{:.1}" fill="none" stroke="#d00" stroke-width="2.5"/>"##,
                    cx(bf.at),
                    cy(bf.at),
                    f64::from(s) * 0.62
                );
            }
        }
    }
    // Bots.
    let r = f64::from(s) * 0.4;
    for (i, b) in f.bots.iter().enumerate() {
        if b.status == Status::Removed || b.at >= a.len() {
            continue;
        }
        let (x, y) = (cx(b.at), cy(b.at));
        let (fill, extra) = match b.status {
            Status::Crashed => ("#888".to_string(), ""),
            Status::Finished => (bot_colour(i as u32), r#" fill-opacity="0.45""#),
            Status::Paused { .. } => (bot_colour(i as u32), r#" stroke-dasharray="2,2""#),
            _ => (bot_colour(i as u32), ""),
        };
        let _ = write!(
            o,
            r##"<g class="bot" data-bot="{i}" data-status="{}"><circle cx="{x:.1}" cy="{y:.1}" r="{r:.1}" fill="{fill}" stroke="#222" stroke-width="1"{extra}/>"##,
            b.status.name()
        );
        if b.carrying {
            let q = r * 0.8;
            let _ = write!(
                o,
                r##"<rect class="carried" x="{:.1}" y="{:.1}" width="{q:.1}" height="{q:.1}" fill="#8d5a2b" stroke="#fff" stroke-width="0.8"/>"##,
                x + r * 0.2,
                y - r
            );
        }
        if b.status == Status::Crashed {
            let d = r * 0.6;
            let _ = write!(
                o,
                r##"<path d="M{:.1},{:.1} L{:.1},{:.1} M{:.1},{:.1} L{:.1},{:.1}" stroke="#000" stroke-width="1.5"/>"##,
                x - d,
                y - d,
                x + d,
                y + d,
                x - d,
                y + d,
                x + d,
                y - d
            );
        }
        if s >= 12 {
            let _ = write!(
                o,
                r##"<text x="{x:.1}" y="{:.1}" font-size="{:.1}" fill="#fff" text-anchor="middle">{i}</text>"##,
                y + r * 0.45,
                r * 1.1
            );
        }
        o.push_str("</g>\n");
    }
    // Wait-for arrows of a deadlock.
    if failing && fail.deadlock {
        for w in frame::wait_arrows(trace, &f, &fail.bots) {
            // Over the discs, centre to centre; an unrecorded direction gets a dashed arrow
            // each way, shifted sideways so the two do not overlap.
            let dirs: &[(u32, u32)] = if w.known {
                &[(w.from, w.to)]
            } else {
                &[(w.from, w.to), (w.to, w.from)]
            };
            for &(from, to) in dirs {
                let (p, q) = (f.bots[from as usize].at, f.bots[to as usize].at);
                let (x1, y1, x2, y2) = (cx(p), cy(p), cx(q), cy(q));
                let (dx, dy) = (x2 - x1, y2 - y1);
                let l = (dx * dx + dy * dy).sqrt().max(1e-9);
                let (ux, uy) = (dx / l, dy / l);
                let e = f64::from(s) * 0.12;
                let side = if w.known { 0.0 } else { f64::from(s) * 0.22 };
                let (sx, sy) = (-uy * side, ux * side);
                let dash = if w.known {
                    ""
                } else {
                    r#" stroke-dasharray="4,2""#
                };
                let _ = writeln!(
                    o,
                    r##"<line class="wait" data-from="{from}" data-to="{to}" x1="{:.1}" y1="{:.1}" x2="{:.1}" y2="{:.1}" stroke="#d00" stroke-width="2" marker-end="url(#arrow)"{dash}/>"##,
                    x1 + ux * e + sx,
                    y1 + uy * e + sy,
                    x2 - ux * e + sx,
                    y2 - uy * e + sy
                );
            }
        }
    }
    // Legend.
    let ly = oy + gh + 18;
    let status = if failing {
        xml(&fail.label)
    } else {
        match fail.tick {
            Some(t) => format!("no failure yet (the recorded failure is in tick {t})"),
            None => format!("outcome {}", trace.outcome.name()),
        }
    };
    let _ = writeln!(
        o,
        r##"<text class="status" x="{ox}" y="{ly}" font-size="11" fill="{}">{status}</text>"##,
        if failing { "#d00" } else { "#333" }
    );
    let _ = writeln!(
        o,
        r##"<text x="{ox}" y="{}" font-size="10" fill="#555">brown: block · pale blue: empty target · green: factory · dark: obstacle · disc: bot (id; small square: carrying; grey ×: crashed)</text>"##,
        ly + 16
    );
    let _ = writeln!(
        o,
        r##"<text x="{ox}" y="{}" font-size="10" fill="#555">lines: path ahead, from the recording (next moves up to the next load or drop) · dashed square: next recorded drop</text>"##,
        ly + 32
    );
    let _ = writeln!(
        o,
        r##"<text x="{ox}" y="{}" font-size="10" fill="#555">red: named by the failure · red arrows: wait-for (solid: bumped into; dashed pair: adjacent, direction not recorded)</text>"##,
        ly + 46
    );
    o.push_str("</svg>\n");
    o
}
