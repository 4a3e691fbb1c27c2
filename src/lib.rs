//! swarmcheck: a deterministic testbed for swarm-construction controllers.
//!
//! See `ARCHITECTURE.md` for how the modules map to the concepts of `SPEC.md`. The short
//! version: [`scenario`] loads a [`world`]; the [`engine`] steps a plain [`engine::State`]
//! value from a [`schedule`]'s decisions and a [`fault`] plan, asking a [`controller`] what
//! each bot does; [`render`] draws it and [`cli`] is a thin layer over all of it.

#[cfg(feature = "analysis")]
pub mod analysis;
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
