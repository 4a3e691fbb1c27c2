//! `swarmcheck diff`: the first tick where two traces differ. Needs no controller.

use crate::trace::{Trace, replay};
use clap::Args;
use std::path::PathBuf;

/// `diff`'s arguments.
#[derive(Args, Debug)]
pub struct DiffArgs {
    /// The first trace (shown as "expected").
    pub a: PathBuf,
    /// The second trace (shown as "actual").
    pub b: PathBuf,
}

pub(super) fn cmd_diff(args: &DiffArgs) -> Result<i32, String> {
    let a = Trace::load(&args.a).map_err(|e| e.to_string())?;
    let b = Trace::load(&args.b).map_err(|e| e.to_string())?;
    match replay::diff(&a, &b) {
        None => {
            println!(
                "no difference over {} ticks, outcome {}",
                a.ticks.len(),
                a.outcome.name()
            );
            Ok(0)
        }
        Some(d) => {
            println!("first difference at tick {} ({})", d.tick, d.kind);
            if d.grids.is_empty() {
                println!("grids after tick {}: identical", d.tick);
            } else {
                println!("grids after tick {}:", d.tick);
                print!("{}", d.grids);
            }
            println!("events around tick {}:", d.tick);
            print!("{}", d.events);
            Ok(1)
        }
    }
}
