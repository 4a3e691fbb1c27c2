//! Asynchrony: a fresh random permutation each tick, from which each bot is left out with
//! probability `p` — slow bots, bots that miss their turn.

use super::Schedule;
use super::rng::Rng;
use crate::world::BotId;

/// Probabilities are fixed-point integers (parts per million), so no float takes a decision.
pub const PPM: u64 = 1_000_000;

#[derive(Clone, Debug)]
/// Shuffle, with each bot missing a tick with a fixed probability.
pub struct Lag {
    seed: u64,
    ppm: u64,
    rng: Rng,
}

impl Lag {
    /// `ppm`: the chance that a bot lags a tick, in parts per million (below 1,000,000).
    pub fn new(seed: u64, ppm: u64) -> Self {
        Lag {
            seed,
            ppm: ppm.min(PPM - 1),
            rng: Rng::new(Rng::derive(seed, 4)),
        }
    }
}

impl Schedule for Lag {
    fn name(&self) -> String {
        format!("lag(p={},seed={})", ppm_to_string(self.ppm), self.seed)
    }

    fn order(&mut self, _tick: u64, active: &[BotId], out: &mut Vec<BotId>) {
        out.clear();
        out.extend_from_slice(active);
        self.rng.shuffle(out);
        let rng = &mut self.rng;
        let ppm = self.ppm;
        out.retain(|_| rng.below(PPM) >= ppm);
    }
}

/// Parses a probability written as a decimal (`0.1`, `.05`, `0`, up to six decimals) into
/// parts per million, exactly.
pub fn parse_ppm(s: &str) -> Result<u64, String> {
    let bad =
        || format!("bad probability {s:?}: expected a decimal in [0, 1) with at most 6 decimals");
    let (int, frac) = s.split_once('.').unwrap_or((s, ""));
    if frac.len() > 6
        || (int.is_empty() && frac.is_empty())
        || !int.chars().chain(frac.chars()).all(|c| c.is_ascii_digit())
    {
        return Err(bad());
    }
    let int: u64 = if int.is_empty() {
        0
    } else {
        int.parse().map_err(|_| bad())?
    };
    let frac_ppm: u64 = if frac.is_empty() {
        0
    } else {
        format!("{frac:0<6}").parse().map_err(|_| bad())?
    };
    let v = int
        .checked_mul(PPM)
        .and_then(|x| x.checked_add(frac_ppm))
        .ok_or_else(bad)?;
    if v >= PPM { Err(bad()) } else { Ok(v) }
}

/// Parts per million back to the shortest decimal.
pub fn ppm_to_string(ppm: u64) -> String {
    let s = format!("0.{ppm:06}");
    let s = s.trim_end_matches('0');
    if s == "0." { "0".into() } else { s.into() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn probabilities_parse_exactly() {
        assert_eq!(parse_ppm("0.1"), Ok(100_000));
        assert_eq!(parse_ppm(".05"), Ok(50_000));
        assert_eq!(parse_ppm("0"), Ok(0));
        assert_eq!(parse_ppm("0.000001"), Ok(1));
        for bad in ["1", "1.5", "0.0000001", "-0.1", "x", "", "."] {
            assert!(parse_ppm(bad).is_err(), "{bad}");
        }
        assert_eq!(ppm_to_string(100_000), "0.1");
        assert_eq!(ppm_to_string(0), "0");
    }

    #[test]
    fn lag_leaves_bots_out_at_about_the_rate() {
        let mut l = Lag::new(1, 250_000);
        let active: Vec<BotId> = (0..8).collect();
        let mut out = Vec::new();
        let mut acted = 0;
        for t in 0..1000 {
            l.order(t, &active, &mut out);
            acted += out.len();
        }
        // 8000 slots at 3/4: expect 6000; a seeded run, so the figure is exact and stable.
        assert!((5800..6200).contains(&acted), "{acted}");
    }
}
