//! Micro-benchmarks: one engine tick (pentagram, 16 bots, mid-build) and one placement
//! decision (a bot's map mid-build). The per-drop checks are in `benches/oracle.rs`.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use swarmcheck::controller::{nav, placement};
use swarmcheck::engine::{self, Sim};
use swarmcheck::fault::FaultPlan;
use swarmcheck::oracle::{CheckMode, Oracle};
use swarmcheck::schedule::{Schedule, Shuffle};
use swarmcheck::{Paper, Scenario};

fn mid_build(bots: u32) -> Sim<'static, Paper> {
    static PAPER: Paper = Paper::DEFAULT;
    let mut s = Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/pentagram.toml"))
        .unwrap();
    s.set_bots(bots).unwrap();
    let mut sim = Sim::new(
        &PAPER,
        &s,
        Box::new(Shuffle::new(0)),
        FaultPlan::default(),
        0,
    );
    let mut ev = Vec::new();
    while sim.state.world.placed() < 200 {
        ev.clear();
        sim.tick(&mut ev);
    }
    sim
}

fn benches(c: &mut Criterion) {
    let sim = mid_build(16);
    let mut sched = Shuffle::new(1);
    let active = sim.state.active_ids();
    let mut order = Vec::new();
    sched.order(sim.state.tick, &active, &mut order);
    c.bench_function("engine_tick_16_bots", |b| {
        b.iter_batched(
            || sim.state.clone(),
            |mut st| {
                let mut ev = Vec::new();
                let mut oracle = Oracle::new(CheckMode::Fast);
                engine::step(&Paper::DEFAULT, &mut st, &[], &order, &mut ev, &mut oracle);
                black_box(st.tick)
            },
            criterion::BatchSize::LargeInput,
        )
    });
    let bot = &sim.state.bots[0];
    let arena = &sim.state.world.arena;
    c.bench_function("placement_decision", |b| {
        b.iter(|| {
            let dist = nav::distances(arena, &bot.known, bot.at);
            black_box(placement::next_position(
                arena,
                &bot.known,
                &dist,
                &bot.mem.remembered,
                &[],
            ))
        })
    });
}

criterion_group!(engine_benches, benches);
criterion_main!(engine_benches);
