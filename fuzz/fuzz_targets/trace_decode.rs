//! Trace bytes must decode or be refused with an error, never panic; a decoded trace must
//! encode back to bytes that decode to the same trace, and the light readers of a trace
//! (diff, the pictures, the event log) must take it without panicking. Replaying a trace
//! runs its controller for up to its whole length, and the JSON Lines export builds a JSON
//! object per event (half of this target's time when it was here): both live in
//! `trace_replay`, so this one covers the decoder and validator by the tens of millions.
//!
//! Each input is tried as given, resealed and framed (`swarmcheck_fuzz::variants`).
#![no_main]

use libfuzzer_sys::fuzz_target;
use swarmcheck::trace::{self, Trace, replay};
use swarmcheck_fuzz::variants;

fn exercise(bytes: &[u8]) {
    let Ok((t, _)) = Trace::decode(bytes) else {
        return;
    };
    let again = Trace::decode(&t.encode()).expect("a re-encoded trace decodes");
    assert_eq!(again.0, t);
    let _ = replay::diff(&t, &t);
    let n = t.ticks.len() as u64;
    let _ = trace::picture_from_events(&t, Some(n / 2));
    let _ = trace::event_lines(&t, 0, n);
}

fuzz_target!(|data: &[u8]| variants(data, exercise));
