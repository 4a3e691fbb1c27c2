//! The command line: a thin layer over the library. Parses flags, loads inputs, calls the
//! library, prints. Exit status per docs/MODEL.md: 0 as expected, 1 a check found a
//! failure, 2 bad input, 4 (5) an output could not be written after the work.
//!
//! The binary's `main` is [`main_with`] over the built-in [`Registry`]; a crate with its
//! own controller calls it with that controller registered and gets every subcommand for
//! it (`examples/greedy.rs`). One file per subcommand; what a report says is decided in the
//! library (`report`, `explore`, `analysis`), so a subcommand only gathers its inputs and
//! prints.

use crate::error::InputError;
use crate::registry::Registry;
use crate::scenario::Scenario;
use clap::builder::{PossibleValue, TypedValueParser};
use clap::{Args, CommandFactory, FromArgMatches, Parser, Subcommand, ValueEnum};
use std::path::{Path, PathBuf};

mod bench;
mod check;
mod diff;
mod export;
mod from_fuzz;
mod merge;
mod replay;
mod run;
mod shrink;
pub mod verify;
pub(crate) mod view;

pub use bench::BenchArgs;
pub use check::CheckArgs;
pub use diff::DiffArgs;
pub use export::ExportArgs;
pub use from_fuzz::FromFuzzArgs;
pub use merge::MergeArgs;
pub use replay::ReplayArgs;
pub use run::RunArgs;
pub use shrink::ShrinkArgs;
pub use verify::VerifyArgs;
pub use view::{RenderArgs, ViewArgs};

/// The parsed command line.
#[derive(Parser, Debug)]
#[command(
    name = "swarmcheck",
    version,
    about = "A deterministic testbed for swarm-construction controllers",
    after_help = "The model, outcomes and exit codes: docs/MODEL.md."
)]
pub struct Cli {
    /// The subcommand.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Run one scenario (a .toml scenario or a bare .pbm shape) and report its outcome.
    Run(Box<RunArgs>),
    /// Re-run a trace from its embedded inputs and check that every tick reproduces.
    Replay(ReplayArgs),
    /// The first tick at which two traces differ, with diffs of grids and events.
    Diff(DiffArgs),
    /// Write a trace in the JSON Lines form (docs/MODEL.md, "Traces").
    Export(ExportArgs),
    /// Run every (scenario, seed) of a campaign in parallel; save the failing runs.
    Check(Box<CheckArgs>),
    /// Merge the --json-report files of a campaign's shards.
    Merge(MergeArgs),
    /// Cut a failing trace down to a smaller run that fails the same way.
    Shrink(ShrinkArgs),
    /// Turn an input of the `schedule` fuzz target into an ordinary trace.
    FromFuzz(FromFuzzArgs),
    /// Makespan, lower bound, speedup and serial fraction per controller and bot count, and
    /// the engine's cost.
    Bench(BenchArgs),
    /// Draw one frame of a trace as SVG, from its recorded events.
    Render(RenderArgs),
    /// Write a self-contained HTML replay viewer of a trace.
    View(ViewArgs),
    /// Explore every schedule (and fault placement) of a small world: prove the invariants
    /// up to a tick bound, or give the shortest counterexample as a trace.
    Verify(Box<VerifyArgs>),
    /// Print a shell completion script on stdout (e.g. `swarmcheck completions bash >
    /// ~/.local/share/bash-completion/completions/swarmcheck`).
    Completions(CompletionsArgs),
    /// Print the man page (roff) on stdout (e.g. `swarmcheck man > swarmcheck.1`).
    Man,
}

/// `completions`' arguments.
#[derive(Args, Debug)]
pub struct CompletionsArgs {
    /// The shell to complete for.
    #[arg(value_enum)]
    pub shell: clap_complete::Shell,
}

/// How pictures are drawn.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RenderMode {
    /// Characters on stdout (the legend follows the picture).
    Ascii,
}

/// A value parser that takes any string but lists the values it knows, for help and
/// completions. Checking is left to the library, whose one-line errors name the flag;
/// clap's own errors would take three lines.
#[derive(Clone)]
struct Listed(Vec<PossibleValue>);

impl TypedValueParser for Listed {
    type Value = String;
    fn parse_ref(
        &self,
        cmd: &clap::Command,
        arg: Option<&clap::Arg>,
        value: &std::ffi::OsStr,
    ) -> Result<String, clap::Error> {
        clap::builder::StringValueParser::new().parse_ref(cmd, arg, value)
    }
    fn possible_values(&self) -> Option<Box<dyn Iterator<Item = PossibleValue> + '_>> {
        Some(Box::new(self.0.iter().cloned()))
    }
}

