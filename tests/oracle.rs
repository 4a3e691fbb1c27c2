//! The oracle on hand-built worlds: each failure is reported at exactly the tick it happens,
//! naming exactly the bots and cells involved; a legal enclosure is not a failure.

use std::path::Path;
use swarmcheck::controller::{Action, Controller, Decision, View};
use swarmcheck::engine::{Outcome, Sim, State};
use swarmcheck::fault::FaultPlan;
use swarmcheck::oracle::CheckMode;
use swarmcheck::schedule::{RoundRobin, Shuffle};
use swarmcheck::world::{Arena, BotId, CellId, Dir, Pos};
use swarmcheck::{Paper, Scenario};

/// One step of a script: an action, and for a wait the cell waited for.
type Step = (Action, Option<Pos>);

/// A controller that plays a fixed script per bot, then waits.
struct Script(Vec<Vec<Step>>);

impl Controller for Script {
    type Memory = usize;
    fn name(&self) -> &'static str {
        "script"
    }
    fn init(&self, _: &Arena, _: BotId, _: CellId, _: u64) -> usize {
        0
    }
    fn decide(&self, view: &View<'_>, next: &mut usize) -> Decision {
        let (action, wants) = self.0[view.id as usize]
            .get(*next)
            .copied()
            .unwrap_or((Action::Wait, None));
        *next += 1;
        Decision {
            wants: wants.map(|p| view.arena.id(p)),
            ..Decision::new(action)
        }
    }
}

fn scenario(map: &str, extra: &str) -> Scenario {
    let text = format!("{extra}\n[shape]\nmap = \"\"\"\n{map}\"\"\"\n");
    Scenario::from_toml("test.toml", &text, Path::new("."), "test".into()).unwrap()
}

fn drop_at(s: &Scenario, x: u32, y: u32) -> Action {
    Action::Drop(s.arena.id(Pos::new(x, y)))
}

fn run_script(s: &Scenario, script: Vec<Vec<Step>>, mode: CheckMode) -> State<usize> {
    let ctrl = Script(script);
    let mut sim = Sim::new(&ctrl, s, Box::new(RoundRobin), FaultPlan::default(), 0);
    sim.oracle = swarmcheck::oracle::Oracle::new(mode);
    sim.run(|_, _| {});
    sim.state
}

/// Bot 0 loads (tick 0), steps down (tick 1) and drops into the only way out of the pocket
/// where bot 1 stands (tick 2).
const POCKET: &str = "FBXXX\n..#BX\n..XXX\n";
/// The same pocket, but holding an empty target cell instead of a bot.
const HOLE: &str = "FBXXX\n..##X\n..XXX\n";
/// The same pocket, empty and not part of the target: closing it is legal.
const RING: &str = "FBXXX\n..#.X\n..XXX\n";

/// Asserts that a run ended with this violation.
fn expect_violation(st: &State<usize>, mode: CheckMode, want: (&str, u64, Vec<BotId>, Vec<Pos>)) {
    match &st.outcome {
        Some(Outcome::Violation {
            invariant,
            tick,
            bots,
            cells,
            ..
        }) => {
            assert_eq!(
                (invariant.as_str(), *tick, bots.clone(), cells.clone()),
                want,
                "{mode:?}"
            );
        }
        other => panic!("{mode:?}: expected a violation, got {other:?}"),
    }
}

fn load_step_drop(s: &Scenario) -> Vec<Step> {
    vec![
        (Action::Load, None),
        (Action::Move(Dir::Down), None),
        (drop_at(s, 2, 1), None),
    ]
}

#[test]
fn a_drop_that_walls_in_a_bot_is_reported_at_its_tick() {
    for mode in [CheckMode::Fast, CheckMode::Full] {
        let s = scenario(POCKET, "");
        let st = run_script(&s, vec![load_step_drop(&s), vec![]], mode);
        let cells = vec![Pos::new(2, 1), Pos::new(3, 1)];
        expect_violation(&st, mode, ("no-enclosure", 2, vec![0, 1], cells));
        assert_eq!(st.tick, 3, "the run stops in the tick of the violation");
    }
}

#[test]
fn a_drop_that_cuts_off_an_empty_target_cell_is_reported_at_its_tick() {
    for mode in [CheckMode::Fast, CheckMode::Full] {
        let s = scenario(HOLE, "bots = 1");
        let st = run_script(&s, vec![load_step_drop(&s)], mode);
        let cells = vec![Pos::new(2, 1), Pos::new(3, 1)];
        expect_violation(&st, mode, ("no-unreachable-hole", 2, vec![0], cells));
    }
}

#[test]
fn closing_a_ring_round_an_empty_non_target_hole_is_legal() {
    for mode in [CheckMode::Fast, CheckMode::Full] {
        let s = scenario(RING, "bots = 1");
        let st = run_script(&s, vec![load_step_drop(&s)], mode);
        assert_eq!(st.outcome, Some(Outcome::Complete), "{mode:?}");
        assert_eq!(st.tick, 3);
    }
}

