//! The cost of recording: one pentagram run (4 bots, seed 0) with and without a trace.
//! Target: recording costs at most 10 %.

use criterion::{Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use swarmcheck::engine::Sim;
use swarmcheck::fault::FaultPlan;
use swarmcheck::oracle::CheckMode;
use swarmcheck::schedule::Shuffle;
use swarmcheck::{Paper, Scenario, trace};

fn runs(c: &mut Criterion) {
    let s = Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/pentagram.toml"))
        .unwrap();
    let mut g = c.benchmark_group("pentagram_run");
    g.sample_size(20);
    g.bench_function("plain", |b| {
        b.iter(|| {
            let mut sim = Sim::new(
                &Paper::DEFAULT,
                &s,
                Box::new(Shuffle::new(0)),
                FaultPlan::default(),
                0,
            );
            black_box(sim.run(|_, _| {}).clone())
        })
    });
    g.bench_function("recorded", |b| {
        b.iter(|| {
            let (_, t) = trace::record(
                &Paper::DEFAULT,
                &s,
                Box::new(Shuffle::new(0)),
                FaultPlan::default(),
                0,
                CheckMode::Fast,
            );
            black_box(t.encode().len())
        })
    });
    g.bench_function("recorded_not_encoded", |b| {
        b.iter(|| {
            let (_, t) = trace::record(
                &Paper::DEFAULT,
                &s,
                Box::new(Shuffle::new(0)),
                FaultPlan::default(),
                0,
                CheckMode::Fast,
            );
            black_box(t.ticks.len())
        })
    });
    g.finish();
}

criterion_group!(benches, runs);
criterion_main!(benches);
