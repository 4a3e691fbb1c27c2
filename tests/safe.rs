//! The `safe` controller (issue 11): safe on every spec, schedule and fault; complete where
//! nothing is lost; the drop rule's invariant on generated shapes; `verify` on tiny worlds.

use proptest::prelude::*;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use swarmcheck::Scenario;
use swarmcheck::controller::safe::SafeMemory;
use swarmcheck::controller::safe::plan::{Plan, Zone};
use swarmcheck::controller::safe::tally;
use swarmcheck::controller::{Builtin, Controller, Safe, builtin};
use swarmcheck::engine::{Outcome, Sim, State};
use swarmcheck::explore::{Campaign, Report, run_campaign};
use swarmcheck::fault::{FaultEvent, FaultKind, FaultPlan};
use swarmcheck::oracle::CheckMode;
use swarmcheck::scenario::generate;
use swarmcheck::schedule::Shuffle;
use swarmcheck::trace::Trace;
use swarmcheck::verify::{Config, ScheduleSpace, Verdict, verify};
use swarmcheck::world::{Arena, CellId};

fn specs() -> Vec<(String, Scenario)> {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs");
    let mut files: Vec<PathBuf> = std::fs::read_dir(&dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "toml"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            (name, Scenario::load(&p).unwrap())
        })
        .collect()
}

fn campaign(
    scenarios: Vec<(String, Scenario)>,
    bots: u32,
    seeds: std::ops::Range<u64>,
    schedule: &str,
    faults_ppm: u64,
) -> Report {
    campaign_of(
        scenarios,
        bots,
        seeds,
        schedule,
        faults_ppm,
        swarmcheck::fault::ALL_KINDS,
    )
}

/// [`campaign`] with random faults of the kinds in `kinds` only (a mask, as
/// [`swarmcheck::fault::parse_random`] gives).
fn campaign_of(
    scenarios: Vec<(String, Scenario)>,
    bots: u32,
    seeds: std::ops::Range<u64>,
    schedule: &str,
    faults_ppm: u64,
    kinds: u8,
) -> Report {
    let scenarios = scenarios
        .into_iter()
        .map(|(n, mut s)| {
            s.set_bots(bots).unwrap();
            (n, s)
        })
        .collect();
    let corpus = std::env::temp_dir().join(format!("swarmcheck-safe-{}", std::process::id()));
    let c = Campaign {
        scenarios,
        seeds,
        shard: (1, 1),
        schedule: schedule.to_string(),
        faults: Vec::new(),
        random_faults_ppm: faults_ppm,
        random_fault_kinds: kinds,
        check: CheckMode::Fast,
        corpus,
    };
    run_campaign(&Safe, &c, 1, &|| {}).unwrap()
}

/// Outcome counts per scenario.
fn outcomes(r: &Report) -> BTreeMap<String, BTreeMap<String, u64>> {
    let mut m: BTreeMap<String, BTreeMap<String, u64>> = BTreeMap::new();
    for run in &r.runs {
        *m.entry(run.scenario.clone())
            .or_default()
            .entry(run.label())
            .or_default() += 1;
    }
    m
}

fn assert_no_failure(r: &Report, what: &str) {
    let bad: Vec<String> = r
        .runs
        .iter()
        .filter(|x| x.failed())
        .map(|x| {
            format!(
                "{} seed {}: {} {:?}",
                x.scenario,
                x.seed,
                x.label(),
                x.detail
            )
        })
        .collect();
    assert!(bad.is_empty(), "{what}: {bad:#?}");
}

/// `safe` completes every spec under every schedule at 1, 4 and 16 bots in these seeds.
/// At 16 bots that is not true of every seed (docs/SAFE.md, "What is not proved"): over
/// seeds 0..100, pentagram ends `incomplete` in 1 of 300 runs (lag:0.3 seed 88: 457 of 458
/// placed, the bots gave up); every other spec completes in all 300. (fig2 missed 3 of 90
/// over seeds 0..30 while its last cells lay at the bottoms of its slots; it misses none
/// since the forest hangs them from the open side.)
#[test]
fn every_spec_every_schedule_no_failure_and_complete() {
    for bots in [1, 4, 16] {
        for schedule in ["shuffle", "pct:3", "lag:0.3"] {
            let seeds = if bots == 16 { 0..4 } else { 0..8 };
            let r = campaign(specs(), bots, seeds, schedule, 0);
            let what = format!("{bots} bots, {schedule}");
            assert_no_failure(&r, &what);
            for (scenario, counts) in outcomes(&r) {
                let complete = counts.get("complete").copied().unwrap_or(0);
                let runs: u64 = counts.values().sum();
                assert_eq!(complete, runs, "{what}: {scenario}: {counts:?}");
            }
        }
    }
}

#[test]
fn random_faults_never_fail() {
    // With crashes and removals a run may end incomplete; with any fault it never fails.
    for bots in [4, 16] {
        for (schedule, ppm) in [("shuffle", 1_000), ("pct:3", 1_000), ("lag:0.3", 5_000)] {
            let r = campaign(specs(), bots, 0..4, schedule, ppm);
            assert_no_failure(&r, &format!("{bots} bots, {schedule}, {ppm} ppm"));
            for run in &r.runs {
                assert!(
                    matches!(run.outcome.as_str(), "complete" | "incomplete"),
                    "{} seed {}: {}",
                    run.scenario,
                    run.seed,
                    run.outcome
                );
            }
        }
    }
}

/// Pause and blind faults lose nothing: every run completes.
#[test]
fn pause_and_blind_faults_complete() {
    for (name, s) in specs() {
        if name == "corridor.toml" {
            continue;
        }
        for seed in 0..3u64 {
            let events: Vec<FaultEvent> = (0..s.bot_count())
                .flat_map(|b| {
                    [
                        FaultEvent {
                            tick: 20 + 7 * u64::from(b) + seed,
                            bot: b,
                            kind: FaultKind::Pause(40),
                        },
                        FaultEvent {
                            tick: 60 + 5 * u64::from(b) + seed,
                            bot: b,
                            kind: FaultKind::Blind(50),
                        },
                    ]
                })
                .collect();
            let mut sim = Sim::new(
                &Safe,
                &s,
                Box::new(Shuffle::new(seed)),
                FaultPlan::new(events),
                seed,
            );
            let out = sim.run(|_, _| {}).clone();
            assert_eq!(out, Outcome::Complete, "{name} seed {seed}");
        }
    }
}

#[test]
fn spec_round_trips_and_is_identity_free() {
    let Ok(Builtin::Safe(s)) = builtin("safe") else {
        panic!("safe is a builtin");
    };
    assert_eq!(s.spec(), "safe");
    assert!(matches!(builtin(&s.spec()), Ok(Builtin::Safe(_))));
    assert!(s.identity_free());
    assert_eq!(s.tally_names().len(), tally::NAMES.len());
    assert!(builtin("safe:x=on").is_err());
}

/// Whether every empty target cell and every cell of `E` is joined to a non-target
/// loading cell through cells that are open and not in `filled`.
fn sound(arena: &Arena, plan: &Plan, filled: &[bool]) -> bool {
    let n = arena.len() as usize;
    let mut seen = vec![false; n];
    let mut stack: Vec<CellId> = (0..arena.len())
        .filter(|&c| plan.zone(c) == Zone::Exterior && arena.is_loading(c))
        .collect();
    for &c in &stack {
        seen[c as usize] = true;
    }
    while let Some(c) = stack.pop() {
        for m in arena.n4(c) {
            let open = arena.is_open(m) && !filled[m as usize] && plan.zone(m) != Zone::Hole;
            if open && !seen[m as usize] {
                seen[m as usize] = true;
                stack.push(m);
            }
        }
    }
    (0..arena.len()).all(|c| {
        let must = match plan.zone(c) {
            Zone::Exterior => true,
            Zone::Target => !filled[c as usize],
            _ => false,
        };
        !must || seen[c as usize]
    })
}

/// The heart of the argument, checked directly: fill the targets of a generated shape in
/// any order the drop rule allows (here: random), and after every fill every empty target
/// and every exterior cell is still joined to a loading cell; and the order finishes.
/// With `round_open` the fallback rule ([`Plan::droppable_round_open`]) decides, and the
/// same holds.
fn drop_rule_keeps_everything_joined(
    seed: u64,
    round_open: bool,
    pick: &mut dyn FnMut(usize) -> usize,
) {
    let held = fixedbitset::FixedBitSet::new();
    let (s, plan, filled) = fill_by_the_rule(seed, round_open, &held, pick);
    let left = s.arena.targets().iter().filter(|&&c| !filled[c as usize]);
    assert_eq!(left.count(), 0, "seed {seed}: the order did not finish");
    assert!(!plan.fallback);
}

/// Fills the targets of generated shape `seed` in a random order the rule allows, never
/// the `held` cells (as if crashed bots stood there), until nothing is droppable, checking
/// after every fill that everything left empty is joined to a loading cell. Returns the
/// filled cells.
fn fill_by_the_rule(
    seed: u64,
    round_open: bool,
    held: &fixedbitset::FixedBitSet,
    pick: &mut dyn FnMut(usize) -> usize,
) -> (Scenario, Plan, Vec<bool>) {
    let s = generate::scenario(seed, 4).unwrap();
    let arena = &s.arena;
    let plan = Plan::new(arena);
    assert!(!plan.fallback && !plan.no_exterior, "seed {seed}");
    let mut known = fixedbitset::FixedBitSet::with_capacity(arena.len() as usize);
    let mut filled = vec![false; arena.len() as usize];
    for step in 0.. {
        let ok: Vec<CellId> = arena
            .targets()
            .iter()
            .copied()
            .filter(|&c| !held.contains(c as usize))
            .filter(|&c| {
                if round_open {
                    plan.droppable_round_open(&known, c)
                } else {
                    plan.droppable(&known, c)
                }
            })
            .collect();
        if ok.is_empty() {
            break;
        }
        let c = ok[pick(ok.len())];
        known.insert(c as usize);
        filled[c as usize] = true;
        assert!(sound(arena, &plan, &filled), "seed {seed}: step {step}");
    }
    (s, plan, filled)
}

