//! The command line: a thin layer over the library. Parses flags, loads the scenario, runs,
//! prints. Exit status per docs/MODEL.md: 0 as expected, 1 a check found a failure, 2 bad input.

use crate::controller::{Controller, Paper};
use crate::engine::{Outcome, Sim, State};
use crate::error::InputError;
use crate::fault::{FaultEvent, FaultPlan};
use crate::oracle::{CheckMode, Oracle};
use crate::render;
use crate::scenario::Scenario;
use crate::schedule;
use crate::trace::{Recorder, Trace, jsonl, replay, save_to_corpus, write_atomic};
use clap::{Args, Parser, Subcommand, ValueEnum};
use serde_json::json;
use std::io::Write;
use std::path::PathBuf;

pub(crate) mod view;

#[derive(Parser, Debug)]
#[command(
    name = "swarmcheck",
    version,
    about = "A deterministic testbed for swarm-construction controllers"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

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
    Render(view::RenderArgs),
    /// Write a self-contained HTML replay viewer of a trace.
    View(view::ViewArgs),
    /// Explore every schedule (and fault placement) of a small world: prove the invariants
    /// up to a tick bound, or give the shortest counterexample as a trace.
    Verify(Box<crate::verify::cli::VerifyArgs>),
}

#[derive(Args, Debug)]
pub struct BenchArgs {
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Bot counts, comma-separated.
    #[arg(long, default_value = "1,2,4,8,16,32", value_delimiter = ',')]
    pub bots: Vec<u32>,
    /// Seeds per (controller, bot count): 0..N.
    #[arg(long, default_value_t = 10)]
    pub seeds: u64,
    /// Controllers, comma-separated.
    #[arg(
        long,
        default_value = "paper,raster,random-order",
        value_delimiter = ','
    )]
    pub controller: Vec<String>,
    /// Grid sides for the per-drop check cost.
    #[arg(long, default_value = "32,64,128,256,512,1024", value_delimiter = ',')]
    pub sides: Vec<u32>,
    /// Print everything as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Write SVG charts into this folder.
    #[arg(long)]
    pub svg: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct FromFuzzArgs {
    /// A crash (or corpus) file of the `schedule` fuzz target.
    pub file: PathBuf,
    /// Where to write the trace (default: into --corpus under its content name).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    #[arg(long, default_value = "corpus")]
    pub corpus: PathBuf,
}

