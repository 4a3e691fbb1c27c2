//! What the trace targets share: the three ways each input is tried.

use swarmcheck::trace::{FORMAT_VERSION, MAGIC};
use xxhash_rust::xxh3::xxh3_64;

/// Calls `exercise` on `data` as it is; with its last 8 bytes replaced by the right checksum
/// (a file whose content is inconsistent but sealed); and as a bare payload wrapped in a
/// valid header and checksum, which puts the fuzzer straight past the framing into the
/// payload decoder and validator. A random byte almost never passes the checksum, so without
/// the last two the decoder's own checks would go unexplored.
pub fn variants(data: &[u8], mut exercise: impl FnMut(&[u8])) {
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
}