/// With cells held empty for good (crashed bots on them), the plain rule leaves every
/// ancestor of a held cell empty, and the fallback only the cells from a held cell up its
/// chain to the first with `E` beside it: exactly what its argument says must stay empty,
/// and the rest of the shape is filled.
fn held_cells_keep_only_their_way_out(seed: u64, held_at: &[u32], picks: &[u32]) {
    let s = generate::scenario(seed, 4).unwrap();
    let targets = s.arena.targets();
    let mut held = fixedbitset::FixedBitSet::with_capacity(s.arena.len() as usize);
    for &h in held_at {
        held.insert(targets[h as usize % targets.len()] as usize);
    }
    for round_open in [false, true] {
        let mut i = 0;
        let (s, plan, filled) = fill_by_the_rule(seed, round_open, &held, &mut |n| {
            i += 1;
            picks[i % picks.len()] as usize % n
        });
        let mut must = vec![false; s.arena.len() as usize];
        for h in held.ones() {
            let mut c = h as CellId;
            must[c as usize] = true;
            while !(round_open && plan.opens(c)) {
                let Some(p) = plan.parent(c) else { break };
                must[p as usize] = true;
                c = p;
            }
        }
        for &t in s.arena.targets() {
            assert_eq!(
                !filled[t as usize], must[t as usize],
                "seed {seed}, round_open {round_open}: cell {t}"
            );
        }
    }
}

/// The fallback is not the plain rule under another name: the forest hangs some cells
/// with `E` beside them from a parent (at slots, by the late starts), in the specs and in
/// generated shapes, so the two rules differ exactly there.
#[test]
fn some_cells_with_e_beside_them_hang_from_a_parent() {
    let hung = |arena: &Arena| {
        let plan = Plan::new(arena);
        arena
            .targets()
            .iter()
            .filter(|&&c| plan.parent(c).is_some() && plan.opens(c))
            .count()
    };
    let fig2 = Scenario::load(Path::new("specs/fig2.toml")).unwrap();
    assert!(hung(&fig2.arena) > 0);
    let shapes = (0..40)
        .filter(|&seed| hung(&generate::scenario(seed, 4).unwrap().arena) > 0)
        .count();
    assert!(shapes >= 10, "{shapes} of 40 generated shapes");
    // Roots have `E` beside them, always.
    let plan = Plan::new(&fig2.arena);
    for &t in fig2.arena.targets() {
        assert!(plan.parent(t).is_some() || plan.opens(t));
    }
}

#[test]
fn generated_shapes_have_the_features_asked_for() {
    let mut total = generate::Features::default();
    for seed in 0..200 {
        let (map, f) = generate::shape(seed);
        let rows: Vec<&str> = map.lines().collect();
        let (w, h) = (rows[0].len(), rows.len());
        assert!(
            (20..=40 + 2 * generate::MARGIN + 8).contains(&w),
            "{seed}: {w}"
        );
        assert!((20..=40 + 2 * generate::MARGIN).contains(&h), "{seed}: {h}");
        generate::scenario(seed, 4).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
        total.pieces += usize::from(f.pieces > 1);
        total.holes += f.holes;
        total.slots += f.slots;
        total.corridors += f.corridors;
        total.notches += f.notches;
    }
    assert!(total.pieces > 50, "{total:?}");
    assert!(total.holes > 100, "{total:?}");
    assert!(total.slots > 30, "{total:?}");
    assert!(total.corridors > 50, "{total:?}");
    assert!(total.notches > 100, "{total:?}");
    // Some shape has a closed hole (a hole of the finished shape) wider than the window.
    let closed = (0..50).any(|seed| {
        let s = generate::scenario(seed, 4).unwrap();
        let plan = Plan::new(&s.arena);
        (0..s.arena.len())
            .filter(|&c| plan.zone(c) == Zone::Hole)
            .count()
            >= generate::HOLE_MIN * generate::HOLE_MIN
    });
    assert!(closed);
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn drop_rule_invariant(seed in 0u64..1_000_000, picks in proptest::collection::vec(any::<u32>(), 64)) {
        let mut i = 0;
        drop_rule_keeps_everything_joined(seed, false, &mut |n| {
            i += 1;
            picks[i % picks.len()] as usize % n
        });
        drop_rule_keeps_everything_joined(seed, true, &mut |n| {
            i += 1;
            picks[i % picks.len()] as usize % n
        });
    }

    #[test]
    fn the_fallback_keeps_only_the_way_out_of_a_held_cell(
        seed in 0u64..1_000_000,
        held in proptest::collection::vec(any::<u32>(), 1..4),
        picks in proptest::collection::vec(any::<u32>(), 64),
    ) {
        held_cells_keep_only_their_way_out(seed, &held, &picks);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 12, ..ProptestConfig::default() })]

    /// `safe` on generated shapes: never a failure, and complete without faults.
    #[test]
    fn safe_on_generated_shapes(seed in 0u64..1_000_000, run_seed in 0u64..1000, bots in 1u32..=8) {
        let s = generate::scenario(seed, bots).unwrap();
        let mut sim = Sim::new(&Safe, &s, Box::new(Shuffle::new(run_seed)), FaultPlan::default(), run_seed);
        let out = sim.run(|_, _| {}).clone();
        prop_assert_eq!(out, Outcome::Complete, "shape {} run {}", seed, run_seed);
    }
}

#[test]
fn generated_shapes_with_faults_never_fail() {
    let shapes: Vec<(String, Scenario)> = (0..12)
        .map(|seed| (format!("gen-{seed}"), generate::scenario(seed, 4).unwrap()))
        .collect();
    for (bots, ppm) in [(4, 0), (4, 1_000), (16, 0), (16, 1_000)] {
        let r = campaign(shapes.clone(), bots, 0..2, "shuffle", ppm);
        assert_no_failure(&r, &format!("generated, {bots} bots, {ppm} ppm"));
        if ppm == 0 && bots == 4 {
            assert!(r.runs.iter().all(|x| x.outcome == "complete"));
        }
    }
}

/// Generated shapes with holes, the first bots started in them (up to three, in the
/// first hole cells in cell order): without faults every run completes; a crash of a
/// starter at once, or random faults, never make a failure.
#[test]
fn generated_shapes_with_bots_in_holes_never_fail() {
    let mut tried = 0;
    for seed in 0..40 {
        let mut s = generate::scenario(seed, 6).unwrap();
        let plan = Plan::new(&s.arena);
        let holes: Vec<CellId> = (0..s.arena.len())
            .filter(|&c| plan.zone(c) == Zone::Hole)
            .take(3)
            .collect();
        if holes.is_empty() || plan.fallback {
            continue;
        }
        tried += 1;
        for (i, &h) in holes.iter().enumerate() {
            s.starts[i] = s.arena.pos(h);
        }
        for run in 0..3u64 {
            let go = |f: FaultPlan| run_safe(&s, run, f).0;
            assert_eq!(
                go(FaultPlan::default()),
                Outcome::Complete,
                "shape {seed} run {run}"
            );
            let out = go(crash(0, run));
            assert!(!out.is_failure(), "shape {seed} run {run}, crash: {out:?}");
            let horizon = s.bounds.livelock_ticks.min(s.max_ticks);
            let out = go(swarmcheck::fault::random_plan(run, 2_000, 6, horizon));
            assert!(
                !out.is_failure(),
                "shape {seed} run {run}, random faults: {out:?}"
            );
        }
    }
    assert!(tried >= 10, "only {tried} shapes with holes");
}

/// A bot that crashes on the drop cell's only access: the cell and everything above it in
/// the forest can never be filled, and the run ends `incomplete`, not in a failure.
#[test]
fn crash_in_a_notch_ends_incomplete() {
    let map = "F......\n.#####.\n.##.##.\n.##.##.\n.......\n";
    let text = format!("bots = 2\n[shape]\nmap = \"\"\"\n{map}\"\"\"\n");
    let s = Scenario::from_toml("t.toml", &text, Path::new("."), "t".into()).unwrap();
    for at in [5u64, 10, 20, 40, 80] {
        for seed in 0..4 {
            let f = crash(0, at);
            let mut sim = Sim::new(&Safe, &s, Box::new(Shuffle::new(seed)), f, seed);
            let out = sim.run(|_, _| {}).clone();
            assert!(
                matches!(out, Outcome::Complete | Outcome::Incomplete),
                "crash at {at}, seed {seed}: {out:?}"
            );
        }
    }
}

/// A 5×3 hole inside a ring, with bot 0 starting at its centre (3 bots, four factories).
fn bot_in_hole() -> Scenario {
    let map = "F.........F\n...........\n..#######..\n..#.....#..\n..#..B..#..\n..#.....#..\n..#######..\n...........\nF.........F\n";
    let text = format!("bots = 3\n[shape]\nmap = \"\"\"\n{map}\"\"\"\n");
    Scenario::from_toml("t.toml", &text, Path::new("."), "t".into()).unwrap()
}

/// One crash of `bot` at tick `at`.
fn crash(bot: u32, at: u64) -> FaultPlan {
    FaultPlan::new(vec![FaultEvent {
        tick: at,
        bot,
        kind: FaultKind::Crash,
    }])
}

/// How a run of `safe` on `s` ends under shuffle seed `seed` (also the run's seed) and the
/// fault plan `f`, with the state it ends in.
fn run_safe(s: &Scenario, seed: u64, f: FaultPlan) -> (Outcome, State<SafeMemory>) {
    let mut sim = Sim::new(&Safe, s, Box::new(Shuffle::new(seed)), f, seed);
    let out = sim.run(|_, _| {}).clone();
    (out, sim.state)
}

/// A bot that starts inside a hole of the finished shape walks out before anyone can
/// close it (holes are walls to everyone else).
#[test]
fn a_bot_starting_in_a_hole_escapes() {
    let s = bot_in_hole();
    for seed in 0..6 {
        let mut sim = Sim::new(
            &Safe,
            &s,
            Box::new(Shuffle::new(seed)),
            FaultPlan::default(),
            seed,
        );
        let out = sim.run(|_, _| {}).clone();
        assert_eq!(out, Outcome::Complete, "seed {seed}");
        assert!(sim.state.totals().tally[tally::ESCAPES] > 0);
    }
}

