//! The self-contained HTML replay viewer (`swarmcheck view`).
//!
//! One file, everything inline (no network): `viewer.html` is the page; [`html`] puts the
//! run's summary in as JSON and the recorded ticks as base64 of the compact byte stream
//! described on [`encode_ticks`]. The page decodes the stream once, keeps periodic
//! snapshots of the state, and draws a frame by replaying the events from the nearest
//! snapshot, so a frame costs the same at tick 10 and at tick 100,000.
//!
//! The viewer is built from the recorded events alone (see [`frame`] for the numbering and
//! for what "path ahead" and "goal" mean), so a trace made by any controller can be viewed.

pub mod frame;

use crate::engine::{EventKind, Outcome};
use crate::fault::FaultKind;
use crate::trace::Trace;
use crate::world::Terrain;
use serde_json::json;

/// The page, with `/*__META__*/null` and `__DATA__` to fill in.
const TEMPLATE: &str = include_str!("viewer.html");

/// Event codes of the tick stream (the low 4 bits of an event's head).
pub mod code {
    /// Moves: 0..=3 by direction (+x, +y, -x, -y); loads: 4..=7, the factory in that
    /// direction; drops: 8..=11, the dropped cell in that direction.
    pub const MOVE: u64 = 0;
    /// Event code of a load in the page's tick stream.
    pub const LOAD: u64 = 4;
    /// Event code of a drop in the page's tick stream.
    pub const DROP: u64 = 8;
    /// Then the bumped cell.
    pub const BUMP: u64 = 12;
    /// Event code of a finish in the page's tick stream.
    pub const FINISH: u64 = 13;
    /// Then a byte (0 crash, 1 remove, 2 pause, 3 blind) and, for pause and blind, ticks.
    pub const FAULT: u64 = 14;
    /// Then a byte (0 move, 1 load, 2 drop) and the absolute cell: anything not adjacent.
    pub const ABSOLUTE: u64 = 15;
}

fn varint(out: &mut Vec<u8>, mut v: u64) {
    while v >= 0x80 {
        out.push((v as u8) | 0x80);
        v >>= 7;
    }
    out.push(v as u8);
}

/// The recorded ticks as bytes, all integers LEB128 varints. Per tick: the activation
/// order (a count, then bot ids), then the events (a count, then per event a head
/// `bot * 16 + code` followed by the code's operands, see [`code`]). Moves, loads and drops
/// name their cell by its direction from the bot, so most events take two bytes.
pub fn encode_ticks(trace: &Trace) -> Vec<u8> {
    let a = &trace.scenario.arena;
    let mut at: Vec<u32> = trace.scenario.starts.iter().map(|&p| a.id(p)).collect();
    let dir = |from: u32, to: u32| -> Option<u64> {
        let (f, t) = (a.pos(from), a.pos(to));
        if f.y == t.y && t.x == f.x + 1 {
            Some(0)
        } else if f.x == t.x && t.y == f.y + 1 {
            Some(1)
        } else if f.y == t.y && t.x + 1 == f.x {
            Some(2)
        } else if f.x == t.x && t.y + 1 == f.y {
            Some(3)
        } else {
            None
        }
    };
    let len = a.len();
    let mut out = Vec::new();
    for rec in trace.ticks.iter() {
        varint(&mut out, rec.order.len() as u64);
        for &b in rec.order {
            varint(&mut out, u64::from(b));
        }
        varint(&mut out, rec.events.len() as u64);
        for e in rec.events {
            let head = u64::from(e.bot) * 16;
            let here = at.get(e.bot as usize).copied().filter(|&c| c < len);
            let rel = |c: u32| here.filter(|_| c < len).and_then(|h| dir(h, c));
            let absolute = |sub: u8, c: u32, out: &mut Vec<u8>| {
                varint(out, head + code::ABSOLUTE);
                out.push(sub);
                varint(out, u64::from(c));
            };
            match e.kind {
                EventKind::Move { to } => {
                    match rel(to) {
                        Some(d) => varint(&mut out, head + code::MOVE + d),
                        None => absolute(0, to, &mut out),
                    }
                    if let Some(p) = at.get_mut(e.bot as usize) {
                        *p = to;
                    }
                }
                EventKind::Load { factory } => match rel(factory) {
                    Some(d) => varint(&mut out, head + code::LOAD + d),
                    None => absolute(1, factory, &mut out),
                },
                EventKind::Drop { at: c } => match rel(c) {
                    Some(d) => varint(&mut out, head + code::DROP + d),
                    None => absolute(2, c, &mut out),
                },
                EventKind::Bump { at: c } => {
                    varint(&mut out, head + code::BUMP);
                    varint(&mut out, u64::from(c));
                }
                EventKind::Finish => varint(&mut out, head + code::FINISH),
                EventKind::Fault(k) => {
                    varint(&mut out, head + code::FAULT);
                    match k {
                        FaultKind::Crash => out.push(0),
                        FaultKind::Remove => out.push(1),
                        FaultKind::Pause(n) => {
                            out.push(2);
                            varint(&mut out, u64::from(n));
                        }
                        FaultKind::Blind(n) => {
                            out.push(3);
                            varint(&mut out, u64::from(n));
                        }
                    }
                }
            }
        }
    }
    out
}

