//! Traces: record, replay, diff, export, the corpus, and bad trace files.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use swarmcheck::fault::FaultPlan;
use swarmcheck::oracle::CheckMode;
use swarmcheck::schedule::Shuffle;
use swarmcheck::trace::{self, Trace, jsonl, replay};
use swarmcheck::{Paper, Scenario};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn specs() -> Vec<PathBuf> {
    let mut v: Vec<_> = std::fs::read_dir(root().join("specs"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    v.sort();
    v
}

fn record(s: &Scenario, seed: u64, faults: FaultPlan) -> Trace {
    trace::record(
        &Paper::DEFAULT,
        s,
        Box::new(Shuffle::new(seed)),
        faults,
        seed,
        CheckMode::Fast,
    )
    .1
}

fn cli(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_swarmcheck"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

#[test]
fn record_then_replay_is_identical_for_every_spec_and_20_seeds() {
    for p in specs() {
        let s = Scenario::load(&p).unwrap();
        for seed in 0..20 {
            let t = record(&s, seed, FaultPlan::default());
            // Through the file format, as a user would.
            let (back, writer) = Trace::decode(&t.encode()).unwrap();
            assert_eq!(back, t);
            assert_eq!(writer, env!("CARGO_PKG_VERSION"));
            let r = replay::replay(&Paper::DEFAULT, &back, |_| {});
            assert_eq!(r.divergence, None, "{} seed {seed}", s.name);
            assert_eq!(r.ticks, t.ticks.len() as u64);
            assert_eq!(r.outcome.as_ref(), Some(&t.outcome));
        }
    }
}

#[test]
fn faults_are_recorded_and_replayed() {
    let s = Scenario::load(&root().join("specs/square.toml")).unwrap();
    let plan = FaultPlan::new(
        ["crash@50:1", "remove@80:2", "pause=7@20:0", "blind=30@10:3"]
            .iter()
            .map(|f| f.parse().unwrap())
            .collect(),
    );
    let t = record(&s, 4, plan);
    let faults = t
        .ticks
        .iter()
        .flat_map(|r| r.events)
        .filter(|e| matches!(e.kind, swarmcheck::engine::EventKind::Fault(_)))
        .count();
    assert_eq!(faults, 4);
    assert_eq!(replay::replay(&Paper::DEFAULT, &t, |_| {}).divergence, None);
}

#[test]
fn a_changed_recording_is_reported_where_it_diverges() {
    let s = Scenario::load(&root().join("specs/square.toml")).unwrap();
    let mut t = record(&s, 2, FaultPlan::default());
    // As if an older engine had recorded a different state after tick 40.
    *t.ticks.fingerprint_mut(40) ^= 1;
    let r = replay::replay(&Paper::DEFAULT, &t, |_| {});
    let d = r.divergence.expect("must not pass silently");
    assert_eq!(d.tick, Some(40));
    assert!(d.what.contains("fingerprint"), "{}", d.what);
    // A different decision at tick 10 changes what happens: the events differ there.
    let mut t = record(&s, 2, FaultPlan::default());
    t.ticks.order_mut(10).reverse();
    let d = replay::replay(&Paper::DEFAULT, &t, |_| {})
        .divergence
        .expect("must diverge");
    assert_eq!(d.tick, Some(10));
    assert!(!d.grid_diff().is_empty() || d.what.contains("events"));
    // A recording cut short: the run goes on past its end.
    let mut t = record(&s, 2, FaultPlan::default());
    t.ticks.truncate(30);
    let d = replay::replay(&Paper::DEFAULT, &t, |_| {})
        .divergence
        .expect("must diverge");
    assert!(d.what.contains("goes on"), "{}", d.what);
}

#[test]
fn export_has_the_spec_fields_and_the_recorded_events() {
    let s = Scenario::load(&root().join("specs/ring.toml")).unwrap();
    let plan = FaultPlan::new(vec![
        "pause=3@5:1".parse().unwrap(),
        "blind=4@6:2".parse().unwrap(),
    ]);
    let t = record(&s, 1, plan);
    assert_eq!(t.outcome.name(), "violation");
    let text = jsonl::export(&t);
    let lines: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    let h = &lines[0];
    assert_eq!(h["type"], "header");
    assert_eq!(h["format"], "swarmcheck-trace");
    assert_eq!(h["version"], 1);
    assert_eq!(h["width"], s.arena.width());
    assert_eq!(h["height"], s.arena.height());
    let cells = h["cells"].as_array().unwrap();
    assert_eq!(cells.len(), s.arena.height() as usize);
    assert!(
        cells
            .iter()
            .all(|r| r.as_str().unwrap().len() == s.arena.width() as usize)
    );
    assert_eq!(cells[0].as_str().unwrap().chars().next(), Some('F'));
    assert_eq!(h["bots"].as_array().unwrap().len(), s.starts.len());
    let kinds = |k: &str| lines.iter().filter(|l| l["type"] == k).count();
    use swarmcheck::engine::EventKind::*;
    let recorded = |f: fn(&swarmcheck::engine::EventKind) -> bool| {
        t.ticks
            .iter()
            .flat_map(|r| r.events)
            .filter(|e| f(&e.kind))
            .count()
    };
    assert_eq!(kinds("move"), recorded(|k| matches!(k, Move { .. })));
    assert_eq!(kinds("load"), recorded(|k| matches!(k, Load { .. })));
    assert_eq!(kinds("drop"), recorded(|k| matches!(k, Drop { .. })));
    assert_eq!(kinds("fault"), 2);
    assert_eq!(kinds("violation"), 1);
    assert_eq!(kinds("end"), 1);
    let needs = |k: &str, fields: &[&str]| {
        for l in lines.iter().filter(|l| l["type"] == k) {
            for f in fields {
                assert!(l.get(*f).is_some(), "{k} line lacks {f}: {l}");
            }
        }
    };
    needs("move", &["tick", "bot", "to"]);
    needs("load", &["tick", "bot", "factory"]);
    needs("drop", &["tick", "bot", "at"]);
    needs("fault", &["tick", "bot", "kind"]);
    needs("violation", &["tick", "invariant"]);
    needs("end", &["tick", "outcome", "placed"]);
    let end = lines.last().unwrap();
    assert_eq!(end["type"], "end");
    assert_eq!(end["outcome"], "violation");
    assert_eq!(end["placed"], kinds("drop"));
    // Ticks never go backwards.
    let ticks: Vec<u64> = lines[1..]
        .iter()
        .map(|l| l["tick"].as_u64().unwrap())
        .collect();
    assert!(ticks.windows(2).all(|w| w[0] <= w[1]));
}

#[test]
fn diff_of_a_trace_with_itself_and_of_two_seeds() {
    let s = Scenario::load(&root().join("specs/corridor.toml")).unwrap();
    let a = record(&s, 0, FaultPlan::default());
    assert_eq!(replay::diff(&a, &a), None);
    let b = record(&s, 1, FaultPlan::default());
    let first = a
        .ticks
        .iter()
        .zip(b.ticks.iter())
        .position(|(x, y)| x.order != y.order)
        .unwrap() as u64;
    let d = replay::diff(&a, &b).unwrap();
    assert_eq!((d.tick, d.kind), (first, "decisions"));
    assert!(d.events.contains("order"), "{}", d.events);
}

/// Replays `t` with `ctrl`: no divergence, the same outcome, every tick's fingerprint.
fn reproduces<C: swarmcheck::Controller>(ctrl: &C, t: &Trace, p: &Path) {
    let mut fps = vec![];
    let mut buf = vec![];
    let r = replay::replay(ctrl, t, |st| {
        fps.push(trace::fingerprint(ctrl, st, &mut buf))
    });
    assert_eq!(r.divergence, None, "{}", p.display());
    assert_eq!(r.outcome.as_ref(), Some(&t.outcome), "{}", p.display());
    assert_eq!(
        fps,
        t.ticks.iter().map(|r| r.fingerprint).collect::<Vec<_>>(),
        "{}",
        p.display()
    );
}

#[test]
fn every_corpus_trace_reproduces() {
    let mut n = 0;
    for e in std::fs::read_dir(root().join("corpus")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "trace") {
            continue;
        }
        let t = Trace::load(&p).unwrap_or_else(|e| panic!("{e}"));
        // Failing runs: a failing outcome, or work given up where `verify
        // --fail-incomplete` asked for completion (`safe` on tiny worlds).
        assert!(
            t.outcome.is_failure()
                || (t.outcome == swarmcheck::engine::Outcome::Incomplete
                    && t.schedule.starts_with("verify:")),
            "{}: the corpus holds failing runs",
            p.display()
        );
        // Each trace is replayed by the controller it names (`paper` and `safe` ones).
        match swarmcheck::controller::builtin(&t.controller).unwrap() {
            swarmcheck::controller::Builtin::Paper(c) => reproduces(&c, &t, &p),
            swarmcheck::controller::Builtin::Safe(c) => reproduces(&c, &t, &p),
            swarmcheck::controller::Builtin::Baseline(c) => reproduces(&c, &t, &p),
        }
        // The name is the content address of the bytes.
        let bytes = std::fs::read(&p).unwrap();
        assert_eq!(
            p.file_name().unwrap().to_str().unwrap(),
            t.file_name(&bytes)
        );
        n += 1;
    }
    assert!(
        n >= 2,
        "corpus/ should hold at least a violation and a deadlock"
    );
}

#[test]
fn cli_run_trace_replay_round_trip_and_saving() {
    let d = tempfile::tempdir().unwrap();
    let corridor = root().join("specs/corridor.toml");
    let out = cli(
        &[
            "run",
            corridor.to_str().unwrap(),
            "--trace",
            "t.trace",
            "--jsonl",
            "t.jsonl",
        ],
        d.path(),
    );
    assert_eq!(out.status.code(), Some(0));
    let out = cli(&["replay", "t.trace"], d.path());
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.starts_with("identical over ") && text.contains("outcome complete"),
        "{text}"
    );
    // export gives the same bytes as run --jsonl.
    let out = cli(&["export", "t.trace", "--jsonl"], d.path());
    assert_eq!(out.stdout, std::fs::read(d.path().join("t.jsonl")).unwrap());
    // A failing run is saved under its content address, once, with no temporary left.
    let ring = root().join("specs/ring.toml");
    for _ in 0..2 {
        let out = cli(&["run", ring.to_str().unwrap(), "--corpus", "c"], d.path());
        assert_eq!(out.status.code(), Some(1));
    }
    let saved: Vec<_> = std::fs::read_dir(d.path().join("c"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .collect();
    assert_eq!(saved.len(), 1, "{saved:?}");
    let name = saved[0].file_name().unwrap().to_str().unwrap().to_string();
    assert!(
        name.starts_with("ring-violation-") && name.ends_with(".trace"),
        "{name}"
    );
    let out = cli(&["replay", saved[0].to_str().unwrap(), "--json"], d.path());
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["identical"], true);
    assert_eq!(v["outcome"], "violation");
    // diff of two seeds exits 1 and names the tick; of a file with itself, 0.
    cli(
        &[
            "run",
            corridor.to_str().unwrap(),
            "--seed",
            "1",
            "--trace",
            "u.trace",
        ],
        d.path(),
    );
    let out = cli(&["diff", "t.trace", "u.trace"], d.path());
    assert_eq!(out.status.code(), Some(1));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("first difference at tick "));
    let out = cli(&["diff", "t.trace", "t.trace"], d.path());
    assert_eq!(out.status.code(), Some(0));
}

#[test]
fn cli_replay_of_a_diverging_trace_exits_1_with_a_grid_diff() {
    let d = tempfile::tempdir().unwrap();
    let s = Scenario::load(&root().join("specs/square.toml")).unwrap();
    let mut t = record(&s, 2, FaultPlan::default());
    t.ticks.order_mut(25).rotate_left(1);
    std::fs::write(d.path().join("x.trace"), t.encode()).unwrap();
    let out = cli(&["replay", "x.trace"], d.path());
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.starts_with("diverges at tick 25: the events differ"),
        "{text}"
    );
    assert!(
        text.contains("tick 25 order"),
        "the event diff shows the tick: {text}"
    );
    assert!(
        text.contains("--- expected") && text.contains("+++ actual"),
        "{text}"
    );
}

