//! One per-drop oracle check, fast path and full search, on square grids of 32, 128 and
//! 512 cells a side. The world: a target square of half the side in the middle, its centre
//! filled out to a quarter of the side (a centre-out build in progress), and the drop an
//! ordinary one on the edge of the filled part.

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use std::hint::black_box;
use std::path::Path;
use swarmcheck::engine::State;
use swarmcheck::oracle::{self, CheckMode, Oracle};
use swarmcheck::world::{CellId, Pos};
use swarmcheck::{Paper, Scenario};

fn world(side: u32) -> (State<swarmcheck::controller::paper::PaperMemory>, CellId) {
    let (lo, hi) = (side / 4, side - side / 4);
    let text = format!(
        "width = {side}\nheight = {side}\nmargin = {lo}\nbots = 1\n[shape]\npolygon = [[{lo},{lo}],[{hi},{lo}],[{hi},{hi}],[{lo},{hi}]]\n"
    );
    let s = Scenario::from_toml("bench.toml", &text, Path::new("."), "bench".into()).unwrap();
    let mut st = State::new(&Paper, &s, 0);
    let (c, r) = (side / 2, side / 8);
    for y in c - r..=c + r {
        for x in c - r..=c + r {
            st.world.put_block(s.arena.id(Pos::new(x, y)));
        }
    }
    let d = s.arena.id(Pos::new(c + r + 1, c));
    st.world.put_block(d);
    (st, d)
}

fn checks(cr: &mut Criterion) {
    let mut g = cr.benchmark_group("drop_check");
    for side in [32u32, 128, 512] {
        let (st, d) = world(side);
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