#[derive(Args, Debug)]
pub struct CheckArgs {
    /// Scenario files (.toml or .pbm).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    #[command(flatten)]
    pub world: WorldArgs,
    /// Seeds, half-open: A..B runs A, A+1, ..., B-1.
    #[arg(long, default_value = "0..100")]
    pub seeds: String,
    /// round-robin, shuffle, pct:D or lag:P.
    #[arg(long, default_value = "shuffle")]
    pub schedule: String,
    /// Random faults: random:RATE (per bot per tick), drawn from each run's seed.
    #[arg(long)]
    pub faults: Option<String>,
    /// A fault event for every run, KIND@TICK:BOT; repeatable.
    #[arg(long = "fault")]
    pub fault: Vec<String>,
    /// Controller: paper, paper-literal (either with options, e.g.
    /// paper:give-way=off,step-aside=off; options: patience, give-way, step-aside, cautious),
    /// raster, random-order or safe (docs/SAFE.md). Default: the scenario's `controller`, else paper.
    #[arg(long)]
    pub controller: Option<String>,
    /// Worker threads (default, and 0: one per core). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run only shard I of N (seeds whose offset from A is I-1 modulo N).
    #[arg(long, default_value = "1/1")]
    pub shard: String,
    /// Where failing runs are saved.
    #[arg(long, default_value = "corpus")]
    pub corpus: PathBuf,
    /// Write the report (settings, every run, summary) as JSON.
    #[arg(long)]
    pub json_report: Option<PathBuf>,
    /// Write the runs as JUnit XML (one test case per run).
    #[arg(long)]
    pub junit: Option<PathBuf>,
    /// Journal finished runs here (default: campaign-<hash of the settings>.journal in
    /// --corpus). A journal left by a killed campaign is resumed.
    #[arg(long, conflicts_with = "resume")]
    pub journal: Option<PathBuf>,
    /// Resume the campaign of this journal (which must exist and match the settings).
    #[arg(long)]
    pub resume: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct MergeArgs {
    #[arg(required = true)]
    pub reports: Vec<PathBuf>,
    /// Write the merged report here instead of stdout.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    /// Also write the merged runs as JUnit XML.
    #[arg(long)]
    pub junit: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct ShrinkArgs {
    pub trace: PathBuf,
    /// Where to write the shrunk trace (default: into --corpus under its content name).
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
    #[arg(long, default_value = "corpus")]
    pub corpus: PathBuf,
    /// At most this many candidate runs.
    #[arg(long, default_value_t = 2000)]
    pub budget: u64,
}

#[derive(Args, Debug)]
pub struct ReplayArgs {
    pub trace: PathBuf,
    /// Draw the re-run grid (at the end, or with --at / --every).
    #[arg(long, value_enum)]
    pub render: Option<RenderMode>,
    /// With --render, draw the grid after this tick only.
    #[arg(long, requires = "render", conflicts_with = "every")]
    pub at: Option<u64>,
    /// With --render, draw every K ticks.
    #[arg(long, requires = "render")]
    pub every: Option<u64>,
    /// Print the verdict as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

#[derive(Args, Debug)]
pub struct DiffArgs {
    pub a: PathBuf,
    pub b: PathBuf,
}

#[derive(Args, Debug)]
pub struct ExportArgs {
    pub trace: PathBuf,
    /// JSON Lines (docs/MODEL.md, "Traces"), the one export format.
    #[arg(long, required = true)]
    pub jsonl: bool,
    /// Write here (atomically) instead of stdout.
    #[arg(short = 'o', long = "output")]
    pub output: Option<PathBuf>,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum RenderMode {
    Ascii,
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
    #[arg(long, default_value = "fast")]
    pub check: CheckMode,
    /// Refuse work expected to need more memory than this (bytes, or with K, M, G, T;
    /// default 4G).
    #[arg(long)]
    pub memory_limit: Option<String>,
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
pub fn check_output(p: &std::path::Path, flag: &str) -> Result<(), String> {
    let shown = p.display();
    if p.is_dir() {
        return Err(format!("{shown}: {flag}: is a folder, not a file"));
    }
    let dir = p
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(std::path::Path::new("."));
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
pub fn check_corpus(dir: &std::path::Path) -> Result<(), String> {
    check_dir(dir, "--corpus")
}

/// A folder for outputs: created if missing, but only inside an existing folder; writable.
pub fn check_dir(dir: &std::path::Path, flag: &str) -> Result<(), String> {
    let shown = dir.display();
    if !dir.exists() {
        let parent = dir
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(std::path::Path::new("."));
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

#[derive(Args, Debug)]
pub struct RunArgs {
    /// Scenario file: .toml, or a .pbm shape that gets the default world.
    pub file: PathBuf,
    #[command(flatten)]
    pub world: WorldArgs,
    /// Seed of the schedule (and of any random choice a controller makes).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Activation order: round-robin (rotating), shuffle (a fresh permutation each tick),
    /// pct:D (PCT with depth D), lag:P (shuffle, each bot lagging with probability P).
    #[arg(long, default_value = "shuffle")]
    pub schedule: String,
    /// Controller.
    /// Controller: paper, paper-literal (either with options, e.g.
    /// paper:give-way=off,step-aside=off; options: patience, give-way, step-aside, cautious),
    /// raster, random-order or safe (docs/SAFE.md). Default: the scenario's `controller`, else paper.
    #[arg(long)]
    pub controller: Option<String>,
    /// Fault event KIND@TICK:BOT (crash, remove, pause=K, blind=K); repeatable.
    #[arg(long = "fault")]
    pub faults: Vec<String>,
    /// Random faults: random:RATE (per bot per tick), drawn from --seed.
    #[arg(long = "faults")]
    pub random_faults: Option<String>,
    /// Draw the grid: at the end, or every K ticks with --every.
    #[arg(long, value_enum)]
    pub render: Option<RenderMode>,
    /// With --render, draw every K ticks as well as at the end.
    #[arg(long, requires = "render")]
    pub every: Option<u64>,
    /// Print the outcome and metrics as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Record the run into this binary trace file.
    #[arg(long)]
    pub trace: Option<PathBuf>,
    /// Write the run in the JSON Lines form (docs/MODEL.md) to this file.
    #[arg(long)]
    pub jsonl: Option<PathBuf>,
    /// Where failing runs are saved.
    #[arg(long, default_value = "corpus")]
    pub corpus: PathBuf,
}

/// Runs `$body` with `$c` bound to the controller that the spec `$name` names.
macro_rules! with_controller {
    ($name:expr, |$c:ident| $body:expr) => {
        match crate::controller::builtin($name) {
            Ok(crate::controller::Builtin::Paper(p)) => {
                let $c = &p;
                $body
            }
            Ok(crate::controller::Builtin::Baseline(b)) => {
                let $c = &b;
                $body
            }
            Ok(crate::controller::Builtin::Safe(s)) => {
                let $c = &s;
                $body
            }
            Err(e) => Err(e),
        }
    };
}

/// The controller a run uses: the command line's, else the scenario's, else `paper`;
/// checked, so a misspelt spec is refused before any work starts.
pub(crate) fn controller_spec(
    flag: Option<&str>,
    scenarios: &[(String, &Scenario)],
) -> Result<String, String> {
    if let Some(f) = flag {
        crate::controller::builtin(f).map_err(|e| format!("--controller: {e}"))?;
        return Ok(f.to_string());
    }
    let mut chosen: Option<(&str, &str)> = None;
    for (file, s) in scenarios {
        let spec = s.controller.as_deref().unwrap_or("paper");
        crate::controller::builtin(spec).map_err(|e| format!("{file}: {e}"))?;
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

/// Parses `std::env::args` and runs; returns the exit status.
pub fn main() -> i32 {
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => {
            let code = if e.use_stderr() { 2 } else { 0 };
            let _ = e.print();
            return code;
        }
    };
    let result = match cli.command {
        Command::Run(args) => cmd_run(&args),
        Command::Replay(args) => cmd_replay(&args),
        Command::Diff(args) => cmd_diff(&args),
        Command::Export(args) => cmd_export(&args),
        Command::Check(args) => cmd_check(&args),
        Command::Merge(args) => cmd_merge(&args),
        Command::Shrink(args) => cmd_shrink(&args),
        Command::FromFuzz(args) => cmd_from_fuzz(&args),
        Command::Bench(args) => cmd_bench(&args),
        Command::Render(args) => view::cmd_render(&args),
        Command::View(args) => view::cmd_view(&args),
        Command::Verify(args) => crate::verify::cli::cmd_verify(&args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            eprintln!("error: {e}");
            2
        }
    }
}

/// Loads a scenario and applies the command-line overrides, with errors naming the file.
pub fn load_scenario(file: &std::path::Path, w: &WorldArgs) -> Result<Scenario, InputError> {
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

fn cmd_run(args: &RunArgs) -> Result<i32, String> {
    if args.every == Some(0) {
        return Err("--every 0: draw every K ticks needs K of at least 1".into());
    }
    let scenario = load_scenario(&args.file, &args.world).map_err(|e| e.to_string())?;
    crate::limits::check(
        &format!("{}: this run", args.file.display()),
        crate::limits::run_bytes(&scenario),
        args.world.memory_limit()?,
    )?;
    if let Some(p) = &args.trace {
        check_output(p, "--trace")?;
    }
    if let Some(p) = &args.jsonl {
        check_output(p, "--jsonl")?;
    }
    check_corpus(&args.corpus)?;
    let mut events = Vec::new();
    for f in &args.faults {
        let e = f
            .parse::<FaultEvent>()
            .map_err(|e| format!("--fault: {e}"))?;
        if e.bot >= scenario.bot_count() {
            return Err(format!(
                "--fault {f}: there is no bot {} (the run has {} bots)",
                e.bot,
                scenario.bot_count()
            ));
        }
        events.push(e);
    }
    if let Some(spec) = &args.random_faults {
        let ppm = crate::fault::parse_random(spec)?;
        let horizon = scenario.bounds.livelock_ticks.min(scenario.max_ticks);
        crate::limits::random_faults(
            horizon,
            scenario.bot_count(),
            ppm,
            args.world.memory_limit()?,
        )?;
        events.extend(
            crate::fault::random_plan(args.seed, ppm, scenario.bot_count(), horizon).events(),
        );
    }
    let faults = FaultPlan::new(events);
    let file = args.file.display().to_string();
    let spec = controller_spec(args.controller.as_deref(), &[(file, &scenario)])?;
    with_controller!(spec.as_str(), |c| run_with(c, &scenario, faults, args))
}

fn run_with<C: Controller>(
    ctrl: &C,
    scenario: &Scenario,
    faults: FaultPlan,
    args: &RunArgs,
) -> Result<i32, String> {
    let sched = schedule::by_name(&args.schedule, args.seed, scenario.bounds.livelock_ticks)
        .map_err(|e| format!("--schedule: {e}"))?;
    let sched_name = sched.name();
    let mut sim = Sim::new(ctrl, scenario, sched, faults, args.seed);
    sim.oracle = Oracle::new(args.world.check);
    let mut rec = Recorder::new(ctrl, &sim.state);
    // Pictures go to stdout, unless stdout carries the JSON.
    let mut pictures: Box<dyn Write> = if args.json {
        Box::new(std::io::stderr())
    } else {
        Box::new(std::io::stdout())
    };
    let every = args.every;
    let mut events = Vec::new();
    while sim.state.outcome.is_none() {
        events.clear();
        let order = sim.tick(&mut events).to_vec();
        rec.tick(ctrl, &order, &events, &sim.state);
        let st = &sim.state;
        if let (Some(_), Some(k)) = (args.render, every) {
            if st.tick % k == 0 && st.outcome.is_none() {
                let _ = writeln!(pictures, "tick {}\n{}", st.tick, render::ascii(st, &[]));
            }
        }
    }
    let outcome = sim
        .state
        .outcome
        .clone()
        .expect("the loop ends with an outcome");
    let trace = rec.finish(&sim, scenario, args.seed, sched_name.clone());
    // The outputs were checked before the run; should a write still fail, the outcome is
    // reported all the same, a failing run is still saved where it can be, and the exit
    // status says both.
    let mut write_errors = Vec::new();
    if let Some(p) = &args.trace {
        if let Err(e) = write_atomic(p, &trace.encode()) {
            write_errors.push(format!("{}: cannot write: {e}", p.display()));
        }
    }
    if let Some(p) = &args.jsonl {
        if let Err(e) = write_atomic(p, jsonl::export(&trace).as_bytes()) {
            write_errors.push(format!("{}: cannot write: {e}", p.display()));
        }
    }
    let saved = if outcome.is_failure() {
        match save_to_corpus(&trace, &args.corpus) {
            Ok(p) => Some(p),
            Err(e) => {
                write_errors.push(format!(
                    "{}: cannot save the failing run: {e}",
                    args.corpus.display()
                ));
                None
            }
        }
    } else {
        None
    };
    let st = &sim.state;
    if args.render.is_some() {
        let _ = writeln!(
            pictures,
            "tick {} ({})\n{}{}",
            st.tick,
            outcome.name(),
            render::ascii(st, &marks(&outcome, st)),
            render::LEGEND
        );
    }
    let summary = summary_json(
        &ctrl.spec(),
        ctrl.tally_names(),
        &sched_name,
        args.seed,
        scenario,
        st,
        &outcome,
    );
    if args.json {
        println!("{summary}");
    }
    let t = st.totals();
    eprintln!(
        "{}: {} after {} ticks; placed {}/{}, moves {}, bumps {}, loads {}, replans {}",
        scenario.name,
        outcome.name(),
        st.tick,
        st.world.placed(),
        scenario.arena.targets().len(),
        t.moves,
        t.bumps,
        t.loads,
        t.replans
    );
    if let Some(d) = outcome_detail(&outcome) {
        eprintln!("  {d}");
    }
    if let Some(p) = saved {
        eprintln!("  saved {}", p.display());
    }
    let code = if outcome.is_failure() { 1 } else { 0 };
    if write_errors.is_empty() {
        Ok(code)
    } else {
        for e in &write_errors {
            eprintln!("error: {e}");
        }
        Ok(code + EXIT_WRITE_FAILED)
    }
}

fn cmd_replay(args: &ReplayArgs) -> Result<i32, String> {
    if args.every == Some(0) {
        return Err("--every 0: draw every K ticks needs K of at least 1".into());
    }
    let trace = Trace::load(&args.trace).map_err(|e| e.to_string())?;
    if let Some(at) = args.at {
        if at >= trace.ticks.len() as u64 {
            return Err(format!(
                "{}: --at {at}: the trace has {} ticks (0 to {})",
                args.trace.display(),
                trace.ticks.len(),
                trace.ticks.len().saturating_sub(1)
            ));
        }
    }
    let every = args.every;
    let report = with_controller!(trace.controller.as_str(), |c| Ok(replay::replay(
        c,
        &trace,
        |st| {
            let t = st.tick - 1;
            let draw = args.render.is_some()
                && (args.at == Some(t) || every.is_some_and(|k| st.tick % k == 0));
            if draw {
                let out = format!("tick {t}\n{}", render::ascii(st, &[]));
                if args.json {
                    eprintln!("{out}")
                } else {
                    println!("{out}")
                }
            }
        }
    )))
    .map_err(|e| format!("{}: {e}", args.trace.display()))?;
    if args.render.is_some() && args.at.is_none() && every.is_none() {
        let out = format!("{}{}", trace_picture_end(&trace), render::LEGEND);
        if args.json {
            eprintln!("{out}")
        } else {
            println!("{out}")
        }
    }
    let outcome = report.outcome.as_ref().map_or("none", |o| o.name());
    match &report.divergence {
        None => {
            if args.json {
                println!(
                    "{}",
                    json!({"identical": true, "ticks": report.ticks, "outcome": outcome})
                );
            } else {
                println!("identical over {} ticks, outcome {}", report.ticks, outcome);
            }
            Ok(0)
        }
        Some(d) => {
            let at = d
                .tick
                .map_or("the start".to_string(), |t| format!("tick {t}"));
            if args.json {
                println!(
                    "{}",
                    json!({"identical": false, "ticks": report.ticks, "diverged_at": d.tick, "what": d.what, "grid_diff": d.grid_diff(), "event_diff": d.event_diff()})
                );
            } else {
                println!("diverges at {at}: {}", d.what);
                let grid = d.grid_diff();
                if grid.is_empty() {
                    println!("grids agree after {at}");
                } else {
                    print!("{grid}");
                }
                print!("{}", d.event_diff());
            }
            Ok(1)
        }
    }
}

/// The recorded final grid, rebuilt from the trace's events.
fn trace_picture_end(trace: &Trace) -> String {
    let last = trace.ticks.len().checked_sub(1).map(|t| t as u64);
    format!(
        "tick {} ({})\n{}",
        last.map_or(0, |t| t + 1),
        trace.outcome.name(),
        crate::trace::picture_from_events(trace, last)
    )
}

fn cmd_diff(args: &DiffArgs) -> Result<i32, String> {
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

fn cmd_export(args: &ExportArgs) -> Result<i32, String> {
    if let Some(p) = &args.output {
        check_output(p, "-o")?;
    }
    let trace = Trace::load(&args.trace).map_err(|e| e.to_string())?;
    let text = jsonl::export(&trace);
    match &args.output {
        Some(p) => write_atomic(p, text.as_bytes())
            .map_err(|e| format!("{}: cannot write: {e}", p.display()))?,
        None => print!("{text}"),
    }
    Ok(0)
}

/// The cells a picture marks: a violation's cells, or where the deadlocked bots stand.
fn marks<M>(o: &Outcome, st: &State<M>) -> Vec<crate::world::Pos> {
    match o {
        Outcome::Violation { cells, .. } => cells.clone(),
        Outcome::Deadlock { bots, .. } => bots
            .iter()
            .map(|&b| st.world.arena.pos(st.bots[b as usize].at))
            .collect(),
        _ => Vec::new(),
    }
}

fn outcome_detail(o: &Outcome) -> Option<String> {
    match o {
        Outcome::Violation {
            invariant,
            tick,
            bots,
            cells,
            detail,
        } => Some(format!(
            "{invariant} at tick {tick}: {detail} (bots {bots:?}, cells {})",
            cells
                .iter()
                .map(|c| c.to_string())
                .collect::<Vec<_>>()
                .join(" ")
        )),
        Outcome::Deadlock { tick, bots, detail } => {
            Some(format!("deadlock at tick {tick}: {detail} (bots {bots:?})"))
        }
        _ => None,
    }
}

/// The `--json` object: outcome and metrics, no wall-clock figures.
/// The controller's named counters as a JSON object, in the controller's order.
fn rule_counts(names: &[&str], tally: &[u64]) -> serde_json::Value {
    let m: serde_json::Map<String, serde_json::Value> = names
        .iter()
        .zip(tally)
        .map(|(n, &v)| (n.to_string(), json!(v)))
        .collect();
    serde_json::Value::Object(m)
}

pub fn summary_json<M>(
    controller: &str,
    tally_names: &[&str],
    schedule: &str,
    seed: u64,
    scenario: &Scenario,
    st: &State<M>,
    outcome: &Outcome,
) -> serde_json::Value {
    let t = st.totals();
    let bots: Vec<_> = st
        .bots
        .iter()
        .enumerate()
        .map(|(i, b)| {
            let p = st.world.arena.pos(b.at);
            json!({
                "id": i,
                "status": b.status.name(),
                "at": [p.x, p.y],
                "carrying": b.carrying,
                "activations": b.stats.activations,
                "moves": b.stats.moves,
                "bumps": b.stats.bumps,
                "loads": b.stats.loads,
                "drops": b.stats.drops,
                "replans": b.stats.replans,
                "waits": b.stats.waits,
            })
        })
        .collect();
    let mut v = json!({
        "scenario": scenario.name,
        "controller": controller,
        "schedule": schedule,
        "seed": seed,
        "bot_count": st.bots.len(),
        "radius": st.radius,
        "targets": scenario.arena.targets().len(),
        "outcome": outcome.name(),
        "ticks": st.tick,
        "placed": st.world.placed(),
        "moves": t.moves,
        "bumps": t.bumps,
        "loads": t.loads,
        "replans": t.replans,
        "waits": t.waits,
        "activations": t.activations,
        "lost": st.lost,
        "carried": st.carried(),
        "rules": rule_counts(tally_names, &t.tally),
        "bots": bots,
    });
    if let Some(d) = outcome_detail(outcome) {
        v["detail"] = json!(d);
    }
    match outcome {
        Outcome::Violation {
            invariant,
            tick,
            bots,
            cells,
            ..
        } => {
            v["invariant"] = json!(invariant);
            v["failed_at_tick"] = json!(tick);
            v["offending_bots"] = json!(bots);
            v["cells"] = json!(cells.iter().map(|c| [c.x, c.y]).collect::<Vec<_>>());
        }
        Outcome::Deadlock { tick, bots, .. } => {
            v["failed_at_tick"] = json!(tick);
            v["offending_bots"] = json!(bots);
        }
        _ => {}
    }
    v
}

fn cmd_check(args: &CheckArgs) -> Result<i32, String> {
    use crate::explore::journal::{Header, Journal};
    use crate::explore::{Campaign, parse_seeds, parse_shard, run_campaign_journaled};
    use std::io::IsTerminal;
    let seeds = parse_seeds(&args.seeds)?;
    let shard = parse_shard(&args.shard)?;
    let mut scenarios = Vec::new();
    for f in &args.files {
        let s = load_scenario(f, &args.world).map_err(|e| e.to_string())?;
        scenarios.push((f.display().to_string(), s));
    }
    let mut fixed = Vec::new();
    for f in &args.fault {
        let e = f
            .parse::<FaultEvent>()
            .map_err(|e| format!("--fault: {e}"))?;
        if let Some((name, _)) = scenarios.iter().find(|(_, s)| e.bot >= s.bot_count()) {
            return Err(format!("--fault {f}: {name} has no bot {}", e.bot));
        }
        fixed.push(e);
    }
    let random_faults_ppm = match &args.faults {
        Some(spec) => crate::fault::parse_random(spec)?,
        None => 0,
    };
    for (_, s) in &scenarios {
        let horizon = s.bounds.livelock_ticks.min(s.max_ticks);
        crate::limits::random_faults(
            horizon,
            s.bot_count(),
            random_faults_ppm,
            args.world.memory_limit()?,
        )?;
    }
    // Check the schedule's spelling once, before starting any run.
    schedule::by_name(&args.schedule, 0, 1).map_err(|e| format!("--schedule: {e}"))?;
    let named: Vec<(String, &Scenario)> = scenarios.iter().map(|(f, s)| (f.clone(), s)).collect();
    let controller = controller_spec(args.controller.as_deref(), &named)?;
    let campaign = Campaign {
        scenarios,
        seeds,
        shard,
        schedule: args.schedule.clone(),
        faults: fixed,
        random_faults_ppm,
        check: args.world.check,
        corpus: args.corpus.clone(),
    };
    // `--jobs 0`, like no `--jobs`, means one thread per core.
    let jobs = match args.jobs {
        Some(n) if n > 0 => n,
        _ => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    // Memory: the runs in flight, and the report's line per run.
    let total = u128::from(campaign.shard_len()) * campaign.scenarios.len() as u128;
    let per_run = campaign
        .scenarios
        .iter()
        .map(|(_, s)| crate::limits::run_bytes(s))
        .max()
        .unwrap_or(0);
    let need = per_run * jobs.min(usize::try_from(total).unwrap_or(usize::MAX)) as u128
        + total * u128::from(crate::limits::REPORT_BYTES_PER_RUN);
    crate::limits::check(
        &format!("this campaign ({total} runs on {jobs} threads)"),
        need,
        args.world.memory_limit()?,
    )?;
    // Outputs, before any work.
    if let Some(p) = &args.json_report {
        check_output(p, "--json-report")?;
    }
    if let Some(p) = &args.junit {
        check_output(p, "--junit")?;
    }
    check_corpus(&args.corpus)?;
    let header = Header::new(&controller, &campaign);
    let journal_path = match (&args.resume, &args.journal) {
        (Some(p), _) | (None, Some(p)) => p.clone(),
        (None, None) => args.corpus.join(header.file_name()),
    };
    if args.resume.is_none() {
        check_output(&journal_path, "--journal")?;
    }
    let (mut journal, done) = Journal::open(&journal_path, &header, args.resume.is_some())?;
    let bar = if std::io::stderr().is_terminal() {
        let b = indicatif::ProgressBar::new(u64::try_from(total).unwrap_or(u64::MAX));
        b.set_style(
            indicatif::ProgressStyle::with_template(
                "{elapsed_precise} [{bar:40}] {pos}/{len} runs ({per_sec}, eta {eta})",
            )
            .expect("a valid template")
            .progress_chars("=> "),
        );
        b.set_position(done.len() as u64);
        b
    } else {
        indicatif::ProgressBar::hidden()
    };
    let started = std::time::Instant::now();
    let run = with_controller!(controller.as_str(), |c| run_campaign_journaled(
        c,
        &campaign,
        jobs,
        &|| bar.inc(1),
        Some(&mut journal),
        done
    ))?;
    drop(journal);
    bar.finish_and_clear();
    let secs = started.elapsed().as_secs_f64();
    let report = &run.report;
    print!("{}", report.summary_table());
    print!("{}", report.rules_table());
    let fails = report.failures();
    println!(
        "{} runs, {} failed{}",
        report.runs.len(),
        fails,
        if fails > 0 {
            format!("; traces in {}", args.corpus.display())
        } else {
            String::new()
        }
    );
    for r in report.runs.iter().filter(|r| r.failed()) {
        if let Some(name) = &r.trace {
            println!("{}", view::view_command(&args.corpus.join(name)));
        }
    }
    let fresh = report.runs.len() - run.resumed;
    eprintln!(
        "{fresh} runs in {secs:.1} s ({:.0} runs/s) on {jobs} threads{}",
        fresh as f64 / secs.max(1e-9),
        if run.resumed > 0 {
            format!(
                "; {} more resumed from {}",
                run.resumed,
                journal_path.display()
            )
        } else {
            String::new()
        }
    );
    let code = if fails > 0 { 1 } else { 0 };
    if let Some(e) = &run.stopped {
        eprintln!("error: {e}");
        eprintln!(
            "stopped after {} of {total} runs; no report written; the journal {} keeps the finished runs: run the same command again (or --resume {}) to go on",
            report.runs.len(),
            journal_path.display(),
            journal_path.display()
        );
        return Ok(code + EXIT_WRITE_FAILED);
    }
    if let Err(e) = write_reports(report, args.json_report.as_deref(), args.junit.as_deref()) {
        eprintln!("error: {e}");
        eprintln!(
            "the journal {} keeps every run: run the same command again to write the reports",
            journal_path.display()
        );
        return Ok(code + EXIT_WRITE_FAILED);
    }
    // Done and reported: the journal has served its purpose.
    let _ = std::fs::remove_file(&journal_path);
    Ok(code)
}

fn write_reports(
    report: &crate::explore::Report,
    json: Option<&std::path::Path>,
    junit: Option<&std::path::Path>,
) -> Result<(), String> {
    if let Some(p) = json {
        write_atomic(p, report.to_json().as_bytes())
            .map_err(|e| format!("{}: cannot write: {e}", p.display()))?;
    }
    if let Some(p) = junit {
        write_atomic(p, report.to_junit().as_bytes())
            .map_err(|e| format!("{}: cannot write: {e}", p.display()))?;
    }
    Ok(())
}

fn cmd_merge(args: &MergeArgs) -> Result<i32, String> {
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
        reports.push(
            crate::explore::Report::from_json(&text)
                .map_err(|e| format!("{}: {e}", p.display()))?,
        );
    }
    let merged = crate::explore::merge(&reports)?;
    match &args.output {
        Some(p) => write_reports(&merged, Some(p), None)?,
        None => print!("{}", merged.to_json()),
    }
    write_reports(&merged, None, args.junit.as_deref())?;
    eprint!("{}", merged.summary_table());
    Ok(if merged.failures() > 0 { 1 } else { 0 })
}

fn cmd_shrink(args: &ShrinkArgs) -> Result<i32, String> {
    match &args.output {
        Some(p) => check_output(p, "-o")?,
        None => check_corpus(&args.corpus)?,
    }
    let trace = Trace::load(&args.trace).map_err(|e| e.to_string())?;
    let shrunk = with_controller!(trace.controller.as_str(), |c| {
        crate::explore::shrink::shrink(c, &trace, args.budget)
    })
    .map_err(|e| format!("{}: {e}", args.trace.display()))?;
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

fn cmd_from_fuzz(args: &FromFuzzArgs) -> Result<i32, String> {
    use crate::explore::fuzz::{Input, check_case, run_case};
    match &args.output {
        Some(p) => check_output(p, "-o")?,
        None => check_corpus(&args.corpus)?,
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
        None => save_to_corpus(&trace, &args.corpus)
            .map_err(|e| format!("{}: cannot save: {e}", args.corpus.display()))?,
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

fn cmd_bench(args: &BenchArgs) -> Result<i32, String> {
    use crate::analysis::bench::{ScenarioBench, bench_controller, engine_cost, ratios};
    use crate::analysis::svg::{Series, chart};
    if args.bots.is_empty() || args.bots.contains(&0) || args.seeds == 0 {
        return Err("--bots needs counts of at least 1 and --seeds at least 1".into());
    }
    if args.sides.iter().any(|&s| !(8..=4096).contains(&s)) {
        return Err("--sides must lie in 8..=4096".into());
    }
    let mut distinct = args.sides.clone();
    distinct.sort_unstable();
    distinct.dedup();
    if distinct.len() < 2 {
        return Err(
            "--sides needs at least two different sides (the cost exponent is a fitted line)"
                .into(),
        );
    }
    let mut scenarios = Vec::new();
    for f in &args.files {
        scenarios.push(Scenario::load(f).map_err(|e| e.to_string())?);
    }
    let mut out = Vec::new();
    for s in &scenarios {
        let mut cs = Vec::new();
        for name in &args.controller {
            crate::controller::builtin(name).map_err(|e| format!("--controller: {e}"))?;
            let b = with_controller!(name.as_str(), |c| bench_controller(
                c, s, &args.bots, args.seeds
            ))?;
            cs.push(b);
        }
        let r = ratios(&cs);
        out.push(ScenarioBench {
            scenario: s.name.clone(),
            targets: s.arena.targets().len() as u64,
            controllers: cs,
            ratios: r,
        });
    }
    let mut first = scenarios[0].clone();
    first
        .set_bots(4)
        .map_err(|e| format!("{}: {e}", args.files[0].display()))?;
    let engine = engine_cost(&first, &args.sides);
    if let Some(dir) = &args.svg {
        check_dir(dir, "--svg")?;
        for sb in &out {
            let mut series: Vec<Series> = sb
                .controllers
                .iter()
                .map(|c| Series {
                    name: c.controller.clone(),
                    points: c
                        .rows
                        .iter()
                        .filter_map(|r| r.makespan.as_ref().map(|m| (f64::from(r.bots), m.median)))
                        .collect(),
                    dashed: false,
                })
                .collect();
            if let Some(c) = sb.controllers.first() {
                series.push(Series {
                    name: "lower bound".into(),
                    points: c
                        .rows
                        .iter()
                        .map(|r| (f64::from(r.bots), r.lower_bound as f64))
                        .collect(),
                    dashed: true,
                });
            }
            let svg = chart(
                &format!("{}: makespan against bots", sb.scenario),
                "bots",
                "ticks (median)",
                &series,
            );
            let p = dir.join(format!("makespan-{}.svg", sb.scenario));
            write_atomic(&p, svg.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))?;
        }
        let pts = |f: fn(&crate::analysis::bench::CheckCost) -> f64| {
            engine
                .check_cost
                .iter()
                .map(|c| (f64::from(c.side), f(c)))
                .collect()
        };
        let series = vec![
            Series {
                name: format!("full (e = {:.2})", engine.full_exponent),
                points: pts(|c| c.full_ns),
                dashed: false,
            },
            Series {
                name: format!("fast (e = {:.2})", engine.fast_exponent),
                points: pts(|c| c.fast_ns),
                dashed: false,
            },
        ];
        let p = dir.join("check-cost.svg");
        write_atomic(
            &p,
            chart(
                "per-drop check cost",
                "grid side (cells)",
                "ns per check (median)",
                &series,
            )
            .as_bytes(),
        )
        .map_err(|e| format!("{}: {e}", p.display()))?;
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json!({"scenarios": out, "engine": engine}))
                .expect("JSON")
        );
        return Ok(0);
    }
    let f = |v: Option<f64>| v.map_or("-".to_string(), |x| format!("{x:.2}"));
    for sb in &out {
        println!("{} ({} target cells)", sb.scenario, sb.targets);
        for c in &sb.controllers {
            println!(
                "  {}: serial fraction {}",
                c.controller,
                f(c.serial_fraction)
            );
            println!(
                "    bots  done  makespan (median [min..max])  lower bound  /bound  speedup  efficiency  bumps/block  replans/block"
            );
            for r in &c.rows {
                let m = r.makespan.as_ref().map_or("-".to_string(), |m| {
                    format!("{:.0} [{}..{}]", m.median, m.min, m.max)
                });
                println!(
                    "    {:>4}  {:>2}/{:<2} {:>27}  {:>11}  {:>6}  {:>7}  {:>10}  {:>11.2}  {:>13.2}",
                    r.bots,
                    r.completed,
                    r.runs,
                    m,
                    r.lower_bound,
                    f(r.makespan_over_lower_bound),
                    f(r.speedup),
                    f(r.efficiency),
                    r.bumps_per_block,
                    r.replans_per_block
                );
            }
        }
        for r in &sb.ratios {
            println!(
                "  {} bots: paper/raster {}, paper/random-order {}",
                r.bots,
                f(r.paper_over_raster),
                f(r.paper_over_random_order)
            );
        }
    }
    println!(
        "engine: {:.0} bot activations per second ({}, 4 bots)",
        engine.activations_per_second, first.name
    );
    for c in &engine.check_cost {
        println!(
            "  check at side {:>5}: fast {:>10.1} ns, full {:>14.1} ns",
            c.side, c.fast_ns, c.full_ns
        );
    }
    println!(
        "  fitted exponent in grid side: fast {:.2}, full {:.2}",
        engine.fast_exponent, engine.full_exponent
    );
    Ok(0)
}