/// A bot that starts inside the 5×3 hole and crashes at tick 0 or 1, before it can walk
/// out, is never walled in: the hole's ring waits for its signal cell, which only it
/// fills, once out (docs/SAFE.md, "Holes with bots in them"). The run ends `incomplete`
/// with the ring open. Without the gates the drop that closed the ring walled it in, in
/// every one of these runs.
#[test]
fn a_crash_inside_a_hole_leaves_the_hole_open() {
    let s = bot_in_hole();
    let inside = s.arena.id(s.starts[0]);
    let plan = Plan::new(&s.arena);
    assert_eq!(plan.zone(inside), Zone::Hole);
    for at in [0u64, 1] {
        for seed in 0..3 {
            let (out, st) = run_safe(&s, seed, crash(0, at));
            assert_eq!(out, Outcome::Incomplete, "crash at {at}, seed {seed}");
            // The ring stays open: none of the 16 targets beside the hole is filled (the
            // run's end without a violation says the crashed bot is still joined to a
            // loading cell).
            let ring: Vec<CellId> = (0..s.arena.len())
                .filter(|&c| {
                    s.arena.is_target(c) && s.arena.n4(c).any(|m| plan.zone(m) == Zone::Hole)
                })
                .collect();
            assert_eq!(ring.len(), 16);
            assert!(
                ring.iter().all(|&c| !st.world.has_block(c)),
                "crash at {at}, seed {seed}"
            );
            let lo = swarmcheck::report::LeftOver::of(&st);
            assert!(lo.cells >= 16 && lo.crashed == 1, "{lo:?}");
        }
    }
}

/// Bots starting in two holes, two in one: every schedule of these seeds completes
/// (each starter walks out and signals), a crash of any one starter before it is out
/// leaves its hole open and never walls it in, and a crash of a bot outside changes
/// nothing of that.
#[test]
fn starters_in_several_holes_signal_before_their_holes_close() {
    let map = "F............F\n..............\n..####..####..\n..#BB#..#.B#..\n..#..#..#..#..\n..####..####..\n..............\nF............F\n";
    let s = tiny(map, 5, 2);
    let plan = Plan::new(&s.arena);
    let inside: Vec<usize> = (0..s.starts.len())
        .filter(|&i| plan.zone(s.arena.id(s.starts[i])) == Zone::Hole)
        .collect();
    assert_eq!(inside.len(), 3, "three bots start in holes");
    for seed in 0..8 {
        let (out, _) = run_safe(&s, seed, FaultPlan::default());
        assert_eq!(out, Outcome::Complete, "seed {seed}");
        for &b in &inside {
            for at in [0u64, 1] {
                let (out, _) = run_safe(&s, seed, crash(b as u32, at));
                assert_eq!(
                    out,
                    Outcome::Incomplete,
                    "bot {b} crashed at {at}, seed {seed}"
                );
            }
        }
    }
}

/// A shape whose only loading cell is a target has no exterior: once finished no bot
/// could reach a loading cell. `safe` never drops there and the run ends `incomplete`
/// (`paper` fills the cell and deadlocks, or walls the bot in).
#[test]
fn no_exterior_is_refused_by_never_dropping() {
    let map = "XXXX\nX#.X\nXFXX\nXXXX\n";
    let text = format!("bots = 1\nmargin = 0\n[shape]\nmap = \"\"\"\n{map}\"\"\"\n");
    let s = Scenario::from_toml("t.toml", &text, Path::new("."), "t".into()).unwrap();
    assert!(Plan::new(&s.arena).no_exterior);
    let mut sim = Sim::new(
        &Safe,
        &s,
        Box::new(Shuffle::new(0)),
        FaultPlan::default(),
        0,
    );
    assert_eq!(*sim.run(|_, _| {}), Outcome::Incomplete);
    assert_eq!(sim.state.world.placed(), 0);
}

fn tiny(map: &str, bots: u32, radius: u32) -> Scenario {
    let text = format!("bots = {bots}\nradius = {radius}\n[shape]\nmap = \"\"\"\n{map}\"\"\"\n");
    Scenario::from_toml("tiny.toml", &text, Path::new("."), "tiny".into()).unwrap()
}

const RING3: &str = "F....\n.###.\n.#.#.\n.###.\n.....\n";
const LINE2: &str = "F...\n.##.\n....\n";
const ELL3: &str = "F...\n.##.\n.#..\n....\n";
const SQ4: &str = "F...\n.##.\n.##.\n....\n";

/// A bot starting in the hole of a ring (one cell, and a 2×1 hole wider than a radius-1
/// window seen from outside), 2 bots: `verify` proves that no order of any tick, with one
/// fault of any kind anywhere (a crash of the bot inside before it is out among them),
/// walls anyone in; and without faults every reachable end is `complete`. The build before
/// the gates had a no-enclosure counterexample on both with one fault.
#[test]
fn verify_holds_with_a_bot_starting_in_a_hole() {
    for (map, f0, f1) in [
        ("F....\n.###.\n.#B#.\n.###.\n.....\n", 160, 23295),
        ("F.....\n.####.\n.#B.#.\n.####.\n......\n", 3371, 343126),
    ] {
        let s = tiny(map, 2, 1);
        let mut got = Vec::new();
        for faults in [0, 1] {
            let cfg = Config {
                schedule: ScheduleSpace::Permutations,
                faults,
                ..Config::default()
            };
            let r = verify(&Safe, &s, &cfg);
            assert_eq!(
                r.verdict,
                Verdict::Holds,
                "{map} f{faults}: {:?}",
                r.failure
            );
            assert!(!r.bounded && r.complete_reached, "{map} f{faults}");
            if faults == 0 {
                assert_eq!(
                    r.terminals.keys().collect::<Vec<_>>(),
                    ["complete"],
                    "{map}: without faults every end completes"
                );
            }
            got.push(r.states);
        }
        assert_eq!(got, [f0, f1], "{map}: state counts");
    }
}

/// `verify` proves `safe` on tiny worlds: every order of every tick (and with one fault
/// of any kind placed anywhere), radius 1 and 2, 2 and 3 bots, as far as state counts
/// allow. The counts are pinned: a change of the controller's decisions shows here.
const PINNED: &[(&str, u32, u32, u32, u64)] = &[
    // (world, bots, radius, faults, states)
    ("ring3", 2, 1, 0, 67),
    ("ring3", 2, 2, 0, 267),
    ("ring3", 2, 1, 1, 7128),
    ("ring3", 2, 2, 1, 19770),
    ("line2", 2, 1, 1, 107),
    ("line2", 2, 2, 1, 129),
    ("ell3", 2, 1, 1, 301),
    ("ell3", 2, 2, 1, 411),
    ("sq4", 2, 1, 1, 897),
    ("sq4", 2, 2, 1, 1679),
    ("line2", 3, 1, 0, 319),
    ("sq4", 3, 1, 0, 30421),
];

#[test]
fn verify_holds_on_tiny_worlds() {
    let mut got = Vec::new();
    for &(world, bots, radius, faults, _) in PINNED {
        let map = match world {
            "ring3" => RING3,
            "line2" => LINE2,
            "ell3" => ELL3,
            _ => SQ4,
        };
        let s = tiny(map, bots, radius);
        let cfg = Config {
            schedule: ScheduleSpace::Permutations,
            faults,
            symmetry: bots == 3,
            por: bots == 3,
            // Without faults every end must be `complete`: an `incomplete` one is work
            // given up, a failure of liveness.
            fail_incomplete: faults == 0,
            ..Config::default()
        };
        let r = verify(&Safe, &s, &cfg);
        assert_eq!(
            r.verdict,
            Verdict::Holds,
            "{world} {bots} bots r{radius} f{faults}: {:?}",
            r.failure
        );
        assert!(!r.bounded, "{world}: every reachable state explored");
        assert!(r.complete_reached, "{world}");
        got.push((world, bots, radius, faults, r.states));
    }
    // All counts at once, so a re-pin sees every change.
    assert_eq!(
        got, PINNED,
        "state counts (world, bots, radius, faults, states)"
    );
}

/// Three bots on a line of three targets, radius 1, no faults: no order of any tick ends
/// `incomplete`. Before `to_roomy` stepped aside when no roomy cell was on the map, two
/// loaded bots held on either side of the empty bot standing on the last empty cell, out
/// of each other's view, until all three gave up (`verify --fail-incomplete` found it
/// here and on six more of the tiny worlds: docs/SAFE.md).
#[test]
fn no_schedule_leaves_a_line_incomplete() {
    for radius in [1, 2] {
        let s = tiny("F..\n.#.\n.#.\n.#.\n...\n", 3, radius);
        every_order_completes(&s, &format!("r{radius}"));
    }
}

/// `verify --fail-incomplete` with bot symmetry and POR: every order of every tick of `s`
/// keeps every invariant and ends `complete`. Returns the states explored.
fn every_order_completes(s: &Scenario, what: &str) -> u64 {
    let cfg = Config {
        schedule: ScheduleSpace::Permutations,
        symmetry: true,
        por: true,
        fail_incomplete: true,
        ..Config::default()
    };
    let r = verify(&Safe, s, &cfg);
    assert_eq!(r.verdict, Verdict::Holds, "{what}: {:?}", r.failure);
    assert!(!r.bounded && r.complete_reached, "{what}");
    assert_eq!(
        r.terminals.keys().collect::<Vec<_>>(),
        ["complete"],
        "{what}: every end completes"
    );
    r.states
}

/// `safe` reads the tick through the lanes' timetables and its give-up clocks, so
/// `verify` must key its states by the timetables' phase and by the clocks' ages, not by
/// neither (merging states whose timetables differ) nor by the absolute tick (never
/// merging anything): the corridor's states a whole period apart, clocks shifted alike,
/// are one node; half a period apart they are two; a bot that never acts again has no
/// clock in the key.
#[test]
fn verify_keys_safe_states_by_the_timetables_phase_and_the_clocks_ages() {
    use swarmcheck::verify::model::{Canon, Keyer, Node};
    let by_name = |name: &str| specs().into_iter().find(|(n, _)| n == name).unwrap().1;
    let corridor = by_name("corridor.toml");
    let half = Plan::new(&corridor.arena).lanes()[0].half();
    assert_eq!(Safe.tick_period(&corridor.arena), Some(2 * half));
    assert_eq!(Safe.tick_period(&by_name("square.toml").arena), None);
    let at = |tick: u64, shift: u64| {
        let mut state = State::new(&Safe, &corridor, 7);
        state.tick = tick;
        // The judge's timers alike in both.
        (state.last_progress, state.last_drop) = (tick - 1, tick - 1);
        for b in &mut state.bots {
            b.mem.clock.idle_since += shift;
            b.mem.clock.looked += shift;
            b.mem.clock.unstuck += shift;
        }
        Node {
            state: Box::new(state),
            faults_left: 0,
        }
    };
    let mut keyer = Keyer::default();
    let mut key = |n: &Node<SafeMemory>| keyer.key(&Safe, n, &Canon::none()).full;
    let base = key(&at(3, 0));
    assert_eq!(base, key(&at(3 + 2 * half, 2 * half)), "a period apart");
    assert_ne!(base, key(&at(3 + half, half)), "half a period apart");
    assert_ne!(
        base,
        key(&at(3 + 2 * half, 0)),
        "the same phase, older clocks"
    );
    // A finished bot's clock is never read again.
    let finished = |shift: u64| {
        let mut n = at(3, 0);
        let b = &mut n.state.bots[0];
        b.status = swarmcheck::engine::Status::Finished;
        b.mem.clock.idle_since += shift;
        n
    };
    assert_eq!(key(&finished(0)), key(&finished(1)));
}

