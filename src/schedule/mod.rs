//! Schedules: who acts in a tick, and in what order (SPEC §3). The order is an explicit
//! input to the engine, never an accident of iteration, so a run can be recorded as the list
//! of these decisions and replayed from it.
//!
//! One file per strategy. Strategies draw randomness only from [`rng::Rng`], whose stream is
//! fixed by this crate (see its docs), so a seed means the same schedule on every machine.

pub mod rng;
pub mod round_robin;
pub mod shuffle;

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

/// The built-in schedules by name, as the command line spells them.
pub fn by_name(name: &str, seed: u64) -> Result<Box<dyn Schedule>, String> {
    match name {
        "round-robin" => Ok(Box::new(RoundRobin)),
        "shuffle" => Ok(Box::new(Shuffle::new(seed))),
        other => Err(format!(
            "unknown schedule {other:?}: expected round-robin or shuffle"
        )),
    }
}
