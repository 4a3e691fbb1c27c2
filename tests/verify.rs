//! `verify`: exhaustive exploration of tiny worlds. Exact state counts are pinned (in
//! [`PINNED`], one table, so a change of the controller's tie-breaks is re-pinned in one
//! place); the reductions are checked against the unreduced search state for state.

use std::path::Path;
use std::process::Command;
use swarmcheck::controller::paper::PaperMemory;
use swarmcheck::controller::{Action, Controller, Decision, View};
use swarmcheck::engine::{EventKind, Outcome, State};
use swarmcheck::fault::FaultPlan;
use swarmcheck::oracle::{CheckMode, Oracle};
use swarmcheck::schedule::Shuffle;
use swarmcheck::trace::{Trace, record, replay::replay};
use swarmcheck::verify::ant::Ant;
use swarmcheck::verify::{Config, Report, ScheduleSpace, Verdict, verify};
use swarmcheck::world::{Arena, BotId, CellId, Dir};
use swarmcheck::{Paper, Scenario};

fn scenario(name: &str, map: &str, extra: &str) -> Scenario {
    let text = format!("name = \"{name}\"\n{extra}\n[shape]\nmap = \"\"\"\n{map}\"\"\"\n");
    Scenario::from_toml("test.toml", &text, Path::new("."), name.into()).unwrap()
}

/// Issue 10's ring: a 3×3 ring of target cells round one free cell, 2 bots, radius 1.
const RING3: &str = "F....\n.###.\n.#.#.\n.###.\n.....\n";
/// Two target cells.
const LINE2: &str = "F...\n.##.\n....\n";
/// Three target cells in an L.
const ELL3: &str = "F...\n.##.\n.#..\n....\n";
/// A 2×2 square.
const SQ4: &str = "F...\n.##.\n.##.\n....\n";

/// Four target cells round a factory in the middle: every rotation and reflection maps
/// the arena onto itself.
const CROSS: &str = ".....\n.#.#.\n..F..\n.#.#.\n.....\n";
/// Four target cells round a factory like the blades of a pinwheel: the quarter turns map
/// the arena onto itself, no reflection does.
const PIN: &str = ".#...\n....#\n..F..\n#....\n...#.\n";

/// Small progress bounds, so that `subsets` (where bots may lag for ever) stays tiny.
const SMALL_BOUNDS: &str = "deadlock_ticks = 6\nlivelock_ticks = 12\ncycle_ticks = 4";

fn world(name: &str) -> Scenario {
    let (map, extra) = match name {
        "ring3" => (RING3, "bots = 2\nradius = 1".to_string()),
        "line2" => (LINE2, format!("bots = 2\nradius = 1\n{SMALL_BOUNDS}")),
        "ell3" => (ELL3, format!("bots = 2\nradius = 1\n{SMALL_BOUNDS}")),
        "sq4" => (SQ4, format!("bots = 2\nradius = 1\n{SMALL_BOUNDS}")),
        "ring3b1" => (RING3, format!("bots = 1\nradius = 1\n{SMALL_BOUNDS}")),
        "sq4b1" => (SQ4, format!("bots = 1\nradius = 1\n{SMALL_BOUNDS}")),
        "pin" => (PIN, format!("bots = 1\nradius = 1\n{SMALL_BOUNDS}")),
        "pin2" => (PIN, format!("bots = 2\nradius = 1\n{SMALL_BOUNDS}")),
        "cross" => (CROSS, format!("bots = 2\nradius = 1\n{SMALL_BOUNDS}")),
        "cross3" => (CROSS, format!("bots = 3\nradius = 1\n{SMALL_BOUNDS}")),
        other => panic!("no world {other}"),
    };
    scenario(name, map, &extra)
}

/// `paper` with every bot's memory made as bot 0's (one random stream for all), and so
/// free of identity: `paper` never reads `View::id`, so this controller may declare it and
/// the symmetry reduction has something to merge.
struct Anon(Paper);

impl Controller for Anon {
    type Memory = PaperMemory;
    fn name(&self) -> &'static str {
        "anon-paper"
    }
    fn identity_free(&self) -> bool {
        true
    }
    fn init(&self, arena: &Arena, _id: BotId, start: CellId, seed: u64) -> PaperMemory {
        self.0.init(arena, 0, start, seed)
    }
    fn decide(&self, view: &View<'_>, mem: &mut PaperMemory) -> Decision {
        self.0.decide(view, mem)
    }
    fn encode_memory(&self, m: &PaperMemory, out: &mut Vec<u8>) {
        self.0.encode_memory(m, out)
    }
}

fn cfg(schedule: ScheduleSpace, faults: u32) -> Config {
    Config {
        schedule,
        faults,
        collect_keys: true,
        ..Config::default()
    }
}

use ScheduleSpace::{Permutations as P, Subsets as S};

/// Pinned distinct-state counts: (world, controller, schedule, faults, reduction, states).
/// `anon` is [`Anon`], `ant` is [`Ant`] (equivariant under the grid's symmetries);
/// reductions: `none`, or `+`-joined `por`, `sym` (bots), `grid`. Re-pin here when the
/// controller's behaviour changes on purpose.
const PINNED: &[(&str, &str, ScheduleSpace, u32, &str, u64)] = &[
    ("ring3", "paper", P, 0, "none", 934),
    ("ring3", "paper", P, 0, "por", 934),
    ("ring3", "paper", P, 1, "none", 18665),
    ("ring3", "paper", P, 1, "por", 18665),
    ("line2", "paper", S, 0, "none", 1632),
    ("line2", "paper", S, 0, "por", 1632),
    ("line2", "paper", S, 1, "none", 12785),
    ("line2", "paper", S, 1, "por", 12785),
    ("ell3", "paper", S, 0, "none", 4638),
    ("ell3", "paper", S, 0, "por", 4638),
    ("sq4", "paper", S, 0, "none", 11110),
    ("sq4", "paper", S, 0, "por", 11110),
    ("ring3", "anon", P, 0, "none", 955),
    ("ring3", "anon", P, 0, "sym", 955),
    ("line2", "anon", S, 0, "none", 1632),
    ("line2", "anon", S, 0, "sym", 1632),
    ("line2", "anon", S, 0, "sym+por", 1632),
    ("sq4", "anon", S, 0, "none", 11110),
    ("sq4", "anon", S, 0, "sym", 11110),
    ("ring3", "ant", P, 0, "none", 59),
    ("ring3", "ant", P, 0, "grid", 59),
    ("ring3", "ant", P, 0, "sym", 59),
    ("ring3", "ant", P, 0, "sym+grid", 31),
    ("ring3b1", "ant", S, 0, "none", 764),
    ("ring3b1", "ant", S, 0, "grid", 764),
    ("ring3b1", "ant", S, 0, "grid+por", 764),
    ("sq4", "ant", S, 0, "none", 8000),
    ("sq4", "ant", S, 0, "grid", 8000),
    ("sq4", "ant", S, 0, "sym", 8000),
    ("sq4", "ant", S, 0, "sym+grid", 4189),
    ("sq4b1", "ant", S, 0, "none", 580),
    ("sq4b1", "ant", S, 0, "grid", 580),
    ("pin", "ant", S, 0, "none", 13),
    ("pin", "ant", S, 0, "grid", 13),
    ("pin2", "ant", S, 0, "none", 138),
    ("pin2", "ant", S, 0, "grid", 138),
    ("pin2", "ant", S, 0, "sym", 138),
    ("pin2", "ant", S, 0, "sym+grid", 138),
    ("pin2", "ant", S, 0, "sym+grid+por", 138),
    ("cross", "ant", S, 0, "none", 39),
    ("cross", "ant", S, 0, "grid", 39),
    ("cross", "ant", S, 0, "sym+grid", 27),
    ("cross3", "ant", P, 0, "none", 4),
    ("cross3", "ant", P, 0, "grid", 4),
    ("cross3", "ant", P, 0, "sym+grid+por", 4),
];