/// The corridor's passage is one lane of 13 cells between (19, 3) and (5, 3), the only lane
/// of that spec; a step along it, into it and out of it has a direction, and the timetable
/// gives each direction its turn, entries only early in the turn.
#[test]
fn the_corridor_passage_is_one_lane_with_a_timetable() {
    let s = specs()
        .into_iter()
        .find(|(n, _)| n == "corridor.toml")
        .unwrap()
        .1;
    let a = &s.arena;
    let plan = Plan::new(a);
    let at = |x, y| a.id(swarmcheck::world::Pos { x, y });
    assert_eq!(plan.lanes().len(), 1, "{:?}", plan.lanes());
    let lane = plan.lanes()[0];
    assert_eq!(lane.len, 13);
    // The chain is walked from (6, 3) rightwards first, so its first end is (18, 3).
    assert_eq!(lane.mouth, [at(19, 3), at(5, 3)]);
    for x in 6..=18 {
        assert_eq!(plan.lane(at(x, 3)).map(|(l, _)| l), Some(0), "x {x}");
    }
    assert!(plan.lane(at(5, 3)).is_none() && plan.lane(at(19, 3)).is_none());
    assert_eq!(plan.heading(at(19, 3), at(18, 3)), Some((0, 0, true)));
    assert_eq!(plan.heading(at(5, 3), at(6, 3)), Some((0, 1, true)));
    assert_eq!(plan.heading(at(9, 3), at(8, 3)), Some((0, 0, false)));
    assert_eq!(plan.heading(at(9, 3), at(10, 3)), Some((0, 1, false)));
    assert_eq!(plan.heading(at(6, 3), at(5, 3)), Some((0, 0, false)));
    assert_eq!(plan.heading(at(18, 3), at(19, 3)), Some((0, 1, false)));
    assert_eq!(plan.heading(at(1, 1), at(2, 1)), None);
    let half = lane.half();
    for t in 0..4 * half {
        let d = ((t / half) % 2) as u8;
        assert!(lane.privileged(d, t) && !lane.privileged(1 - d, t));
        assert_eq!(lane.open(d, t), t % half < lane.window(), "tick {t}");
        assert!(!lane.open(1 - d, t));
    }
    // Open space has no lanes.
    let sq = specs()
        .into_iter()
        .find(|(n, _)| n == "square.toml")
        .unwrap()
        .1;
    assert!(Plan::new(&sq.arena).lanes().is_empty());
}

/// The dead ends of `E` are read off the finished shape: a room closed but for a one-cell
/// slot is one, slot and all, while the cell in front of the slot is not; a factory in the
/// room, or a lane, anchors the far side instead. On the specs only fig2's three notches
/// are dead ends (the corridor's shape side lies behind its lane).
#[test]
fn dead_ends_are_told_from_the_finished_shape() {
    let dead = |s: &Scenario| -> Vec<(u32, u32)> {
        let plan = Plan::new(&s.arena);
        (0..s.arena.len())
            .filter(|&c| plan.is_dead_end(c))
            .map(|c| {
                let p = s.arena.pos(c);
                (p.x, p.y)
            })
            .collect()
    };
    let room = tiny(
        "F.........\n.#######..\n.#.....#..\n.#.....#..\n.###.###..\n..........\n",
        2,
        1,
    );
    let mut want: Vec<(u32, u32)> = (2..=6).flat_map(|x| [(x, 2), (x, 3)]).collect();
    want.push((4, 4));
    want.sort_by_key(|&(x, y)| (y, x));
    assert_eq!(dead(&room), want);
    let anchored = tiny(
        "F.........\n.#######..\n.#F....#..\n.#.....#..\n.###.###..\n..........\n",
        2,
        1,
    );
    assert_eq!(dead(&anchored), vec![]);
    for (name, s) in specs() {
        let got = dead(&s);
        if name == "fig2.toml" {
            let want: Vec<(u32, u32)> = (3..=6).flat_map(|y| [(6, y), (10, y), (14, y)]).collect();
            assert_eq!(got, want, "{name}");
        } else {
            assert_eq!(got, vec![], "{name}");
        }
    }
}

/// A room of `E` reached through a long one-cell slot, on generated shapes 215, 483 and
/// 590: loaded bots going in and empty ones coming out met in the slot, each side yielded
/// and came back, and under `lag:0.3` all 16 bots gave up after thousands of ticks without
/// a drop. With the slot and room told as a dead end the bot coming out has the way.
#[test]
fn a_slot_into_a_room_does_not_jam() {
    for seed in [215, 483, 590] {
        let s = generate::scenario(seed, 4).unwrap();
        let plan = Plan::new(&s.arena);
        assert!(
            (0..s.arena.len()).any(|c| plan.is_dead_end(c)),
            "gen-{seed} has no dead end"
        );
        let r = campaign_of(vec![(format!("gen-{seed}"), s)], 16, 0..1, "lag:0.3", 0, 0);
        let run = &r.runs[0];
        assert_eq!(run.outcome, "complete", "gen-{seed}: {run:?}");
    }
}

/// The bots of a run share one plan (docs/SAFE.md, "Memory"): every memory of a state holds
/// the same `Arc`, and a plan for a different arena is a different one.
#[test]
fn the_bots_of_a_run_share_one_plan() {
    let all = specs();
    let mut s = all[0].1.clone();
    s.set_bots(6).unwrap();
    let sim = Sim::new(
        &Safe,
        &s,
        Box::new(Shuffle::new(0)),
        FaultPlan::default(),
        0,
    );
    let plans: Vec<_> = sim.state.bots.iter().map(|b| b.mem.plan.ptr()).collect();
    assert!(plans.iter().all(|&p| p == plans[0]), "{plans:?}");
    let other = Sim::new(
        &Safe,
        &all[1].1,
        Box::new(Shuffle::new(0)),
        FaultPlan::default(),
        0,
    );
    assert_ne!(other.state.bots[0].mem.plan.ptr(), plans[0]);
}

/// Whether `c` is a cell of `E` in some 2×2 block of four cells of `E` (room to pass).
fn roomy_exterior(arena: &Arena, plan: &Plan, c: CellId) -> bool {
    let p = arena.pos(c);
    let ext = |x: i64, y: i64| {
        arena.contains(x, y)
            && plan.zone(arena.id(swarmcheck::world::Pos {
                x: x as u32,
                y: y as u32,
            })) == Zone::Exterior
    };
    let (x, y) = (i64::from(p.x), i64::from(p.y));
    ext(x, y)
        && [(-1, -1), (-1, 1), (1, -1), (1, 1)]
            .iter()
            .any(|&(dx, dy)| ext(x + dx, y) && ext(x, y + dy) && ext(x + dx, y + dy))
}

/// The forest hangs the targets beside fig2's one-cell slots from the open side: every root
/// of `T` (a cell filled last in its subtree) touches a cell of `E` with room round it, so
/// no bot has to go down a slot for the last cells. A plain breadth-first forest from all of
/// `E` makes the cells at the slots' bottoms roots (they touch the slot), and 16 bots then
/// queue in the slots for them (docs/FINDINGS.md, "`safe`"). Where `E` has room everywhere
/// (the square), every root touches `E` with room anyway.
#[test]
fn roots_of_the_forest_touch_open_exterior() {
    for name in ["fig2.toml", "square.toml", "u-trap.toml"] {
        let s = specs().into_iter().find(|(n, _)| n == name).unwrap().1;
        let (a, plan) = (&s.arena, Plan::new(&s.arena));
        let mut roots = 0;
        for &t in a.targets() {
            assert!(plan.depth(t) > 0, "{name}: every target is in T");
            match plan.parent(t) {
                Some(p) => assert!(a.adjacent(t, p) && plan.depth(p) + 1 == plan.depth(t)),
                None => {
                    roots += 1;
                    assert!(
                        a.n4(t).any(|m| roomy_exterior(a, &plan, m)),
                        "{name}: root {:?} touches only narrow exterior",
                        a.pos(t)
                    );
                }
            }
        }
        assert!(roots > 0, "{name}");
    }
    // fig2's slots are one cell wide and four deep: the cell beside the bottom of a slot is
    // no root, and hangs from above.
    let s = specs()
        .into_iter()
        .find(|(n, _)| n == "fig2.toml")
        .unwrap()
        .1;
    let (a, plan) = (&s.arena, Plan::new(&s.arena));
    let slot_bottoms: Vec<CellId> = (0..a.len())
        .filter(|&c| {
            plan.zone(c) == Zone::Exterior && a.n4(c).filter(|&m| a.is_target(m)).count() == 3
        })
        .collect();
    assert_eq!(slot_bottoms.len(), 3, "fig2 has three slots");
    for b in slot_bottoms {
        for m in a.n4(b).filter(|&m| a.is_target(m)) {
            assert!(plan.parent(m).is_some(), "{:?} is a root", a.pos(m));
        }
    }
    // Of the tiny worlds of `verify`, only ell3 has a 2×2 block of `E` (its bottom right):
    // there (1, 1), beside the narrow cells (1, 0) and (0, 1), hangs from (2, 1), which
    // touches the block; in the plain forest all three targets were roots.
    let s = tiny(ELL3, 2, 1);
    let (a, plan) = (&s.arena, Plan::new(&s.arena));
    let at = |x, y| a.id(swarmcheck::world::Pos { x, y });
    assert_eq!(plan.parent(at(1, 1)), Some(at(2, 1)));
    assert_eq!((plan.parent(at(2, 1)), plan.parent(at(1, 2))), (None, None));
}

