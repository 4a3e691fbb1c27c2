//! A trace that decodes, however inconsistent its recording, must replay and export
//! without a panic: replay either reproduces it or names the first tick that differs, and
//! the JSON Lines export writes a line per event. Inputs are tried the
//! same three ways as in `trace_decode` (as given, resealed, framed), so mutated payloads
//! reach the replayer.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swarmcheck::Paper;
use swarmcheck::trace::{Trace, jsonl, replay};
use swarmcheck_fuzz::variants;

fn exercise(bytes: &[u8]) {
    let Ok((t, _)) = Trace::decode(bytes) else {
        return;
    };
    let _ = jsonl::export(&t);
    if t.controller == "paper" {
        let _ = replay::replay(&Paper::DEFAULT, &t, |_| {});
    }
}

fuzz_target!(|data: &[u8]| variants(data, exercise));
