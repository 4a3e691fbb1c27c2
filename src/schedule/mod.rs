//! Schedules: who acts in a tick, and in what order (SPEC §3). The order is an explicit
//! input to the engine, never an accident of iteration, so a run can be recorded as the list
//! of these decisions and replayed from it.
//!
//! One file per strategy. Strategies draw randomness only from [`rng::Rng`], whose stream is
//! fixed by this crate (see its docs), so a seed means the same schedule on every machine.

pub mod bytes;
pub mod lag;
pub mod pct;
pub mod recorded;
pub mod rng;
pub mod round_robin;
pub mod shuffle;

pub use bytes::Bytes;
pub use lag::Lag;
pub use pct::Pct;
pub use recorded::Recorded;
pub use round_robin::RoundRobin;
pub use shuffle::Shuffle;

use crate::world::BotId;

/// Chooses each tick's activation order.
pub trait Schedule {
    /// A stable description (recorded in reports), e.g. `shuffle`.
    fn name(&self) -> String;

    /// Writes into `out` (cleared first) the bots that act in `tick`, in order: a permutation
    /// of a subset of `active` (ascending ids). A bot left out lags this tick.
    fn order(&mut self, tick: u64, active: &[BotId], out: &mut Vec<BotId>);
}

/// The built-in schedules by name, as the command line spells them: `round-robin`,
/// `shuffle`, `pct:D`, `lag:P`. `horizon` is PCT's spread of change points (the expected
/// run length in ticks).
pub fn by_name(name: &str, seed: u64, horizon: u64) -> Result<Box<dyn Schedule>, String> {
    let (kind, arg) = name
        .split_once(':')
        .map_or((name, None), |(k, a)| (k, Some(a)));
    match (kind, arg) {
        ("round-robin", None) => Ok(Box::new(RoundRobin)),
        ("shuffle", None) => Ok(Box::new(Shuffle::new(seed))),
        ("pct", Some(d)) => match d.parse::<u32>() {
            Ok(d) if (1..=64).contains(&d) => Ok(Box::new(Pct::new(seed, d, horizon))),
            _ => Err(format!(
                "bad schedule {name:?}: pct:D needs a depth D from 1 to 64"
            )),
        },
        ("lag", Some(p)) => Ok(Box::new(Lag::new(seed, lag::parse_ppm(p)?))),
        _ => Err(format!(
            "unknown schedule {name:?}: expected round-robin, shuffle, pct:D or lag:P"
        )),
    }
}
