//! The one source of randomness for schedules, faults and controllers.
//!
//! Stream, fixed by this crate and covered by a test that pins its first outputs:
//! - the 64-bit seed is expanded to ChaCha's 32-byte key by four steps of SplitMix64
//!   (Steele, Lea, Flood 2014), each output written little-endian;
//! - words come from `rand_chacha::ChaCha8Rng::next_u64`, whose output rand_chacha
//!   documents as reproducible across versions and platforms;
//! - a number below `n` is drawn with Lemire's multiply-and-reject method on 64-bit words,
//!   so it is unbiased and never depends on `rand`'s distribution code.
//!
//! rand's `StdRng` and `gen_range` are not used: neither promises a stable stream.

use rand_chacha::ChaCha8Rng;
use rand_core::{RngCore, SeedableRng};

#[derive(Clone, Debug)]
/// The project's one random stream: ChaCha8, seeded per use, the same on every machine.
pub struct Rng(ChaCha8Rng);

/// SplitMix64's output function for state `x` (after its increment).
fn splitmix64(state: &mut u64) -> u64 {
    *state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
    let mut z = *state;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Lemire's multiply-and-reject: uniform in `0..n` from uniform 64-bit words, unbiased.
fn below(mut next: impl FnMut() -> u64, n: u64) -> u64 {
    debug_assert!(n > 0);
    let threshold = n.wrapping_neg() % n;
    loop {
        let m = u128::from(next()) * u128::from(n);
        if (m as u64) >= threshold {
            return (m >> 64) as u64;
        }
    }
}

impl Rng {
    /// A stream from a seed.
    pub fn new(seed: u64) -> Self {
        let mut key = [0u8; 32];
        let mut s = seed;
        for chunk in key.chunks_exact_mut(8) {
            chunk.copy_from_slice(&splitmix64(&mut s).to_le_bytes());
        }
        Rng(ChaCha8Rng::from_seed(key))
    }

    /// A seed derived from a parent seed and a stream label, so independent uses of one run
    /// seed (schedule, faults, controller) do not share draws.
    pub fn derive(seed: u64, label: u64) -> u64 {
        let mut s = seed ^ label.wrapping_mul(0xD6E8_FEB8_6659_FD93);
        splitmix64(&mut s)
    }

    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        self.0.next_u64()
    }

    /// Uniform in `0..n`. `n` must be at least 1.
    pub fn below(&mut self, n: u64) -> u64 {
        below(|| self.next_u64(), n)
    }

    /// Fisher–Yates, from the last element down.
    pub fn shuffle<T>(&mut self, v: &mut [T]) {
        for i in (1..v.len()).rev() {
            let j = self.below(i as u64 + 1) as usize;
            v.swap(i, j);
        }
    }
}

/// A tiny generator for state that must live inside the run state (controller memories):
/// one `u64`, so it is `Eq + Hash + serde` and cheap to clone. Its stream is SplitMix64's
/// outputs, reduced to a range with the same multiply-and-reject method as [`Rng::below`].
#[derive(
    Clone, Copy, Debug, Default, PartialEq, Eq, Hash, serde::Serialize, serde::Deserialize,
)]
pub struct SplitMix64(pub u64);

impl SplitMix64 {
    /// The next 64 random bits.
    pub fn next_u64(&mut self) -> u64 {
        splitmix64(&mut self.0)
    }
    /// Uniform in `0..n`. `n` must be at least 1.
    pub fn below(&mut self, n: u64) -> u64 {
        below(|| self.next_u64(), n)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Pins the stream: if this changes, every recorded seed means a different run.
    #[test]
    fn stream_is_pinned() {
        let mut r = Rng::new(42);
        let draws: Vec<u64> = (0..6).map(|_| r.below(1000)).collect();
        assert_eq!(draws, PINNED);
        let mut v: Vec<u32> = (0..8).collect();
        Rng::new(7).shuffle(&mut v);
        assert_eq!(v, PINNED_SHUFFLE);
    }

    const PINNED: [u64; 6] = [191, 91, 968, 723, 28, 251];
    const PINNED_SHUFFLE: [u32; 8] = [6, 1, 4, 2, 0, 7, 5, 3];

    /// SplitMix64 from state 0 must give the reference implementation's first output.
    #[test]
    fn splitmix64_matches_the_reference() {
        assert_eq!(SplitMix64(0).next_u64(), 0xE220_A839_7B1D_CDAF);
    }

    #[test]
    fn below_is_in_range_and_covers_it() {
        let mut r = Rng::new(1);
        let mut seen = [false; 7];
        for _ in 0..1000 {
            seen[r.below(7) as usize] = true;
        }
        assert!(seen.iter().all(|&s| s));
    }
}