fn run(world_name: &str, ctrl: &str, schedule: ScheduleSpace, faults: u32, red: &str) -> Report {
    let s = world(world_name);
    let mut c = cfg(schedule, faults);
    c.por = red.contains("por");
    c.symmetry = red.contains("sym");
    c.grid = red.contains("grid");
    match ctrl {
        "paper" => verify(&Paper::default(), &s, &c),
        "anon" => verify(&Anon(Paper::default()), &s, &c),
        "ant" => verify(&Ant, &s, &c),
        o => panic!("no controller {o}"),
    }
}

#[test]
fn pinned_state_counts() {
    let mut wrong = Vec::new();
    for &(w, ctrl, sch, k, red, want) in PINNED {
        let r = run(w, ctrl, sch, k, red);
        if r.states != want {
            wrong.push(format!(
                "(\"{w}\", \"{ctrl}\", {sch:?}, {k}, \"{red}\", {}) — pinned {want}; {}",
                r.states,
                r.text().lines().next().unwrap_or("")
            ));
        }
    }
    assert!(
        wrong.is_empty(),
        "state counts drifted:\n{}",
        wrong.join("\n")
    );
}

/// The reductions reach the same verdict and exactly the same canonical states.
#[test]
fn por_reaches_the_same_states() {
    for (w, sch, k) in [
        ("ring3", P, 0),
        ("line2", S, 1),
        ("ell3", S, 0),
        ("sq4", S, 0),
    ] {
        let a = run(w, "paper", sch, k, "none");
        let b = run(w, "paper", sch, k, "por");
        assert_eq!(a.verdict, b.verdict, "{w}");
        assert_eq!(a.failure, b.failure, "{w}");
        assert_eq!(a.keys, b.keys, "{w}: POR changed the reachable states");
        assert!(b.transitions <= a.transitions, "{w}");
    }
}

#[test]
fn symmetry_reaches_the_canonical_states() {
    for (w, sch) in [("ring3", P), ("line2", S), ("sq4", S)] {
        let a = run(w, "anon", sch, 0, "none");
        let b = run(w, "anon", sch, 0, "sym");
        assert!(b.symmetric, "{w}: the reduction applied");
        assert_eq!(a.verdict, b.verdict, "{w}");
        assert_eq!(a.failure, b.failure, "{w}");
        if a.verdict == Verdict::Holds {
            assert_eq!(
                a.sym_keys, b.keys,
                "{w}: the reduced search reaches exactly the canonical images"
            );
        }
        assert!(b.states <= a.states, "{w}");
    }
    // `paper` does not declare itself identity-free: the reduction is refused, not unsound.
    let r = run("line2", "paper", S, 0, "sym");
    assert!(!r.symmetric && r.notes.iter().any(|n| n.contains("symmetry off")));
}

#[test]
fn dfs_and_threads_agree_with_bfs() {
    let s = world("sq4");
    let base = verify(&Paper::default(), &s, &cfg(S, 0));
    let mut d = cfg(S, 0);
    d.dfs = true;
    let dfs = verify(&Paper::default(), &s, &d);
    assert_eq!(base.keys, dfs.keys, "DFS reaches the same states");
    assert_eq!(base.verdict, dfs.verdict);
    let ring = world("ring3");
    let one = verify(&Paper::default(), &ring, &cfg(P, 0));
    let mut t = cfg(P, 0);
    t.threads = 2;
    let two = verify(&Paper::default(), &ring, &t);
    assert_eq!((one.states, one.transitions), (two.states, two.transitions));
    assert_eq!(one.keys, two.keys);
    let (a, b) = (one.trace.unwrap(), two.trace.unwrap());
    assert_eq!(
        a.encode(),
        b.encode(),
        "the same counterexample at any thread count"
    );
}

/// The threaded search books what one thread books, a batch of a level after another: the
/// same report, its clock and thread count aside, and the same reachable states. On sq4
/// with a fault (levels of many batches, sibling successors with the same key), on the
/// line of five under `safe` with bot symmetry and partial-order reduction, and cut by a
/// state limit in the middle of a level and by the memory limit.
#[test]
fn threads_book_what_one_thread_books() {
    fn without_clock(r: &Report) -> serde_json::Value {
        let mut j = r.to_json();
        let o = j.as_object_mut().expect("a report is an object");
        for k in ["threads", "seconds", "states_per_second"] {
            assert!(o.remove(k).is_some(), "the report has {k}");
        }
        j
    }
    /// The one-thread report, once two threads gave the same.
    fn agree<C: Controller>(ctrl: &C, s: &Scenario, c: Config) -> Report {
        let one = verify(
            ctrl,
            s,
            &Config {
                threads: 1,
                ..c.clone()
            },
        );
        let two = verify(ctrl, s, &Config { threads: 2, ..c });
        assert_eq!(without_clock(&one), without_clock(&two), "{}", s.name);
        assert!(one.keys.is_some());
        assert_eq!(one.keys, two.keys, "{}", s.name);
        assert_eq!(one.sym_keys, two.sym_keys, "{}", s.name);
        one
    }
    let sq4 = world("sq4");
    assert_eq!(agree(&Paper::default(), &sq4, cfg(S, 1)).states, 86_114);
    let cut = agree(
        &Paper::default(),
        &sq4,
        Config {
            max_states: 5_000,
            ..cfg(S, 1)
        },
    );
    assert_eq!(cut.states, 5_000);
    // Stopped by the memory limit, checked every 4,096 states of a level (sq4's reach
    // 8,002) at either thread count.
    let limited = Config {
        memory_limit: 24 << 20,
        ..cfg(S, 1)
    };
    let stopped = agree(&Paper::default(), &sq4, limited);
    assert!(stopped.memory_limited, "{}", stopped.text());
    assert_eq!(stopped.verdict, Verdict::Inconclusive);
    assert!(
        stopped.states > 5_000 && stopped.states < 86_114,
        "{}",
        stopped.states
    );
    let line5 = Scenario::load(Path::new(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/specs/verify/line5.toml"
    )))
    .unwrap();
    let on_line5 = agree(
        &swarmcheck::controller::Safe,
        &line5,
        Config {
            symmetry: true,
            por: true,
            fail_incomplete: true,
            ..cfg(P, 0)
        },
    );
    assert_eq!(on_line5.states, 101_141);
}

fn failing_outcome(t: &Trace) -> (&'static str, String) {
    match &t.outcome {
        Outcome::Violation { invariant, .. } => ("violation", invariant.clone()),
        o => (o.name(), String::new()),
    }
}

