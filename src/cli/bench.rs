//! `swarmcheck bench`: construction quality per controller and bot count, and the engine's
//! cost. The report (text, JSON, charts) is `analysis::bench::BenchReport`'s.

use super::{Progress, check_dir};
use crate::analysis::bench::{BenchReport, ScenarioBench, engine_cost, ratios};
use crate::registry::Registry;
use crate::scenario::Scenario;
use crate::trace::write_atomic;
use clap::Args;
use std::path::PathBuf;

/// `bench`'s arguments.
#[derive(Args, Debug)]
pub struct BenchArgs {
    /// Scenario files (.toml or .pbm); the engine's cost is taken on the first.
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// Bot counts, comma-separated.
    #[arg(long, default_value = "1,2,4,8,16,32", value_delimiter = ',')]
    pub bots: Vec<u32>,
    /// Seeds per (controller, bot count): N runs seeds 0..N (also as A..B, like check).
    #[arg(long, default_value = "10")]
    pub seeds: String,
    /// Controller specs, comma-separated.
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

/// `--seeds N` (0..N) or, as `check` takes it, `--seeds 0..N`. Bench seeds always start
/// at 0 so that bot counts compare over the same runs.
fn bench_seeds(s: &str) -> Result<u64, String> {
    if let Ok(n) = s.parse::<u64>() {
        return Ok(n);
    }
    let r = crate::explore::parse_seeds(s).map_err(|e| format!("--seeds: {e}"))?;
    if r.start != 0 {
        return Err(format!(
            "--seeds {s}: bench seeds start at 0 (give N or 0..N)"
        ));
    }
    Ok(r.end)
}

pub(super) fn cmd_bench(registry: &Registry, args: &BenchArgs) -> Result<i32, String> {
    let seeds = bench_seeds(&args.seeds)?;
    if args.bots.is_empty() || args.bots.contains(&0) || seeds == 0 {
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
    let files = super::distinct_files(&args.files);
    let mut scenarios = Vec::new();
    for f in &files {
        scenarios.push(Scenario::load(f).map_err(|e| e.to_string())?);
    }
    let mut controllers = Vec::new();
    for name in &args.controller {
        controllers.push(
            registry
                .get(name)
                .map_err(|e| format!("--controller: {e}"))?,
        );
    }
    if let Some(dir) = &args.svg {
        check_dir(dir, "--svg")?;
    }
    let total = (scenarios.len() * controllers.len() * args.bots.len()) as u64 * seeds;
    let bar = Progress::new(total, "runs");
    let mut out = Vec::new();
    for s in &scenarios {
        let mut cs = Vec::new();
        for c in &controllers {
            cs.push(c.bench(s, &args.bots, seeds, &|| bar.inc())?);
        }
        let r = ratios(&cs);
        out.push(ScenarioBench {
            scenario: s.name.clone(),
            targets: s.arena.targets().len() as u64,
            controllers: cs,
            ratios: r,
        });
    }
    bar.finish();
    let mut first = scenarios[0].clone();
    first
        .set_bots(4)
        .map_err(|e| format!("{}: {e}", files[0].display()))?;
    let report = BenchReport {
        scenarios: out,
        engine: engine_cost(&first, &args.sides),
        engine_scenario: first.name.clone(),
    };
    if let Some(dir) = &args.svg {
        for (name, svg) in report.charts() {
            let p = dir.join(name);
            write_atomic(&p, svg.as_bytes()).map_err(|e| format!("{}: {e}", p.display()))?;
        }
    }
    if args.json {
        println!("{}", report.to_json());
    } else {
        print!("{}", report.text());
    }
    Ok(0)
}