/// The schedules `--schedule` takes (run, check).
fn schedules() -> Listed {
    Listed(vec![
        PossibleValue::new("shuffle").help("a fresh permutation every tick, from the seed"),
        PossibleValue::new("round-robin").help("everyone in id order, the first bot rotating"),
        PossibleValue::new("pct:D").help("PCT with D priority-change points"),
        PossibleValue::new("lag:P").help("shuffle; each bot misses a tick with probability P"),
    ])
}

/// The controllers `--controller` takes: the registry's families.
fn controllers(registry: &Registry) -> Listed {
    Listed(
        registry
            .families()
            .into_iter()
            .map(|f| PossibleValue::new(f.to_string()))
            .collect(),
    )
}

/// The clap command for a registry: the derived one, with `--controller` listing the
/// registered controllers.
pub fn command(registry: &Registry) -> clap::Command {
    let listed = controllers(registry);
    let mut cmd = Cli::command();
    for sub in ["run", "check", "bench", "verify"] {
        let l = listed.clone();
        cmd = cmd.mut_subcommand(sub, |c| c.mut_arg("controller", |a| a.value_parser(l)));
    }
    for sub in ["run", "check"] {
        cmd = cmd.mut_subcommand(sub, |c| {
            c.mut_arg("schedule", |a| a.value_parser(schedules()))
        });
    }
    cmd
}

/// Parses `std::env::args` and runs with the built-in controllers; returns the exit status.
pub fn main() -> i32 {
    main_with(&Registry::builtin())
}

/// Parses `std::env::args` and runs with the controllers of `registry`; returns the exit
/// status. This is the whole `swarmcheck` binary: a crate with its own controller calls it
/// from its `main` with the controller registered.
pub fn main_with(registry: &Registry) -> i32 {
    run_args(registry, std::env::args_os())
}