#[test]
fn ring_counterexample_is_shortest_and_replays() {
    let s = world("ring3");
    let r = verify(&Paper::default(), &s, &cfg(P, 0));
    assert_eq!(r.verdict, Verdict::Counterexample);
    assert_eq!(r.failure.as_deref(), Some("violation:no-enclosure"));
    assert_eq!(r.exit_code(), 1);
    let trace = r.trace.clone().unwrap();
    assert_eq!(
        failing_outcome(&trace),
        ("violation", "no-enclosure".to_string())
    );
    assert_eq!(trace.ticks.len() as u32, r.failure_depth.unwrap());
    // An ordinary trace: through its bytes, replayed by the engine, identical.
    let (back, _) = Trace::decode(&trace.encode()).unwrap();
    let rep = replay(&Paper::default(), &back, |_| {});
    assert!(rep.divergence.is_none(), "{:?}", rep.divergence);
    assert_eq!(rep.outcome.as_ref(), Some(&trace.outcome));
    // No shuffle seed finds a shorter one; and some seed finds one at all.
    let mut found = 0;
    for seed in 0..2000 {
        let (_, t) = record(
            &Paper::default(),
            &s,
            Box::new(Shuffle::new(seed)),
            FaultPlan::default(),
            0,
            CheckMode::Fast,
        );
        if t.outcome.is_failure() {
            found += 1;
            assert!(
                trace.ticks.len() <= t.ticks.len(),
                "seed {seed} fails in {} ticks, verify's counterexample has {}",
                t.ticks.len(),
                trace.ticks.len()
            );
        }
    }
    assert!(
        found > 0,
        "shuffle seeds 0..2000 find the failure too (rarely)"
    );
}

#[test]
fn a_world_without_failure_is_proved() {
    let s = scenario("sq4p", SQ4, "bots = 2\nradius = 1");
    let r = verify(&Paper::default(), &s, &cfg(P, 0));
    assert_eq!(r.verdict, Verdict::Holds);
    assert_eq!(r.exit_code(), 0);
    assert!(
        !r.bounded,
        "every reachable state explored, not cut by the tick bound"
    );
    assert!(r.complete_reached && !r.vacuous());
    assert!(r.coverage.iter().all(|c| c.1));
    assert!(r.trace.is_none());
    // With a bound too short to finish, the proof is flagged vacuous.
    let mut short = s.clone();
    short.max_ticks = 3;
    let r = verify(&Paper::default(), &short, &cfg(P, 0));
    assert_eq!(r.verdict, Verdict::Holds);
    assert!(r.bounded && r.vacuous(), "{}", r.text());
}

/// specs/verify/sq4.toml, the world of scripts/verify_instructions.sh, is the sq4 of the
/// pinned counts: the same states under `subsets` as the table's.
#[test]
fn the_sq4_spec_is_the_pinned_sq4() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::load(&root.join("specs/verify/sq4.toml")).unwrap();
    let pinned = PINNED
        .iter()
        .find(|p| (p.0, p.1, p.2, p.3, p.4) == ("sq4", "paper", S, 0, "none"))
        .expect("sq4 is pinned")
        .5;
    let r = verify(&Paper::default(), &s, &cfg(S, 0));
    assert_eq!(r.states, pinned, "{}", r.text());
    let inline = verify(&Paper::default(), &world("sq4"), &cfg(S, 0));
    assert_eq!(r.transitions, inline.transitions);
}

/// Coverage counts the blocks of every terminal state. Terminal states share one key per
/// outcome class, so only the first of each class is new to the visited set: on line5
/// (specs/verify/line5.toml) with `paper`, cut at 8 ticks, the fourth target cell is filled
/// only in states that the tick bound ends, and not in the first of them (covered only from
/// states new to the visited set, 3 cells).
#[test]
fn coverage_counts_every_terminal_state() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut s = Scenario::load(&root.join("specs/verify/line5.toml")).unwrap();
    s.max_ticks = 8;
    let r = verify(&Paper::default(), &s, &cfg(P, 0));
    assert_eq!(r.verdict, Verdict::Holds, "{}", r.text());
    assert!(r.bounded);
    let filled = r.coverage.iter().filter(|c| c.1).count();
    assert_eq!(filled, 4, "{:?}", r.coverage);
    // The fourth is filled at the bound's last tick: with one tick more, its states go on
    // and are new to the visited set.
    let mut longer = s.clone();
    longer.max_ticks = 9;
    let r9 = verify(&Paper::default(), &longer, &cfg(P, 0));
    for (c8, c9) in r.coverage.iter().zip(&r9.coverage) {
        assert!(!c8.1 || c9.1, "{c8:?} covered at 8 ticks and not at 9");
    }
}

/// The oracle's fast path reasons from a sound world, and `verify` lets it do so from the
/// first drop of every successor when the initial world passed the full check. A world
/// that starts unsound (a bot shut in by obstacles, where each drop is locally harmless)
/// must still be judged by the full check at its first drop, as a run judges it (with
/// the fast path from the start, every drop here is locally harmless and it would hold).
#[test]
fn a_world_that_starts_unsound_fails_at_its_first_drop() {
    let s = scenario(
        "walled",
        "F....XXX\n.##..XBX\n.##..XXX\n........\n",
        "bots = 2\nradius = 1",
    );
    let r = verify(&Paper::default(), &s, &cfg(P, 0));
    assert_eq!(r.verdict, Verdict::Counterexample, "{}", r.text());
    assert_eq!(r.failure.as_deref(), Some("violation:no-enclosure"));
    let t = r.trace.as_ref().expect("a counterexample has a trace");
    let drops = t
        .ticks
        .iter()
        .flat_map(|k| k.events)
        .filter(|e| matches!(e.kind, EventKind::Drop { .. }))
        .count();
    assert_eq!(drops, 1, "found at the first drop");
}

/// Each bot tries once to step east: if the cell is taken it waits for it for ever,
/// else it steps and finishes. Two bots side by side: if the western bot acts first it is
/// blocked for good (a state no decision changes); if the eastern one acts first both step.
struct OnceEast;

impl Controller for OnceEast {
    type Memory = u8;
    fn name(&self) -> &'static str {
        "once-east"
    }
    fn init(&self, _: &Arena, _: BotId, _: CellId, _: u64) -> u8 {
        0
    }
    fn decide(&self, v: &View<'_>, m: &mut u8) -> Decision {
        let east = v.arena.step(v.at, Dir::Right);
        match *m {
            0 => match east {
                Some(e) if v.passable(e) && !v.sees_bot_at(e) => {
                    *m = 1;
                    Decision::new(Action::Move(Dir::Right))
                }
                _ => {
                    *m = 2;
                    Decision {
                        wants: east,
                        ..Decision::new(Action::Wait)
                    }
                }
            },
            1 => Decision::new(Action::Finish),
            _ => Decision {
                wants: east,
                ..Decision::new(Action::Wait)
            },
        }
    }
}