/// Asserts exit 2 and one line naming the file and saying `want`.
fn bad_trace(bytes: &[u8], want: &str) {
    let d = tempfile::tempdir().unwrap();
    std::fs::write(d.path().join("bad.trace"), bytes).unwrap();
    for cmd in [
        vec!["replay", "bad.trace"],
        vec!["export", "bad.trace", "--jsonl"],
        vec!["diff", "bad.trace", "bad.trace"],
    ] {
        let out = cli(&cmd, d.path());
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{cmd:?}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        assert!(
            err.contains("bad.trace") && err.contains(want),
            "{want:?} not in {err}"
        );
        assert!(!err.contains("panicked"));
    }
}

fn good_bytes() -> Vec<u8> {
    let s = Scenario::load(&root().join("specs/l-shape.toml")).unwrap();
    record(&s, 0, FaultPlan::default()).encode()
}

#[test]
fn truncated_trace() {
    let b = good_bytes();
    bad_trace(&b[..b.len() / 2], "truncated trace");
    bad_trace(&b[..10], "truncated trace");
}

#[test]
fn flipped_byte_fails_the_checksum() {
    let mut b = good_bytes();
    let mid = b.len() / 2;
    b[mid] ^= 0x40;
    bad_trace(&b, "checksum mismatch");
}

