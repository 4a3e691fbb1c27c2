//! `swarmcheck run`: one scenario, recorded; a failing run is saved to the corpus.

use super::{EXIT_WRITE_FAILED, RenderMode, WorldArgs, check_corpus, check_output};
use crate::fault::{FaultEvent, FaultPlan};
use crate::registry::Registry;
use crate::trace::{jsonl, write_atomic};
use clap::Args;
use std::io::Write;
use std::path::PathBuf;

/// `run`'s arguments.
#[derive(Args, Debug)]
pub struct RunArgs {
    /// Scenario file: .toml, or a .pbm shape that gets the default world.
    pub file: PathBuf,
    #[command(flatten)]
    /// Overrides of the scenario's settings.
    pub world: WorldArgs,
    /// Seed of the schedule (and of any random choice a controller makes).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Activation order: round-robin (rotating), shuffle (a fresh permutation each tick),
    /// pct:D (PCT with depth D), lag:P (shuffle, each bot lagging with probability P).
    #[arg(long, default_value = "shuffle")]
    pub schedule: String,
    /// Controller spec: a registered controller, with options for paper and paper-literal
    /// (e.g. paper:give-way=off,step-aside=off; options: patience, give-way, step-aside,
    /// cautious, stuck=N). Default: the scenario's `controller`, else paper.
    #[arg(long)]
    pub controller: Option<String>,
    /// Fault event KIND@TICK:BOT (crash, remove, pause=K, blind=K); repeatable.
    #[arg(long = "fault")]
    pub faults: Vec<String>,
    /// Random faults: random:RATE (per bot per tick), drawn from --seed; random:RATE:KIND,...
    /// draws only those kinds (crash, remove, pause, blind).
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
    /// Where failing runs are saved. Default: ./corpus, unless ./corpus holds files committed
    /// to git (a checkout's corpus, which its tests replay): then target/corpus.
    #[arg(long)]
    pub corpus: Option<PathBuf>,
}

pub(super) fn cmd_run(registry: &Registry, args: &RunArgs) -> Result<i32, String> {
    let corpus = super::corpus_dir(args.corpus.as_deref());
    if args.every == Some(0) {
        return Err("--every 0: draw every K ticks needs K of at least 1".into());
    }
    let scenario = super::load_scenario(&args.file, &args.world).map_err(|e| e.to_string())?;
    crate::limits::check(
        &format!("{}: this run", args.file.display()),
        crate::limits::spooled_run_bytes(&scenario),
        args.world.memory_limit()?,
    )?;
    if let Some(p) = &args.trace {
        check_output(p, "--trace")?;
    }
    if let Some(p) = &args.jsonl {
        check_output(p, "--jsonl")?;
    }
    check_corpus(&corpus)?;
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
        let (ppm, kinds) = crate::fault::parse_random(spec)?;
        let horizon = scenario.bounds.livelock_ticks.min(scenario.max_ticks);
        crate::limits::random_faults(
            horizon,
            scenario.bot_count(),
            ppm,
            args.world.memory_limit()?,
        )?;
        let plan =
            crate::fault::random_plan_of(args.seed, ppm, kinds, scenario.bot_count(), horizon);
        events.extend(plan.events());
    }
    let faults = FaultPlan::new(events);
    let file = args.file.display().to_string();
    let spec = super::controller_spec(registry, args.controller.as_deref(), &[(file, &scenario)])?;
    let ctrl = registry.get(&spec)?;
    let livelock = scenario.bounds.livelock_ticks;
    crate::schedule::by_name(&args.schedule, args.seed, livelock)
        .map_err(|e| format!("--schedule: {e}"))?;
    let sched =
        || crate::schedule::by_name(&args.schedule, args.seed, livelock).expect("parsed above");
    // Pictures go to stdout, unless stdout carries the JSON.
    let mut pictures: Box<dyn Write> = if args.json {
        Box::new(std::io::stderr())
    } else {
        Box::new(std::io::stdout())
    };
    let every = args.every.filter(|_| args.render.is_some());
    let bar = super::Progress::new(scenario.max_ticks, "ticks");
    // A passing run is recorded only if a trace of it is asked for; a failing one always.
    let always = args.trace.is_some() || args.jsonl.is_some();
    let run = ctrl.record_run(
        &scenario,
        &sched,
        faults,
        args.seed,
        args.world.check,
        always,
        &|t| {
            // Every 256 ticks: a bar's update reads the clock, which would cost a
            // noticeable share of a cheap tick.
            if (t + 1) % 256 == 0 {
                bar.set(t + 1);
            }
            every.is_some_and(|k| (t + 1) % k == 0)
        },
        &mut |p| {
            let _ = writeln!(pictures, "{p}");
        },
    );
    bar.finish();
    // The outputs were checked before the run; should a write still fail, the outcome is
    // reported all the same, a failing run is still saved where it can be, and the exit
    // status says both.
    let mut write_errors = Vec::new();
    let failed = run.outcome.is_failure();
    let mut recording = run.recording;
    let saved = match &mut recording {
        Err(lost) => {
            // Say which outputs that cost.
            write_errors.push(lost.clone());
            for p in args.trace.iter().chain(&args.jsonl) {
                write_errors.push(format!(
                    "{}: cannot write: the recording was lost",
                    p.display()
                ));
            }
            if failed {
                write_errors.push(format!(
                    "{}: cannot save the failing run: the recording was lost",
                    corpus.display()
                ));
            }
            None
        }
        Ok(None) => None,
        Ok(Some(rec)) => {
            if let Some(p) = &args.trace {
                if let Err(e) = rec.save_atomic(p) {
                    write_errors.push(format!("{}: cannot write: {e}", p.display()));
                }
            }
            if let Some(p) = &args.jsonl {
                let text = rec.load().map(|t| jsonl::export(&t));
                let written =
                    text.and_then(|x| write_atomic(p, x.as_bytes()).map_err(|e| e.to_string()));
                if let Err(e) = written {
                    write_errors.push(format!("{}: cannot write: {e}", p.display()));
                }
            }
            if failed {
                match rec.save_to_corpus(&corpus) {
                    Ok(p) => Some(p),
                    Err(e) => {
                        write_errors.push(format!(
                            "{}: cannot save the failing run: {e}",
                            corpus.display()
                        ));
                        None
                    }
                }
            } else {
                None
            }
        }
    };
    if args.render.is_some() {
        let _ = writeln!(pictures, "{}{}", run.picture, crate::render::LEGEND);
    }
    if args.json {
        println!("{}", run.summary);
    }
    eprintln!("{}", run.line);
    if let Some(f) = &run.failure {
        eprintln!("  {}", f.line());
    }
    if let Some(p) = saved {
        eprintln!("  saved {}", p.display());
    }
    let code = if failed { 1 } else { 0 };
    if write_errors.is_empty() {
        Ok(code)
    } else {
        for e in &write_errors {
            eprintln!("error: {e}");
        }
        Ok(code + EXIT_WRITE_FAILED)
    }
}