#[test]
fn a_deadlock_of_one_interleaving_is_found() {
    let s = scenario("once-east", ".BB.\n....\nF..#\n", "radius = 1");
    // Eastern bot first, every tick: nobody is stuck; the bots finish (incomplete).
    let mut st = State::new(&OnceEast, &s, 0);
    let mut oracle = Oracle::new(CheckMode::Fast);
    let mut ev = Vec::new();
    while st.outcome.is_none() {
        swarmcheck::engine::step(&OnceEast, &mut st, &[], &[1, 0], &mut ev, &mut oracle);
    }
    assert_eq!(st.outcome, Some(Outcome::Incomplete));
    let r = verify(&OnceEast, &s, &cfg(P, 0));
    assert_eq!(r.verdict, Verdict::Counterexample);
    assert_eq!(r.failure.as_deref(), Some("stuck"));
    let t = r.trace.unwrap();
    assert_eq!(
        t.ticks.get(0).unwrap().order,
        &[0, 1],
        "the one bad interleaving"
    );
    let rep = replay(&OnceEast, &t, |_| {});
    assert!(rep.divergence.is_none());
    assert_eq!(
        t.outcome.name(),
        "deadlock",
        "the engine's own bound ends the trace"
    );
}

#[test]
fn faults_find_failures_a_fault_free_search_cannot() {
    // On two cells one fault never breaks anything: the space grows, the proof holds.
    let s = world("line2");
    let free = verify(&Paper::default(), &s, &cfg(P, 0));
    let faulty = verify(&Paper::default(), &s, &cfg(P, 1));
    assert_eq!(
        (free.verdict.clone(), faulty.verdict.clone()),
        (Verdict::Holds, Verdict::Holds)
    );
    assert!(faulty.states > free.states);
    // On the ring one fault walls a bot in sooner than any fault-free schedule can.
    let ring = world("ring3");
    let fault_free = verify(&Paper::default(), &ring, &cfg(P, 0));
    assert_eq!(fault_free.failure_depth, Some(49));
    let r = verify(&Paper::default(), &ring, &cfg(P, 1));
    assert_eq!(r.failure.as_deref(), Some("violation:no-enclosure"));
    assert_eq!(r.failure_depth, Some(34));
    let t = r.trace.unwrap();
    assert_eq!(
        t.faults.events().len(),
        1,
        "the counterexample uses its one fault"
    );
    let rep = replay(&Paper::default(), &t, |_| {});
    assert!(rep.divergence.is_none());
    assert_eq!(
        failing_outcome(&t),
        ("violation", "no-enclosure".to_string())
    );
}

/// Writes a 2-bot, radius-1 scenario of `map` named `name` into `dir`, for the CLI tests.
fn spec_file(dir: &std::path::Path, name: &str, map: &str) -> std::path::PathBuf {
    let spec = dir.join(format!("{name}.toml"));
    std::fs::write(
        &spec,
        format!("name = \"{name}\"\nbots = 2\nradius = 1\n[shape]\nmap = \"\"\"\n{map}\"\"\"\n"),
    )
    .unwrap();
    spec
}

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_swarmcheck"))
}

#[test]
fn cli_verify_json_and_trace() {
    let d = tempfile::tempdir().unwrap();
    let spec = spec_file(d.path(), "ring3", RING3);
    let out_trace = d.path().join("cx.trace");
    let out = bin()
        .arg("verify")
        .arg(&spec)
        .arg("--json")
        .arg("--trace-out")
        .arg(&out_trace)
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let r = &j["results"][0];
    assert_eq!(r["verdict"], "counterexample");
    assert_eq!(r["failure"], "violation:no-enclosure");
    let pinned = PINNED
        .iter()
        .find(|p| p.0 == "ring3" && p.1 == "paper" && p.3 == 0 && p.4 == "none")
        .unwrap()
        .5;
    assert_eq!(r["states"], pinned);
    let rep = bin().arg("replay").arg(&out_trace).output().unwrap();
    assert_eq!(rep.status.code(), Some(0), "the trace replays identically");
    let said = String::from_utf8_lossy(&rep.stdout);
    assert!(
        said.contains("identical") && said.contains("violation"),
        "{said}"
    );
    // In text form, the counterexample comes with the command that opens its viewer.
    let corpus = d.path().join("corpus");
    std::fs::create_dir(&corpus).unwrap();
    let out = bin()
        .arg("verify")
        .arg(&spec)
        .arg("--corpus")
        .arg(&corpus)
        .current_dir(d.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let text = String::from_utf8_lossy(&out.stdout);
    let line = text
        .lines()
        .find(|l| l.contains("view: swarmcheck view "))
        .unwrap_or_else(|| panic!("{text}"));
    assert!(
        line.contains(corpus.to_str().unwrap()) && line.ends_with(".html"),
        "{line}"
    );
}

#[test]
fn bad_input_exits_2() {
    let d = tempfile::tempdir().unwrap();
    let bad = d.path().join("bad.toml");
    std::fs::write(&bad, "bots = \"x\"\n[shape]\nmap = \"#\"\n").unwrap();
    let missing = d.path().join("missing.toml");
    for (args, name) in [
        (vec![bad.display().to_string()], bad.display().to_string()),
        (
            vec![missing.display().to_string()],
            missing.display().to_string(),
        ),
    ] {
        let out = bin().arg("verify").args(&args).output().unwrap();
        assert_eq!(out.status.code(), Some(2));
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{err}");
        assert!(err.contains(&name), "{err}");
    }
    let ok = d.path().join("ok.toml");
    std::fs::write(&ok, format!("[shape]\nmap = \"\"\"\n{LINE2}\"\"\"\n")).unwrap();
    for flags in [
        vec!["--schedule", "sometimes"],
        vec!["--threads", "0"],
        vec!["--symmetry", "maybe"],
        vec!["--controller", "nope"],
    ] {
        let out = bin().arg("verify").arg(&ok).args(&flags).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{flags:?}");
    }
    // Fault kinds: unknown, none, one named twice, or kinds with no fault to place.
    for flags in [
        vec!["--faults", "1", "--fault-kinds", "crash,fire"],
        vec!["--faults", "1", "--fault-kinds", ""],
        vec!["--faults", "1", "--fault-kinds", "pause,pause"],
        vec!["--fault-kinds", "pause"],
    ] {
        let out = bin().arg("verify").arg(&ok).args(&flags).output().unwrap();
        assert_eq!(out.status.code(), Some(2), "{flags:?}");
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(err.trim().lines().count(), 1, "{flags:?}: {err}");
        assert!(err.contains("--fault-kinds"), "{flags:?}: {err}");
    }
}

/// The symmetric key is the same for a state and its renaming, and only then.
#[test]
fn symmetric_key_is_a_canonical_representative() {
    use swarmcheck::verify::model::{Canon, Keyer, Node};
    let s = world("ring3");
    let ctrl = Anon(Paper::default());
    let st = State::new(&ctrl, &s, 0);
    let mut swapped = st.clone();
    // (Occupancy follows from the bots' cells and is not part of the key.)
    swapped.bots.swap(0, 1);
    let node = |st: &State<PaperMemory>| Node {
        state: Box::new(st.clone()),
        faults_left: 0,
    };
    let mut k = Keyer::default();
    let (a, b) = (node(&st), node(&swapped));
    assert_eq!(
        k.key(&ctrl, &a, &Canon::bots()).full,
        k.key(&ctrl, &b, &Canon::bots()).full
    );
    assert_ne!(
        k.key(&ctrl, &a, &Canon::none()),
        k.key(&ctrl, &b, &Canon::none())
    );
    // Two bots exchanging places (bodies only) is a renaming for `anon-paper`, whose
    // memories are alike, but not for `paper`, whose per-bot random streams differ.
    let swap_places = |st: &mut State<PaperMemory>| {
        let (a0, a1) = (st.bots[0].at, st.bots[1].at);
        st.bots[0].at = a1;
        st.bots[1].at = a0;
    };
    let mut places = st.clone();
    swap_places(&mut places);
    assert_eq!(
        k.key(&ctrl, &a, &Canon::bots()).full,
        k.key(&ctrl, &node(&places), &Canon::bots()).full
    );
    let p = Paper::default();
    let st = State::new(&p, &s, 0);
    let mut sw = st.clone();
    swap_places(&mut sw);
    let (a, b) = (node(&st), node(&sw));
    assert_ne!(
        k.key(&p, &a, &Canon::bots()).full,
        k.key(&p, &b, &Canon::bots()).full
    );
}

/// A bot that circles the grid's border clockwise for ever and never builds anything.
struct Circler;

impl Controller for Circler {
    type Memory = ();
    fn name(&self) -> &'static str {
        "circler"
    }
    fn init(&self, _: &Arena, _: BotId, _: CellId, _: u64) {}
    fn decide(&self, v: &View<'_>, _: &mut ()) -> Decision {
        let p = v.arena.pos(v.at);
        let (w, h) = (v.arena.width(), v.arena.height());
        let d = if p.y == 0 && p.x + 1 < w {
            Dir::Right
        } else if p.x + 1 == w && p.y + 1 < h {
            Dir::Down
        } else if p.y + 1 == h && p.x > 0 {
            Dir::Left
        } else {
            Dir::Up
        };
        Decision::new(Action::Move(d))
    }
}