#[test]
fn wrong_magic() {
    let mut b = good_bytes();
    b[0] = b'X';
    bad_trace(&b, "wrong magic");
    bad_trace(b"", "empty");
}

#[test]
fn newer_format_version() {
    let mut b = good_bytes();
    b[8..12].copy_from_slice(&(swarmcheck::trace::FORMAT_VERSION + 1).to_le_bytes());
    bad_trace(&b, "newer than this swarmcheck");
}

#[test]
fn json_passed_as_a_trace() {
    let s = Scenario::load(&root().join("specs/l-shape.toml")).unwrap();
    let t = record(&s, 0, FaultPlan::default());
    bad_trace(jsonl::export(&t).as_bytes(), "it is JSON");
}

/// The spooled recorder writes exactly the bytes of the recording kept in memory, for runs
/// that complete, fail, carry faults and end at the tick limit; its corpus name is the one
/// `save_to_corpus` gives; and what it loads back is the same trace.
#[test]
fn spooled_recording_writes_the_same_bytes_as_in_memory() {
    use swarmcheck::engine::Sim;
    use swarmcheck::trace::{Recorder, spool::Spool};
    let d = tempfile::tempdir().unwrap();
    let cases = [
        ("pentagram.toml", 1, FaultPlan::default(), None),
        ("ring.toml", 3, FaultPlan::default(), None),
        (
            "square.toml",
            2,
            FaultPlan::new(vec![
                "crash@12:1".parse().unwrap(),
                "blind=9@5:3".parse().unwrap(),
            ]),
            None,
        ),
        ("cross.toml", 4, FaultPlan::default(), Some(40)),
    ];
    for (name, seed, faults, max_ticks) in cases {
        let mut s = Scenario::load(&root().join("specs").join(name)).unwrap();
        if let Some(m) = max_ticks {
            s.max_ticks = m;
        }
        let ctrl = Paper::DEFAULT;
        let mut sim = Sim::new(&ctrl, &s, Box::new(Shuffle::new(seed)), faults, seed);
        let mut mem = Recorder::new(&ctrl, &sim.state);
        let mut disk = Spool::new(&ctrl, &sim.state).unwrap();
        let mut events = Vec::new();
        while sim.state.outcome.is_none() {
            events.clear();
            let order = sim.tick(&mut events).to_vec();
            mem.tick(&ctrl, &order, &events, &sim.state);
            disk.tick(&ctrl, &order, &events, &sim.state).unwrap();
        }
        let sched = "shuffle".to_string();
        let t = mem.finish(&sim, &s, seed, sched.clone());
        let mut sp = disk.finish(&sim, &s, seed, sched).unwrap();
        let mut bytes = Vec::new();
        sp.write_to(&mut bytes).unwrap();
        assert_eq!(bytes, t.encode(), "{name}");
        assert_eq!(sp.ticks(), t.ticks.len() as u64);
        let saved = sp.save_to_corpus(d.path()).unwrap();
        assert_eq!(
            saved,
            trace::save_to_corpus(&t, d.path()).unwrap(),
            "{name}"
        );
        assert_eq!(std::fs::read(&saved).unwrap(), bytes);
        assert_eq!(sp.load().unwrap(), t, "{name}");
    }
}

