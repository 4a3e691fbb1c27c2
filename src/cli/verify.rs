//! `swarmcheck verify`: every schedule (and fault placement) of a small world explored.

use super::{WorldArgs, controller_spec, load_scenario};
use crate::registry::Registry;
use crate::scenario::Scenario;
use crate::trace::{save_to_corpus, write_atomic};
use crate::verify::{Config, FaultKinds, ScheduleSpace};
use clap::{Args, ValueEnum};
use std::path::PathBuf;

/// A switch.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum OnOff {
    /// Enabled.
    On,
    /// Disabled.
    Off,
}

/// `verify`'s arguments.
#[derive(Args, Debug)]
pub struct VerifyArgs {
    /// Scenario files (.toml or .pbm); keep them tiny.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    #[command(flatten)]
    /// Overrides of the scenarios' settings.
    pub world: WorldArgs,
    /// Controller (as for `run`). Default: the scenario's `controller`, else paper.
    #[arg(long)]
    pub controller: Option<String>,
    /// The orders a tick may have: permutations (every active bot acts, in every order) or
    /// subsets (every ordered subset: bots may lag).
    #[arg(long, default_value = "permutations")]
    pub schedule: String,
    /// Place up to K fault events (crash, remove, pause 1, blind 1) on any bot at any tick.
    #[arg(long, default_value_t = 0)]
    pub faults: u32,
    /// Which kinds of fault events `--faults` places: a comma-separated list of crash,
    /// remove, pause and blind (pause and blind for one tick). `pause,blind` with
    /// `--fail-incomplete` checks that a run still completes after them.
    /// All four when not given.
    #[arg(long)]
    pub fault_kinds: Option<String>,
    /// Symmetry reduction: bot symmetry where the controller declares itself identity-free,
    /// and the arena's rotations and reflections where it declares itself equivariant under
    /// them; the report says which were applied.
    #[arg(long, value_enum, default_value = "off")]
    pub symmetry: OnOff,
    /// Partial-order reduction of the orders within a tick.
    #[arg(long, value_enum, default_value = "off")]
    pub por: OnOff,
    /// Breadth-first search (the default; a counterexample is a shortest one).
    #[arg(long, conflicts_with = "dfs")]
    pub bfs: bool,
    /// Depth-first search (less memory; the counterexample need not be shortest).
    #[arg(long)]
    pub dfs: bool,
    /// Threads expanding a breadth-first level. Results do not depend on it.
    #[arg(long, default_value_t = 1)]
    pub threads: usize,
    /// Stop (verdict inconclusive) after this many distinct states.
    #[arg(long, default_value_t = 50_000_000)]
    pub max_states: u64,
    /// Seed of the controllers' random streams.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Write the counterexample trace here (one FILE only); otherwise into --corpus.
    #[arg(long)]
    pub trace_out: Option<PathBuf>,
    /// Write the first possible livelock (the way into the cycle, then the cycle repeated
    /// until the run ends) as a trace here (one FILE only).
    #[arg(long)]
    pub livelock_trace: Option<PathBuf>,
    /// Write the explored state graph as a self-contained HTML page here (one FILE only):
    /// every state's picture, its successors and the decisions that lead there. It holds
    /// a picture per state, so keep the world tiny.
    #[arg(long)]
    pub explore: Option<PathBuf>,
    /// Where failing runs are saved. Default: ./corpus, unless ./corpus holds files committed
    /// to git (a checkout's corpus, which its tests replay): then target/corpus.
    #[arg(long)]
    pub corpus: Option<PathBuf>,
    /// Print the reports as one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
    /// Print a line to standard error after each breadth-first level (every 2^20
    /// expansions depth-first): states, transitions, states waiting and the memory estimate.
    #[arg(long)]
    pub progress: bool,
    /// Count a reachable `incomplete` end (every bot finished, crashed or removed while
    /// work is left) as a failure, with its trace: for a controller that claims to finish.
    /// Without faults such an end is work given up; with crash or remove faults it may be
    /// work no bot could still reach.
    #[arg(long)]
    pub fail_incomplete: bool,
}

