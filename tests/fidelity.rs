//! Fidelity to the paper: rule 4's remedy, "stuck → finished", the Fig. 2 pocket, and the
//! controller variants (`paper-literal`, `paper` with its options) recorded in traces.

use std::path::Path;
use swarmcheck::Scenario;
use swarmcheck::controller::paper::{Options, PaperMemory, tally};
use swarmcheck::controller::{Controller, Paper};
use swarmcheck::engine::{self, EventKind, Outcome, Sim, State, Status};
use swarmcheck::fault::{FaultEvent, FaultKind, FaultPlan};
use swarmcheck::oracle::{CheckMode, Oracle};
use swarmcheck::schedule::Shuffle;
use swarmcheck::trace::{self, replay};
use swarmcheck::world::Pos;

fn scenario(map: &str, extra: &str) -> Scenario {
    let text = format!("{extra}\n[shape]\nmap = \"\"\"\n{map}\"\"\"\n");
    Scenario::from_toml("test.toml", &text, Path::new("."), "test".into()).unwrap()
}

fn spec(name: &str) -> Scenario {
    Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("specs")
            .join(name),
    )
    .unwrap()
}

/// A pocket of two target cells: the inner cell (2,2), walled by blocks on three sides, and
/// its mouth (3,2). The bot stands east of the mouth, loaded, with the mouth as its planned
/// drop cell (a plan made before the walls went up).
const POCKET: &str = "\
F.......
.###....
.###B...
.###....
........
";

fn pocket_state(ctrl: &Paper) -> (Scenario, State<PaperMemory>) {
    let s = scenario(POCKET, "bots = 1");
    let mut st = State::new(ctrl, &s, 0);
    let a = &s.arena;
    // Blocks the bot has seen before (its window now reaches only x >= 2).
    for (x, y) in [(1, 1), (2, 1), (3, 1), (1, 2), (1, 3), (2, 3), (3, 3)] {
        let c = a.id(Pos::new(x, y));
        st.world.put_block(c);
        st.bots[0].learn(c);
    }
    st.loaded = 8;
    st.bots[0].carrying = true;
    st.bots[0].mem.drop_at = Some(a.id(Pos::new(3, 2)));
    (s, st)
}

#[test]
fn rule4_goes_to_the_cut_off_cell_and_drops_there() {
    for ctrl in [Paper::DEFAULT, Paper::LITERAL] {
        let (s, mut st) = pocket_state(&ctrl);
        let a = &s.arena;
        let mut oracle = Oracle::new(CheckMode::Full);
        let mut ev = Vec::new();
        // Tick 0: dropping into the mouth would cut the inner cell off, so the bot heads
        // for the inner cell instead: it steps into the mouth.
        engine::step(&ctrl, &mut st, &[], &[0], &mut ev, &mut oracle);
        assert_eq!(
            ev.last().map(|e| e.kind),
            Some(EventKind::Move {
                to: a.id(Pos::new(3, 2))
            }),
            "{}",
            ctrl.spec()
        );
        assert_eq!(st.bots[0].stats.tally[tally::RULE4_SUBSTITUTIONS], 1);
        assert_eq!(st.bots[0].mem.drop_at, Some(a.id(Pos::new(2, 2))));
        // Tick 1: from the mouth it fills the inner cell.
        ev.clear();
        engine::step(&ctrl, &mut st, &[], &[0], &mut ev, &mut oracle);
        assert_eq!(
            ev.last().map(|e| e.kind),
            Some(EventKind::Drop {
                at: a.id(Pos::new(2, 2))
            })
        );
        assert_eq!(st.outcome, None);
        // And the run finishes the shape with no violation.
        while st.outcome.is_none() {
            ev.clear();
            engine::step(&ctrl, &mut st, &[], &[0], &mut ev, &mut oracle);
        }
        assert_eq!(st.outcome, Some(Outcome::Complete), "{}", ctrl.spec());
    }
}

/// A one-cell corridor from the factories to the target, with bot 0 crashed in it.
const BLOCKED: &str = "\
F.....XXXXXX.....
.................
F.....XXXXXX..#..
";