/// A campaign records a run only once it has failed, by running it again: the trace it
/// gets must be the one a recording from the first tick gives, byte for byte, and a
/// passing run ends in the same state without one.
#[test]
fn a_run_recorded_after_failing_is_the_run_recorded_from_the_start() {
    let mut failed = 0;
    for path in specs() {
        let s = Scenario::load(&path).unwrap();
        for seed in 0..12 {
            let sched =
                || -> Box<dyn swarmcheck::schedule::Schedule> { Box::new(Shuffle::new(seed)) };
            let (st, late) = trace::record_failing(
                &Paper::DEFAULT,
                &s,
                &sched,
                FaultPlan::default(),
                seed,
                CheckMode::Fast,
            )
            .unwrap();
            let (st0, whole) = trace::record(
                &Paper::DEFAULT,
                &s,
                sched(),
                FaultPlan::default(),
                seed,
                CheckMode::Fast,
            );
            assert_eq!(st, st0, "{} seed {seed}", path.display());
            match late {
                Some(t) => {
                    failed += 1;
                    assert!(whole.outcome.is_failure());
                    assert_eq!(t.encode(), whole.encode(), "{} seed {seed}", path.display());
                }
                None => assert!(
                    !whole.outcome.is_failure(),
                    "{} seed {seed}",
                    path.display()
                ),
            }
        }
    }
    // The specs fail often enough under `paper` for the comparison to mean something.
    assert!(failed >= 5, "only {failed} failing runs");
}

