//! Properties of whole runs on random small worlds: random shapes (holes, several pieces,
//! obstacles), 1–6 bots, random byte-driven schedules and random faults. For every run: the
//! engine does not panic, the physical invariants hold, blocks are conserved, the recording
//! replays identically, and the fast and full oracle checks agree.

use proptest::prelude::*;
use proptest::strategy::ValueTree;
use swarmcheck::Paper;
use swarmcheck::explore::fuzz::{Input, check_case};

fn input() -> impl Strategy<Value = Input> {
    (
        any::<u8>(),
        any::<u8>(),
        proptest::collection::vec(any::<u8>(), 0..40),
        any::<u8>(),
        any::<u8>(),
        proptest::collection::vec(any::<(u16, u8, u8, u8)>(), 0..5),
        proptest::collection::vec(any::<u8>(), 0..600),
    )
        .prop_map(
            |(width, height, cells, bots, radius, faults, schedule)| Input {
                width,
                height,
                cells,
                bots,
                radius,
                faults,
                schedule,
            },
        )
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn every_generated_run_keeps_physics_and_replays(inp in input()) {
        if let Some(case) = inp.case() {
            if let Err(e) = check_case(&Paper::DEFAULT, &case) {
                prop_assert!(false, "{e}");
            }
        }
    }
}

/// Most generated inputs are valid scenarios (so the property is not vacuous).
#[test]
fn generated_inputs_mostly_make_scenarios() {
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let strategy = input();
    let mut valid = 0;
    for _ in 0..200 {
        let inp = strategy.new_tree(&mut runner).unwrap().current();
        valid += usize::from(inp.case().is_some());
    }
    assert!(valid > 100, "only {valid} of 200 inputs made a scenario");
}