#[test]
fn a_stuck_bot_leaves_the_work_and_finishes_and_the_run_is_incomplete() {
    let s = scenario(BLOCKED, "starts = [[8, 1], [2, 1]]");
    let crash = FaultPlan::new(vec![FaultEvent {
        tick: 0,
        bot: 0,
        kind: FaultKind::Crash,
    }]);
    let ctrl = Paper::LITERAL;
    let mut sim = Sim::new(&ctrl, &s, Box::new(Shuffle::new(1)), crash, 1);
    let outcome = sim.run(|_, _| {}).clone();
    assert_eq!(outcome, Outcome::Incomplete);
    let b = &sim.state.bots[1];
    assert_eq!(b.status, Status::Finished);
    assert_eq!(b.stats.tally[tally::STUCK_FINISHES], 1);
    assert!(b.carrying, "it loaded a block it could not deliver");
    // It left the corridor and the loading cells: it finished out of everyone's way.
    let at = s.arena.pos(b.at);
    assert!(at.x < 6, "finished at {at}, inside the corridor");
    assert!(!s.arena.is_loading(b.at), "finished on a loading cell {at}");
    // Without line 4 this run ends in the engine's no-progress deadlock; the bot decides it
    // is stuck, leaves and finishes before that bound is reached.
    assert!(
        sim.state.tick < s.bounds.deadlock_ticks,
        "{} ticks",
        sim.state.tick
    );
}

#[test]
fn placement_skips_cells_it_cannot_reach_before_scoring() {
    // The phantom (4,2) has four known block neighbours but cannot be reached; (5,3) scores 3
    // and (6,4) scores 1 and is nearer the bot. Steps 5-6 over the reachable candidates pick
    // (5,3); scoring the phantom first lost the score and took the nearest cell.
    let s = scenario(
        "F.........\n....#.....\n...###....\n....##....\n.....##...\n.........B\n",
        "bots = 1",
    );
    let a = &s.arena;
    let mut known = fixedbitset::FixedBitSet::with_capacity(a.len() as usize);
    for (x, y) in [(4, 1), (3, 2), (5, 2), (4, 3), (5, 4)] {
        known.insert(a.id(Pos::new(x, y)) as usize);
    }
    let from = a.id(Pos::new(9, 5));
    let dist = swarmcheck::controller::nav::distances(a, &known, from);
    assert_eq!(dist[a.id(Pos::new(4, 2)) as usize], u32::MAX);
    let got = swarmcheck::controller::placement::next_position(a, &known, &dist, &[], &[]);
    assert_eq!(got, Some(a.id(Pos::new(5, 3))));
}

#[test]
fn fig2_pockets_are_filled_from_the_inside_and_trap_nobody() {
    // In specs/fig2.toml several bots building at once leave U-shaped pockets: an empty
    // target cell with three block neighbours whose fourth neighbour is another empty target
    // cell (the pocket's mouth). Step 5 fills the inner cell first; the mouth filled first
    // would leave a hole (or a bot standing inside walled in).
    // One known exception, pinned so that drift shows: since the path search's tie-break
    // (Up, Right, Down, Left), `paper-literal` with 4 bots cuts off a target cell on seed
    // 3, the one no-unreachable-hole of docs/FINDINGS.md's radius table (Fig. 2, radius 2).
    // The literal algorithm has no jam handling; `paper` has no such run.
    let known_failure =
        |ctrl: &Paper, bots: u32, seed: u64| *ctrl == Paper::LITERAL && bots == 4 && seed == 3;
    let base = spec("fig2.toml");
    let mut pockets = 0;
    for ctrl in [Paper::DEFAULT, Paper::LITERAL] {
        for bots in [4, 16] {
            let mut s = base.clone();
            s.set_bots(bots).unwrap();
            for seed in 0..20 {
                let mut sim = Sim::new(
                    &ctrl,
                    &s,
                    Box::new(Shuffle::new(seed)),
                    FaultPlan::default(),
                    seed,
                );
                sim.oracle = Oracle::new(CheckMode::Full);
                let mut bad = None;
                sim.run(|st, events| {
                    let w = &st.world;
                    let a = &w.arena;
                    let blocks = |c: u32| a.n4(c).filter(|&n| w.has_block(n)).count();
                    let empty_target = |c: u32| a.is_target(c) && !w.has_block(c);
                    for e in events {
                        let EventKind::Drop { at } = e.kind else {
                            continue;
                        };
                        if blocks(at) == 3 && a.n4(at).any(empty_target) {
                            pockets += 1;
                        }
                        // No drop closes the last side of an empty target cell.
                        if let Some(u) = a.n4(at).find(|&u| empty_target(u) && blocks(u) == 4) {
                            bad = Some((seed, a.pos(u)));
                        }
                    }
                });
                // No run traps anyone or cuts a pocket off; `paper` also always finishes
                // (the literal algorithm may give up, which is another matter).
                let o = sim.state.outcome.as_ref().unwrap();
                if known_failure(&ctrl, bots, seed) {
                    assert!(
                        matches!(o, Outcome::Violation { invariant, .. } if invariant == "no-unreachable-hole"),
                        "paper-literal, 4 bots, seed 3 no longer cuts a cell off: {o:?}"
                    );
                    continue;
                }
                assert!(
                    !matches!(o, Outcome::Violation { .. }),
                    "{} with {bots} bots, seed {seed}: {o:?}",
                    ctrl.spec()
                );
                if ctrl == Paper::DEFAULT {
                    assert_eq!(o, &Outcome::Complete, "paper with {bots} bots, seed {seed}");
                }
                assert_eq!(
                    bad,
                    None,
                    "{}: a pocket was closed from outside",
                    ctrl.spec()
                );
            }
        }
    }
    assert!(pockets > 0, "the Fig. 2 situation never arose");
}

