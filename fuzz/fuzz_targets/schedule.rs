//! Scenario + schedule bytes + faults -> a run of the `paper` controller. Fails on a panic,
//! a broken physical invariant, a re-run that differs, or fast and full checks disagreeing.
//! `swarmcheck from-fuzz CRASH_FILE` turns a crash input into an ordinary trace.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swarmcheck::Paper;
use swarmcheck::explore::fuzz::{Input, check_case};

fuzz_target!(|input: Input| {
    if let Some(case) = input.case() {
        if let Err(e) = check_case(&Paper::DEFAULT, &case) {
            panic!("{e}");
        }
    }
});
