//! Whole runs of the `paper` controller: completion, physics, determinism.

use std::collections::hash_map::DefaultHasher;
use std::hash::{Hash, Hasher};
use std::path::Path;
use swarmcheck::engine::{Outcome, Sim, State};
use swarmcheck::fault::FaultPlan;
use swarmcheck::schedule::{RoundRobin, Schedule, Shuffle};
use swarmcheck::{Paper, Scenario};

fn spec(name: &str, bots: u32) -> Scenario {
    let mut s = Scenario::load(
        &Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("specs")
            .join(name),
    )
    .unwrap();
    s.set_bots(bots).unwrap();
    s
}

fn run(
    s: &Scenario,
    schedule: Box<dyn Schedule>,
    seed: u64,
) -> (
    State<swarmcheck::controller::paper::PaperMemory>,
    Vec<Vec<u32>>,
) {
    let mut sim = Sim::new(&Paper::DEFAULT, s, schedule, FaultPlan::default(), seed);
    let mut orders = Vec::new();
    let mut events = Vec::new();
    while sim.state.outcome.is_none() {
        events.clear();
        let o = sim.tick(&mut events).to_vec();
        orders.push(o);
    }
    (sim.state, orders)
}

/// Every target cell holds exactly one block, no block is off the target, and blocks are
/// conserved.
fn assert_built(s: &Scenario, st: &State<swarmcheck::controller::paper::PaperMemory>, what: &str) {
    assert_eq!(
        st.outcome,
        Some(Outcome::Complete),
        "{what}: ended {:?} at tick {}",
        st.outcome,
        st.tick
    );
    let a = &s.arena;
    for c in 0..a.len() {
        assert_eq!(
            st.world.has_block(c),
            a.is_target(c),
            "{what}: cell {} block/target mismatch",
            a.pos(c)
        );
    }
    assert_eq!(
        st.world.placed() as usize,
        a.targets().len(),
        "{what}: one block per target cell"
    );
    assert_eq!(st.world.blocks().count_ones(..), a.targets().len());
    assert_eq!(
        st.loaded,
        u64::from(st.world.placed()) + st.carried() + st.lost,
        "{what}: conservation"
    );
}

fn pentagram_completes(bots: u32) {
    let s = spec("pentagram.toml", bots);
    for seed in 0..20 {
        let (st, _) = run(&s, Box::new(Shuffle::new(seed)), seed);
        assert_built(&s, &st, &format!("pentagram, {bots} bots, seed {seed}"));
    }
}

#[test]
fn pentagram_completes_with_1_bot_over_20_seeds() {
    pentagram_completes(1);
}

#[test]
fn pentagram_completes_with_4_bots_over_20_seeds() {
    pentagram_completes(4);
}

#[test]
fn pentagram_completes_with_16_bots_over_20_seeds() {
    pentagram_completes(16);
}

#[test]
fn round_robin_builds_the_square() {
    let s = spec("square.toml", 4);
    let (st, _) = run(&s, Box::new(RoundRobin), 0);
    assert_built(&s, &st, "square, round-robin");
}

fn hash_of<T: Hash>(v: &T) -> u64 {
    let mut h = DefaultHasher::new();
    v.hash(&mut h);
    h.finish()
}

#[test]
fn same_inputs_same_state_and_counters() {
    let s = spec("pentagram.toml", 4);
    let (a, oa) = run(&s, Box::new(Shuffle::new(7)), 7);
    let (b, ob) = run(&s, Box::new(Shuffle::new(7)), 7);
    assert_eq!(a, b, "final state values differ");
    assert_eq!(hash_of(&a), hash_of(&b));
    assert_eq!(a.totals(), b.totals());
    assert_eq!(oa, ob, "activation orders differ");
    // The state value round-trips through serde (bincode, the trace encoding) unchanged.
    let bytes = bincode::serde::encode_to_vec(&a, bincode::config::standard()).unwrap();
    let (back, _): (State<swarmcheck::controller::paper::PaperMemory>, usize) =
        bincode::serde::decode_from_slice(&bytes, bincode::config::standard()).unwrap();
    assert_eq!(a, back);
}

#[test]
fn different_seeds_give_different_activation_orders() {
    let s = spec("square.toml", 4);
    let (_, oa) = run(&s, Box::new(Shuffle::new(1)), 1);
    let (_, ob) = run(&s, Box::new(Shuffle::new(2)), 2);
    let n = oa.len().min(ob.len()).min(50);
    assert!(
        oa[..n] != ob[..n],
        "seeds 1 and 2 chose the same first {n} orders"
    );
}

