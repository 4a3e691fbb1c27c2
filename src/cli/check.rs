//! `swarmcheck check`: a campaign of (scenario, seed) runs in parallel, journaled so a
//! killed campaign resumes; failing runs saved; reports as JSON and JUnit.

use super::{
    EXIT_WRITE_FAILED, Progress, WorldArgs, check_corpus, check_output, load_scenario, view,
};
use crate::fault::FaultEvent;
use crate::registry::Registry;
use crate::scenario::Scenario;
use crate::schedule;
use crate::trace::write_atomic;
use clap::Args;
use std::path::PathBuf;

/// `check`'s arguments.
#[derive(Args, Debug)]
pub struct CheckArgs {
    /// Scenario files (.toml or .pbm).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    #[command(flatten)]
    /// Overrides of the scenarios' settings.
    pub world: WorldArgs,
    /// Seeds, half-open: A..B runs A, A+1, ..., B-1.
    #[arg(long, default_value = "0..100")]
    pub seeds: String,
    /// Activation order: round-robin, shuffle, pct:D or lag:P.
    #[arg(long, default_value = "shuffle")]
    pub schedule: String,
    /// Random faults: random:RATE (per bot per tick), drawn from each run's seed;
    /// random:RATE:KIND,... draws only those kinds (crash, remove, pause, blind).
    #[arg(long)]
    pub faults: Option<String>,
    /// A fault event for every run, KIND@TICK:BOT; repeatable.
    #[arg(long = "fault")]
    pub fault: Vec<String>,
    /// Controller spec (as for `run`). Default: the scenario's `controller`, else paper.
    #[arg(long)]
    pub controller: Option<String>,
    /// Worker threads (default, and 0: one per core). Results do not depend on it.
    #[arg(long)]
    pub jobs: Option<usize>,
    /// Run only shard I of N (seeds whose offset from A is I-1 modulo N); `auto` reads I and
    /// N from a Slurm array, a Kubernetes Indexed Job or a CI matrix (README, "Beyond one
    /// machine").
    #[arg(long, default_value = "1/1")]
    pub shard: String,
    /// Where failing runs are saved. Default: ./corpus, unless ./corpus holds files committed
    /// to git (a checkout's corpus, which its tests replay): then target/corpus.
    #[arg(long)]
    pub corpus: Option<PathBuf>,
    /// Write the report (settings, every run, summary) as JSON.
    #[arg(long)]
    pub json_report: Option<PathBuf>,
    /// Write the runs as JUnit XML (one test case per run).
    #[arg(long)]
    pub junit: Option<PathBuf>,
    /// Journal finished runs here (default: campaign-HASH.journal in --corpus, HASH a
    /// digest of the settings). A journal left by a killed campaign is resumed.
    #[arg(long, conflicts_with = "resume")]
    pub journal: Option<PathBuf>,
    /// Resume the campaign of this journal (which must exist and match the settings).
    #[arg(long)]
    pub resume: Option<PathBuf>,
}

pub(super) fn cmd_check(registry: &Registry, args: &CheckArgs) -> Result<i32, String> {
    let corpus = super::corpus_dir(args.corpus.as_deref());
    use crate::explore::journal::{Header, Journal};
    use crate::explore::{Campaign, parse_seeds, parse_shard};
    let seeds = parse_seeds(&args.seeds)?;
    let shard = if args.shard == "auto" {
        crate::explore::shard_from_env(|k| std::env::var(k).ok())?
    } else {
        parse_shard(&args.shard)?
    };
    let mut scenarios = Vec::new();
    for f in &super::distinct_files(&args.files) {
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
    let (random_faults_ppm, random_fault_kinds) = match &args.faults {
        Some(spec) => crate::fault::parse_random(spec)?,
        None => (0, crate::fault::ALL_KINDS),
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
    let controller = super::controller_spec(registry, args.controller.as_deref(), &named)?;
    let ctrl = registry.get(&controller)?;
    let campaign = Campaign {
        scenarios,
        seeds,
        shard,
        schedule: args.schedule.clone(),
        faults: fixed,
        random_faults_ppm,
        random_fault_kinds,
        check: args.world.check,
        corpus: corpus.clone(),
    };
    // `--jobs 0`, like no `--jobs`, means one thread per core.
    let jobs = match args.jobs {
        Some(n) if n > 0 => n,
        _ => std::thread::available_parallelism().map_or(1, |n| n.get()),
    };
    let total = campaign.total_runs();
    let need = campaign.memory_bytes(jobs);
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
    check_corpus(&corpus)?;
    let header = Header::new(&controller, &campaign);
    let journal_path = match (&args.resume, &args.journal) {
        (Some(p), _) | (None, Some(p)) => p.clone(),
        (None, None) => corpus.join(header.file_name()),
    };
    if args.resume.is_none() {
        check_output(&journal_path, "--journal")?;
    }
    let (mut journal, done) = Journal::open(&journal_path, &header, args.resume.is_some())?;
    let bar = Progress::new(u64::try_from(total).unwrap_or(u64::MAX), "runs");
    bar.set_position(done.len() as u64);
    let started = std::time::Instant::now();
    let run = ctrl.campaign(&campaign, jobs, &|| bar.inc(), Some(&mut journal), done)?;
    drop(journal);
    bar.finish();
    let secs = started.elapsed().as_secs_f64();
    let report = &run.report;
    print!("{}", report.summary_table());
    print!("{}", report.rules_table());
    print!("{}", report.left_over_line());
    let fails = report.failures();
    println!(
        "{} runs, {} failed{}",
        report.runs.len(),
        fails,
        if fails > 0 {
            format!("; traces in {}", corpus.display())
        } else {
            String::new()
        }
    );
    for r in report.runs.iter().filter(|r| r.failed()) {
        if let Some(name) = &r.trace {
            println!("{}", view::view_command(&corpus.join(name)));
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
