//! The exported trace (SPEC §8): JSON Lines that outside tools can read without this crate.
//! Bumps and finishes are the project's own events and are not exported.

use super::Trace;
use crate::engine::{EventKind, Outcome};
use crate::world::Terrain;
use serde_json::json;

/// The whole trace as SPEC §8 JSON Lines, one object per line, in the order things took
/// effect. The `end` line's `tick` is the tick in which the run ended.
pub fn export(trace: &Trace) -> String {
    let s = &trace.scenario;
    let a = &s.arena;
    let cells: Vec<String> = (0..a.height())
        .map(|y| {
            (0..a.width())
                .map(|x| match a.terrain(y * a.width() + x) {
                    Terrain::Target => '#',
                    Terrain::Factory => 'F',
                    Terrain::Obstacle => 'X',
                    Terrain::Free => '.',
                })
                .collect()
        })
        .collect();
    let xy = |c: u32| {
        let p = a.pos(c);
        json!([p.x, p.y])
    };
    let mut out = String::new();
    let mut line = |v: serde_json::Value| {
        out.push_str(&v.to_string());
        out.push('\n');
    };
    line(json!({
        "type": "header", "format": "swarmcheck-trace", "version": 1,
        "width": a.width(), "height": a.height(), "cells": cells,
        "bots": s.starts.iter().map(|p| json!([p.x, p.y])).collect::<Vec<_>>(),
        "scenario": s.name, "controller": trace.controller, "seed": trace.seed,
        "schedule": trace.schedule, "radius": s.radius,
    }));
    let mut placed = 0u64;
    for rec in trace.ticks.iter() {
        for e in rec.events {
            let (t, b) = (e.tick, e.bot);
            match e.kind {
                EventKind::Move { to } => {
                    line(json!({"type": "move", "tick": t, "bot": b, "to": xy(to)}))
                }
                EventKind::Load { factory } => {
                    line(json!({"type": "load", "tick": t, "bot": b, "factory": xy(factory)}))
                }
                EventKind::Drop { at } => {
                    placed += 1;
                    line(json!({"type": "drop", "tick": t, "bot": b, "at": xy(at)}))
                }
                EventKind::Fault(k) => {
                    let mut v = json!({"type": "fault", "tick": t, "bot": b, "kind": k.name()});
                    if let crate::fault::FaultKind::Pause(n) | crate::fault::FaultKind::Blind(n) = k
                    {
                        v["ticks"] = json!(n);
                    }
                    line(v)
                }
                EventKind::Bump { .. } | EventKind::Finish => {}
            }
        }
    }
    let end_tick = trace.ticks.len().saturating_sub(1) as u64;
    if let Outcome::Violation {
        invariant,
        tick,
        bots,
        cells,
        detail,
    } = &trace.outcome
    {
        line(json!({
            "type": "violation", "tick": tick, "invariant": invariant, "bots": bots,
            "cells": cells.iter().map(|c| json!([c.x, c.y])).collect::<Vec<_>>(), "detail": detail,
        }));
    }
    let mut end =
        json!({"type": "end", "tick": end_tick, "outcome": trace.outcome.name(), "placed": placed});
    if let Outcome::Deadlock { bots, detail, .. } = &trace.outcome {
        end["bots"] = json!(bots);
        end["detail"] = json!(detail);
    }
    line(end);
    out
}
