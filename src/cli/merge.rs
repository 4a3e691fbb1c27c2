//! `swarmcheck merge`: the reports of a campaign's shards joined into the whole campaign's.

use super::check_output;
use crate::explore::Report;
use clap::Args;
use std::path::PathBuf;

/// `merge`'s arguments.
#[derive(Args, Debug)]
pub struct MergeArgs {
    /// The shards' --json-report files, in any order; together they must cover every shard
    /// of one campaign exactly once.
    #[arg(required = true)]
    pub reports: Vec<PathBuf>,
    /// Write the merged report here instead of stdout.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Also write the merged runs as JUnit XML.
    #[arg(long)]
    pub junit: Option<PathBuf>,
}

pub(super) fn cmd_merge(args: &MergeArgs) -> Result<i32, String> {
    if let Some(p) = &args.output {
        check_output(p, "-o")?;
    }
    if let Some(p) = &args.junit {
        check_output(p, "--junit")?;
    }
    let mut reports = Vec::new();
    for p in &args.reports {
        let text =
            std::fs::read_to_string(p).map_err(|e| format!("{}: cannot read: {e}", p.display()))?;
        reports.push(Report::from_json(&text).map_err(|e| format!("{}: {e}", p.display()))?);
    }
    let merged = crate::explore::merge(&reports)?;
    super::write_or_print(args.output.as_ref(), &merged.to_json())?;
    if let Some(p) = &args.junit {
        super::write_or_print(Some(p), &merged.to_junit())?;
    }
    eprint!("{}", merged.summary_table());
    eprint!("{}", merged.left_over_line());
    Ok(if merged.failures() > 0 { 1 } else { 0 })
}
