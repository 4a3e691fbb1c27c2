//! Fault plans (SPEC §4): `(tick, bot, kind)` events applied at the start of their tick.
//! A plan is data, sorted once, so the same plan always has the same effect and a trace can
//! carry it whole.

use crate::world::BotId;
use serde::{Deserialize, Serialize};
use std::fmt;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
/// What a fault does to a bot.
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
/// One fault: `kind` strikes `bot` at the start of `tick`.
pub struct FaultEvent {
    /// The tick it strikes at the start of.
    pub tick: u64,
    /// The bot it strikes.
    pub bot: BotId,
    /// What it does.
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
    /// A plan of these events, sorted by (tick, bot, kind).
    pub fn new(mut events: Vec<FaultEvent>) -> Self {
        events.sort();
        events.dedup();
        FaultPlan { events }
    }
    /// The events, sorted.
    pub fn events(&self) -> &[FaultEvent] {
        &self.events
    }
    /// Whether there are none.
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

/// The fault kinds a random plan draws from, in the fixed order of its draw; a set of
/// them is a bit mask in this order ([`ALL_KINDS`]: every one).
pub const RANDOM_KINDS: [&str; 4] = ["crash", "remove", "pause", "blind"];

/// The longest pause or blindness a random plan draws (each lasts 1 to this many ticks,
/// uniformly): part of the fault model, which a controller's waits may be sized by.
pub const LONGEST_RANDOM_FAULT: u32 = 50;

/// Every kind of [`RANDOM_KINDS`].
pub const ALL_KINDS: u8 = (1 << RANDOM_KINDS.len()) - 1;

/// A seeded random fault plan: in each tick `0..horizon`, each bot suffers a fault with
/// probability `rate_ppm` per million, of a kind drawn uniformly from crash, remove,
/// pause and blind (pause and blind last 1–50 ticks). Same inputs, same plan.
pub fn random_plan(seed: u64, rate_ppm: u64, bots: u32, horizon: u64) -> FaultPlan {
    random_plan_of(seed, rate_ppm, ALL_KINDS, bots, horizon)
}

/// [`random_plan`] with the kind drawn uniformly from the set `kinds` only (a mask over
/// [`RANDOM_KINDS`]), at the same rate: `random:0.001:pause,blind` is a fault per bot per
/// thousand ticks, each a pause or a blindness. With every kind it is [`random_plan`],
/// draw for draw, so the plans of campaigns run before kinds could be named stay the same.
pub fn random_plan_of(seed: u64, rate_ppm: u64, kinds: u8, bots: u32, horizon: u64) -> FaultPlan {
    use crate::schedule::rng::Rng;
    let mut rng = Rng::new(Rng::derive(seed, 5));
    let mut events = Vec::new();
    let named: Vec<usize> = named_kinds(kinds).collect();
    if rate_ppm == 0 || named.is_empty() {
        return FaultPlan::new(events);
    }
    for tick in 0..horizon {
        for bot in 0..bots {
            if rng.below(1_000_000) < rate_ppm {
                let k = rng.below(u64::from(LONGEST_RANDOM_FAULT)) as u32 + 1;
                let kind = match named[rng.below(named.len() as u64) as usize] {
                    0 => FaultKind::Crash,
                    1 => FaultKind::Remove,
                    2 => FaultKind::Pause(k),
                    _ => FaultKind::Blind(k),
                };
                events.push(FaultEvent { tick, bot, kind });
            }
        }
    }
    FaultPlan::new(events)
}

/// The indices into [`RANDOM_KINDS`] of the kinds in the set `kinds`, in order.
fn named_kinds(kinds: u8) -> impl Iterator<Item = usize> {
    (0..RANDOM_KINDS.len()).filter(move |&i| kinds & (1 << i) != 0)
}

/// `random:RATE` or `random:RATE:KIND,KIND...` (RATE a probability per bot per tick, e.g.
/// `random:0.001`; KINDs among [`RANDOM_KINDS`], each once; none named: all of them). The
/// rate in parts per million and the set of kinds.
pub fn parse_random(spec: &str) -> Result<(u64, u8), String> {
    let bad = |why: &str| format!("bad --faults {spec:?}: {why}");
    let Some(rest) = spec.strip_prefix("random:") else {
        return Err(bad("expected random:RATE or random:RATE:KINDS"));
    };
    let (rate, kinds) = match rest.split_once(':') {
        Some((r, k)) => (r, Some(k)),
        None => (rest, None),
    };
    let ppm = crate::schedule::lag::parse_ppm(rate).map_err(|e| bad(&e))?;
    let Some(kinds) = kinds else {
        return Ok((ppm, ALL_KINDS));
    };
    let mut mask = 0u8;
    for k in kinds.split(',') {
        let Some(i) = RANDOM_KINDS.iter().position(|&n| n == k) else {
            return Err(bad(&format!(
                "unknown fault kind {k:?} (kinds: {})",
                RANDOM_KINDS.join(", ")
            )));
        };
        if mask & (1 << i) != 0 {
            return Err(bad(&format!("fault kind {k:?} named twice")));
        }
        mask |= 1 << i;
    }
    Ok((ppm, mask))
}

/// The `:KIND,...` suffix of a random fault spec: empty for every kind.
pub fn kinds_label(kinds: u8) -> String {
    if kinds & ALL_KINDS == ALL_KINDS {
        return String::new();
    }
    let named: Vec<&str> = named_kinds(kinds).map(|i| RANDOM_KINDS[i]).collect();
    format!(":{}", named.join(","))
}

#[cfg(test)]
mod random_tests {
    use super::*;

