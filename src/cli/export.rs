//! `swarmcheck export`: a trace as JSON Lines (docs/MODEL.md, "Traces"; every line kind has
//! a schema in docs/schema/). Needs no controller.

use super::check_output;
use crate::trace::{Trace, jsonl};
use clap::Args;
use std::path::PathBuf;

/// `export`'s arguments.
#[derive(Args, Debug)]
pub struct ExportArgs {
    /// The trace file to export.
    pub trace: PathBuf,
    /// JSON Lines, the one export format and the default; kept so that older command lines
    /// still work.
    #[arg(long)]
    pub jsonl: bool,
    /// Write here (atomically) instead of stdout.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
}

pub(super) fn cmd_export(args: &ExportArgs) -> Result<i32, String> {
    if let Some(p) = &args.output {
        check_output(p, "-o")?;
    }
    let trace = Trace::load(&args.trace).map_err(|e| e.to_string())?;
    super::write_or_print(args.output.as_ref(), &jsonl::export(&trace))?;
    Ok(0)
}