#[test]
fn every_spec_loads_and_runs_to_an_outcome() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs");
    let mut names: Vec<_> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    names.sort();
    for want in [
        "pentagram",
        "square",
        "l-shape",
        "u-trap",
        "cross",
        "ring",
        "two-islands",
        "corridor",
    ] {
        assert!(
            names.iter().any(|p| p.file_stem().unwrap() == want),
            "specs/{want}.toml is missing"
        );
    }
    for p in names {
        let s = Scenario::load(&p).unwrap_or_else(|e| panic!("{e}"));
        assert!(!s.arena.targets().is_empty());
        let (st, _) = run(&s, Box::new(Shuffle::new(0)), 0);
        assert!(st.outcome.is_some());
        assert_eq!(
            st.loaded,
            u64::from(st.world.placed()) + st.carried() + st.lost,
            "{}: conservation",
            s.name
        );
    }
}

#[test]
fn faults_take_effect() {
    let s = spec("square.toml", 4);
    let plan = FaultPlan::new(vec![
        "remove@30:0".parse().unwrap(),
        "crash@40:1".parse().unwrap(),
        "pause=20@10:2".parse().unwrap(),
    ]);
    let mut sim = Sim::new(&Paper::DEFAULT, &s, Box::new(Shuffle::new(3)), plan, 3);
    let mut events = Vec::new();
    let mut pos_at_40 = None;
    while sim.state.outcome.is_none() {
        events.clear();
        sim.tick(&mut events);
        if sim.state.tick == 41 {
            pos_at_40 = Some(sim.state.bots[1].at);
        }
        if sim.state.tick == 30 {
            // Paused for ticks 10..30: ten activations only.
            assert_eq!(sim.state.bots[2].stats.activations, 10);
        }
        if sim.state.tick == 31 {
            assert_eq!(sim.state.bots[2].stats.activations, 11);
        }
    }
    let st = &sim.state;
    assert_eq!(st.bots[0].status, swarmcheck::engine::Status::Removed);
    assert_eq!(st.bots[1].status, swarmcheck::engine::Status::Crashed);
    assert_eq!(
        Some(st.bots[1].at),
        pos_at_40,
        "a crashed bot stays where it is"
    );
    assert_eq!(st.bots[0].stats.activations, 30);
    assert_eq!(
        st.loaded,
        u64::from(st.world.placed()) + st.carried() + st.lost
    );
}

/// The engine keeps each map's digest as the map grows; the fingerprint trusts it, so it
/// must equal the digest of the map itself at the end of real runs.
#[test]
fn kept_map_digests_match_the_maps() {
    for (name, bots) in [
        ("pentagram.toml", 16),
        ("ring.toml", 4),
        ("corridor.toml", 4),
    ] {
        let s = spec(name, bots);
        let (st, _) = run(&s, Box::new(Shuffle::new(3)), 3);
        for b in &st.bots {
            assert!(b.known_count > 0, "{name}: a bot saw nothing");
            let sum = b.known.ones().fold(0u64, |d, c| {
                d.wrapping_add(swarmcheck::engine::map_term(c as u32))
            });
            assert_eq!(b.known_digest, sum, "{name}");
            assert_eq!(b.known_count as usize, b.known.count_ones(..), "{name}");
        }
    }
}