/// Components of the cells where `member` holds, flooded from the cells where `start`
/// holds: each cell's component (`u32::MAX` where no flood reached) and their count.
fn components(
    a: &Arena,
    start: impl Fn(CellId) -> bool,
    member: impl Fn(CellId) -> bool,
) -> (Vec<u32>, u32) {
    let mut comp = vec![u32::MAX; a.len() as usize];
    let mut k = 0;
    for s in (0..a.len()).filter(|&c| start(c)) {
        if comp[s as usize] != u32::MAX {
            continue;
        }
        let mut stack = vec![s];
        comp[s as usize] = k;
        while let Some(c) = stack.pop() {
            for m in a.n4(c) {
                if member(m) && comp[m as usize] == u32::MAX {
                    comp[m as usize] = k;
                    stack.push(m);
                }
            }
        }
        k += 1;
    }
    (comp, k)
}

/// Bots parked on every parking cell at once block no way: `E` without the parking cells
/// still joins every one of its cells, every root of `T` (through a side neighbour in `E`)
/// and every loading cell to one another, in every spec and in 200 generated shapes. Parking
/// cells taken one by one, each locally simple against the finished shape alone, let three
/// bots that gave up round the corridor's left mouth wall the one-cell passage off from the
/// factories: the bots behind them could never load again, and runs of 16 bots ended
/// `incomplete` (42 / 13 / 240 of 10,000 under shuffle / pct:3 / lag:0.3).
#[test]
fn bots_parked_on_every_parking_cell_block_no_way() {
    let mut worlds: Vec<(String, Scenario)> = specs();
    for seed in 0..200 {
        worlds.push((
            format!("shape {seed}"),
            generate::scenario(seed, 4).unwrap(),
        ));
    }
    let mut parks = 0;
    for (name, s) in &worlds {
        let (a, plan) = (&s.arena, Plan::new(&s.arena));
        let free = |c: CellId| plan.zone(c) == Zone::Exterior && !plan.is_park(c);
        // Each component of `E` minus the parking cells, by a flood from its loading cells;
        // without parked bots, `E` has one component per component of the arena's `E`.
        let (comp, k) = components(a, |c| free(c) && a.is_loading(c), free);
        let exterior = |c: CellId| plan.zone(c) == Zone::Exterior;
        let (_, kw) = components(a, exterior, exterior);
        assert_eq!(k, kw, "{name}: parked bots split `E`");
        for c in 0..a.len() {
            if plan.is_park(c) {
                parks += 1;
                assert_eq!(plan.zone(c), Zone::Exterior, "{name}");
                assert!(
                    !a.is_loading(c) && !a.n4(c).any(|m| a.is_target(m)),
                    "{name}"
                );
            } else if plan.zone(c) == Zone::Exterior {
                assert_ne!(
                    comp[c as usize],
                    u32::MAX,
                    "{name}: {:?} walled off",
                    a.pos(c)
                );
            }
        }
        for &t in a.targets() {
            if plan.parent(t).is_none() && plan.depth(t) > 0 {
                assert!(
                    a.n4(t).any(&free),
                    "{name}: root {:?} touches only parking cells",
                    a.pos(t)
                );
            }
        }
    }
    assert!(parks > 1000, "parking cells exist: {parks}");
    // The regression itself: of the three cells round the corridor's left mouth, not all park.
    let s = &worlds.iter().find(|(n, _)| n == "corridor.toml").unwrap().1;
    let plan = Plan::new(&s.arena);
    let id = |x, y| s.arena.id(swarmcheck::world::Pos { x, y });
    let round_mouth = [id(4, 3), id(5, 2), id(5, 4)];
    assert!(round_mouth.iter().any(|&c| !plan.is_park(c)));
}

/// Runs of 16 bots that once ended `incomplete` with work left and every bot able to reach
/// it, now complete. Pentagram (457 of 458 placed): a bot that stepped aside into the root
/// at a notch's mouth held still there while the crowd outside, waiting for that very
/// cell, closed in behind it; a sidestep now goes off the shape where it can and never
/// holds on a target. Corridor: bots that gave up parked round the passage's mouth and
/// walled it off (see `bots_parked_on_every_parking_cell_block_no_way`), and bots beside
/// the work gave up in the crowd (a witnessed drop now restarts their give-up clock).
#[test]
fn crowds_that_once_gave_up_complete() {
    let cases: &[(&str, &str, &[u64])] = &[
        ("pentagram.toml", "shuffle", &[4243, 4465, 6600, 7548]),
        (
            "pentagram.toml",
            "pct:3",
            &[1339, 1363, 2294, 7104, 8813, 8848],
        ),
        ("pentagram.toml", "lag:0.3", &[88, 1313, 2172, 4481, 6194]),
    ];
    for &(name, schedule, seeds) in cases {
        let spec: Vec<_> = specs().into_iter().filter(|(n, _)| n == name).collect();
        for &seed in seeds {
            let r = campaign(spec.clone(), 16, seed..seed + 1, schedule, 0);
            let run = &r.runs[0];
            assert_eq!(
                run.outcome, "complete",
                "{name} {schedule} seed {seed}: {:?}",
                run.detail
            );
        }
    }
    // The corridor's misses were about 2.4 % of runs under lag:0.3 (5 of these 300 seeds);
    // now 3 in 10,000 (docs/FINDINGS.md, "`safe`").
    let spec: Vec<_> = specs()
        .into_iter()
        .filter(|(n, _)| n == "corridor.toml")
        .collect();
    let r = campaign(spec, 16, 0..300, "lag:0.3", 0);
    let missed: Vec<u64> = r
        .runs
        .iter()
        .filter(|x| x.outcome != "complete")
        .map(|x| x.seed)
        .collect();
    assert!(missed.is_empty(), "corridor, lag:0.3: {missed:?}");
}

/// An `incomplete` run says why (`report::LeftOver`): which cells are left, which a bot
/// could still reach, which of those could be filled without walling a crashed bot in,
/// and which are shut in behind crashed bots; a crashed bot's own cell does not count.
#[test]
fn an_incomplete_run_says_why() {
    use swarmcheck::engine::{State, Status};
    use swarmcheck::report::LeftOver;
    use swarmcheck::world::Pos;
    let world = |map: &str, bots: u32| {
        let text = format!("bots = {bots}\n[shape]\nmap = \"\"\"\n{map}\"\"\"\n");
        let s = Scenario::from_toml("t.toml", &text, Path::new("."), "t".into()).unwrap();
        let st = State::new(&Safe, &s, 0);
        (s, st)
    };
    let put = |st: &mut State<_>, s: &Scenario, b: usize, x, y, status| {
        st.bots[b].at = s.arena.id(Pos { x, y });
        st.bots[b].status = status;
    };
    // Row 1 is the shape; (2, 1) is filled; three crashed bots shut (1, 1) in.
    let (s, mut st) = world("....F\n.###.\n.....\n", 4);
    st.world.put_block(s.arena.id(Pos { x: 2, y: 1 }));
    for (b, (x, y)) in [(0, 1), (1, 0), (1, 2)].into_iter().enumerate() {
        put(&mut st, &s, b, x, y, Status::Crashed);
    }
    put(&mut st, &s, 3, 0, 2, Status::Removed);
    let lo = LeftOver::of(&st);
    assert_eq!(
        (lo.cells, lo.reachable, lo.fillable, lo.shut_in),
        (2, 1, 1, 1),
        "{lo:?}"
    );
    assert_eq!((lo.finished, lo.crashed, lo.removed), (0, 3, 1));
    assert!(
        lo.line()
            .starts_with("2 target cells left: 1 reachable (1 fillable")
    );
    // The shut-in cell makes finishing impossible, though no crashed bot would be walled in.
    assert_eq!(lo.sealed, 0);
    assert!(!lo.completable());
    // A bot crashed on (3, 1): that cell no longer counts.
    put(&mut st, &s, 3, 3, 1, Status::Crashed);
    let lo = LeftOver::of(&st);
    assert_eq!(
        (lo.cells, lo.reachable, lo.shut_in, lo.crashed),
        (1, 0, 1, 4)
    );
    // (2, 1) is the only way out of the dead end (3, 1), where a bot crashed: it can be
    // reached but not filled.
    let (s, mut st) = world("F..X\n..#.\n...X\n", 2);
    put(&mut st, &s, 0, 3, 1, Status::Crashed);
    put(&mut st, &s, 1, 0, 2, Status::Finished);
    let lo = LeftOver::of(&st);
    assert_eq!(
        (lo.cells, lo.reachable, lo.fillable, lo.shut_in, lo.finished),
        (1, 1, 0, 0, 1),
        "{lo:?}"
    );
    // Finishing would wall the crashed bot in: no controller could complete this run.
    assert_eq!(lo.sealed, 1, "{lo:?}");
    assert!(!lo.completable());
    assert!(lo.line().contains("1 held bot walled in if finished"));
    // The oracle walls in no bot that is not removed: a finished bot in the dead end makes
    // (2, 1) as unfillable as a crashed one does.
    let (s, mut st) = world("F..X\n..#.\n...X\n", 2);
    put(&mut st, &s, 0, 3, 1, Status::Finished);
    put(&mut st, &s, 1, 0, 2, Status::Finished);
    let lo = LeftOver::of(&st);
    assert_eq!((lo.cells, lo.reachable, lo.fillable), (1, 1, 0), "{lo:?}");
    // But that is the controller's doing: the finished bot could have stood elsewhere.
    assert_eq!(lo.sealed, 0);
    assert!(lo.completable());
    // Unless it finished shut in behind a crashed bot since removed (stranded): it could
    // not tell the crashed bot from a swarm at a standstill, so it had to stop, and it
    // stays. To the report it holds its cell as a crashed bot does.
    let (s, mut st) = world("F..X\n..#.\n...X\n", 3);
    put(&mut st, &s, 0, 3, 1, Status::Finished);
    put(&mut st, &s, 1, 0, 2, Status::Finished);
    put(&mut st, &s, 2, 2, 1, Status::Removed);
    st.history.stranded.push(0);
    let lo = LeftOver::of(&st);
    assert_eq!(
        (lo.cells, lo.reachable, lo.fillable, lo.sealed, lo.stranded),
        (1, 1, 0, 1, 1),
        "{lo:?}"
    );
    assert_eq!(lo.finished_shut_in, 1, "{lo:?}");
    assert!(!lo.completable());
    assert!(
        lo.line().ends_with("1 removed, 1 stranded"),
        "{}",
        lo.line()
    );
    // A stranded bot on a target: its cell counts, and is shut in for good.
    let (s, mut st) = world("F..X\n..##\n...X\n", 2);
    put(&mut st, &s, 0, 3, 1, Status::Finished);
    put(&mut st, &s, 1, 0, 2, Status::Finished);
    st.history.stranded.push(0);
    let lo = LeftOver::of(&st);
    assert_eq!((lo.cells, lo.shut_in), (2, 1), "{lo:?}");
    assert!(!lo.completable());
    // A target that is a loading cell (beside the factory) is reachable only if a bot can
    // stand beside it: here both its free neighbours hold crashed bots.
    let (s, mut st) = world("F#.\n...\n", 2);
    put(&mut st, &s, 0, 2, 0, Status::Crashed);
    put(&mut st, &s, 1, 1, 1, Status::Crashed);
    let lo = LeftOver::of(&st);
    assert_eq!((lo.cells, lo.reachable, lo.shut_in), (1, 0, 1), "{lo:?}");
    // A finished bot in a dead end whose mouth a bot crashed on can reach no loading cell:
    // with no other bot left, the cells it could have filled are no controller's to fill.
    let (s, mut st) = world("F....\n.###X\n.....\n", 3);
    put(&mut st, &s, 0, 4, 0, Status::Finished);
    put(&mut st, &s, 1, 3, 0, Status::Crashed);
    put(&mut st, &s, 2, 0, 2, Status::Removed);
    let lo = LeftOver::of(&st);
    assert_eq!(
        (lo.cells, lo.shut_in, lo.finished, lo.finished_shut_in),
        (3, 0, 1, 1),
        "{lo:?}"
    );
    assert!(!lo.completable());
    assert!(
        lo.line()
            .contains("bots: 1 finished (1 shut in), 1 crashed, 1 removed")
    );
    assert!(!completable(&lo.line()));
    // Another finished bot, outside: the work is that bot's to do.
    put(&mut st, &s, 2, 0, 2, Status::Finished);
    let lo = LeftOver::of(&st);
    assert_eq!((lo.finished, lo.finished_shut_in), (2, 1), "{lo:?}");
    assert!(lo.completable());
    assert!(completable(&lo.line()));
}

