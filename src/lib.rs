//! swarmcheck: a deterministic testbed for swarm-construction controllers.
//!
//! See `ARCHITECTURE.md` for how the modules map to the concepts of `docs/MODEL.md`. The short
//! version: [`scenario`] loads a [`world`]; the [`engine`] steps a plain [`engine::State`]
//! value from a [`schedule`]'s decisions and a [`fault`] plan, asking a [`controller`] what
//! each bot does; the [`oracle`] judges every action; [`trace`] records a run so that it
//! replays bit for bit; [`report`] explains how it ended; [`registry`] names controllers
//! for the command line, and `cli` (feature `cli`, the default) is a thin layer over all of
//! it. With `default-features = false` the library builds without clap, indicatif and faer.
//!
//! Load a scenario, run it, and read the oracle's verdict:
//!
//! ```
//! use swarmcheck::fault::FaultPlan;
//! use swarmcheck::schedule::Shuffle;
//! use swarmcheck::{Outcome, Paper, Scenario, Sim};
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/ring.toml");
//! let scenario = Scenario::load(std::path::Path::new(path)).unwrap();
//! let seed = 88;
//! let mut sim = Sim::new(&Paper::DEFAULT, &scenario, Box::new(Shuffle::new(seed)), FaultPlan::default(), seed);
//! let outcome = sim.run(|_state, _events| {}).clone();
//! // Closing the ring cuts off empty target cells (corpus/README.md): the oracle says which.
//! let Outcome::Violation { invariant, tick, .. } = &outcome else { panic!("{outcome:?}") };
//! assert_eq!(invariant, "no-unreachable-hole");
//! assert_eq!(sim.state.tick, tick + 1, "the run stops in the tick of the violation");
//! let failure = swarmcheck::report::Failure::of_state(&sim.state).unwrap();
//! assert!(failure.line().starts_with("no-unreachable-hole at tick 710:"));
//! ```
//!
//! Record a run, write it, read it back and replay it tick by tick:
//!
//! ```
//! use swarmcheck::fault::FaultPlan;
//! use swarmcheck::oracle::CheckMode;
//! use swarmcheck::schedule::Shuffle;
//! use swarmcheck::trace::{self, Trace, replay};
//! use swarmcheck::{Paper, Scenario};
//!
//! let path = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/square.toml");
//! let scenario = Scenario::load(std::path::Path::new(path)).unwrap();
//! let (_end, recorded) = trace::record(
//!     &Paper::DEFAULT, &scenario, Box::new(Shuffle::new(7)), FaultPlan::default(), 7, CheckMode::Fast,
//! );
//! let bytes = recorded.encode();
//! let (back, _engine_version) = Trace::decode(&bytes).unwrap();
//! let report = replay::replay(&Paper::DEFAULT, &back, |_state| {});
//! assert!(report.divergence.is_none());
//! assert_eq!(report.ticks, back.ticks.len() as u64);
//! ```

#![warn(missing_docs)]
// The library is safe Rust throughout: the fuzz targets that run it are built without
// AddressSanitizer (fuzz/README.md, "Two builds"), which this keeps true.
#![forbid(unsafe_code)]

/// Makes `$t` no part of any state it sits in: a clone starts from `Default`, any two are
/// equal, hashing skips it, and it debugs as its name. For the scratch and caches that
/// states carry only to save work (the engine's tick buffers, a bot's sensing mark, a
/// controller's search buffers), which never decide anything; the field itself also wants
/// `#[serde(skip)]`.
macro_rules! not_state {
    ($t:ty) => {
        impl Clone for $t {
            fn clone(&self) -> Self {
                <$t>::default()
            }
        }
        outside_equality!($t);
        impl std::fmt::Debug for $t {
            fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str(stringify!($t))
            }
        }
    };
}

/// Keeps `$t` out of the equality and hashing of what holds it: any two are equal and
/// hashing skips it. For what a state carries that a clone must keep but no decision
/// reads (a shared plan, a run's history for its report); the field also wants
/// `#[serde(skip)]`.
macro_rules! outside_equality {
    ($t:ty) => {
        impl PartialEq for $t {
            fn eq(&self, _: &Self) -> bool {
                true
            }
        }
        impl Eq for $t {}
        impl std::hash::Hash for $t {
            fn hash<H: std::hash::Hasher>(&self, _: &mut H) {}
        }
    };
}

#[cfg(feature = "analysis")]
pub mod analysis;
pub mod body;
#[cfg(feature = "cli")]
pub mod cli;
pub mod controller;
pub mod engine;
pub mod error;
pub mod explore;
pub mod fault;
pub mod limits;
pub mod oracle;
pub mod registry;
pub mod render;
pub mod report;
pub mod scenario;
pub mod schedule;
pub mod trace;
pub mod verify;
pub mod view;
pub mod world;

pub use controller::{Controller, Paper};
pub use engine::{Outcome, Sim, State};
pub use scenario::Scenario;
