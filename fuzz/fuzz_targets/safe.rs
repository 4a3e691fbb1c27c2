//! `safe` on generated worlds: the small random worlds of the `schedule` target and the
//! shapes of `scenario::generate` (holes wider than the window, slots, pieces, zigzags,
//! notches), some bots started in their holes, with a byte-driven schedule and faults.
//! Fails on a panic, a broken physical invariant, a replay that differs, fast and full
//! checks disagreeing (small worlds), and —
//! unlike `schedule` — on any violation, deadlock or livelock: `safe` must have none.
#![no_main]

use libfuzzer_sys::arbitrary::{Arbitrary, Unstructured};
use libfuzzer_sys::fuzz_target;
use swarmcheck::controller::Safe;
use swarmcheck::controller::safe::plan::{Plan, Zone};
use swarmcheck::engine::Outcome;
use swarmcheck::explore::fuzz::{Case, Input, check_case, run_case};
use swarmcheck::fault::{FaultEvent, FaultKind, FaultPlan};
use swarmcheck::oracle::CheckMode;
use swarmcheck::scenario::generate;

fn judge(outcome: &Outcome) {
    if outcome.is_failure() {
        panic!("safe failed: {outcome:?}");
    }
}

fuzz_target!(|data: &[u8]| {
    let mut u = Unstructured::new(data);
    let Ok(kind) = u8::arbitrary(&mut u) else {
        return;
    };
    if kind % 4 != 0 {
        // A small world, checked in full.
        let Ok(input) = Input::arbitrary_take_rest(u) else {
            return;
        };
        if let Some(case) = input.case() {
            match check_case(&Safe, &case) {
                Ok(st) => judge(st.outcome.as_ref().expect("a finished run has an outcome")),
                Err(e) => panic!("{e}"),
            }
        }
        return;
    }
    // A generated shape (one run, fast check: these worlds are large).
    let (Ok(seed), Ok(bots), Ok(in_holes)) = (
        u16::arbitrary(&mut u),
        u8::arbitrary(&mut u),
        u16::arbitrary(&mut u),
    ) else {
        return;
    };
    let faults: Vec<(u16, u8, u8, u8)> = Vec::arbitrary(&mut u).unwrap_or_default();
    let schedule: Vec<u8> = u.take_rest().to_vec();
    let bots = 1 + u32::from(bots % 8);
    let Ok(mut scenario) = generate::scenario(u64::from(seed), bots) else {
        panic!("generated shape {seed} is refused");
    };
    // Up to three of the bots start in holes (consecutive hole cells from an offset), for
    // the gates that keep a hole open until its starters are out (docs/SAFE.md).
    let plan = Plan::new(&scenario.arena);
    let holes: Vec<_> = (0..scenario.arena.len())
        .filter(|&c| plan.zone(c) == Zone::Hole)
        .collect();
    let k = usize::from(in_holes % 4).min(bots as usize).min(holes.len());
    let off = usize::from(in_holes / 4);
    for i in 0..k {
        scenario.starts[i] = scenario.arena.pos(holes[(off + i) % holes.len()]);
    }
    let events = faults
        .iter()
        .take(6)
        .map(|&(tick, bot, kind, k)| FaultEvent {
            tick: u64::from(tick % 2000),
            bot: u32::from(bot) % bots,
            kind: match kind % 4 {
                0 => FaultKind::Crash,
                1 => FaultKind::Remove,
                2 => FaultKind::Pause(1 + u32::from(k % 50)),
                _ => FaultKind::Blind(1 + u32::from(k % 50)),
            },
        })
        .collect();
    let case = Case {
        scenario,
        schedule,
        faults: FaultPlan::new(events),
    };
    let (st, t) = run_case(&Safe, &case, CheckMode::Fast);
    if st.loaded != u64::from(st.world.placed()) + st.carried() + st.lost {
        panic!("blocks not conserved");
    }
    judge(&t.outcome);
});
