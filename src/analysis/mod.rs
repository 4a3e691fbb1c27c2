//! Analysis: how well and how fast swarms build, and what the engine costs.

pub mod bench;
pub mod fit;
pub mod svg;