pub(super) fn cmd_verify(registry: &Registry, args: &VerifyArgs) -> Result<i32, String> {
    let corpus = super::corpus_dir(args.corpus.as_deref());
    let schedule: ScheduleSpace = args
        .schedule
        .parse()
        .map_err(|e| format!("--schedule: {e}"))?;
    if args.threads == 0 {
        return Err("--threads: must be at least 1".into());
    }
    if args.max_states == 0 {
        return Err("--max-states: must be at least 1".into());
    }
    if args.explore.is_some() && args.files.len() > 1 {
        return Err("--explore: names one file, so give one scenario".into());
    }
    if (args.trace_out.is_some() || args.livelock_trace.is_some()) && args.files.len() > 1 {
        return Err("--trace-out: names one file, so give one scenario (or use --corpus)".into());
    }
    let mut scenarios = Vec::new();
    for f in &super::distinct_files(&args.files) {
        let s = load_scenario(f, &args.world).map_err(|e| e.to_string())?;
        scenarios.push((f.display().to_string(), s));
    }
    let named: Vec<(String, &Scenario)> = scenarios.iter().map(|(f, s)| (f.clone(), s)).collect();
    let spec = controller_spec(registry, args.controller.as_deref(), &named)?;
    let ctrl = registry.get(&spec)?;
    let cfg = Config {
        schedule,
        faults: args.faults,
        fault_kinds: match &args.fault_kinds {
            None => FaultKinds::ALL,
            Some(_) if args.faults == 0 => {
                return Err(
                    "--fault-kinds: places nothing without --faults K (K at least 1)".into(),
                );
            }
            Some(k) => k.parse().map_err(|e| format!("--fault-kinds: {e}"))?,
        },
        symmetry: args.symmetry == OnOff::On,
        grid: args.symmetry == OnOff::On,
        por: args.por == OnOff::On,
        dfs: args.dfs,
        threads: args.threads,
        max_states: args.max_states,
        memory_limit: args.world.memory_limit()?,
        check: args.world.check,
        seed: args.seed,
        collect_keys: false,
        explore: args.explore.is_some(),
        fail_incomplete: args.fail_incomplete,
        progress: args.progress,
    };
    let mut code = 0;
    let mut json = Vec::new();
    for (file, s) in &scenarios {
        let report = ctrl.verify(s, &cfg);
        let mut saved = None;
        if let Some(t) = &report.trace {
            let path = match &args.trace_out {
                Some(p) => write_atomic(p, &t.encode()).map(|()| p.clone()),
                None => save_to_corpus(t, &corpus),
            }
            .map_err(|e| format!("{file}: cannot write the counterexample trace: {e}"))?;
            saved = Some(path.display().to_string());
        }
        if let (Some(p), Some(t)) = (&args.livelock_trace, &report.livelock_trace) {
            write_atomic(p, &t.encode())
                .map_err(|e| format!("{file}: cannot write the livelock trace: {e}"))?;
        }
        if let (Some(p), Some(h)) = (&args.explore, &report.explore_html) {
            write_atomic(p, h.as_bytes())
                .map_err(|e| format!("{file}: cannot write the explorer page: {e}"))?;
        }
        code = code.max(report.exit_code());
        if args.json {
            let mut j = report.to_json();
            j["file"] = file.clone().into();
            j["trace"] = saved.into();
            json.push(j);
        } else {
            print!("{file}: {}", report.text());
            if let Some(p) = saved {
                println!("  trace: {p} (swarmcheck replay {p})");
                println!("{}", super::view::view_command(std::path::Path::new(&p)));
            }
        }
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&serde_json::json!({ "results": json }))
                .expect("JSON values serialize")
        );
    }
    Ok(code)
}
