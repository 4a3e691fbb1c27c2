//! `swarmcheck render` (one frame as SVG) and `swarmcheck view` (the HTML replay viewer):
//! both read a trace's recorded events only, so no controller is needed.

use crate::trace::{Trace, write_atomic};
use clap::Args;
use std::path::{Path, PathBuf};

#[derive(Args, Debug)]
/// `render`'s arguments.
pub struct RenderArgs {
    /// The trace to draw (any controller's: no re-run).
    pub trace: PathBuf,
    /// Write the frame as SVG to this file.
    #[arg(long, required = true)]
    pub svg: PathBuf,
    /// The frame: the state after this many ticks (0 = the start; default: the end).
    #[arg(long)]
    pub at: Option<u64>,
}

#[derive(Args, Debug)]
/// `view`'s arguments.
pub struct ViewArgs {
    /// The trace to view (any controller's: no re-run).
    pub trace: PathBuf,
    /// Where to write the page (default: the trace's file name with `.html`, in the
    /// current folder).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
}

/// The default page name for a trace: its file stem plus `.html`, in the current folder.
pub fn default_page(trace: &Path) -> PathBuf {
    let stem = trace
        .file_stem()
        .map_or_else(|| "run".into(), |s| s.to_string_lossy().into_owned());
    PathBuf::from(format!("{stem}.html"))
}

/// The one line `check` prints for a failing run: the command that opens its viewer.
pub fn view_command(trace: &Path) -> String {
    format!(
        "  view: swarmcheck view {} -o {}",
        trace.display(),
        default_page(trace).display()
    )
}

pub fn cmd_render(args: &RenderArgs) -> Result<i32, String> {
    let trace = Trace::load(&args.trace).map_err(|e| e.to_string())?;
    let n = trace.ticks.len() as u64;
    let k = args.at.unwrap_or(n);
    if k > n {
        return Err(format!(
            "{}: --at {k} is past the end: the trace has {n} ticks (frames 0..={n})",
            args.trace.display()
        ));
    }
    let svg = crate::render::svg::frame_svg(&trace, k);
    write_atomic(&args.svg, svg.as_bytes())
        .map_err(|e| format!("{}: cannot write: {e}", args.svg.display()))?;
    eprintln!(
        "wrote {} (frame {k} of {n}, {} bytes)",
        args.svg.display(),
        svg.len()
    );
    Ok(0)
}

pub fn cmd_view(args: &ViewArgs) -> Result<i32, String> {
    let trace = Trace::load(&args.trace).map_err(|e| e.to_string())?;
    let out = args
        .output
        .clone()
        .unwrap_or_else(|| default_page(&args.trace));
    let name = args
        .trace
        .file_name()
        .map_or_else(String::new, |s| s.to_string_lossy().into_owned());
    let page = crate::view::html(&trace, &name);
    write_atomic(&out, page.as_bytes())
        .map_err(|e| format!("{}: cannot write: {e}", out.display()))?;
    let abs = std::fs::canonicalize(&out).unwrap_or(out.clone());
    println!(
        "wrote {} ({} bytes, {} ticks); open file://{}",
        out.display(),
        page.len(),
        trace.ticks.len(),
        abs.display()
    );
    Ok(0)
}