/// Standard base64 with padding.
pub fn base64(bytes: &[u8]) -> String {
    const A: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut s = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for ch in bytes.chunks(3) {
        let b = [ch[0], *ch.get(1).unwrap_or(&0), *ch.get(2).unwrap_or(&0)];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for i in 0..4 {
            if i <= ch.len() {
                s.push(A[((n >> (18 - 6 * i)) & 63) as usize] as char);
            } else {
                s.push('=');
            }
        }
    }
    s
}

/// The run's summary and static world, as the page reads it.
pub fn meta(trace: &Trace, file_name: &str) -> serde_json::Value {
    let s = &trace.scenario;
    let a = &s.arena;
    let terrain: String = (0..a.len())
        .map(|c| match a.terrain(c) {
            Terrain::Free => '.',
            Terrain::Target => 'T',
            Terrain::Factory => 'F',
            Terrain::Obstacle => 'X',
        })
        .collect();
    let f = frame::failure(trace);
    let outcome = match &trace.outcome {
        Outcome::Violation {
            invariant,
            tick,
            bots,
            cells,
            detail,
        } => json!({"name": "violation", "invariant": invariant, "tick": tick, "bots": bots,
            "cells": cells.iter().map(|p| [p.x, p.y]).collect::<Vec<_>>(), "detail": detail}),
        Outcome::Deadlock { tick, bots, detail } => {
            json!({"name": "deadlock", "tick": tick, "bots": bots, "detail": detail})
        }
        o => json!({"name": o.name()}),
    };
    json!({
        "file": file_name,
        "version": env!("CARGO_PKG_VERSION"),
        "scenario": s.name,
        "controller": trace.controller,
        "seed": trace.seed,
        "schedule": trace.schedule,
        "check": format!("{:?}", trace.check).to_lowercase(),
        "radius": s.radius,
        "max_ticks": s.max_ticks,
        "bounds": {"deadlock_ticks": s.bounds.deadlock_ticks, "livelock_ticks": s.bounds.livelock_ticks, "cycle_ticks": s.bounds.cycle_ticks},
        "width": a.width(),
        "height": a.height(),
        "terrain": terrain,
        "targets": a.targets().len(),
        "starts": s.starts.iter().map(|&p| a.id(p)).collect::<Vec<_>>(),
        "faults": trace.faults.events().iter().map(|e| json!({"tick": e.tick, "bot": e.bot, "kind": e.kind.name(), "arg": match e.kind { FaultKind::Pause(k) | FaultKind::Blind(k) => k, _ => 0 }})).collect::<Vec<_>>(),
        "ticks": trace.ticks.len(),
        "outcome": outcome,
        "failure": {"tick": f.tick, "cells": f.cells, "bots": f.bots, "deadlock": f.deadlock, "label": f.label},
    })
}

/// The viewer page for a trace: the same bytes for the same trace and file name.
pub fn html(trace: &Trace, file_name: &str) -> String {
    // Inside a <script>, "</" could close it: JSON allows "<" only inside strings, where
    // "\u003c" means the same.
    let meta = meta(trace, file_name).to_string().replace('<', "\\u003c");
    let data = base64(&encode_ticks(trace));
    let title = html_escape(&format!(
        "swarmcheck: {} ({})",
        trace.scenario.name, file_name
    ));
    // Split the template itself at its markers, so that nothing filled in is searched.
    let (head, rest) = TEMPLATE
        .split_once("__TITLE__")
        .expect("template has a title");
    let (mid, rest) = rest.split_once("__DATA__").expect("template has data");
    let (mid2, tail) = rest
        .split_once("/*__META__*/null")
        .expect("template has meta");
    let mut out = String::with_capacity(TEMPLATE.len() + meta.len() + data.len() + title.len());
    for part in [head, &title, mid, &data, mid2, &meta, tail] {
        out.push_str(part);
    }
    out
}

fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn base64_matches_rfc4648_vectors() {
        for (i, o) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(i.as_bytes()), o);
        }
    }

    #[test]
    fn the_template_has_each_marker_once_in_order() {
        let at = |m: &str| {
            assert_eq!(TEMPLATE.matches(m).count(), 1, "{m}");
            TEMPLATE.find(m).unwrap()
        };
        assert!(at("__TITLE__") < at("__DATA__"));
        assert!(at("__DATA__") < at("/*__META__*/null"));
    }

    /// Decodes the tick stream the way the page does (src/view/viewer.html, `eachEvent`).
    /// One decoded tick: the order, and (bot, event) pairs.
    type Decoded = (Vec<u32>, Vec<(u32, EventKind)>);

    fn decode(trace: &Trace, bytes: &[u8]) -> Vec<Decoded> {
        let a = &trace.scenario.arena;
        let w = i64::from(a.width());
        let d = [1, w, -1, -w];
        let mut pos: Vec<i64> = trace
            .scenario
            .starts
            .iter()
            .map(|&p| i64::from(a.id(p)))
            .collect();
        let mut p = 0usize;
        let rv = |p: &mut usize| {
            let (mut v, mut shift) = (0u64, 0);
            loop {
                let b = bytes[*p];
                *p += 1;
                v |= u64::from(b & 127) << shift;
                shift += 7;
                if b & 128 == 0 {
                    return v;
                }
            }
        };
        let mut out = Vec::new();
        while p < bytes.len() {
            let n = rv(&mut p);
            let order = (0..n).map(|_| rv(&mut p) as u32).collect();
            let m = rv(&mut p);
            let mut events = Vec::new();
            for _ in 0..m {
                let head = rv(&mut p);
                let (bot, k) = ((head / 16) as u32, head % 16);
                let here = pos[bot as usize];
                let kind = match k {
                    0..=3 => {
                        pos[bot as usize] = here + d[k as usize];
                        EventKind::Move {
                            to: pos[bot as usize] as u32,
                        }
                    }
                    4..=7 => EventKind::Load {
                        factory: (here + d[k as usize - 4]) as u32,
                    },
                    8..=11 => EventKind::Drop {
                        at: (here + d[k as usize - 8]) as u32,
                    },
                    12 => EventKind::Bump {
                        at: rv(&mut p) as u32,
                    },
                    13 => EventKind::Finish,
                    14 => {
                        let f = bytes[p];
                        p += 1;
                        EventKind::Fault(match f {
                            0 => FaultKind::Crash,
                            1 => FaultKind::Remove,
                            2 => FaultKind::Pause(rv(&mut p) as u32),
                            _ => FaultKind::Blind(rv(&mut p) as u32),
                        })
                    }
                    _ => {
                        let sub = bytes[p];
                        p += 1;
                        let c = rv(&mut p) as u32;
                        match sub {
                            0 => {
                                pos[bot as usize] = i64::from(c);
                                EventKind::Move { to: c }
                            }
                            1 => EventKind::Load { factory: c },
                            _ => EventKind::Drop { at: c },
                        }
                    }
                };
                events.push((bot, kind));
            }
            out.push((order, events));
        }
        out
    }

    #[test]
    // `Paper::default()`: the controller may carry options; Default builds it either way.
    #[allow(clippy::default_constructed_unit_structs)]
    fn the_tick_stream_decodes_back_to_every_recorded_event() {
        use crate::fault::{FaultEvent, FaultPlan};
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/corridor.toml");
        let scenario = crate::Scenario::load(std::path::Path::new(path)).unwrap();
        let faults: Vec<FaultEvent> = ["pause=5@3:1", "blind=4@6:2", "crash@40:3", "remove@60:0"]
            .iter()
            .map(|f| f.parse().unwrap())
            .collect();
        let sched = crate::schedule::by_name("shuffle", 7, 1000).unwrap();
        let (_, trace) = crate::trace::record(
            &crate::Paper::default(),
            &scenario,
            sched,
            FaultPlan::new(faults),
            7,
            crate::oracle::CheckMode::Fast,
        );
        let bytes = encode_ticks(&trace);
        let got = decode(&trace, &bytes);
        assert_eq!(got.len(), trace.ticks.len());
        let mut kinds = std::collections::BTreeSet::new();
        for (t, (rec, (order, events))) in trace.ticks.iter().zip(&got).enumerate() {
            assert_eq!(rec.order, &order[..], "order of tick {t}");
            let want: Vec<(u32, EventKind)> = rec.events.iter().map(|e| (e.bot, e.kind)).collect();
            assert_eq!(&want, events, "events of tick {t}");
            for e in rec.events {
                kinds.insert(match e.kind {
                    EventKind::Move { .. } => 0,
                    EventKind::Load { .. } => 1,
                    EventKind::Drop { .. } => 2,
                    EventKind::Bump { .. } => 3,
                    EventKind::Finish => 4,
                    EventKind::Fault(_) => 5,
                });
            }
        }
        assert!(kinds.len() >= 4, "moves, loads, drops and faults at least");
        // About two bytes per event and per activation, as documented.
        let events: usize = trace
            .ticks
            .iter()
            .map(|t| t.events.len() + t.order.len())
            .sum();
        assert!(
            bytes.len() < 3 * events + 2 * trace.ticks.len(),
            "{} bytes",
            bytes.len()
        );
    }

    #[test]
    fn varints() {
        let mut v = Vec::new();
        varint(&mut v, 0);
        varint(&mut v, 127);
        varint(&mut v, 128);
        varint(&mut v, 300);
        assert_eq!(v, [0, 127, 0x80, 1, 0xac, 2]);
    }
}
