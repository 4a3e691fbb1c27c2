//! Trace bytes must decode or be refused with an error, never panic; a decoded trace must
//! encode back to bytes that decode to the same trace.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swarmcheck::trace::Trace;

fuzz_target!(|data: &[u8]| {
    if let Ok((t, _)) = Trace::decode(data) {
        let again = Trace::decode(&t.encode()).expect("a re-encoded trace decodes");
        assert_eq!(again.0, t);
    }
});