#[test]
fn a_cycle_without_progress_is_a_possible_livelock_with_a_trace() {
    let map = "....\n.#F.\n....\n....\n";
    // Within 30 ticks the engine's livelock bound (200) is not reached: the proof holds,
    // is vacuous (nothing is ever built), and the 12-cell circuit is a possible livelock.
    let s = scenario(
        "circuit",
        map,
        "bots = 1\nstarts = [[0, 0]]\nmax_ticks = 30\nlivelock_ticks = 200\ndeadlock_ticks = 200",
    );
    let r = verify(&Circler, &s, &cfg(P, 0));
    assert_eq!(r.verdict, Verdict::Holds, "{}", r.text());
    assert!(r.vacuous());
    assert_eq!(r.livelocks.len(), 1, "{}", r.text());
    assert_eq!(r.livelocks[0].states, 12);
    let t = r.livelock_trace.expect("the livelock as a trace");
    assert_eq!(t.outcome.name(), "timeout");
    assert!(replay(&Circler, &t, |_| {}).divergence.is_none());
    // With the bound within reach, the same cycle is the engine's livelock: a failure.
    let s = scenario(
        "circuit",
        map,
        "bots = 1\nstarts = [[0, 0]]\nmax_ticks = 100\nlivelock_ticks = 40\ndeadlock_ticks = 200",
    );
    let r = verify(&Circler, &s, &cfg(P, 0));
    assert_eq!(r.failure.as_deref(), Some("livelock"));
    assert_eq!(r.failure_depth, Some(40));
}

/// The grid symmetries an arena has: rotations and reflections that map every cell onto
/// one of the same terrain.
#[test]
fn arena_symmetries_are_the_terrain_preserving_ones() {
    use swarmcheck::verify::model::arena_symmetries;
    let names = |w: &str| -> Vec<&'static str> {
        arena_symmetries(&world(w).arena)
            .into_iter()
            .map(|g| g.0)
            .collect()
    };
    // The factory in a corner leaves the diagonal through it.
    assert_eq!(names("ring3"), ["transpose"]);
    assert_eq!(names("sq4"), ["transpose"]);
    // Not square, and the factory in a corner: none.
    assert!(names("line2").is_empty());
    let mut quarter = names("pin");
    quarter.sort_unstable();
    assert_eq!(quarter, ["rotate-180", "rotate-270", "rotate-90"]);
    // Centred: the whole dihedral group.
    let mut all = names("cross");
    all.sort_unstable();
    assert_eq!(
        all,
        [
            "anti-transpose",
            "mirror-x",
            "mirror-y",
            "rotate-180",
            "rotate-270",
            "rotate-90",
            "transpose"
        ]
    );
    // Each is a permutation of the cells.
    for (_, p) in arena_symmetries(&world("cross").arena) {
        let mut q = p.clone();
        q.sort_unstable();
        assert_eq!(q, (0..p.len() as u32).collect::<Vec<_>>());
    }
}

/// The grid-reduced key of a state and of its mirror image agree; the exact keys do not.
#[test]
fn grid_key_is_a_canonical_representative() {
    use swarmcheck::verify::model::{Canon, Keyer, Node, arena_symmetries};
    let s = world("cross");
    let grid = arena_symmetries(&s.arena);
    let st = State::new(&Ant, &s, 0);
    let node = Node {
        state: Box::new(st.clone()),
        faults_left: 0,
    };
    let canon = Canon {
        bots: false,
        grid: grid.clone(),
    };
    let mut k = Keyer::default();
    // Move both bots by a symmetry through a run of the engine, then compare: the image of
    // the tick-0 state is reached by placing the bots on the image cells.
    for (name, perm) in &grid {
        let mut img = s.clone();
        img.starts = s
            .starts
            .iter()
            .map(|&p| s.arena.pos(perm[s.arena.id(p) as usize]))
            .collect();
        let inode = Node {
            state: Box::new(State::new(&Ant, &img, 0)),
            faults_left: 0,
        };
        assert_eq!(
            k.key(&Ant, &node, &canon).full,
            k.key(&Ant, &inode, &canon).full,
            "{name}"
        );
        if img.starts != s.starts {
            assert_ne!(
                k.key(&Ant, &node, &Canon::none()).full,
                k.key(&Ant, &inode, &Canon::none()).full,
                "{name}"
            );
        }
    }
}

/// The grid reduction (alone, with bot symmetry, with POR) reaches the same verdict and,
/// where the search is complete, exactly the canonical images of the unreduced search's
/// states; and it merges states.
#[test]
fn grid_symmetry_reaches_the_canonical_states() {
    let mut merged = false;
    for (w, sch) in [
        ("ring3", P),
        ("ring3b1", S),
        ("sq4", S),
        ("sq4b1", S),
        ("pin", S),
        ("pin2", S),
        ("cross", S),
        ("cross3", P),
    ] {
        let a = run(w, "ant", sch, 0, "none");
        for red in ["grid", "sym+grid", "grid+por"] {
            let b = run(w, "ant", sch, 0, red);
            assert!(!b.grid_symmetries.is_empty(), "{w} {red}: applied");
            assert_eq!(a.verdict, b.verdict, "{w} {red}");
            assert_eq!(a.failure, b.failure, "{w} {red}");
            assert_eq!(a.failure_depth, b.failure_depth, "{w} {red}");
            assert_eq!(a.complete_reached, b.complete_reached, "{w} {red}");
            assert_eq!(a.coverage, b.coverage, "{w} {red}");
            if a.verdict == Verdict::Holds {
                let want = if red.contains("sym") {
                    &a.sym_grid_keys
                } else {
                    &a.grid_keys
                };
                assert_eq!(want, &b.keys, "{w} {red}: the canonical images exactly");
            }
            assert!(b.states <= a.states, "{w} {red}");
            merged |= b.states < a.states;
        }
    }
    assert!(merged, "the grid reduction merges states somewhere");
    // Where the start maps onto itself only with its bots exchanged (the two bots on the
    // two loading cells either side of the diagonal), bot symmetry alone merges nothing and
    // the grid's symmetry with it does.
    for (w, sch) in [("ring3", P), ("sq4", S)] {
        let sym = run(w, "ant", sch, 0, "sym").states;
        let both = run(w, "ant", sch, 0, "sym+grid").states;
        assert_eq!(sym, run(w, "ant", sch, 0, "none").states, "{w}");
        assert!(both < sym, "{w}: {both} < {sym}");
    }
    // `paper` breaks ties by direction: the grid reduction is refused, with a note.
    let r = run("ring3", "paper", P, 0, "grid");
    assert!(r.grid_symmetries.is_empty());
    assert!(r.notes.iter().any(|n| n.contains("grid symmetry off")));
    assert_eq!(r.states, run("ring3", "paper", P, 0, "none").states);
}

