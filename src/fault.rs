//! Fault plans (SPEC §4): `(tick, bot, kind)` events applied at the start of their tick.
//! A plan is data, sorted once, so the same plan always has the same effect and a trace can
//! carry it whole.

use crate::world::BotId;
use serde::{Deserialize, Serialize};
use std::fmt;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub enum FaultKind {
    /// Stops for good where it is, keeping its block and its cell.
    Crash,
    /// Taken out of the arena; its block is lost.
    Remove,
    /// Does nothing for this many ticks, keeping its cell.
    Pause(u32),
    /// For this many ticks its sensing returns nothing new.
    Blind(u32),
}

impl FaultKind {
    /// The SPEC §8 name.
    pub fn name(&self) -> &'static str {
        match self {
            FaultKind::Crash => "crash",
            FaultKind::Remove => "remove",
            FaultKind::Pause(_) => "pause",
            FaultKind::Blind(_) => "blind",
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
pub struct FaultEvent {
    pub tick: u64,
    pub bot: BotId,
    pub kind: FaultKind,
}

impl fmt::Display for FaultEvent {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self.kind {
            FaultKind::Pause(k) | FaultKind::Blind(k) => {
                write!(f, "{}={}@{}:{}", self.kind.name(), k, self.tick, self.bot)
            }
            _ => write!(f, "{}@{}:{}", self.kind.name(), self.tick, self.bot),
        }
    }
}

impl std::str::FromStr for FaultEvent {
    type Err = String;

    /// `KIND@TICK:BOT`, with `KIND` one of `crash`, `remove`, `pause=K`, `blind=K`.
    fn from_str(s: &str) -> Result<Self, String> {
        let bad = || {
            format!(
                "bad fault {s:?}: expected KIND@TICK:BOT, KIND one of crash, remove, pause=K, blind=K"
            )
        };
        let (kind, rest) = s.split_once('@').ok_or_else(bad)?;
        let (tick, bot) = rest.split_once(':').ok_or_else(bad)?;
        let tick: u64 = tick.parse().map_err(|_| bad())?;
        let bot: BotId = bot.parse().map_err(|_| bad())?;
        let (name, k) = match kind.split_once('=') {
            Some((n, k)) => (n, Some(k.parse::<u32>().map_err(|_| bad())?)),
            None => (kind, None),
        };
        let kind = match (name, k) {
            ("crash", None) => FaultKind::Crash,
            ("remove", None) => FaultKind::Remove,
            ("pause", Some(k)) if k > 0 => FaultKind::Pause(k),
            ("blind", Some(k)) if k > 0 => FaultKind::Blind(k),
            _ => return Err(bad()),
        };
        Ok(FaultEvent { tick, bot, kind })
    }
}

/// A sorted list of fault events.
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct FaultPlan {
    events: Vec<FaultEvent>,
}

impl FaultPlan {
    pub fn new(mut events: Vec<FaultEvent>) -> Self {
        events.sort();
        events.dedup();
        FaultPlan { events }
    }
    pub fn events(&self) -> &[FaultEvent] {
        &self.events
    }
    pub fn is_empty(&self) -> bool {
        self.events.is_empty()
    }
    /// The events of one tick.
    pub fn at(&self, tick: u64) -> &[FaultEvent] {
        let lo = self.events.partition_point(|e| e.tick < tick);
        let hi = self.events.partition_point(|e| e.tick <= tick);
        &self.events[lo..hi]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn parse_and_display_round_trip() {
        for s in ["crash@120:3", "remove@0:0", "pause=5@7:1", "blind=2@9:4"] {
            let e: FaultEvent = s.parse().unwrap();
            assert_eq!(e.to_string(), s);
        }
        for bad in ["crash", "crash@x:1", "pause@1:1", "melt@1:1", "pause=0@1:1"] {
            assert!(bad.parse::<FaultEvent>().is_err(), "{bad}");
        }
    }

    #[test]
    fn plan_is_sorted_and_sliced_by_tick() {
        let p = FaultPlan::new(vec![
            "crash@5:1".parse().unwrap(),
            "remove@2:0".parse().unwrap(),
            "blind=1@5:0".parse().unwrap(),
        ]);
        assert_eq!(p.at(5).len(), 2);
        assert_eq!(p.at(5)[0].bot, 0);
        assert_eq!(p.at(3).len(), 0);
    }
}