/// The engine notes the removal of a crashed bot that opens a way (`History::reopened`),
/// and an incomplete run's left-over line says how long before the end it came: the bots,
/// which cannot tell a crashed bot from a waiting one nor see a removal, had only that long
/// for the work it opened. Removing a crashed bot that shut nothing in, or a bot that had
/// not crashed, opens nothing.
#[test]
fn a_removal_that_opens_the_way_is_told() {
    use swarmcheck::engine::{State, Status, step};
    use swarmcheck::oracle::Oracle;
    use swarmcheck::report::LeftOver;
    use swarmcheck::world::Pos;
    // Loading cells beside the factory; the shape is the row's last three cells.
    let text = "bots = 3\n[shape]\nmap = \"\"\"\nF.###\n.....\n\"\"\"\n";
    let s = Scenario::from_toml("t.toml", text, Path::new("."), "t".into()).unwrap();
    let mut st = State::new(&Safe, &s, 0);
    let at = |x, y| s.arena.id(Pos { x, y });
    // Crashed bots on (1, 0) and (2, 1) shut the shape in: the loading cell (0, 1) leads
    // only to (1, 1). A third, crashed on (4, 1), shuts nothing more in.
    for (b, x, y) in [(0, 4, 1), (1, 2, 1), (2, 1, 0)] {
        st.bots[b].at = at(x, y);
        st.bots[b].status = Status::Crashed;
    }
    let mut reach = swarmcheck::controller::nav::Scratch::default();
    assert_eq!(st.shut_in(None, &mut reach).cells, 3);
    let mut oracle = Oracle::default();
    let mut events = Vec::new();
    // Each removal leaves no bot active, which ends the run: the next one starts it again.
    let mut remove = |st: &mut State<_>, tick, bot| {
        st.tick = tick;
        st.outcome = None;
        let f = [FaultEvent {
            tick,
            bot,
            kind: FaultKind::Remove,
        }];
        step(&Safe, st, &f, &[], &mut events, &mut oracle);
    };
    // Bot 0 shut nothing in: its removal opens nothing.
    remove(&mut st, 5, 0);
    assert_eq!(st.bots[0].status, Status::Removed);
    assert_eq!(st.history.reopened, None);
    // Bot 1 held row 1: removing it opens the way to the shape.
    remove(&mut st, 9, 1);
    assert_eq!(st.history.reopened, Some(9));
    assert_eq!(st.shut_in(None, &mut reach).cells, 0);
    for b in &mut st.bots[2..] {
        b.status = Status::Finished;
    }
    st.tick = 40;
    let lo = LeftOver::of(&st);
    assert_eq!((lo.reopened, lo.reopened_before_end()), (Some(9), Some(30)));
    let bound = st.bounds.livelock_ticks;
    assert!(
        lo.line().ends_with(&format!(
            "; a removal opened the way at tick 9, 30 ticks before the end (within the livelock bound of {bound})"
        )),
        "{}",
        lo.line()
    );
    assert_eq!(lo.json()["reopened_before_end"], 30);
    assert!(lo.opened_late());
    // Opened a whole livelock bound before the end: the bots had it within reach longer
    // than any give-up clock runs.
    st.tick = 10 + bound;
    let lo = LeftOver::of(&st);
    assert!(!lo.opened_late(), "{lo:?}");
    assert!(
        lo.line()
            .ends_with(&format!("(more than the livelock bound of {bound})"))
    );
    assert_eq!(lo.json()["opened_late"], false);
}

/// One run of the spec file `name` (in specs/), as a one-seed campaign reports it.
fn one_run(name: &str, bots: u32, seed: u64, schedule: &str, faults_ppm: u64) -> Report {
    let spec: Vec<_> = specs().into_iter().filter(|(n, _)| n == name).collect();
    assert_eq!(spec.len(), 1, "no spec {name}");
    campaign(spec, bots, seed..seed + 1, schedule, faults_ppm)
}

/// Under lag and random faults, the last active bot, shut into a slot by a crashed bot,
/// finishes before the engine's no-progress bound. It did not while a removal in its view
/// counted as traffic moving (a bot leaving the view, as it does when removed, is no sign
/// of progress) and while it waited a quarter of its stall bound before finishing in place:
/// these four seeds were deadlocks.
#[test]
fn a_bot_shut_in_by_a_crash_finishes_in_time() {
    for (name, seed) in [
        ("cross.toml", 1508),
        ("ring.toml", 1055),
        ("square.toml", 681),
        ("u-trap.toml", 418),
    ] {
        let r = one_run(name, 16, seed, "lag:0.3", 1_000);
        assert_no_failure(&r, &format!("{name} seed {seed}"));
    }
}

/// Work a controller gave up on with random faults, though it could have been done: each
/// of these runs (16 bots, `shuffle`, random faults) ended `incomplete` with the rest of
/// the shape still completable (`LeftOver::completable`), and none now leaves completable work.
/// u-trap 4408, l-shape 5696, square 5536: a blind bot kept stepping into a bot it could
/// not see at the mouth of a notch, gave up there, and the bot inside never got out (a
/// bump is now taken for a bot on the next step). fig2 289: a bot crashed on a target
/// beside a slot kept the target above it empty (the drop rule's fallback). cross 9477: a
/// crashed bot held the only approach to a leaf, and every bot came back to that leaf
/// (a drop cell whose every way the bots in view cut is given up until the next drop).
/// Since the wait before a long detour (stop 29) fig2 289 and cross 9477 take another
/// course and end `incomplete` with one and two cells shut in behind crashed bots, which no
/// controller could fill: what is asserted is that none leaves completable work.
#[test]
fn work_that_could_be_done_is_done() {
    for (name, seed) in [
        ("u-trap.toml", 4408),
        ("l-shape.toml", 5696),
        ("square.toml", 5536),
        ("fig2.toml", 289),
        ("cross.toml", 9477),
    ] {
        let r = one_run(name, 16, seed, "shuffle", 1_000);
        let run = &r.runs[0];
        assert!(
            run.outcome == "complete"
                || (run.outcome == "incomplete"
                    && run.detail.as_deref().is_some_and(|d| !completable(d))),
            "{name} seed {seed}: {run:?}"
        );
    }
}

/// A loaded bot between two crashed bots, each out of view from the other: in cross 3631
/// (4 bots, `shuffle`, random faults) it went the long way round the one at (13, 8), met
/// the one at (13, 2), and came back the short way to the first, for 1,650 ticks without a
/// drop, and gave up with 51 cells left that it could have filled. Remembering where the
/// bots it went round stood (`SafeMemory::blockers`), it fills every cell it can reach:
/// what is left is shut in behind crashed bots.
#[test]
fn a_bot_between_two_crashed_bots_goes_round_both() {
    let r = one_run("cross.toml", 4, 3631, "shuffle", 1_000);
    let run = &r.runs[0];
    assert!(!run.failed(), "{run:?}");
    if run.outcome == "incomplete" {
        let lo = run.left_over.as_ref().expect("left_over");
        assert_eq!(lo["completable"], false, "{lo}");
        assert_eq!(lo["reachable"], 0, "{lo}");
    }
    assert!(run.placed > 73, "{run:?}");
}

/// Bots that gave up parked round two crashed bots in the corridor's lobby, and together
/// they walled the passage off from the factories: the loaded bots still working gave up
/// behind them with the work in reach (16 bots, random faults; corridor 5390 and 9522
/// under `shuffle`, 3446 under `lag:0.3`, and two-islands 7267 under `lag:0.3`, all
/// `incomplete` with completable work and no removal to blame). A bot now stops only
/// where its window shows it cuts no way (`clear_to_stop`); all four complete.
#[test]
fn bots_that_give_up_do_not_park_across_the_way() {
    for (name, seed, schedule) in [
        ("corridor.toml", 5390, "shuffle"),
        ("corridor.toml", 9522, "shuffle"),
        ("corridor.toml", 3446, "lag:0.3"),
        ("two-islands.toml", 7267, "lag:0.3"),
    ] {
        let r = one_run(name, 16, seed, schedule, 1_000);
        let run = &r.runs[0];
        assert_eq!(run.outcome, "complete", "{name} {seed} {schedule}: {run:?}");
    }
}