/// `--symmetry on` says which symmetries it applied.
#[test]
fn cli_symmetry_reports_what_it_applied() {
    let d = tempfile::tempdir().unwrap();
    let spec = spec_file(d.path(), "ring3", RING3);
    let out = bin()
        .arg("verify")
        .arg(&spec)
        .args(["--symmetry", "on", "--json", "--corpus"])
        .arg(d.path())
        .output()
        .unwrap();
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let r = &j["results"][0];
    assert_eq!(r["symmetry"], false);
    assert_eq!(r["grid_symmetries"], serde_json::json!([]));
    let notes = r["notes"].to_string();
    assert!(
        notes.contains("symmetry off") && notes.contains("grid symmetry off"),
        "{notes}"
    );
}

/// The graph page of `--explore`: the JSON inside it, parsed.
fn explore_page(
    spec: &Path,
    page: &Path,
    extra: &[&str],
) -> (Option<i32>, serde_json::Value, serde_json::Value) {
    let out = bin()
        .arg("verify")
        .arg(spec)
        .args(["--json", "--explore"])
        .arg(page)
        .args(["--corpus"])
        .arg(page.parent().unwrap())
        .args(extra)
        .output()
        .unwrap();
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let html = std::fs::read_to_string(page).unwrap();
    let start = html
        .find(r#"<script id="graph" type="application/json">"#)
        .unwrap();
    let body = &html[start..];
    let body = &body[body.find('>').unwrap() + 1..body.find("</script>").unwrap()];
    let g: serde_json::Value = serde_json::from_str(body).unwrap();
    (out.status.code(), j["results"][0].clone(), g)
}

#[test]
fn explore_writes_the_whole_graph() {
    let d = tempfile::tempdir().unwrap();
    // A world that holds: every transition is in the page.
    let spec = spec_file(d.path(), "line2", LINE2);
    let page = d.path().join("line2.html");
    let (code, r, g) = explore_page(&spec, &page, &[]);
    assert_eq!(code, Some(0));
    assert_eq!(r["verdict"], "holds");
    let n = g["picture"].as_array().unwrap().len();
    assert_eq!(n as u64, r["states"].as_u64().unwrap());
    assert_eq!(g["depth"].as_array().unwrap().len(), n);
    let edges = g["edges"].as_array().unwrap();
    assert_eq!(edges.len() as u64, r["transitions"].as_u64().unwrap());
    let mut has_out = vec![false; n];
    for e in edges {
        let (a, b) = (
            e[0].as_u64().unwrap() as usize,
            e[1].as_u64().unwrap() as usize,
        );
        assert!(a < n && b < n);
        assert!(e[2].as_str().unwrap().starts_with("order ["), "{e}");
        has_out[a] = true;
    }
    // Every state that is not terminal was expanded; terminal ones have no successors.
    for (i, o) in g["outcome"].as_array().unwrap().iter().enumerate() {
        assert_eq!(has_out[i], o.is_null(), "state {i}");
    }
    assert!(g["failure"].is_null());
    assert!(g["picture"][0].as_str().unwrap().starts_with("F"));
    // The same bytes at two threads.
    let page2 = d.path().join("line2-2.html");
    explore_page(&spec, &page2, &["--threads", "2"]);
    assert_eq!(
        std::fs::read(&page).unwrap(),
        std::fs::read(&page2).unwrap()
    );
    // A world that fails: the page points at the failing state.
    let spec = spec_file(d.path(), "ring3", RING3);
    let page = d.path().join("ring3.html");
    let (code, r, g) = explore_page(&spec, &page, &[]);
    assert_eq!(code, Some(1));
    let f = g["failure"].as_u64().unwrap() as usize;
    assert_eq!(g["outcome"][f], "violation:no-enclosure");
    assert_eq!(g["depth"][f], r["failure_depth"]);
    assert_eq!(
        g["picture"].as_array().unwrap().len() as u64,
        r["states"].as_u64().unwrap()
    );
}

/// `verify` makes successors by copying a state into a spent one (`clone_from`), which
/// keeps the spent memories' search buffers and forgets their caches (`nav::Scratch`).
/// A run continued from such a copy must go exactly as the run itself and as one continued
/// from a clone: the same events every tick, the same outcome. The spent memories are
/// warm (another run's, 60 ticks in, their caches full of other maps), so a cache that
/// outlived its forgetting, or a buffer that decides something, shows as a different run.
/// The same for a clone given the buffers that such warm memories shed
/// (`Controller::shed_memory`, `Controller::refit_memory`), as `verify` refits a state
/// taken from its frontier.
#[test]
fn a_memory_copied_into_a_spent_one_decides_as_a_clone() {
    fn check<C: Controller>(ctrl: &C, name: &str) -> u64
    where
        C::Memory: Default,
    {
        let path = Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("specs")
            .join(name);
        let mut s = Scenario::load(&path).unwrap();
        s.set_bots(6).unwrap();
        let mut compared = 0;
        for seed in 0..3u64 {
            let faults = || swarmcheck::fault::random_plan(seed, 1_000, 6, 3_000);
            let sim = |seed| {
                swarmcheck::engine::Sim::new(ctrl, &s, Box::new(Shuffle::new(seed)), faults(), seed)
            };
            let (mut ahead, mut copied, mut cloned) = (sim(seed), sim(seed), sim(seed));
            let mut refitted = sim(seed);
            // Other runs' memories, 60 ticks in: their caches are of other maps.
            let (mut behind, mut shed) = (sim(seed + 100), sim(seed + 100));
            let mut ev = Vec::new();
            for t in 0..120 {
                if t < 60 {
                    behind.tick(&mut ev);
                    shed.tick(&mut ev);
                }
                ahead.tick(&mut ev);
                copied.tick(&mut ev);
                cloned.tick(&mut ev);
                refitted.tick(&mut ev);
            }
            if ahead.state.outcome.is_some() {
                continue;
            }
            cloned.state = ahead.state.clone();
            let mut st = ahead.state.clone();
            for (b, warm) in st.bots.iter_mut().zip(behind.state.bots.iter_mut().rev()) {
                let mut m = std::mem::take(&mut warm.mem);
                m.clone_from(&b.mem);
                b.mem = m;
            }
            copied.state = st;
            // A clone given the search buffers that the same warm memories shed, as
            // `verify` refits a state taken from its frontier.
            let mut st = ahead.state.clone();
            for (b, warm) in st.bots.iter_mut().zip(shed.state.bots.iter_mut().rev()) {
                let spare = ctrl.shed_memory(&mut warm.mem);
                if let Some(spare) = spare {
                    assert!(
                        ctrl.refit_memory(&mut b.mem, spare).is_none(),
                        "{name}: a clone's memory refused shed buffers"
                    );
                }
            }
            refitted.state = st;
            let (mut e1, mut e2, mut e3, mut e4) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
            while ahead.state.outcome.is_none() {
                e1.clear();
                e2.clear();
                e3.clear();
                e4.clear();
                ahead.tick(&mut e1);
                copied.tick(&mut e2);
                cloned.tick(&mut e3);
                refitted.tick(&mut e4);
                assert_eq!(
                    e1, e2,
                    "{name} seed {seed}: the copy into a spent memory differs"
                );
                assert_eq!(e1, e3, "{name} seed {seed}: the clone differs");
                assert_eq!(
                    e1, e4,
                    "{name} seed {seed}: the clone given shed buffers differs"
                );
                compared += 1;
            }
            assert_eq!(ahead.state.outcome, copied.state.outcome);
            assert_eq!(ahead.state.outcome, cloned.state.outcome);
            assert_eq!(ahead.state.outcome, refitted.state.outcome);
        }
        compared
    }
    let mut ticks = 0;
    for name in ["pentagram.toml", "ring.toml", "corridor.toml"] {
        ticks += check(&Paper::default(), name);
        ticks += check(&swarmcheck::controller::Safe, name);
    }
    assert!(ticks > 1_000, "only {ticks} ticks compared");
}

/// A search that would outgrow `--memory-limit` stops there, inconclusive, and says so,
/// instead of taking the machine's memory: after the same state at any thread count (the
/// limit is checked against an estimate, at the same points), and not at all under a
/// limit it stays below.
#[test]
fn verify_stops_at_the_memory_limit() {
    let d = tempfile::tempdir().unwrap();
    let spec = spec_file(d.path(), "ring3", RING3);
    let run = |limit: &str, threads: &str| {
        let out = bin()
            .args(["verify", "--faults", "1", "--json", "--memory-limit", limit])
            .args(["--threads", threads])
            .arg(&spec)
            .output()
            .unwrap();
        let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        (out.status.code(), j["results"][0].clone())
    };
    let (code, full) = run("4G", "1");
    assert_eq!(code, Some(1), "ring3 with a fault has a counterexample");
    assert_eq!(full["verdict"], "counterexample");
    let (code, small) = run("3M", "1");
    assert_eq!(code, Some(0), "inconclusive exits 0");
    assert_eq!(small["verdict"], "inconclusive");
    let states = small["states"].as_u64().unwrap();
    assert!(states > 0 && states < full["states"].as_u64().unwrap());
    let notes = small["notes"].to_string();
    assert!(notes.contains("stopped at the memory limit"), "{notes}");
    assert!(
        notes.contains("3.0 MiB") || notes.contains("3 MiB"),
        "{notes}"
    );
    let (_, threaded) = run("3M", "2");
    assert_eq!(threaded["states"], small["states"]);
    assert_eq!(threaded["transitions"], small["transitions"]);
}

/// Finishes at its first activation, whatever is left: every run ends `incomplete`.
struct Quitter;

impl Controller for Quitter {
    type Memory = ();
    fn name(&self) -> &'static str {
        "quitter"
    }
    fn init(&self, _: &Arena, _: BotId, _: CellId, _: u64) {}
    fn decide(&self, _: &View<'_>, _: &mut ()) -> Decision {
        Decision::new(Action::Finish)
    }
}

