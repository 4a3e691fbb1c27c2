//! `swarmcheck replay`: re-run a trace and check every tick reproduces; explain its failure
//! the way `run` does.

use super::RenderMode;
use crate::registry::Registry;
use crate::report::{Failure, replay_json, trace_picture};
use crate::trace::Trace;
use clap::Args;
use std::path::PathBuf;

/// `replay`'s arguments.
#[derive(Args, Debug)]
pub struct ReplayArgs {
    /// The trace file to re-run (as written by run --trace, check or shrink).
    pub trace: PathBuf,
    /// Draw the re-run grid (at the end, or with --at / --every).
    #[arg(long, value_enum)]
    pub render: Option<RenderMode>,
    /// With --render, draw the grid after this tick only (ticks count from 0).
    #[arg(long, requires = "render", conflicts_with = "every")]
    pub at: Option<u64>,
    /// With --render, draw every K ticks.
    #[arg(long, requires = "render")]
    pub every: Option<u64>,
    /// Print the verdict as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

pub(super) fn cmd_replay(registry: &Registry, args: &ReplayArgs) -> Result<i32, String> {
    if args.every == Some(0) {
        return Err("--every 0: draw every K ticks needs K of at least 1".into());
    }
    let trace = Trace::load(&args.trace).map_err(|e| e.to_string())?;
    let n = trace.ticks.len() as u64;
    if let Some(at) = args.at {
        if at >= n {
            return Err(format!(
                "{}: --at {at}: the trace has {n} ticks (0 to {})",
                args.trace.display(),
                n.saturating_sub(1)
            ));
        }
    }
    // Pictures go to stdout, unless stdout carries the JSON.
    let show = |s: &str| {
        if args.json {
            eprintln!("{s}")
        } else {
            println!("{s}")
        }
    };
    let end_picture = args.render.is_some() && args.at.is_none() && args.every.is_none();
    let ctrl = match registry.get(&trace.controller) {
        Ok(c) => c,
        // Drawing needs no controller: the recording is enough.
        Err(e) if args.render.is_some() => {
            return Ok(recorded_only(&trace, args, &e, &show));
        }
        Err(e) => return Err(format!("{}: {e}", args.trace.display())),
    };
    let every = args.every;
    let draw = |t: u64| {
        args.render.is_some() && (args.at == Some(t) || every.is_some_and(|k| (t + 1) % k == 0))
    };
    let report = ctrl.replay(&trace, &draw, &mut |p| show(&p));
    if end_picture {
        show(&format!(
            "{}{}",
            trace_picture(&trace, n),
            crate::render::LEGEND
        ));
    }
    let outcome = report.outcome.as_ref().map_or("none", |o| o.name());
    if args.json {
        println!("{}", replay_json(&trace, &report));
        return Ok(if report.divergence.is_none() { 0 } else { 1 });
    }
    match &report.divergence {
        None => {
            println!("identical over {} ticks, outcome {}", report.ticks, outcome);
            if let Some(f) = Failure::of_trace(&trace) {
                println!("  {}", f.line());
            }
            Ok(0)
        }
        Some(d) => {
            let at = d
                .tick
                .map_or("the start".to_string(), |t| format!("tick {t}"));
            println!("diverges at {at}: {}", d.what);
            let grid = d.grid_diff();
            if grid.is_empty() {
                println!("grids agree after {at}");
            } else {
                print!("{grid}");
            }
            print!("{}", d.event_diff());
            Ok(1)
        }
    }
}

/// `replay --render` of a trace whose controller this binary does not offer: the pictures
/// come from the recording, and the verdict says it was not re-run.
fn recorded_only(trace: &Trace, args: &ReplayArgs, why: &str, show: &dyn Fn(&str)) -> i32 {
    let n = trace.ticks.len() as u64;
    match (args.at, args.every) {
        (Some(t), _) => show(&trace_picture(trace, t + 1)),
        (None, Some(k)) => {
            for t in (k..=n).step_by(k as usize) {
                show(&trace_picture(trace, t));
            }
        }
        (None, None) => show(&format!(
            "{}{}",
            trace_picture(trace, n),
            crate::render::LEGEND
        )),
    }
    eprintln!("note: not re-run ({why}); the pictures are the recording's");
    let failure = Failure::of_trace(trace);
    if args.json {
        let mut v = serde_json::json!({
            "identical": null,
            "rerun": false,
            "ticks": n,
            "outcome": trace.outcome.name(),
        });
        if let Some(f) = &failure {
            f.add_to(&mut v);
        }
        println!("{v}");
    } else {
        println!(
            "recorded (not re-run) over {n} ticks, outcome {}",
            trace.outcome.name()
        );
        if let Some(f) = &failure {
            println!("  {}", f.line());
        }
    }
    0
}
