//! `swarmcheck shrink`: a failing trace cut down by delta debugging.

use super::{check_corpus, check_output};
use crate::registry::Registry;
use crate::trace::{Trace, save_to_corpus, write_atomic};
use clap::Args;
use std::path::PathBuf;

/// `shrink`'s arguments.
#[derive(Args, Debug)]
pub struct ShrinkArgs {
    /// The failing trace to shrink (its controller must be registered).
    pub trace: PathBuf,
    /// Where to write the shrunk trace (default: into --corpus under its content name).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Where the shrunk trace is saved without -o.
    #[arg(long, default_value = "corpus")]
    pub corpus: PathBuf,
    /// At most this many candidate runs.
    #[arg(long, default_value_t = 2000)]
    pub budget: u64,
}

pub(super) fn cmd_shrink(registry: &Registry, args: &ShrinkArgs) -> Result<i32, String> {
    match &args.output {
        Some(p) => check_output(p, "-o")?,
        None => check_corpus(&args.corpus)?,
    }
    let trace = Trace::load(&args.trace).map_err(|e| e.to_string())?;
    let shown = args.trace.display();
    let ctrl = registry
        .get(&trace.controller)
        .map_err(|e| format!("{shown}: {e}"))?;
    let shrunk = ctrl
        .shrink(&trace, args.budget)
        .map_err(|e| format!("{shown}: {e}"))?;
    let path = match &args.output {
        Some(p) => {
            write_atomic(p, &shrunk.trace.encode())
                .map_err(|e| format!("{}: cannot write: {e}", p.display()))?;
            p.clone()
        }
        None => save_to_corpus(&shrunk.trace, &args.corpus)
            .map_err(|e| format!("{}: cannot save: {e}", args.corpus.display()))?,
    };
    println!("before: {}", shrunk.before);
    println!("after:  {}", shrunk.after);
    println!("{} candidate runs; wrote {}", shrunk.runs, path.display());
    Ok(0)
}
