//! One per-drop oracle check, fast path and full search, on square grids of 32, 128 and
//! 512 cells a side, in the bench's world (`analysis::bench::check_world`: a centre-out
//! build in progress and an ordinary drop on its edge).

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use swarmcheck::analysis::bench::check_world;
use swarmcheck::oracle::{self, CheckMode, Oracle};

fn checks(cr: &mut Criterion) {
    let mut g = cr.benchmark_group("drop_check");
    for side in [32u32, 128, 512] {
        let (st, d) = check_world(side);
        assert!(oracle::locally_safe(&st.world, d));
        assert!(oracle::full_check(&st, Some((0, d))).is_none());
        let mut fast = Oracle::new(CheckMode::Fast);
        fast.after_drop(&st, 0, d); // the first drop verifies the world
        g.bench_with_input(BenchmarkId::new("fast", side), &side, |b, _| {
            b.iter(|| black_box(fast.after_drop(black_box(&st), 0, black_box(d))))
        });
        assert_eq!(
            fast.stats.full_checks, 1,
            "every later drop took the fast path"
        );
        let mut full = Oracle::new(CheckMode::Full);
        g.bench_with_input(BenchmarkId::new("full", side), &side, |b, _| {
            b.iter(|| black_box(full.after_drop(black_box(&st), 0, black_box(d))))
        });
    }
    g.finish();
}

criterion_group!(benches, checks);
criterion_main!(benches);