#[test]
fn specs_round_trip_and_bad_options_are_refused() {
    for spec in [
        "paper",
        "paper-literal",
        "paper:give-way=off",
        "paper:patience=off,step-aside=off",
        "paper:stuck=48",
        "paper-literal:cautious=on,stuck=10",
    ] {
        let p = Paper::parse(spec).unwrap().unwrap();
        assert_eq!(p.spec(), spec);
    }
    // The canonical spec names the nearer base; it always parses back to the same variant.
    let p = Paper::parse("paper:patience=off,step-aside=off,cautious=off")
        .unwrap()
        .unwrap();
    assert_eq!(p.spec(), "paper-literal:give-way=on,stuck=192");
    assert_eq!(Paper::parse(&p.spec()).unwrap().unwrap(), p);
    let all_on = Paper::parse("paper-literal:patience=on,give-way=on,step-aside=on,cautious=on");
    assert_eq!(all_on.unwrap().unwrap().spec(), "paper:stuck=48");
    let all_off = Paper::parse("paper:patience=off,give-way=off,step-aside=off,cautious=off");
    assert_eq!(all_off.unwrap().unwrap().spec(), "paper-literal:stuck=192");
    let all_off =
        Paper::parse("paper:patience=off,give-way=off,step-aside=off,cautious=off,stuck=48");
    assert_eq!(all_off.unwrap().unwrap().spec(), "paper-literal");
    let p = Paper::parse("paper-literal:give-way=on").unwrap().unwrap();
    assert_eq!(p.spec(), "paper-literal:give-way=on");
    assert_eq!(Paper::parse(&p.spec()).unwrap().unwrap(), p);
    assert!(Paper::parse("paper:stuck=0").unwrap().is_err());
    assert_eq!(Paper::LITERAL.options, Options::LITERAL);
    assert!(Paper::parse("raster").is_none());
    let e = Paper::parse("paper:nerve=off").unwrap().unwrap_err();
    assert!(e.contains("unknown option \"nerve\""), "{e}");
    let e = Paper::parse("paper:give-way=maybe").unwrap().unwrap_err();
    assert!(e.contains("not on or off"), "{e}");
    assert!(Paper::parse("paper:give-way").unwrap().is_err());
}

#[test]
fn each_option_changes_behaviour_and_the_trace_replays_the_variant() {
    // (spec, seed) runs in which `paper` uses each option: patience and step-aside on the
    // pentagram, give-way in the corridor, cautious on the ring.
    let runs = [
        ("pentagram.toml", 1, "patience", tally::PATIENCE_REJECTIONS),
        ("corridor.toml", 1, "give-way", tally::GIVE_WAYS),
        ("pentagram.toml", 0, "step-aside", tally::STEP_ASIDES),
        ("ring.toml", 7, "cautious", tally::CAUTIOUS_REFUSALS),
    ];
    let record = |ctrl: &Paper, s: &Scenario, seed: u64| {
        let (st, t) = trace::record(
            ctrl,
            s,
            Box::new(Shuffle::new(seed)),
            FaultPlan::default(),
            seed,
            CheckMode::Fast,
        );
        assert_eq!(t.controller, ctrl.spec());
        // The trace names the variant, and replaying that name reproduces the run.
        let back = trace::Trace::decode(&t.encode()).unwrap().0;
        let again = Paper::parse(&back.controller).unwrap().unwrap();
        assert_eq!(again, *ctrl);
        assert_eq!(replay::replay(&again, &back, |_| {}).divergence, None);
        (st, t)
    };
    for (file, seed, option, slot) in runs {
        let s = spec(file);
        let (st, on) = record(&Paper::DEFAULT, &s, seed);
        assert!(
            st.totals().tally[slot] > 0,
            "{option} never acted in {file} seed {seed}"
        );
        let off = Paper::parse(&format!("paper:{option}=off"))
            .unwrap()
            .unwrap();
        let (st_off, t_off) = record(&off, &s, seed);
        assert_eq!(st_off.totals().tally[slot], 0, "{option}=off still acted");
        assert!(
            trace::replay::diff(&on, &t_off).is_some(),
            "{option}=off ran exactly as paper in {file} seed {seed}"
        );
    }
    let (_, t) = record(&Paper::LITERAL, &spec("pentagram.toml"), 1);
    assert_eq!(t.controller, "paper-literal");
}
