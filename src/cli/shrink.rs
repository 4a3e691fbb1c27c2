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
    /// Where failing runs are saved. Default: ./corpus, unless ./corpus holds files committed
    /// to git (a checkout's corpus, which its tests replay): then target/corpus.
    #[arg(long)]
    pub corpus: Option<PathBuf>,
    /// At most this many candidate runs.
    #[arg(long, default_value_t = 2000)]
    pub budget: u64,
}

pub(super) fn cmd_shrink(registry: &Registry, args: &ShrinkArgs) -> Result<i32, String> {
    let corpus = super::corpus_dir(args.corpus.as_deref());
    match &args.output {
        Some(p) => check_output(p, "-o")?,
        None => check_corpus(&corpus)?,
    }
    let trace = Trace::load(&args.trace).map_err(|e| e.to_string())?;
    let shown = args.trace.display();
    let ctrl = registry
        .get(&trace.controller)
        .map_err(|e| format!("{shown}: {e}"))?;
    let bar = super::Progress::new(args.budget, "candidate runs");
    let shrunk = ctrl
        .shrink(&trace, args.budget, &|n| bar.set(n))
        .map_err(|e| format!("{shown}: {e}"));
    bar.finish();
    let shrunk = shrunk?;
    let path = match &args.output {
        Some(p) => {
            write_atomic(p, &shrunk.trace.encode())
                .map_err(|e| format!("{}: cannot write: {e}", p.display()))?;
            p.clone()
        }
        None => save_to_corpus(&shrunk.trace, &corpus)
            .map_err(|e| format!("{}: cannot save: {e}", corpus.display()))?,
    };
    println!("before: {}", shrunk.before);
    println!("after:  {}", shrunk.after);
    println!("{} candidate runs; wrote {}", shrunk.runs, path.display());
    if shrunk.budget_spent {
        println!(
            "stopped by the budget ({} runs), not by minimality: --budget N to go further",
            args.budget
        );
    } else {
        println!("the search ran to its end within the budget");
    }
    Ok(0)
}