/// A blind loaded bot at a notch's mouth bumps into the empty bot inside, which waits for
/// the way out (the pocket rule). The bump is taken for a bot for one activation, so the
/// blind bot waited, tried the step again, and bumped again; while every try restarted its
/// count of waits it never reached `LOADED_PATIENCE`, never gave way, and both bots gave up
/// with the work in reach (fig2 2914 and 5876, 4 bots, `pct:3`, random faults; nothing
/// removed opened it late). Bumps in a row now count towards its patience as waits do
/// (`SafeMemory::bumps`).
#[test]
fn a_blind_bot_that_keeps_bumping_gives_way() {
    for seed in [2914, 5876] {
        let r = one_run("fig2.toml", 4, seed, "pct:3", 1_000);
        let run = &r.runs[0];
        assert_eq!(run.outcome, "complete", "fig2 {seed}: {run:?}");
    }
}

/// A crashed bot that the finished shape would wall in keeps the last cells from being
/// filled (`sealed`), and its removal long after every bot gave up opens that work as a
/// removal that opens a way does: the report counts it as opened late (`History::reopened`
/// notes removals that unseal too). Ring 75 (16 bots, `pct:3`, random faults): the last
/// drop at tick 209, the removal at 1564, the end five ticks later.
#[test]
fn a_removal_that_unseals_the_work_opens_it_late() {
    let r = one_run("ring.toml", 16, 75, "pct:3", 1_000);
    let run = &r.runs[0];
    assert_eq!(run.outcome, "incomplete", "{run:?}");
    let lo = run.left_over.as_ref().expect("left_over");
    assert_eq!(lo["completable"], true, "{lo}");
    assert_eq!(lo["sealed"], 0, "{lo}");
    assert_eq!(lo["opened_late"], true, "{lo}");
    assert_eq!(lo["reopened"], 1564, "{lo}");
}

/// Runs with random faults (4 bots, `shuffle`) whose work was judged completable while a
/// bot that finished shut in behind a crashed bot counted as free to move once a removal
/// opened its way: in cross 2184 a bot dropped from the cell under the cross's right arm
/// and a bot crashed in its only way out the next tick; it finished 65 activations later,
/// and the removal came 100 ticks after that. A bot shut in sees only bots that do not
/// move, and cannot tell them from a swarm at a standstill, so it must finish within the
/// engine's deadlock bound; it is stranded (`engine::History::stranded`), and the report
/// holds its cell as a crashed bot's: not completable.
#[test]
fn a_bot_that_finished_shut_in_holds_its_cell() {
    for (name, seed) in [
        ("cross.toml", 2184),
        ("cross.toml", 4365),
        ("fig2.toml", 4165),
    ] {
        let r = one_run(name, 4, seed, "shuffle", 1_000);
        let run = &r.runs[0];
        assert_eq!(run.outcome, "incomplete", "{name} {seed}: {run:?}");
        let lo = run.left_over.as_ref().expect("left_over");
        assert_eq!(lo["stranded"], 1, "{name} {seed}: {lo}");
        assert_eq!(lo["completable"], false, "{name} {seed}: {lo}");
        let line = run.detail.as_deref().unwrap_or_default();
        assert!(
            !completable(line) && line.contains(", 1 stranded"),
            "{line}"
        );
    }
}

/// The runs with random faults that ended `incomplete` with work a bot could still have
/// done (stop 29: ten of 24,000 on the specs other than the pentagram). In each, crashed
/// bots shut that work in until a removal less than one livelock bound before the end
/// (here 6 to 248 ticks): the bots, which cannot tell a crashed bot from a waiting one, nor
/// see a removal or the drops out of view, had given up or were about to on their idle
/// clocks, which must run out before the engine's livelock bound does. And fig2 126, which
/// counted as completable until the left-over line told the bots shut in: the last bot
/// finished in a notch whose mouth a bot had crashed on, and could reach no factory.
#[test]
fn work_left_behind_was_opened_late() {
    let spec = |name: &str| {
        specs()
            .into_iter()
            .find(|(n, _)| n == name)
            .unwrap_or_else(|| panic!("no spec {name}"))
            .1
    };
    for (name, bots, schedule, seed) in [
        ("corridor.toml", 16, "lag:0.3", 281),
        ("corridor.toml", 16, "lag:0.3", 531),
        ("corridor.toml", 16, "lag:0.3", 590),
        ("corridor.toml", 16, "lag:0.3", 621),
        ("corridor.toml", 16, "lag:0.3", 836),
        ("corridor.toml", 16, "shuffle", 136),
        ("corridor.toml", 16, "shuffle", 367),
        ("corridor.toml", 16, "shuffle", 429),
        ("square.toml", 16, "shuffle", 942),
        ("corridor.toml", 4, "shuffle", 4),
        ("fig2.toml", 4, "shuffle", 126),
    ] {
        let what = format!("{name} {bots} bots {schedule} seed {seed}");
        let r = one_run(name, bots, seed, schedule, 1_000);
        let run = &r.runs[0];
        assert!(!run.failed(), "{what}: {run:?}");
        let Some(line) = run
            .detail
            .as_deref()
            .filter(|_| run.outcome == "incomplete")
        else {
            continue;
        };
        // The report's `left_over` says in numbers what the line says in words.
        let lo = run
            .left_over
            .as_ref()
            .expect("an incomplete run's left_over");
        assert_eq!(lo["completable"] == true, completable(line), "{what}: {lo}");
        if !completable(line) {
            assert_eq!(
                r.left_over_line(),
                "incomplete runs: 1; still completable: 0\n"
            );
            continue;
        }
        assert_eq!(
            r.left_over_line(),
            "incomplete runs: 1; still completable: 1 (1 opened by a removal within the livelock bound before the end, 0 not)\n",
            "{what}"
        );
        let bound = spec(name).bounds.livelock_ticks;
        let ago = lo["reopened_before_end"].as_u64();
        assert!(
            ago.is_some_and(|a| a < bound) && lo["opened_late"] == true,
            "{what}: completable, not opened late: {line}"
        );
        assert!(
            line.ends_with(&format!(
                " ticks before the end (within the livelock bound of {bound})"
            )),
            "{line}"
        );
    }
}

/// Whether the left-over line of an `incomplete` run (`LeftOver::line`) says the run was
/// completable: no cell shut in behind crashed bots, no held bot walled in if finished,
/// a bot that merely finished outside them (`LeftOver::completable`).
fn completable(line: &str) -> bool {
    // The count `words` words before `after`.
    let count = |after: &str, words: usize| -> u32 {
        let i = line
            .find(after)
            .unwrap_or_else(|| panic!("{after:?} in {line:?}"));
        let word = line[..i].split_whitespace().rev().nth(words);
        word.and_then(|w| w.trim_start_matches('(').parse().ok())
            .unwrap_or_else(|| panic!("a count before {after:?} in {line:?}"))
    };
    count(" shut in behind", 0) == 0
        && count(" walled in if finished", 2) == 0
        && count(" finished (", 0) > count(" shut in),", 0)
}

/// Sixteen bots crowding the corridor's one-cell passage for nine cells. Counting their
/// give-up clocks in activations, for a 70 % activation rate, every bot gave up after less
/// than half the engine's livelock bound where all act every tick: these runs ended
/// `incomplete`, every bot finished, one cell left (`pct:3` seed 1462, and `lag:0.3` with
/// pauses and blindness, seeds 284 and 421); counted in ticks, the clocks last nearly the
/// bound. In seeds 3508 and 5038 no block was dropped for 680 ticks with two cells left:
/// the empty bots waiting for their turn home stood on every cell round the inner mouth,
/// the loaded ones in the passage could not get out, and backed out when their turn ran
/// out; bots now wait for a lane's turn two steps before its mouth. Every run completes,
/// within a third of the livelock bound.
#[test]
fn the_corridor_crowd_gets_through() {
    let corridor: Vec<_> = specs()
        .into_iter()
        .filter(|(n, _)| n == "corridor.toml")
        .collect();
    let livelock = corridor[0].1.bounds.livelock_ticks;
    let (ppm, kinds) = swarmcheck::fault::parse_random("random:0.001:pause,blind").unwrap();
    for (seed, schedule, ppm) in [
        (1462, "pct:3", 0),
        (284, "lag:0.3", ppm),
        (421, "lag:0.3", ppm),
        (3508, "lag:0.3", ppm),
        (5038, "lag:0.3", ppm),
    ] {
        let r = campaign_of(corridor.clone(), 16, seed..seed + 1, schedule, ppm, kinds);
        let run = &r.runs[0];
        assert_eq!(run.outcome, "complete", "seed {seed} {schedule}: {run:?}");
        assert!(run.ticks < livelock / 3, "seed {seed} {schedule}: {run:?}");
    }
}

/// Bots that gave up finished where they stood, in the way, after waiting out less than a
/// pause nearby (16 bots, `pct:3`, pauses and blindness; all three ended `incomplete`).
/// Corridor 2025 and 7986: a loaded convoy in the passage, its head paused for 46 ticks
/// (in 7986 its tail too, until tick 121) while the lane's turn passed to the empty bots;
/// the bots between gave up, and four finished in the passage, which walled it for good.
/// Cross 5548: an empty bot deep in the notch at (10, 7), waiting for the bots at the
/// notch's mouth to back out, gave up and finished inside it, on a target. On a target, in a
/// lane or at its mouth a bot now finishes only once nothing has gone on round it for the
/// engine's no-progress bound less the longest random pause and 8 ticks; all three complete.
#[test]
fn bots_that_give_up_wait_out_a_pause_before_finishing_in_the_way() {
    let (ppm, kinds) = swarmcheck::fault::parse_random("random:0.001:pause,blind").unwrap();
    for (name, seed) in [
        ("corridor.toml", 2025),
        ("corridor.toml", 7986),
        ("cross.toml", 5548),
    ] {
        let spec: Vec<_> = specs().into_iter().filter(|(n, _)| n == name).collect();
        let r = campaign_of(spec, 16, seed..seed + 1, "pct:3", ppm, kinds);
        let run = &r.runs[0];
        assert_eq!(run.outcome, "complete", "{name} {seed}: {run:?}");
    }
}

