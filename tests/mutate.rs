//! The mutation sweep: every payload byte of two small traces is changed (five ways each),
//! the checksum recomputed, and the result fed to everything that reads a trace — decode,
//! replay, diff, export, the pictures. Nothing may panic: a mutant is either refused by
//! `Trace::decode` with an error or used safely. Its own test binary, because it silences
//! the panic hook while it counts.

use std::panic::{AssertUnwindSafe, catch_unwind};
use swarmcheck::engine::Outcome;
use swarmcheck::fault::{FaultEvent, FaultKind, FaultPlan};
use swarmcheck::oracle::CheckMode;
use swarmcheck::schedule;
use swarmcheck::trace::{self, Trace, jsonl, replay};
use swarmcheck::world::Pos;
use swarmcheck::{Paper, Scenario};
use xxhash_rust::xxh3::xxh3_64;

fn small_traces() -> Vec<Trace> {
    let text = "bots = 2\nradius = 1\n[shape]\nmap = \"\"\"\nF....\n.##..\n.#..X\n....F\n\"\"\"\n";
    let s = Scenario::from_toml("m.toml", text, std::path::Path::new("."), "m".into()).unwrap();
    let faults = FaultPlan::new(vec![
        FaultEvent {
            tick: 2,
            bot: 1,
            kind: FaultKind::Pause(3),
        },
        FaultEvent {
            tick: 4,
            bot: 0,
            kind: FaultKind::Blind(2),
        },
    ]);
    let sched = schedule::by_name("shuffle", 7, s.bounds.livelock_ticks).unwrap();
    let (_, real) = trace::record(&Paper::DEFAULT, &s, sched, faults, 7, CheckMode::Fast);
    assert!(real.ticks.len() > 5, "a run of a few ticks");
    // The same run claiming a violation and a crash, so outcome fields get mutated too.
    let mut claimed = real.clone();
    claimed.ticks.truncate(4);
    claimed.outcome = Outcome::Violation {
        invariant: "no-enclosure".into(),
        tick: 3,
        bots: vec![1, 0],
        cells: vec![Pos::new(1, 1), Pos::new(2, 1)],
        detail: "made up".into(),
    };
    claimed.faults = FaultPlan::new(vec![FaultEvent {
        tick: 1,
        bot: 0,
        kind: FaultKind::Crash,
    }]);
    vec![real, claimed]
}

/// Where the payload lies in a trace file.
fn payload_range(bytes: &[u8]) -> std::ops::Range<usize> {
    let vlen = u16::from_le_bytes([bytes[12], bytes[13]]) as usize;
    14 + vlen + 8..bytes.len() - 8
}

fn reseal(bytes: &mut [u8]) {
    let n = bytes.len() - 8;
    let sum = xxh3_64(&bytes[..n]);
    bytes[n..].copy_from_slice(&sum.to_le_bytes());
}

/// Everything the CLI does with a loaded trace.
fn use_it(t: &Trace, original: &Trace) {
    if t.controller == "paper" {
        let _ = replay::replay(&Paper::DEFAULT, t, |_| {});
    }
    let _ = replay::diff(t, original);
    let _ = replay::diff(original, t);
    let _ = jsonl::export(t);
    let n = t.ticks.len() as u64;
    for at in [
        None,
        Some(0),
        Some(n / 2),
        Some(n.saturating_sub(1)),
        Some(n + 5),
    ] {
        let _ = trace::picture_from_events(t, at);
    }
    let _ = trace::event_lines(t, 0, n);
}

#[test]
fn no_mutant_of_a_trace_panics() {
    let traces = small_traces();
    std::panic::set_hook(Box::new(|_| {}));
    let (mut mutants, mut accepted, mut panics) = (0u64, 0u64, Vec::new());
    for original in &traces {
        let bytes = original.encode();
        assert_eq!(&Trace::decode(&bytes).unwrap().0, original);
        for i in payload_range(&bytes) {
            for how in 0..5u8 {
                let mut m = bytes.clone();
                m[i] = match how {
                    0 => m[i] ^ 0x01,
                    1 => m[i] ^ 0x80,
                    2 => m[i] ^ 0x10,
                    3 => 0x00,
                    _ => 0xff,
                };
                if m[i] == bytes[i] {
                    continue;
                }
                reseal(&mut m);
                mutants += 1;
                let r = catch_unwind(AssertUnwindSafe(|| {
                    if let Ok((t, _)) = Trace::decode(&m) {
                        use_it(&t, original);
                        true
                    } else {
                        false
                    }
                }));
                match r {
                    Ok(true) => accepted += 1,
                    Ok(false) => {}
                    Err(_) => panics.push((i, how)),
                }
            }
        }
    }
    let _ = std::panic::take_hook();
    eprintln!(
        "mutation sweep: {mutants} mutants, {accepted} accepted, {} refused, {} panics",
        mutants - accepted - panics.len() as u64,
        panics.len()
    );
    assert!(mutants > 1000, "{mutants} mutants");
    assert!(
        panics.is_empty(),
        "{} panics, first at {:?}",
        panics.len(),
        panics.first()
    );
}