/// Two bots walk towards each other in a one-cell corridor and then each waits for the
/// cell the other holds.
fn corridor(cycle_ticks: u64) -> State<usize> {
    let s = scenario(
        "XXXXXXX\nFB...B#\nXXXXXXX\n",
        &format!("cycle_ticks = {cycle_ticks}"),
    );
    let wait = |x| (Action::Wait, Some(Pos::new(x, 1)));
    let script = vec![
        vec![
            (Action::Move(Dir::Right), None),
            wait(3),
            wait(3),
            wait(3),
            wait(3),
            wait(3),
        ],
        vec![
            (Action::Move(Dir::Left), None),
            (Action::Move(Dir::Left), None),
            wait(2),
            wait(2),
            wait(2),
            wait(2),
        ],
    ];
    run_script(&s, script, CheckMode::Fast)
}

#[test]
fn a_wait_for_cycle_in_the_corridor_is_a_deadlock_at_its_tick() {
    // Bot 0: (1,1) -> (2,1) at tick 0, then waits for (3,1). Bot 1: (5,1) -> (4,1) -> (3,1)
    // by tick 1, then waits for (2,1). Bot 0's wait at tick 1 already points at bot 1, and
    // bot 1's first wait is at tick 2: the cycle closes in tick 2.
    let st = corridor(1);
    match st.outcome {
        Some(Outcome::Deadlock { tick, bots, .. }) => {
            assert_eq!(tick, 2);
            assert_eq!(bots, vec![0, 1]);
        }
        other => panic!("expected a deadlock, got {other:?}"),
    }
    // A cycle must last `cycle_ticks` ticks: with 3 it is declared in tick 4.
    match corridor(3).outcome {
        Some(Outcome::Deadlock { tick, bots, .. }) => assert_eq!((tick, bots), (4, vec![0, 1])),
        other => panic!("expected a deadlock, got {other:?}"),
    }
}

#[test]
fn a_wait_for_a_bot_that_is_not_waiting_back_is_no_cycle() {
    let s = scenario("XXXXXXX\nFB...B#\nXXXXXXX\n", "cycle_ticks = 1");
    let script = vec![
        vec![
            (Action::Move(Dir::Right), None),
            (Action::Move(Dir::Right), None),
            (Action::Move(Dir::Right), None),
            (Action::Wait, Some(Pos::new(5, 1))),
        ],
        vec![],
    ];
    let ctrl = Script(script);
    let mut sim = Sim::new(&ctrl, &s, Box::new(RoundRobin), FaultPlan::default(), 0);
    let mut ev = Vec::new();
    for _ in 0..4 {
        sim.tick(&mut ev);
    }
    assert_eq!(sim.state.bots[0].at, s.arena.id(Pos::new(4, 1)));
    assert_eq!(
        sim.state.bots[0].waiting_for,
        Some(s.arena.id(Pos::new(5, 1)))
    );
    assert_eq!(
        sim.state.outcome, None,
        "bot 1 waits for nobody, so there is no cycle"
    );
}

#[test]
fn the_fast_path_skips_the_search_on_ordinary_centre_out_drops() {
    let s = {
        let mut s =
            Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/square.toml"))
                .unwrap();
        s.set_bots(1).unwrap();
        s
    };
    let mut sim = Sim::new(
        &Paper::DEFAULT,
        &s,
        Box::new(Shuffle::new(0)),
        FaultPlan::default(),
        0,
    );
    let mut ev = Vec::new();
    while sim.oracle.stats.drops < 2 {
        sim.tick(&mut ev);
    }
    // The first drop is judged in full (the oracle has not yet seen a sound world); the
    // second, next to it in open space, is proved safe locally.
    assert_eq!(sim.oracle.stats.full_checks, 1);
    assert_eq!(sim.oracle.stats.fast_accepts, 1);
    sim.run(|_, _| {});
    assert_eq!(sim.state.outcome, Some(Outcome::Complete));
    let st = sim.oracle.stats;
    assert_eq!(st.drops, 144);
    assert!(
        st.full_checks * 4 < st.drops,
        "{st:?}: most drops should take the fast path"
    );
}

#[test]
fn fast_and_full_agree_on_every_spec_run() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs");
    for name in [
        "ring.toml",
        "pentagram.toml",
        "two-islands.toml",
        "u-trap.toml",
    ] {
        let s = Scenario::load(&dir.join(name)).unwrap();
        for seed in 0..5 {
            let mut outcomes = Vec::new();
            for mode in [CheckMode::Fast, CheckMode::Full] {
                let mut sim = Sim::new(
                    &Paper::DEFAULT,
                    &s,
                    Box::new(Shuffle::new(seed)),
                    FaultPlan::default(),
                    seed,
                );
                sim.oracle = swarmcheck::oracle::Oracle::new(mode);
                sim.run(|_, _| {});
                outcomes.push((sim.state.outcome.clone(), sim.state.tick));
            }
            assert_eq!(outcomes[0], outcomes[1], "{name} seed {seed}");
        }
    }
}
