//! Trace bytes must decode or be refused with an error, never panic; a decoded trace must
//! encode back to bytes that decode to the same trace, and everything that reads a trace
//! (replay, diff, export, the pictures) must take it without panicking.
//!
//! A random byte almost never passes the checksum, so each input is tried three ways: as
//! it is; with its last 8 bytes replaced by the right checksum (a file whose content is
//! inconsistent but sealed); and as a bare payload wrapped in a valid header and checksum,
//! which puts the fuzzer straight past the framing into the payload decoder and validator.
#![no_main]

use libfuzzer_sys::fuzz_target;
use swarmcheck::Paper;
use swarmcheck::trace::{self, FORMAT_VERSION, MAGIC, Trace, jsonl, replay};
use xxhash_rust::xxh3::xxh3_64;

fn exercise(bytes: &[u8]) {
    let Ok((t, _)) = Trace::decode(bytes) else {
        return;
    };
    let again = Trace::decode(&t.encode()).expect("a re-encoded trace decodes");
    assert_eq!(again.0, t);
    if t.controller == "paper" {
        let _ = replay::replay(&Paper::DEFAULT, &t, |_| {});
    }
    let _ = replay::diff(&t, &t);
    let _ = jsonl::export(&t);
    let n = t.ticks.len() as u64;
    let _ = trace::picture_from_events(&t, Some(n / 2));
    let _ = trace::event_lines(&t, 0, n);
}

fuzz_target!(|data: &[u8]| {
    exercise(data);
    if data.len() >= 8 {
        let mut sealed = data.to_vec();
        let n = sealed.len() - 8;
        let sum = xxh3_64(&sealed[..n]);
        sealed[n..].copy_from_slice(&sum.to_le_bytes());
        exercise(&sealed);
    }
    let mut framed = Vec::with_capacity(data.len() + 40);
    framed.extend_from_slice(&MAGIC);
    framed.extend_from_slice(&FORMAT_VERSION.to_le_bytes());
    framed.extend_from_slice(&4u16.to_le_bytes());
    framed.extend_from_slice(b"fuzz");
    framed.extend_from_slice(&(data.len() as u64).to_le_bytes());
    framed.extend_from_slice(data);
    let sum = xxh3_64(&framed);
    framed.extend_from_slice(&sum.to_le_bytes());
    exercise(&framed);
});