/// `paper` keeps caches between activations (the candidate frontier, cells proven out of
/// reach, failed searches, the centroid) outside the hashed memory. They must never
/// decide: a run whose bots start every activation with empty caches is the same run.
#[test]
fn caches_never_decide() {
    use swarmcheck::controller::paper::PaperMemory;
    use swarmcheck::controller::{Controller, Decision, View};
    use swarmcheck::world::{Arena, BotId, CellId};
    struct Fresh(Paper);
    impl Controller for Fresh {
        type Memory = PaperMemory;
        fn name(&self) -> &'static str {
            "fresh"
        }
        fn init(&self, a: &Arena, id: BotId, at: CellId, seed: u64) -> PaperMemory {
            self.0.init(a, id, at, seed)
        }
        fn decide(&self, v: &View<'_>, m: &mut PaperMemory) -> Decision {
            m.scratch = Default::default();
            self.0.decide(v, m)
        }
    }
    // The run with its caches and the run without, in lockstep; the first's end state.
    let lockstep = |s: &Scenario,
                    sched: &dyn Fn() -> Box<dyn Schedule>,
                    faults: &FaultPlan,
                    seed,
                    what: &str| {
        let (ctrl, fresh) = (Paper::DEFAULT, Fresh(Paper::DEFAULT));
        let mut a = Sim::new(&ctrl, s, sched(), faults.clone(), seed);
        let mut b = Sim::new(&fresh, s, sched(), faults.clone(), seed);
        let (mut ea, mut eb) = (Vec::new(), Vec::new());
        while a.state.outcome.is_none() || b.state.outcome.is_none() {
            ea.clear();
            eb.clear();
            a.tick(&mut ea);
            b.tick(&mut eb);
            assert_eq!(ea, eb, "{what} tick {}", a.state.tick);
        }
        assert!(a.state == b.state, "{what}: final states differ");
        a.state
    };
    for (name, bots, seeds) in [
        ("pentagram.toml", 16, 0..2),
        ("ring.toml", 4, 0..6),
        ("corridor.toml", 4, 0..6),
        ("fig2.toml", 16, 0..3),
        ("u-trap.toml", 1, 0..3),
    ] {
        let s = spec(name, bots);
        for seed in seeds {
            let sched = || -> Box<dyn Schedule> { Box::new(Shuffle::new(seed)) };
            let what = format!("{name} seed {seed}");
            lockstep(&s, &sched, &FaultPlan::default(), seed, &what);
        }
    }
    // A jam from the `schedule` fuzz corpus: 6 bots on an 11 x 12 grid that livelock, asking
    // the same questions of their searches activation after activation (rule 1 reroutes
    // in more than two activations of five), which is where the records of failed
    // searches are read.
    use swarmcheck::explore::fuzz::Input;
    let mut bytes = vec![0x74, 0x11, 0x83, 0xfc, 0xbd];
    bytes.extend([0x9d; 106]);
    bytes.extend([
        0x4e, 0x9b, 0xc5, 0x1d, 0x2b, 0xd9, 0x00, 0xbd, 0x74, 0x74, 0xad,
    ]);
    let case = Input::from_bytes(&bytes)
        .and_then(|i| i.case())
        .expect("the jam decodes");
    let sched = || -> Box<dyn Schedule> {
        Box::new(swarmcheck::schedule::Bytes::new(case.schedule.clone()))
    };
    let st = lockstep(&case.scenario, &sched, &case.faults, 0, "the jam");
    let acts: u64 = st.bots.iter().map(|b| b.stats.activations).sum();
    let rule1 = swarmcheck::controller::paper::tally::RULE1_REROUTES;
    let reroutes: u64 = st.bots.iter().map(|b| b.stats.tally[rule1]).sum();
    assert!(
        st.outcome == Some(Outcome::Livelock) && 5 * reroutes > 2 * acts,
        "the jam is no jam: {:?}, {reroutes} reroutes in {acts} activations",
        st.outcome
    );
}

/// Sensing skips the cells that cannot hold a block new to the bot (it remembers where it
/// last sensed, outside the state). A clone forgets that and scans its window in full, so
/// a run whose state is cloned before every tick senses everything every time: it must be
/// the same run, event for event, with blind faults (which leave the mark as it was) and
/// random crashes, pauses and removals among the moves.
#[test]
fn sensing_what_can_be_new_is_sensing_everything() {
    use swarmcheck::controller::Safe;
    use swarmcheck::engine::Event;
    fn lockstep<C: swarmcheck::controller::Controller>(
        ctrl: &C,
        s: &Scenario,
        seed: u64,
        faults: FaultPlan,
    ) -> u64 {
        let sim = || Sim::new(ctrl, s, Box::new(Shuffle::new(seed)), faults.clone(), seed);
        let (mut a, mut b) = (sim(), sim());
        let (mut ea, mut eb): (Vec<Event>, Vec<Event>) = (Vec::new(), Vec::new());
        while a.state.outcome.is_none() {
            b.state = b.state.clone();
            ea.clear();
            eb.clear();
            a.tick(&mut ea);
            b.tick(&mut eb);
            assert_eq!(ea, eb, "{} seed {seed} tick {}", s.name, a.state.tick);
        }
        assert!(
            a.state == b.state,
            "{} seed {seed}: end states differ",
            s.name
        );
        a.state.tick
    }
    let mut ticks = 0;
    for (name, bots) in [
        ("pentagram.toml", 16),
        ("fig2.toml", 8),
        ("ring.toml", 4),
        ("corridor.toml", 4),
    ] {
        let s = spec(name, bots);
        for seed in 0..3 {
            let horizon = s.bounds.livelock_ticks.min(s.max_ticks);
            let faults = swarmcheck::fault::random_plan(seed, 3000, bots, horizon);
            ticks += lockstep(&Paper::DEFAULT, &s, seed, faults.clone());
            ticks += lockstep(&Safe, &s, seed, faults);
            ticks += lockstep(&Paper::DEFAULT, &s, seed, FaultPlan::default());
        }
    }
    assert!(ticks > 10_000, "only {ticks} ticks compared");
}