    #[test]
    fn a_plan_of_some_kinds_holds_only_those() {
        // Every kind is the plan of before kinds could be named, draw for draw: these are
        // the events the old loop (6b830d8) drew for seed 3, so campaigns re-run with the
        // same seeds meet the same faults.
        let e = |tick, bot, kind| FaultEvent { tick, bot, kind };
        let pinned = [
            e(9, 1, FaultKind::Pause(20)),
            e(9, 3, FaultKind::Crash),
            e(31, 1, FaultKind::Pause(41)),
            e(39, 2, FaultKind::Pause(36)),
            e(42, 3, FaultKind::Pause(15)),
            e(48, 3, FaultKind::Crash),
            e(66, 2, FaultKind::Pause(25)),
            e(77, 1, FaultKind::Remove),
            e(92, 2, FaultKind::Blind(2)),
        ];
        assert_eq!(random_plan(3, 20_000, 4, 100).events(), &pinned[..]);
        assert_eq!(
            random_plan_of(3, 20_000, ALL_KINDS, 4, 100).events(),
            &pinned[..]
        );
        let (ppm, kinds) = parse_random("random:0.02:pause,blind").unwrap();
        assert_eq!((ppm, kinds), (20_000, 0b1100));
        let p = random_plan_of(3, ppm, kinds, 4, 1000);
        assert!(p.events().len() > 40, "{}", p.events().len());
        assert!(
            p.events()
                .iter()
                .all(|e| matches!(e.kind, FaultKind::Pause(_) | FaultKind::Blind(_)))
        );
        // The same rate: about as many events as with every kind.
        let all = random_plan(3, ppm, 4, 1000).events().len();
        assert!(p.events().len() * 2 > all && all * 2 > p.events().len());
        assert_eq!(kinds_label(kinds), ":pause,blind");
        assert_eq!(kinds_label(ALL_KINDS), "");
        assert_eq!(parse_random("random:0.001").unwrap(), (1000, ALL_KINDS));
        assert_eq!(parse_random("random:0.001:crash").unwrap(), (1000, 1));
        for bad in [
            "random:0.001:",
            "random:0.001:fire",
            "random:0.001:pause,pause",
            "random:x:pause",
            "rand:0.1",
        ] {
            let e = parse_random(bad).unwrap_err();
            assert!(e.contains(bad), "{e}");
        }
    }

    #[test]
    fn random_plans_are_seeded() {
        let a = random_plan(3, 2_000, 4, 1000);
        assert_eq!(a, random_plan(3, 2_000, 4, 1000));
        assert_ne!(a, random_plan(4, 2_000, 4, 1000));
        // 4000 bot-ticks at 0.2 %: about 8 events.
        assert!((2..20).contains(&a.events().len()), "{}", a.events().len());
        assert!(random_plan(3, 0, 4, 1000).is_empty());
    }
}