/// Should a run not be a function of its inputs, the re-run that records a failing run
/// ends elsewhere: that is an error naming the run, never a trace of some other run.
#[test]
fn a_failing_run_that_is_not_deterministic_is_an_error() {
    use std::sync::atomic::{AtomicU32, Ordering};
    use swarmcheck::controller::{Action, Controller, Decision, View};
    use swarmcheck::world::{Arena, BotId, CellId};
    /// Waits forever (a deadlock), remembering how many bots were made before it.
    struct Flaky(AtomicU32);
    impl Controller for Flaky {
        type Memory = u32;
        fn name(&self) -> &'static str {
            "flaky"
        }
        fn init(&self, _: &Arena, _: BotId, _: CellId, _: u64) -> u32 {
            self.0.fetch_add(1, Ordering::Relaxed)
        }
        fn decide(&self, _: &View<'_>, _: &mut u32) -> Decision {
            Decision::new(Action::Wait)
        }
    }
    let s = Scenario::load(&root().join("specs/corridor.toml")).unwrap();
    let ctrl = Flaky(AtomicU32::new(0));
    let sched = || -> Box<dyn swarmcheck::schedule::Schedule> { Box::new(Shuffle::new(3)) };
    let e = trace::record_failing(&ctrl, &s, &sched, FaultPlan::default(), 3, CheckMode::Fast)
        .unwrap_err();
    assert!(e.contains("not deterministic"), "{e}");
    assert!(e.contains("corridor seed 3"), "{e}");
    assert!(e.contains("deadlock"), "{e}");
}
