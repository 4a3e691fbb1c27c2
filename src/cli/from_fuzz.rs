//! `swarmcheck from-fuzz`: an input of the `schedule` fuzz target as an ordinary trace. The
//! fuzz target drives the `paper` controller, so this one needs no registry.

use super::{check_corpus, check_output};
use crate::controller::Paper;
use crate::oracle::CheckMode;
use crate::trace::{save_to_corpus, write_atomic};
use clap::Args;
use std::path::PathBuf;

/// `from-fuzz`'s arguments.
#[derive(Args, Debug)]
pub struct FromFuzzArgs {
    /// A crash (or corpus) file of the `schedule` fuzz target.
    pub file: PathBuf,
    /// Where to write the trace (default: into --corpus under its content name).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Where failing runs are saved. Default: ./corpus, unless ./corpus holds files committed
    /// to git (a checkout's corpus, which its tests replay): then target/corpus.
    #[arg(long)]
    pub corpus: Option<PathBuf>,
}

pub(super) fn cmd_from_fuzz(args: &FromFuzzArgs) -> Result<i32, String> {
    let corpus = super::corpus_dir(args.corpus.as_deref());
    use crate::explore::fuzz::{Input, check_case, run_case};
    match &args.output {
        Some(p) => check_output(p, "-o")?,
        None => check_corpus(&corpus)?,
    }
    let name = args.file.display().to_string();
    let bytes = std::fs::read(&args.file).map_err(|e| format!("{name}: cannot read: {e}"))?;
    let case = Input::from_bytes(&bytes)
        .and_then(|i| i.case())
        .ok_or_else(|| {
            format!("{name}: this input makes no valid scenario (the fuzz target skips it)")
        })?;
    let (_, trace) = run_case(&Paper::DEFAULT, &case, CheckMode::Fast);
    let path = match &args.output {
        Some(p) => {
            write_atomic(p, &trace.encode())
                .map_err(|e| format!("{}: cannot write: {e}", p.display()))?;
            p.clone()
        }
        None => save_to_corpus(&trace, &corpus)
            .map_err(|e| format!("{}: cannot save: {e}", corpus.display()))?,
    };
    println!(
        "{}: {} after {} ticks; wrote {}",
        name,
        trace.outcome.name(),
        trace.ticks.len(),
        path.display()
    );
    match check_case(&Paper::DEFAULT, &case) {
        Ok(_) => {
            println!("the fuzz target's checks pass on this input");
            Ok(0)
        }
        Err(e) => {
            println!("the fuzz target's checks fail: {e}");
            Ok(1)
        }
    }
}