/// The failures of `safe` that were found, saved and then fixed (corpus/fixed/, whose
/// README row says what each was): the run each names, from its command's seed, ends
/// without a failure. Corridor 2007: a 48-tick pause in the stall count of the last active bot,
/// which had moved since giving up. Cross 7726: a look after a blindness took the blocks
/// passed blind for witnessed drops, twice. Corridor 1695: a load restarted the give-up
/// clock of a bot that had taken a whole bound to reach a factory. Corridor 337: the last
/// active bot, leaving, waited at the passage's mouth to cross it to a parking cell.
/// Corridor 7174 (4 bots, `shuffle`): the last active bot waited at the passage's mouth
/// for its direction's turn, with a crashed bot in view, and a pause took its window.
#[test]
fn the_fixed_failures_stay_fixed() {
    for (name, seed, bots, schedule) in [
        ("corridor.toml", 2007, 16, "lag:0.3"),
        ("cross.toml", 7726, 16, "lag:0.3"),
        ("corridor.toml", 1695, 16, "lag:0.3"),
        ("corridor.toml", 337, 16, "lag:0.3"),
        ("corridor.toml", 7174, 4, "shuffle"),
    ] {
        let r = one_run(name, bots, seed, schedule, 1_000);
        assert_no_failure(&r, &format!("{name} seed {seed}"));
    }
    // The saved traces are kept as the failing build recorded them (a replay by this one
    // diverges). Playing their orders back is no fair schedule once the runs diverge: a
    // bot finished in the recording and active here is left out of every later tick.
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/fixed");
    let mut n = 0;
    for e in std::fs::read_dir(dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "trace") {
            continue;
        }
        let t = Trace::load(&p).unwrap();
        // `verify --fail-incomplete` saves work given up as a failure too.
        assert!(
            t.outcome.is_failure()
                || (t.outcome == Outcome::Incomplete && t.schedule.starts_with("verify:")),
            "{}: a saved failure",
            p.display()
        );
        assert_eq!(t.controller, "safe");
        n += 1;
    }
    assert_eq!(n, 12);
}

/// The `incomplete` ends `verify` found (corpus/fixed/tiny5-*-incomplete-*): on a line of
/// five targets two loaded bots held on either side of an empty one standing on the last
/// empty cell until all three gave up (stop 28); on the others, depth-first, bots kept in
/// step rerouted round each other the long way for over a hundred ticks without a drop
/// (fixed by the wait before a long detour, `safe::DETOUR_PATIENCE`). Each recording's
/// orders, played back to today's `safe` (the bots still active, in the recorded order),
/// and then every active bot in id order each tick, complete the shape.
#[test]
fn the_boxed_in_bot_gets_out() {
    use swarmcheck::engine::{Status, step};
    use swarmcheck::oracle::Oracle;
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut traces: Vec<_> = std::fs::read_dir(root.join("corpus/fixed"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| {
            p.file_name()
                .is_some_and(|n| n.to_string_lossy().starts_with("tiny5-"))
        })
        .collect();
    traces.sort();
    assert_eq!(traces.len(), 7, "{traces:?}");
    for trace in &traces {
        let t = Trace::load(trace).unwrap();
        assert_eq!(t.outcome, Outcome::Incomplete);
        assert!(t.schedule.starts_with("verify:"), "{}", trace.display());
        let s = &t.scenario;
        let mut st = State::new(&Safe, s, t.seed);
        let mut oracle = Oracle::new(CheckMode::Full);
        let mut events = Vec::new();
        let active = |st: &State<SafeMemory>, b: u32| st.bots[b as usize].status == Status::Active;
        for tick in t.ticks.iter() {
            if st.outcome.is_some() {
                break;
            }
            let order: Vec<u32> = tick
                .order
                .iter()
                .copied()
                .filter(|&b| active(&st, b))
                .collect();
            events.clear();
            step(&Safe, &mut st, &[], &order, &mut events, &mut oracle);
        }
        while st.outcome.is_none() {
            let order: Vec<u32> = (0..st.bots.len() as u32)
                .filter(|&b| active(&st, b))
                .collect();
            events.clear();
            step(&Safe, &mut st, &[], &order, &mut events, &mut oracle);
        }
        assert_eq!(
            st.outcome,
            Some(Outcome::Complete),
            "{} after {} ticks",
            trace.display(),
            st.tick
        );
    }
}

/// The line of five with 3 bots at radius 1 (specs/verify/line5.toml): no order of any
/// tick ends it `incomplete`, nor in any failure. Before the wait before a long detour a
/// depth-first search found an order that did, after 291 ticks (corpus/fixed/tiny5-0-*).
#[test]
fn no_schedule_leaves_the_line_of_five_incomplete() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::load(&root.join("specs/verify/line5.toml")).unwrap();
    assert_eq!(every_order_completes(&s, "line5"), 101_141);
}

/// `verify`'s key of a `safe` memory is written by hand (`Controller::encode_memory_at`);
/// it must tell memories apart exactly as the encoding it replaced did, bincode's of the
/// serde fields followed by the clock's ages, or state counts would move (merged states
/// would be a search that misses some). Both encodings of every bot's memory after every
/// tick of runs with lanes (the corridor), holes, a bot that starts in a hole (gates and
/// duties), 16 bots, and crashes, removals, pauses and blindness, must induce the same
/// partition: equal under one exactly when equal under the other.
#[test]
fn the_key_encoding_tells_memories_apart_as_bincode_does() {
    // `unstuck`'s age is read only as `age >= wait`, `wait` the no-progress bound less the
    // longest random pause and 8 ticks; older ages are one.
    let reference = |m: &SafeMemory, now: Option<u64>, arena: &swarmcheck::world::Arena| {
        let mut out = bincode::serde::encode_to_vec(m, bincode::config::standard()).unwrap();
        let age = |t: u64| now.map_or(0, |n| n.saturating_sub(t));
        let c = m.clock;
        let wait = 2 * u64::from(arena.width() + arena.height()) + 64
            - u64::from(swarmcheck::fault::LONGEST_RANDOM_FAULT)
            - 8;
        let stuck = age(c.unstuck).min(wait);
        let ages = match now {
            None => [0; 4],
            Some(_) if m.mode == swarmcheck::controller::safe::Mode::Leave => {
                [0, age(c.looked), age(c.gave_up), stuck]
            }
            Some(_) => [age(c.idle_since), age(c.looked), 0, stuck],
        };
        for t in ages {
            out.extend_from_slice(&t.to_le_bytes());
        }
        out
    };
    let mut worlds: Vec<(Scenario, u32)> = specs()
        .into_iter()
        .filter(|(n, _)| ["corridor.toml", "ring.toml", "cross.toml"].contains(&n.as_str()))
        .map(|(_, s)| (s, 16))
        .collect();
    worlds.push((bot_in_hole(), 3));
    let (mut fast_to_slow, mut slow_to_fast) = (BTreeMap::new(), BTreeMap::new());
    let (mut memories, mut gated) = (0u64, 0u64);
    for (s, bots) in &worlds {
        let mut s = s.clone();
        s.set_bots(*bots).unwrap();
        for seed in 0..3u64 {
            let faults = swarmcheck::fault::random_plan(seed, 3_000, *bots, 4_000);
            let mut sim = Sim::new(&Safe, &s, Box::new(Shuffle::new(seed)), faults, seed);
            let mut events = Vec::new();
            while sim.state.outcome.is_none() {
                events.clear();
                sim.tick(&mut events);
                let t = sim.state.tick;
                for b in &sim.state.bots {
                    for now in [Some(t), None] {
                        let mut fast = Vec::new();
                        Safe.encode_memory_at(&b.mem, now, &mut fast);
                        let slow = reference(&b.mem, now, &s.arena);
                        assert_eq!(
                            fast_to_slow
                                .entry(fast.clone())
                                .or_insert_with(|| slow.clone()),
                            &slow,
                            "two memories that bincode tells apart share a key"
                        );
                        assert_eq!(
                            slow_to_fast.entry(slow).or_insert_with(|| fast.clone()),
                            &fast,
                            "two memories that bincode encodes alike have different keys"
                        );
                    }
                    memories += 1;
                    gated += u64::from(b.mem.gates.is_some());
                }
            }
        }
    }
    // Enough distinct memories, some of them gated, for the comparison to mean something.
    assert!(
        fast_to_slow.len() > 50_000,
        "{} distinct",
        fast_to_slow.len()
    );
    assert!(
        gated > 500 && memories > 50_000,
        "{gated} gated of {memories}"
    );
}

/// `completable` reads `LeftOver::line` as `LeftOver::completable` would judge.
#[test]
fn the_left_over_line_tells_completable_runs() {
    assert!(!completable(
        "1 target cells left: 0 reachable (0 fillable), 1 shut in behind crashed bots, 0 held bots walled in if finished; bots: 11 finished (0 shut in), 1 crashed, 4 removed"
    ));
    assert!(completable(
        "3 target cells left: 1 reachable (1 fillable), 0 shut in behind crashed bots, 0 held bots walled in if finished; bots: 14 finished (0 shut in), 2 crashed, 0 removed"
    ));
    assert!(!completable(
        "3 target cells left: 1 reachable (1 fillable), 0 shut in behind crashed bots, 1 held bot walled in if finished; bots: 14 finished (0 shut in), 2 crashed, 0 removed"
    ));
    assert!(!completable(
        "3 target cells left: 1 reachable (1 fillable), 0 shut in behind crashed bots, 0 held bots walled in if finished; bots: 0 finished (0 shut in), 2 crashed, 14 removed"
    ));
    assert!(!completable(
        "5 target cells left: 5 reachable (5 fillable), 0 shut in behind crashed bots, 0 held bots walled in if finished; bots: 1 finished (1 shut in), 1 crashed, 2 removed"
    ));
    assert!(completable(
        "2 target cells left: 2 reachable (2 fillable), 0 shut in behind crashed bots, 0 held bots walled in if finished; bots: 14 finished (0 shut in), 1 crashed, 1 removed; a removal opened the way at tick 624, 248 ticks before the end (within the livelock bound of 984)"
    ));
}
