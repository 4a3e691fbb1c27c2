//! Analysis: how well and how fast swarms build, and what the engine costs.

pub mod fit;