/// Like [`main_with`], on the given arguments (the first is the program's name).
pub fn run_args<I, T>(registry: &Registry, args: I) -> i32
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let parsed = command(registry)
        .try_get_matches_from(args)
        .and_then(|m| Cli::from_arg_matches(&m));
    let cli = match parsed {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let result = match cli.command {
        Command::Run(args) => run::cmd_run(registry, &args),
        Command::Replay(args) => replay::cmd_replay(registry, &args),
        Command::Diff(args) => diff::cmd_diff(&args),
        Command::Export(args) => export::cmd_export(&args),
        Command::Check(args) => check::cmd_check(registry, &args),
        Command::Merge(args) => merge::cmd_merge(&args),
        Command::Shrink(args) => shrink::cmd_shrink(registry, &args),
        Command::FromFuzz(args) => from_fuzz::cmd_from_fuzz(&args),
        Command::Bench(args) => bench::cmd_bench(registry, &args),
        Command::Render(args) => view::cmd_render(&args),
        Command::View(args) => view::cmd_view(&args),
        Command::Verify(args) => verify::cmd_verify(registry, &args),
        Command::Completions(args) => {
            let mut cmd = command(registry);
            let name = cmd.get_name().to_string();
            clap_complete::generate(args.shell, &mut cmd, name, &mut std::io::stdout());
            Ok(0)
        }
        Command::Man => clap_mangen::Man::new(command(registry))
            .render(&mut std::io::stdout())
            .map(|()| 0)
            .map_err(|e| format!("cannot write the man page: {e}")),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}

/// Overrides that apply to any command that runs a scenario.
#[derive(Args, Debug, Clone, Default)]
pub struct WorldArgs {
    /// Number of bots (keeps the scenario's first starts, places the rest next to factories).
    #[arg(long)]
    pub bots: Option<u32>,
    /// Sensing radius (Chebyshev), at least 1.
    #[arg(long)]
    pub radius: Option<u32>,
    /// Tick limit.
    #[arg(long)]
    pub max_ticks: Option<u64>,
    /// Ticks without any move, load or drop before a run is called deadlocked.
    #[arg(long)]
    pub deadlock_ticks: Option<u64>,
    /// Ticks without a drop before a run is called livelocked.
    #[arg(long)]
    pub livelock_ticks: Option<u64>,
    /// Ticks a wait-for cycle must last before it is a deadlock (1: at once).
    #[arg(long)]
    pub cycle_ticks: Option<u64>,
    /// How the oracle judges drops: fast (O(1) local proof, else a full search) or full.
    #[arg(long, default_value = "fast", value_parser = check_modes())]
    pub check: crate::oracle::CheckMode,
    /// Refuse work expected to need more memory than this (bytes, or with K, M, G, T;
    /// default 4G).
    #[arg(long)]
    pub memory_limit: Option<String>,
}

/// `--check`'s values, listed.
fn check_modes() -> impl TypedValueParser<Value = crate::oracle::CheckMode> {
    clap::builder::PossibleValuesParser::new([
        PossibleValue::new("fast").help("the O(1) local proof where it applies, else a search"),
        PossibleValue::new("full").help("a full search after every drop (same verdicts)"),
    ])
    .map(|s| s.parse().expect("a listed check mode"))
}

impl WorldArgs {
    fn memory_limit(&self) -> Result<u64, String> {
        match &self.memory_limit {
            None => Ok(crate::limits::DEFAULT_MEMORY_LIMIT),
            Some(s) => crate::limits::parse_size(s).map_err(|e| format!("--memory-limit: {e}")),
        }
    }
}

/// Refuses an output file before any work starts: its folder must exist and be writable,
/// and it must not be a folder itself. Nothing is created.
pub fn check_output(p: &Path, flag: &str) -> Result<(), String> {
    let shown = p.display();
    if p.is_dir() {
        return Err(format!("{shown}: {flag}: is a folder, not a file"));
    }
    let dir = p
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    if !dir.is_dir() {
        return Err(format!(
            "{shown}: {flag}: the folder {} does not exist",
            dir.display()
        ));
    }
    tempfile::Builder::new()
        .prefix(".tmp-")
        .tempfile_in(dir)
        .map(drop)
        .map_err(|e| format!("{shown}: {flag}: cannot write in {}: {e}", dir.display()))
}

/// Checks a corpus folder before any work starts: it is created if missing, but only
/// inside an existing folder, and must be writable.
pub fn check_corpus(dir: &Path) -> Result<(), String> {
    check_dir(dir, "--corpus")
}

/// A folder for outputs: created if missing, but only inside an existing folder; writable.
pub fn check_dir(dir: &Path, flag: &str) -> Result<(), String> {
    let shown = dir.display();
    if !dir.exists() {
        let parent = dir
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        if !parent.is_dir() {
            return Err(format!(
                "{shown}: {flag}: the folder {} does not exist",
                parent.display()
            ));
        }
        std::fs::create_dir(dir).map_err(|e| format!("{shown}: {flag}: cannot create: {e}"))?;
    }
    if !dir.is_dir() {
        return Err(format!("{shown}: {flag}: not a folder"));
    }
    tempfile::Builder::new()
        .prefix(".tmp-")
        .tempfile_in(dir)
        .map(drop)
        .map_err(|e| format!("{shown}: {flag}: cannot write: {e}"))
}

/// Exit status when an output could not be written after the work was done: 4, or 5 when
/// a check also found a failure (1 + 4).
pub const EXIT_WRITE_FAILED: i32 = 4;

/// The controller a run uses: the command line's, else the scenario's, else `paper`;
/// checked against the registry, so a misspelt spec is refused before any work starts.
pub(crate) fn controller_spec(
    registry: &Registry,
    flag: Option<&str>,
    scenarios: &[(String, &Scenario)],
) -> Result<String, String> {
    if let Some(f) = flag {
        registry.get(f).map_err(|e| format!("--controller: {e}"))?;
        return Ok(f.to_string());
    }
    let mut chosen: Option<(&str, &str)> = None;
    for (file, s) in scenarios {
        let spec = s.controller.as_deref().unwrap_or("paper");
        registry.get(spec).map_err(|e| format!("{file}: {e}"))?;
        match chosen {
            Some((f0, c0)) if c0 != spec => {
                return Err(format!(
                    "{file}: asks for controller {spec:?} but {f0} asks for {c0:?}; name one with --controller"
                ));
            }
            None => chosen = Some((file, spec)),
            _ => {}
        }
    }
    Ok(chosen.map_or("paper", |(_, c)| c).to_string())
}

/// Loads a scenario and applies the command-line overrides, with errors naming the file.
pub fn load_scenario(file: &Path, w: &WorldArgs) -> Result<Scenario, InputError> {
    let mut s = Scenario::load(file)?;
    let name = file.display().to_string();
    if let Some(n) = w.bots {
        s.set_bots(n)
            .map_err(|m| InputError::new(&name, format!("--bots {n}: {m}")))?;
    }
    if let Some(r) = w.radius {
        if !(1..=crate::scenario::MAX_RADIUS).contains(&r) {
            return Err(InputError::new(
                &name,
                format!(
                    "--radius {r}: radius must be at least 1 and at most {}",
                    crate::scenario::MAX_RADIUS
                ),
            ));
        }
        s.radius = r;
    }
    if let Some(t) = w.max_ticks {
        if t == 0 {
            return Err(InputError::new(
                &name,
                "--max-ticks 0: the tick limit must be at least 1",
            ));
        }
        s.max_ticks = t;
    }
    if let Some(d) = w.deadlock_ticks {
        s.bounds.deadlock_ticks = d.max(1);
    }
    if let Some(l) = w.livelock_ticks {
        s.bounds.livelock_ticks = l.max(1);
    }
    if let Some(c) = w.cycle_ticks {
        s.bounds.cycle_ticks = c.max(1);
    }
    Ok(s)
}

/// Writes the text to `path` atomically, or prints it on stdout without a path.
pub(crate) fn write_or_print(path: Option<&PathBuf>, text: &str) -> Result<(), String> {
    match path {
        Some(p) => crate::trace::write_atomic(p, text.as_bytes())
            .map_err(|e| format!("{}: cannot write: {e}", p.display())),
        None => {
            print!("{text}");
            Ok(())
        }
    }
}

/// A progress bar on stderr for work that may take a while: drawn only on a terminal, and
/// only once the work has run for a second, so quick commands and logs stay clean.
pub(crate) struct Progress {
    bar: indicatif::ProgressBar,
    started: std::time::Instant,
    shown: std::sync::atomic::AtomicBool,
    terminal: bool,
}

impl Progress {
    /// A bar over `len` units named `unit` (`runs`, `candidate runs`).
    pub(crate) fn new(len: u64, unit: &str) -> Self {
        use std::io::IsTerminal;
        let bar = indicatif::ProgressBar::with_draw_target(
            Some(len),
            indicatif::ProgressDrawTarget::hidden(),
        );
        bar.set_style(
            indicatif::ProgressStyle::with_template(&format!(
                "{{elapsed_precise}} [{{bar:40}}] {{pos}}/{{len}} {unit} ({{per_sec}}, eta {{eta}})"
            ))
            .expect("a valid template")
            .progress_chars("=> "),
        );
        Progress {
            bar,
            started: std::time::Instant::now(),
            shown: std::sync::atomic::AtomicBool::new(false),
            terminal: std::io::stderr().is_terminal(),
        }
    }
    /// Starts the bar at `pos` (work resumed from a journal).
    pub(crate) fn set_position(&self, pos: u64) {
        self.bar.set_position(pos);
    }
    /// Sets the bar to `pos`.
    pub(crate) fn set(&self, pos: u64) {
        self.bar.set_position(pos);
        self.reveal();
    }
    /// One more unit done.
    pub(crate) fn inc(&self) {
        self.bar.inc(1);
        self.reveal();
    }
    fn reveal(&self) {
        use std::sync::atomic::Ordering;
        if self.terminal
            && !self.shown.load(Ordering::Relaxed)
            && self.started.elapsed() >= std::time::Duration::from_secs(1)
            && !self.shown.swap(true, Ordering::Relaxed)
        {
            self.bar
                .set_draw_target(indicatif::ProgressDrawTarget::stderr());
        }
    }
    /// Clears the bar.
    pub(crate) fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// The files with repeats dropped (the same file named twice, by any path), keeping the
/// first; says on stderr which it dropped, so a count of runs is never silently doubled.
pub(crate) fn distinct_files(files: &[PathBuf]) -> Vec<PathBuf> {
    let mut seen: Vec<PathBuf> = Vec::new();
    let mut out = Vec::new();
    for f in files {
        let key = std::fs::canonicalize(f).unwrap_or_else(|_| f.clone());
        if seen.contains(&key) {
            eprintln!(
                "note: {} is given more than once; it is run once",
                f.display()
            );
            continue;
        }
        seen.push(key);
        out.push(f.clone());
    }
    out
}

/// Where failing runs are saved: `--corpus DIR` when given, else `./corpus` — unless
/// `./corpus` holds files committed to git. That is a checkout's own corpus, which its tests
/// replay and whose files are reviewed one by one (corpus/README.md), so a casual run there
/// must not add to it: failing runs then go to `target/corpus` (created if missing), and
/// `--corpus corpus` adds to the committed one deliberately.
pub(crate) fn corpus_dir(flag: Option<&Path>) -> PathBuf {
    if let Some(dir) = flag {
        return dir.to_path_buf();
    }
    let default = PathBuf::from("corpus");
    let committed = default.is_dir()
        && std::process::Command::new("git")
            .args(["ls-files", "--", "corpus"])
            .stderr(std::process::Stdio::null())
            .output()
            .is_ok_and(|o| o.status.success() && !o.stdout.is_empty());
    if !committed {
        return default;
    }
    let fallback = PathBuf::from("target").join("corpus");
    let _ = std::fs::create_dir_all(&fallback);
    fallback
}