/// An `incomplete` end is a terminal state like any other, until `--fail-incomplete` makes
/// it a failure: then it is the counterexample, and its trace replays to that outcome.
#[test]
fn an_incomplete_end_fails_only_when_asked() {
    let s = scenario("quitter", RING3, "radius = 1\nbots = 2");
    let plain = verify(&Quitter, &s, &cfg(P, 0));
    assert_eq!(plain.verdict, Verdict::Holds);
    assert_eq!(plain.terminals.keys().collect::<Vec<_>>(), ["incomplete"]);
    assert!(plain.vacuous(), "no state completes");
    let asked = Config {
        fail_incomplete: true,
        ..cfg(P, 0)
    };
    let r = verify(&Quitter, &s, &asked);
    assert_eq!(r.verdict, Verdict::Counterexample);
    assert_eq!(r.failure.as_deref(), Some("incomplete"));
    assert_eq!(r.failure_depth, Some(1));
    assert_eq!(r.exit_code(), 1);
    let t = r.trace.expect("a counterexample has a trace");
    let rep = replay(&Quitter, &t, |_| {});
    assert!(rep.divergence.is_none());
    assert_eq!(rep.outcome, Some(Outcome::Incomplete));
}

/// `--progress` reports each breadth-first level on stderr and changes nothing on stdout.
#[test]
fn verify_progress_goes_to_stderr() {
    let d = tempfile::tempdir().unwrap();
    let spec = spec_file(d.path(), "ring3", RING3);
    let run = |progress: bool| {
        let mut c = bin();
        c.current_dir(d.path())
            .args(["verify", "--json"])
            .arg(&spec);
        if progress {
            c.arg("--progress");
        }
        c.output().unwrap()
    };
    let (quiet, loud) = (run(false), run(true));
    assert_eq!(quiet.status.code(), loud.status.code());
    let j = |o: &std::process::Output| {
        let mut v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        v["results"][0]["seconds"] = 0.into();
        v["results"][0]["states_per_second"] = 0.into();
        v
    };
    assert_eq!(j(&quiet), j(&loud));
    assert!(quiet.stderr.is_empty());
    let levels = j(&loud)["results"][0]["max_depth"].as_u64().unwrap();
    let err = String::from_utf8(loud.stderr).unwrap();
    assert!(err.starts_with("verify: depth 1 done: "), "{err}");
    // A line per level done: every level but the one a counterexample stops, if any.
    assert!(
        err.lines().all(|l| l.starts_with("verify: depth ")),
        "{err}"
    );
    assert!(
        err.lines().count() as u64 + 1 >= levels,
        "a line per level: {err}"
    );
}

