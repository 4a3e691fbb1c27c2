//! Property: the fast path never changes a verdict. On random worlds (holes, several
//! pieces, obstacles, bots anywhere) and random sequences of drops, an oracle in `fast` mode
//! and one in `full` mode give the same finding after every drop. And wherever the local
//! test calls a drop safe in a sound world, petgraph's articulation points agree that the
//! cell is no cut vertex of the free space.

use super::*;
use crate::controller::Feedback;
use crate::engine::{Bot, BotStats, State};
use crate::scenario::Bounds;
use crate::world::{Arena, Terrain};
use proptest::prelude::*;

fn world_strategy() -> impl Strategy<Value = (u32, u32, Vec<u8>, Vec<u16>, Vec<u16>, Vec<u16>)> {
    (3u32..=10, 3u32..=10).prop_flat_map(|(w, h)| {
        let n = (w * h) as usize;
        (
            Just(w),
            Just(h),
            proptest::collection::vec(0u8..20, n),
            proptest::collection::vec(any::<u16>(), 1..=3),
            proptest::collection::vec(any::<u16>(), 0..=4),
            proptest::collection::vec(any::<u16>(), 1..=40),
        )
    })
}

fn state(w: u32, h: u32, cells: &[u8], factories: &[u16], bots: &[u16]) -> State<()> {
    let n = (w * h) as usize;
    let mut terrain: Vec<Terrain> = cells
        .iter()
        .map(|&c| match c {
            0..=10 => Terrain::Free,
            11..=18 => Terrain::Target,
            _ => Terrain::Obstacle,
        })
        .collect();
    for &f in factories {
        terrain[f as usize % n] = Terrain::Factory;
    }
    let mut world = World::new(Arena::new(w, h, terrain));
    let mut placed = Vec::new();
    for &b in bots {
        let c = (b as usize % n) as CellId;
        if world.passable(c) && world.occupant(c).is_none() {
            world.set_occupant(c, placed.len() as BotId);
            placed.push(Bot {
                at: c,
                carrying: false,
                status: Status::Active,
                blind_until: 0,
                known: fixedbitset::FixedBitSet::with_capacity(n),
                known_count: 0,
                known_digest: 0,
                feedback: Feedback::None,
                waiting_for: None,
                stats: BotStats::default(),
                mem: (),
                sensed: Default::default(),
            });
        }
    }
    State::from_parts(world, placed, 2, 1, Bounds::derive(w, h))
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(10_000))]

    #[test]
    fn fast_and_full_agree((w, h, cells, factories, bots, drops) in world_strategy()) {
        let mut st = state(w, h, &cells, &factories, &bots);
        let mut fast = Oracle::new(CheckMode::Fast);
        let mut full = Oracle::new(CheckMode::Full);
        let n = st.world.arena.len();
        for &d in &drops {
            let d = d as CellId % n;
            if !st.world.arena.is_target(d) || st.world.has_block(d) || st.world.occupant(d).is_some() {
                continue;
            }
            let sound = full_check(&st, None).is_none();
            if sound && locally_safe(&st.world, d) {
                let cut = petgraph::algo::articulation_points::articulation_points(&Grid::new(&st.world));
                prop_assert!(!cut.contains(&d), "locally safe cell {} is a cut vertex", st.world.arena.pos(d));
            }
            st.world.put_block(d);
            let a = fast.after_drop(&st, 0, d);
            let b = full.after_drop(&st, 0, d);
            prop_assert_eq!(&a, &b);
            if a.is_some() {
                break;
            }
        }
        prop_assert_eq!(full.stats.full_checks, full.stats.drops);
    }
}

/// A 4x3 world: factory top-left, target cells in the middle row, two bots.
fn small() -> State<()> {
    // Terrain codes as in `state`: 0 free, 11 target, 19 obstacle.
    let cells = [0, 0, 0, 0, 11, 11, 11, 0, 0, 0, 0, 0];
    state(4, 3, &cells, &[0], &[1, 8])
}

#[test]
fn physics_findings_name_the_invariant_bot_and_cell() {
    let mut o = Oracle::new(CheckMode::Fast);
    let st = small();
    assert_eq!(o.after_action(&st, 0, &EventKind::Finish), None);

    let mut shared = st.clone();
    shared.bots[1].at = shared.bots[0].at;
    let f = o.after_action(&shared, 1, &EventKind::Finish).unwrap();
    assert_eq!(
        (f.invariant, f.bots, f.cells),
        ("no-shared-cells", vec![1, 0], vec![1])
    );

    let mut on_block = st.clone();
    on_block.world.put_block(5);
    on_block.bots[0].at = 5;
    let f = o
        .after_action(&on_block, 0, &EventKind::Move { to: 5 })
        .unwrap();
    assert_eq!((f.invariant, f.cells), ("bots-on-passable", vec![5]));

    let f = o.after_action(&st, 0, &EventKind::Drop { at: 9 }).unwrap();
    assert_eq!((f.invariant, f.cells), ("blocks-on-target", vec![9]));

    let mut leak = st.clone();
    leak.loaded = 1;
    let f = o
        .after_action(&leak, 0, &EventKind::Load { factory: 0 })
        .unwrap();
    assert_eq!(f.invariant, "conservation");
    leak.bots[0].carrying = true;
    assert_eq!(
        o.after_action(&leak, 0, &EventKind::Load { factory: 0 }),
        None
    );
}