/// `--fault-kinds` limits the kinds `--faults` places: with pause and blind only, no
/// successor crashes or removes a bot, and the fault choices of a tick are the empty set
/// and one event of each allowed kind on each active bot.
#[test]
fn fault_kinds_limit_the_faults_placed() {
    use swarmcheck::fault::FaultKind;
    use swarmcheck::verify::model::{FaultKinds, fault_choices};
    let s = scenario("ring3", RING3, "radius = 1\nbots = 2");
    let st = State::new(&Paper::default(), &s, 0);
    let all = fault_choices(&st, 1, FaultKinds::ALL);
    assert_eq!(all.len(), 1 + 2 * 4);
    let soft: FaultKinds = "pause,blind".parse().unwrap();
    assert_eq!(soft.names(), ["pause", "blind"]);
    let some = fault_choices(&st, 1, soft);
    assert_eq!(some.len(), 1 + 2 * 2);
    assert!(
        some.iter()
            .flatten()
            .all(|&(_, k)| matches!(k, FaultKind::Pause(1) | FaultKind::Blind(1)))
    );
    assert!("pause,fire".parse::<FaultKinds>().is_err());
    assert!("pause,pause".parse::<FaultKinds>().is_err());
    // A whole search (`safe` holds on the line with any one fault): fewer states, and the
    // report names the kinds.
    let s = scenario("line2", LINE2, "radius = 1\nbots = 2");
    let safe = swarmcheck::controller::Safe;
    let r_all = verify(&safe, &s, &cfg(P, 1));
    let r_soft = verify(
        &safe,
        &s,
        &Config {
            fault_kinds: soft,
            ..cfg(P, 1)
        },
    );
    assert_eq!(
        (r_all.verdict.clone(), r_soft.verdict.clone()),
        (Verdict::Holds, Verdict::Holds)
    );
    assert!(
        r_soft.states < r_all.states,
        "{} {}",
        r_soft.states,
        r_all.states
    );
    assert_eq!(
        r_soft.to_json()["fault_kinds"],
        serde_json::json!(["pause", "blind"])
    );
    assert_eq!(r_soft.to_json()["fail_incomplete"], false);
    assert_eq!(
        r_all.to_json()["fault_kinds"],
        serde_json::json!(["crash", "remove", "pause", "blind"])
    );
}

/// One successor as [`successors_afresh`] makes it: faults, order, state, events.
type Fresh = (
    Vec<(BotId, swarmcheck::fault::FaultKind)>,
    Vec<BotId>,
    State<PaperMemory>,
    Vec<swarmcheck::engine::Event>,
);

/// Every successor of `node` made as the successor function made them before activations
/// were shared between orders: for each fault set and each activation order, a fresh copy
/// of the state, a fresh judge and a whole tick of `engine::act`. The reference for
/// [`shared_prefixes_give_the_successors_of_fresh_orders`].
fn successors_afresh(
    ctrl: &Paper,
    node: &swarmcheck::verify::model::Node<PaperMemory>,
    space: &swarmcheck::verify::model::Space,
) -> Vec<Fresh> {
    use swarmcheck::engine;
    use swarmcheck::fault::FaultEvent;
    use swarmcheck::verify::model;
    let judge = || {
        let mut o = Oracle::default();
        o.reset(space.check);
        o.set_sound(space.root_sound);
        o
    };
    let mut out = Vec::new();
    if node.state.outcome.is_some() {
        return out;
    }
    let t = node.state.tick;
    for faults in model::fault_choices(&node.state, node.faults_left, space.kinds) {
        let plan: Vec<FaultEvent> = faults
            .iter()
            .map(|&(bot, kind)| FaultEvent { tick: t, bot, kind })
            .collect();
        let mut after = (*node.state).clone();
        let mut events = Vec::new();
        engine::begin_tick(&mut after, &plan, &mut events, &mut judge());
        if after.outcome.is_some() {
            out.push((faults, Vec::new(), after, events));
            continue;
        }
        let mut active = Vec::new();
        after.active_ids_into(&mut active);
        for order in model::orders(&active, space.schedule, None) {
            let (mut st, mut ev) = (after.clone(), events.clone());
            engine::act(ctrl, &mut st, &order, &mut ev, &mut judge());
            out.push((faults.clone(), order, st, ev));
        }
    }
    out
}

/// The successor function continues a prefix of activations shared by several orders
/// instead of activating each order from the start of the tick. Every state expanded must
/// have exactly the successors, in the same order, with the same events, as activating
/// each order afresh. The states expanded: the first of a breadth-first walk, and a dive
/// of a few hundred ticks down one successor at a time (so that drops are judged and
/// runs end in the middle of a tick, and later activations of an order meet a state
/// that a finding stopped). The worlds: three bots under `subsets`, where most orders
/// share a prefix; two under both schedules; a bot walled in by obstacles, whose world
/// is unsound from the start, so that its judge's first full check fails at a drop. All
/// with one fault; judges that start sound and not, so that the soundness a full check
/// gives is carried along a prefix.
#[test]
fn shared_prefixes_give_the_successors_of_fresh_orders() {
    use swarmcheck::verify::model::{self, FaultKinds, Node, Space};
    let ctrl = Paper::default();
    let walled = scenario(
        "walled",
        "F....XXX\n.##..XBX\n.##..XXX\n........\n",
        "bots = 2\nradius = 1",
    );
    let (mut drops, mut stopped) = (0, 0);
    for (s, schedule, root_sound) in [
        (world("cross3"), S, true),
        (world("cross3"), S, false),
        (world("sq4"), S, true),
        (world("ring3"), P, true),
        (walled.clone(), S, false),
        (walled, P, false),
    ] {
        let w = s.name.clone();
        let root = Node {
            state: Box::new(State::new(&ctrl, &s, 0)),
            faults_left: 1,
        };
        let space = Space {
            schedule,
            por: false,
            check: CheckMode::default(),
            kinds: FaultKinds::ALL,
            root_sound,
        };
        // Compares the successors of `node` and returns them.
        let (mut expanded, mut compared) = (0, 0);
        let mut expand = |node: &Node<PaperMemory>| {
            expanded += usize::from(node.state.outcome.is_none());
            let got = model::successors(&ctrl, node, &space);
            let want = successors_afresh(&ctrl, node, &space);
            assert_eq!(got.len(), want.len(), "{w}, tick {}", node.state.tick);
            for (g, (faults, order, st, ev)) in got.iter().zip(&want) {
                let at = format!(
                    "{w}, tick {}, faults {faults:?}, order {order:?}",
                    node.state.tick
                );
                assert_eq!(&g.decision.faults, faults, "{at}");
                assert_eq!(&g.decision.order, order, "{at}");
                assert_eq!(&*g.node.state, st, "{at}");
                assert_eq!(&g.events, ev, "{at}");
                drops += ev
                    .iter()
                    .filter(|e| matches!(e.kind, EventKind::Drop { .. }))
                    .count();
                stopped += usize::from(
                    matches!(st.outcome, Some(Outcome::Violation { .. })) && order.len() > 1,
                );
                compared += 1;
            }
            got
        };
        let mut queue = std::collections::VecDeque::from([root.clone()]);
        for _ in 0..100 {
            let node = queue.pop_front().expect("the walk ran out of states");
            queue.extend(expand(&node).into_iter().map(|s| s.node));
        }
        let mut node = root;
        for step in 0..300usize {
            let next: Vec<_> = expand(&node)
                .into_iter()
                .filter(|s| s.node.state.outcome.is_none())
                .collect();
            if next.is_empty() {
                break;
            }
            let pick = (step * 7 + 3) % next.len();
            node = next.into_iter().nth(pick).expect("in range").node;
        }
        // Every state expanded has a successor, and most have several.
        assert!(
            compared > expanded,
            "{w}: only {compared} successors of {expanded} states compared"
        );
    }
    assert!(drops > 100, "only {drops} drops compared");
    assert!(stopped > 0, "no order continued past a finding");
}
