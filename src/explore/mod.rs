//! Exploration: campaigns over many (scenario, seed) runs, their reports, and shrinking.
//!
//! Runs are independent, so a campaign spreads them over threads (rayon) and collects the
//! results in (scenario, seed) order: the report, and every saved trace, are the same bytes
//! whatever the thread count. Reports hold no wall-clock figures.

pub mod fuzz;
pub mod journal;
pub mod shrink;

use crate::controller::Controller;
use crate::engine::Outcome;
use crate::fault::{FaultEvent, FaultPlan, random_plan_of};
use crate::oracle::CheckMode;
use crate::scenario::Scenario;
use crate::schedule;
use crate::trace::{self, Trace};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// Everything that decides a campaign's runs, except the controller.
#[derive(Clone, Debug)]
pub struct Campaign {
    /// The scenarios, with the names they are reported under (their file paths).
    pub scenarios: Vec<(String, Scenario)>,
    /// Seeds, half-open.
    pub seeds: std::ops::Range<u64>,
    /// `(i, n)`: run only the seeds whose offset from the start is `i − 1` modulo `n`.
    pub shard: (u64, u64),
    /// The schedule's name (`shuffle`, `pct:3`, ...), instantiated per run from its seed.
    pub schedule: String,
    /// Fault events given one by one, for every run.
    pub faults: Vec<FaultEvent>,
    /// Random faults per bot per tick, in parts per million, drawn from each run's seed.
    pub random_faults_ppm: u64,
    /// The kinds the random faults are drawn from ([`crate::fault::RANDOM_KINDS`], a mask).
    pub random_fault_kinds: u8,
    /// How drops are judged.
    pub check: CheckMode,
    /// Where failing runs are saved.
    pub corpus: PathBuf,
}

impl Campaign {
    /// A campaign of every scenario over `seeds`: the whole campaign (no shard), the
    /// `shuffle` schedule, no faults, fast checks, failing runs saved to `corpus`. The
    /// schedule is checked by [`Campaign::with_schedule`], before any run.
    ///
    /// ```
    /// use swarmcheck::explore::{Campaign, run_campaign};
    /// let path = concat!(env!("CARGO_MANIFEST_DIR"), "/specs/square.toml");
    /// let s = swarmcheck::Scenario::load(std::path::Path::new(path)).unwrap();
    /// let corpus = tempfile::tempdir().unwrap();
    /// let c = Campaign::new(vec![("square".into(), s)], 0..4, corpus.path())
    ///     .with_schedule("round-robin")
    ///     .unwrap();
    /// let report = run_campaign(&swarmcheck::Paper::DEFAULT, &c, 1, &|| {}).unwrap();
    /// assert_eq!(report.runs.len(), 4);
    /// assert_eq!(report.schedule, "round-robin");
    /// assert!(report.runs.iter().all(|r| r.outcome == "complete"));
    /// assert!(Campaign::new(vec![], 0..1, ".").with_schedule("sideways").is_err());
    /// ```
    pub fn new(
        scenarios: Vec<(String, Scenario)>,
        seeds: std::ops::Range<u64>,
        corpus: impl Into<PathBuf>,
    ) -> Campaign {
        Campaign {
            scenarios,
            seeds,
            shard: (1, 1),
            schedule: "shuffle".into(),
            faults: Vec::new(),
            random_faults_ppm: 0,
            random_fault_kinds: crate::fault::ALL_KINDS,
            check: CheckMode::Fast,
            corpus: corpus.into(),
        }
    }

    /// The same campaign with another schedule (`round-robin`, `shuffle`, `pct:D`,
    /// `lag:P`), or why that is not one.
    pub fn with_schedule(mut self, schedule: &str) -> Result<Campaign, String> {
        schedule::by_name(schedule, 0, 1)?;
        self.schedule = schedule.to_string();
        Ok(self)
    }

    /// The memory the campaign is expected to need on `jobs` threads: the runs in flight
    /// and the report's line per run (see [`crate::limits`]).
    pub fn memory_bytes(&self, jobs: usize) -> u128 {
        let total = self.total_runs();
        let per_run = self
            .scenarios
            .iter()
            .map(|(_, s)| crate::limits::run_bytes(s))
            .max()
            .unwrap_or(0);
        per_run * jobs.min(usize::try_from(total).unwrap_or(usize::MAX)) as u128
            + total * u128::from(crate::limits::REPORT_BYTES_PER_RUN)
    }

    /// How many runs this shard of the campaign has.
    pub fn total_runs(&self) -> u128 {
        u128::from(self.shard_len()) * self.scenarios.len() as u128
    }

    /// The seeds of this shard, ascending, streamed (a range of 2^64 seeds costs nothing
    /// until it runs).
    pub fn shard_seeds(&self) -> impl Iterator<Item = u64> + Clone + use<> {
        let (i, n) = self.shard;
        let step = usize::try_from(n).unwrap_or(usize::MAX);
        let end = self.seeds.end;
        let first = self.seeds.start.checked_add(i - 1).filter(|&f| f < end);
        first.map_or(0..0, |f| f..end).step_by(step.max(1))
    }

    /// How many seeds this shard has, without listing them.
    pub fn shard_len(&self) -> u64 {
        let (i, n) = self.shard;
        let len = self.seeds.end - self.seeds.start;
        if len < i { 0 } else { (len - i) / n + 1 }
    }

    /// Every run of the campaign, scenario by scenario, seeds ascending, streamed.
    pub fn work(&self) -> impl Iterator<Item = (usize, u64)> + '_ {
        (0..self.scenarios.len()).flat_map(move |i| self.shard_seeds().map(move |s| (i, s)))
    }

    /// The faults as the report names them.
    pub fn faults_label(&self) -> String {
        let mut f: Vec<String> = self.faults.iter().map(|e| e.to_string()).collect();
        if self.random_faults_ppm > 0 {
            f.push(format!(
                "random:{}{}",
                crate::schedule::lag::ppm_to_string(self.random_faults_ppm),
                crate::fault::kinds_label(self.random_fault_kinds)
            ));
        }
        if f.is_empty() {
            "none".to_string()
        } else {
            f.join(",")
        }
    }

    /// `I/N`, or `all`.
    pub fn shard_label(&self) -> String {
        if self.shard.1 == 1 {
            "all".into()
        } else {
            format!("{}/{}", self.shard.0, self.shard.1)
        }
    }

    /// The fault plan of one run.
    pub fn plan(&self, scenario: &Scenario, seed: u64) -> FaultPlan {
        let mut events = self.faults.clone();
        if self.random_faults_ppm > 0 {
            let horizon = scenario.bounds.livelock_ticks.min(scenario.max_ticks);
            let plan = random_plan_of(
                seed,
                self.random_faults_ppm,
                self.random_fault_kinds,
                scenario.bot_count(),
                horizon,
            );
            events.extend(plan.events());
        }
        FaultPlan::new(events)
    }
}

/// One run's line in a report.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct RunResult {
    /// The scenario file, as given.
    pub scenario: String,
    /// The run's seed.
    pub seed: u64,
    /// The outcome's name.
    pub outcome: String,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    /// The broken invariant, for a violation.
    pub invariant: Option<String>,
    /// Ticks run.
    pub ticks: u64,
    /// Blocks placed.
    pub placed: u64,
    /// Target cells.
    pub targets: u64,
    #[serde(skip_serializing_if = "Option::is_none", default)]
    /// The oracle's account of a failure.
    pub detail: Option<String>,
    /// The saved trace's file name, for failing runs.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub trace: Option<String>,
    /// How often each of the controller's named rules acted in the run
    /// ([`Controller::tally_names`]).
    #[serde(skip_serializing_if = "BTreeMap::is_empty", default)]
    pub rules: BTreeMap<String, u64>,
    /// For an `incomplete` run, why it left work ([`crate::report::LeftOver::json`], as
    /// `run --json` gives it): what `detail` says in words, for scripts to count.
    #[serde(skip_serializing_if = "Option::is_none", default)]
    pub left_over: Option<serde_json::Value>,
}

impl RunResult {
    /// Whether the run failed (violation, deadlock, livelock).
    pub fn failed(&self) -> bool {
        matches!(self.outcome.as_str(), "violation" | "deadlock" | "livelock")
    }
    /// `violation: INVARIANT` for violations, else the outcome.
    pub fn label(&self) -> String {
        match &self.invariant {
            Some(i) => format!("{}: {i}", self.outcome),
            None => self.outcome.clone(),
        }
    }
}

/// A campaign's report: its settings and one line per run, in (scenario, seed) order.
#[derive(Clone, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct Report {
    /// [`REPORT_FORMAT`].
    pub format: String,
    /// The report format's version.
    pub version: u32,
    /// The controller spec.
    pub controller: String,
    /// The schedule's name.
    pub schedule: String,
    /// The fault settings.
    pub faults: String,
    /// How drops were judged.
    pub check: CheckMode,
    /// The scenario files.
    pub scenarios: Vec<String>,
    /// The seed range, half-open.
    pub seeds: [u64; 2],
    /// `I/N`, or `all` for a whole or merged campaign.
    pub shard: String,
    /// Every run, in (scenario, seed) order.
    pub runs: Vec<RunResult>,
}

/// The `format` field of a campaign report.
pub const REPORT_FORMAT: &str = "swarmcheck-report";

impl Report {
    /// Outcome counts per scenario (labels as in [`RunResult::label`]).
    pub fn summary(&self) -> BTreeMap<String, BTreeMap<String, u64>> {
        let mut m: BTreeMap<String, BTreeMap<String, u64>> = BTreeMap::new();
        for r in &self.runs {
            *m.entry(r.scenario.clone())
                .or_default()
                .entry(r.label())
                .or_default() += 1;
        }
        m
    }

    /// How many runs failed.
    pub fn failures(&self) -> usize {
        self.runs.iter().filter(|r| r.failed()).count()
    }

    /// The summary as a text table: one row per scenario, one column per outcome seen.
    pub fn summary_table(&self) -> String {
        let sum = self.summary();
        let mut cols: Vec<String> = sum.values().flat_map(|m| m.keys().cloned()).collect();
        cols.sort();
        cols.dedup();
        let name_w = self
            .scenarios
            .iter()
            .map(|s| s.len())
            .max()
            .unwrap_or(8)
            .max(8);
        let mut out = format!("{:<name_w$}  {:>6}", "scenario", "runs");
        for c in &cols {
            out.push_str(&format!("  {c:>w$}", w = c.len().max(5)));
        }
        out.push('\n');
        for s in &self.scenarios {
            let Some(m) = sum.get(s) else { continue };
            out.push_str(&format!("{s:<name_w$}  {:>6}", m.values().sum::<u64>()));
            for c in &cols {
                out.push_str(&format!(
                    "  {:>w$}",
                    m.get(c).copied().unwrap_or(0),
                    w = c.len().max(5)
                ));
            }
            out.push('\n');
        }
        out
    }

    /// What the `incomplete` runs left, in one line (empty when none ended so): how many,
    /// how many were still completable ([`crate::report::LeftOver::completable`]), and of
    /// those how many had their work opened by a removal of a crashed bot less than one
    /// livelock bound before the end ([`crate::report::LeftOver::opened_late`]). The
    /// others are work the controller gave up on though it had it within reach for longer.
    pub fn left_over_line(&self) -> String {
        let (mut incomplete, mut completable, mut late) = (0, 0, 0);
        for lo in self.runs.iter().filter_map(|r| r.left_over.as_ref()) {
            incomplete += 1;
            if lo["completable"] == true {
                completable += 1;
                late += u32::from(lo["opened_late"] == true);
            }
        }
        if incomplete == 0 {
            return String::new();
        }
        let after = if completable > 0 {
            format!(
                " ({late} opened by a removal within the livelock bound before the end, {} not)",
                completable - late
            )
        } else {
            String::new()
        };
        format!("incomplete runs: {incomplete}; still completable: {completable}{after}\n")
    }

    /// Each named rule's count summed over the runs, per scenario, as a text table (empty
    /// when the controller names no rules).
    pub fn rules_table(&self) -> String {
        let mut sums: BTreeMap<&str, BTreeMap<&str, u64>> = BTreeMap::new();
        for r in &self.runs {
            let row = sums.entry(r.scenario.as_str()).or_default();
            for (k, v) in &r.rules {
                *row.entry(k.as_str()).or_default() += v;
            }
        }
        let cols: Vec<&str> = {
            let mut c: Vec<&str> = sums.values().flat_map(|m| m.keys().copied()).collect();
            c.sort_unstable();
            c.dedup();
            c
        };
        if cols.is_empty() {
            return String::new();
        }
        let name_w = self
            .scenarios
            .iter()
            .map(|s| s.len())
            .max()
            .unwrap_or(8)
            .max(8);
        let mut out = format!("{:<name_w$}", "rules");
        for c in &cols {
            out.push_str(&format!("  {c:>w$}", w = c.len()));
        }
        out.push('\n');
        for s in &self.scenarios {
            let Some(m) = sums.get(s.as_str()) else {
                continue;
            };
            out.push_str(&format!("{s:<name_w$}"));
            for c in &cols {
                let v = m.get(c).copied().unwrap_or(0);
                out.push_str(&format!("  {v:>w$}", w = c.len()));
            }
            out.push('\n');
        }
        out
    }

    /// The report as pretty JSON (the `--json-report` file).
    pub fn to_json(&self) -> String {
        let mut v = serde_json::to_value(self).expect("reports serialize");
        let summary: BTreeMap<_, _> = self.summary();
        v["summary"] = serde_json::to_value(summary).expect("summaries serialize");
        let mut s = serde_json::to_string_pretty(&v).expect("JSON");
        s.push('\n');
        s
    }

    /// Reads a report written by [`Report::to_json`], refusing other formats and versions.
    pub fn from_json(text: &str) -> Result<Report, String> {
        let r: Report =
            serde_json::from_str(text).map_err(|e| format!("not a swarmcheck report: {e}"))?;
        if r.format != REPORT_FORMAT {
            return Err(format!("not a swarmcheck report (format {:?})", r.format));
        }
        if r.version != 1 {
            return Err(format!(
                "report version {} is not supported (this swarmcheck reads 1)",
                r.version
            ));
        }
        Ok(r)
    }

    /// JUnit XML: one test suite per scenario, one test case per run; failing runs carry a
    /// `<failure>` with the outcome and detail.
    pub fn to_junit(&self) -> String {
        let esc = |s: &str| {
            s.replace('&', "&amp;")
                .replace('<', "&lt;")
                .replace('>', "&gt;")
                .replace('"', "&quot;")
                .replace('\'', "&apos;")
        };
        let mut out = String::from("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n");
        out.push_str(&format!(
            "<testsuites name=\"swarmcheck\" tests=\"{}\" failures=\"{}\">\n",
            self.runs.len(),
            self.failures()
        ));
        for s in &self.scenarios {
            let runs: Vec<&RunResult> = self.runs.iter().filter(|r| &r.scenario == s).collect();
            let fails = runs.iter().filter(|r| r.failed()).count();
            out.push_str(&format!(
                "  <testsuite name=\"{}\" tests=\"{}\" failures=\"{fails}\">\n",
                esc(s),
                runs.len()
            ));
            for r in runs {
                out.push_str(&format!(
                    "    <testcase classname=\"{}\" name=\"seed {}\"",
                    esc(s),
                    r.seed
                ));
                if r.failed() {
                    out.push_str(">\n");
                    let body = format!(
                        "{} at tick {}; trace {}",
                        r.detail.as_deref().unwrap_or(""),
                        r.ticks.saturating_sub(1),
                        r.trace.as_deref().unwrap_or("-")
                    );
                    out.push_str(&format!(
                        "      <failure type=\"{}\" message=\"{}\">{}</failure>\n",
                        esc(&r.outcome),
                        esc(&r.label()),
                        esc(&body)
                    ));
                    out.push_str("    </testcase>\n");
                } else {
                    out.push_str("/>\n");
                }
            }
            out.push_str("  </testsuite>\n");
        }
        out.push_str("</testsuites>\n");
        out
    }
}

/// Merges shard reports of one campaign: the settings must agree; runs are united, in
/// (scenario, seed) order; a run in two reports must have the same result in both.
pub fn merge(reports: &[Report]) -> Result<Report, String> {
    let first = reports.first().ok_or("nothing to merge")?;
    let same = |r: &Report| {
        r.controller == first.controller
            && r.schedule == first.schedule
            && r.faults == first.faults
            && r.check == first.check
            && r.scenarios == first.scenarios
            && r.seeds == first.seeds
    };
    if let Some(i) = reports.iter().position(|r| !same(r)) {
        return Err(format!(
            "report {} is from a different campaign than report 1",
            i + 1
        ));
    }
    let order: BTreeMap<&String, usize> = first
        .scenarios
        .iter()
        .enumerate()
        .map(|(i, s)| (s, i))
        .collect();
    let mut runs: BTreeMap<(usize, u64), RunResult> = BTreeMap::new();
    for r in reports {
        for run in &r.runs {
            let key = (
                *order
                    .get(&run.scenario)
                    .ok_or_else(|| format!("run of unknown scenario {}", run.scenario))?,
                run.seed,
            );
            if let Some(prev) = runs.get(&key) {
                if prev != run {
                    return Err(format!(
                        "{} seed {} has different results in two reports",
                        run.scenario, run.seed
                    ));
                }
            }
            runs.insert(key, run.clone());
        }
    }
    Ok(Report {
        shard: "all".into(),
        runs: runs.into_values().collect(),
        ..first.clone()
    })
}

/// One run of a campaign; a failing run is recorded ([`trace::record_failing`]), saved to
/// the corpus and returned.
pub fn run_one<C: Controller>(
    ctrl: &C,
    c: &Campaign,
    name: &str,
    scenario: &Scenario,
    seed: u64,
) -> Result<(RunResult, Option<Trace>), String> {
    let livelock = scenario.bounds.livelock_ticks;
    schedule::by_name(&c.schedule, seed, livelock)?;
    let sched = || schedule::by_name(&c.schedule, seed, livelock).expect("parsed above");
    let faults = c.plan(scenario, seed);
    let (st, t) = trace::record_failing(ctrl, scenario, &sched, faults, seed, c.check)?;
    let saved = match &t {
        Some(t) => {
            let p = trace::save_to_corpus(t, &c.corpus)
                .map_err(|e| format!("{}: cannot save a trace: {e}", c.corpus.display()))?;
            p.file_name().map(|f| f.to_string_lossy().into_owned())
        }
        None => None,
    };
    let outcome = st.outcome.clone().unwrap_or(Outcome::Timeout);
    let (invariant, detail, left_over) = match &outcome {
        Outcome::Violation {
            invariant, detail, ..
        } => (Some(invariant.clone()), Some(detail.clone()), None),
        Outcome::Deadlock { detail, .. } => (None, Some(detail.clone()), None),
        Outcome::Incomplete => {
            let lo = crate::report::LeftOver::of(&st);
            (None, Some(lo.line()), Some(lo.json()))
        }
        _ => (None, None, None),
    };
    let r = RunResult {
        scenario: name.to_string(),
        seed,
        outcome: outcome.name().to_string(),
        invariant,
        ticks: st.tick,
        placed: u64::from(st.world.placed()),
        targets: scenario.arena.targets().len() as u64,
        detail,
        trace: saved,
        rules: ctrl
            .tally_names()
            .iter()
            .zip(st.totals().tally)
            .map(|(n, v)| (n.to_string(), v))
            .collect(),
        left_over,
    };
    Ok((r, t))
}

/// What became of a campaign: the report of every finished run (all of them unless it
/// stopped), and why it stopped early, if it did.
#[derive(Debug)]
pub struct CampaignRun {
    /// The report of every finished run.
    pub report: Report,
    /// Runs taken from the journal rather than run again.
    pub resumed: usize,
    /// The error that stopped the campaign (a full disk, an unwritable corpus).
    pub stopped: Option<String>,
}

/// Runs a whole campaign on `jobs` threads. `progress` is told after each finished run.
pub fn run_campaign<C: Controller>(
    ctrl: &C,
    c: &Campaign,
    jobs: usize,
    progress: &(dyn Fn() + Sync),
) -> Result<Report, String> {
    let run = run_campaign_journaled(ctrl, c, jobs, progress, None, BTreeMap::new())?;
    match run.stopped {
        Some(e) => Err(e),
        None => Ok(run.report),
    }
}

/// Runs the campaign's runs not in `done`, streaming the work list, appending each
/// finished run to `journal`; stops at the first run that cannot be saved or journaled
/// (the runs already finished are kept). The report holds `done` and the new runs in
/// (scenario, seed) order, so it does not depend on `jobs` or on how often it resumed.
pub fn run_campaign_journaled<C: Controller>(
    ctrl: &C,
    c: &Campaign,
    jobs: usize,
    progress: &(dyn Fn() + Sync),
    journal: Option<&mut journal::Journal>,
    done: BTreeMap<(usize, u64), RunResult>,
) -> Result<CampaignRun, String> {
    use rayon::prelude::*;
    use std::sync::Mutex;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.max(1))
        .build()
        .map_err(|e| e.to_string())?;
    let resumed = done.len();
    if let Some(j) = &journal {
        same_build(ctrl, c, &done, &j.path)?;
    }
    let results = Mutex::new(done);
    let journal = journal.map(Mutex::new);
    let stop = Mutex::new(None::<String>);
    {
        let todo = c
            .work()
            .filter(|k| !results.lock().expect("lock").contains_key(k));
        let finish = |key: (usize, u64)| -> Result<(), ()> {
            let (i, seed) = key;
            let (name, s) = &c.scenarios[i];
            let fail = |e: String| {
                stop.lock().expect("lock").get_or_insert(e);
            };
            let r = match run_one(ctrl, c, name, s, seed) {
                Ok((r, _)) => r,
                Err(e) => {
                    fail(e);
                    return Err(());
                }
            };
            if let Some(j) = &journal {
                let mut j = j.lock().expect("lock");
                if let Err(e) = j.append(&r) {
                    fail(format!(
                        "{}: cannot write the journal: {e}",
                        j.path.display()
                    ));
                    return Err(());
                }
            }
            results.lock().expect("lock").insert(key, r);
            progress();
            Ok(())
        };
        let _ = pool.install(|| todo.par_bridge().try_for_each(finish));
    }
    if let Some(j) = journal {
        let j = j.into_inner().expect("lock");
        if let Err(e) = j.sync() {
            stop.lock().expect("lock").get_or_insert(format!(
                "{}: cannot sync the journal: {e}",
                j.path.display()
            ));
        }
    }
    Ok(CampaignRun {
        report: Report {
            format: REPORT_FORMAT.into(),
            version: 1,
            controller: ctrl.spec(),
            schedule: c.schedule.clone(),
            faults: c.faults_label(),
            check: c.check,
            scenarios: c.scenarios.iter().map(|(n, _)| n.clone()).collect(),
            seeds: [c.seeds.start, c.seeds.end],
            shard: c.shard_label(),
            runs: results.into_inner().expect("lock").into_values().collect(),
        },
        resumed,
        stopped: stop.into_inner().expect("lock"),
    })
}

/// Whether this build makes the runs a journal holds: the header names the settings and the
/// scenarios' contents, not the controller's code, and a journal left by an older build
/// would otherwise be resumed and mixed silently into a report of this one. Up to three
/// finished runs (the first, the middle and the last by scenario and seed) are run again
/// and must come out as journaled, to the rule counts; a change of behaviour that leaves
/// all three alike goes unnoticed, one that leaves any of them different is refused
/// before any new run is made.
fn same_build<C: Controller>(
    ctrl: &C,
    c: &Campaign,
    done: &BTreeMap<(usize, u64), RunResult>,
    journal: &Path,
) -> Result<(), String> {
    let keys: Vec<_> = done.keys().collect();
    let mut picks = vec![0, keys.len() / 2, keys.len().saturating_sub(1)];
    picks.dedup();
    for &i in picks.iter().filter(|&&i| i < keys.len()) {
        let key @ &(sc, seed) = keys[i];
        let (name, s) = &c.scenarios[sc];
        let (now, _) = run_one(ctrl, c, name, s, seed)?;
        let then = &done[key];
        if &now != then {
            return Err(format!(
                "{}: the journal was written by another build: {name} seed {seed} was {} after {} ticks there and is {} after {} ticks now (or differs in its rule counts); delete the journal, or use another --corpus, to start afresh",
                journal.display(),
                then.outcome,
                then.ticks,
                now.outcome,
                now.ticks
            ));
        }
    }
    Ok(())
}

/// `A..B` (half-open, as in Rust).
pub fn parse_seeds(s: &str) -> Result<std::ops::Range<u64>, String> {
    let bad = || format!("bad --seeds {s:?}: expected A..B with A < B, half-open as in Rust");
    let (a, b) = s.split_once("..").ok_or_else(bad)?;
    let (a, b): (u64, u64) = (a.parse().map_err(|_| bad())?, b.parse().map_err(|_| bad())?);
    if a >= b { Err(bad()) } else { Ok(a..b) }
}

/// `I/N` with `1 ≤ I ≤ N`.
pub fn parse_shard(s: &str) -> Result<(u64, u64), String> {
    let bad = || format!("bad --shard {s:?}: expected I/N with 1 <= I <= N");
    let (i, n) = s.split_once('/').ok_or_else(bad)?;
    let (i, n): (u64, u64) = (i.parse().map_err(|_| bad())?, n.parse().map_err(|_| bad())?);
    if i == 0 || n == 0 || i > n {
        Err(bad())
    } else {
        Ok((i, n))
    }
}

/// The environment variables `--shard auto` reads, in the order it tries them: a pair is
/// used when its index is set. Indices are as each system numbers them; the result is
/// [`parse_shard`]'s `(I, N)` with `I` from 1.
///
/// | system | index | count |
/// |---|---|---|
/// | any (CI matrix, scripts) | `SWARMCHECK_SHARD_INDEX` (from 1) | `SWARMCHECK_SHARD_COUNT` |
/// | Slurm array job | `SLURM_ARRAY_TASK_ID` (less `SLURM_ARRAY_TASK_MIN`, default 0) | `SLURM_ARRAY_TASK_COUNT` |
/// | Kubernetes Indexed Job | `JOB_COMPLETION_INDEX` (from 0) | `SWARMCHECK_SHARD_COUNT` (set it to `.spec.completions`) |
/// | GitLab CI `parallel:` | `CI_NODE_INDEX` (from 1) | `CI_NODE_TOTAL` |
pub const SHARD_ENV: &[(&str, &str)] = &[
    ("SWARMCHECK_SHARD_INDEX", "SWARMCHECK_SHARD_COUNT"),
    ("SLURM_ARRAY_TASK_ID", "SLURM_ARRAY_TASK_COUNT"),
    ("JOB_COMPLETION_INDEX", "SWARMCHECK_SHARD_COUNT"),
    ("CI_NODE_INDEX", "CI_NODE_TOTAL"),
];

/// The shard of this process from its environment (`--shard auto`; see [`SHARD_ENV`]).
/// `get` reads a variable, so tests need not touch the process's environment.
pub fn shard_from_env(get: impl Fn(&str) -> Option<String>) -> Result<(u64, u64), String> {
    let num = |k: &str| -> Result<Option<u64>, String> {
        match get(k) {
            None => Ok(None),
            Some(v) => v
                .trim()
                .parse::<u64>()
                .map(Some)
                .map_err(|_| format!("--shard auto: {k}={v:?} is not a whole number")),
        }
    };
    for &(index, count) in SHARD_ENV {
        let Some(i) = num(index)? else { continue };
        let n = num(count)?.ok_or_else(|| {
            format!("--shard auto: {index} is set but {count} (the number of shards) is not")
        })?;
        let from_one = match index {
            "SWARMCHECK_SHARD_INDEX" | "CI_NODE_INDEX" => i,
            "SLURM_ARRAY_TASK_ID" => {
                let min = num("SLURM_ARRAY_TASK_MIN")?.unwrap_or(0);
                i.checked_sub(min).ok_or_else(|| {
                    format!(
                        "--shard auto: SLURM_ARRAY_TASK_ID={i} is below SLURM_ARRAY_TASK_MIN={min}"
                    )
                })? + 1
            }
            _ => i + 1,
        };
        if n == 0 || from_one == 0 || from_one > n {
            return Err(format!(
                "--shard auto: {index}={i} and {count}={n} do not name a shard (shard {from_one} of {n})"
            ));
        }
        return Ok((from_one, n));
    }
    let names: Vec<&str> = SHARD_ENV.iter().map(|(i, _)| *i).collect();
    Err(format!(
        "--shard auto: no shard index in the environment (looked for {})",
        names.join(", ")
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shards_from_each_system() {
        let env = |pairs: &'static [(&'static str, &'static str)]| {
            move |k: &str| {
                pairs
                    .iter()
                    .find(|(n, _)| *n == k)
                    .map(|(_, v)| v.to_string())
            }
        };
        assert_eq!(
            shard_from_env(env(&[
                ("SWARMCHECK_SHARD_INDEX", "2"),
                ("SWARMCHECK_SHARD_COUNT", "4")
            ])),
            Ok((2, 4))
        );
        assert_eq!(
            shard_from_env(env(&[
                ("SLURM_ARRAY_TASK_ID", "0"),
                ("SLURM_ARRAY_TASK_COUNT", "4")
            ])),
            Ok((1, 4))
        );
        assert_eq!(
            shard_from_env(env(&[
                ("SLURM_ARRAY_TASK_ID", "7"),
                ("SLURM_ARRAY_TASK_MIN", "4"),
                ("SLURM_ARRAY_TASK_COUNT", "4")
            ])),
            Ok((4, 4))
        );
        assert_eq!(
            shard_from_env(env(&[
                ("JOB_COMPLETION_INDEX", "3"),
                ("SWARMCHECK_SHARD_COUNT", "4")
            ])),
            Ok((4, 4))
        );
        assert_eq!(
            shard_from_env(env(&[("CI_NODE_INDEX", "1"), ("CI_NODE_TOTAL", "3")])),
            Ok((1, 3))
        );
        assert!(
            shard_from_env(env(&[
                ("JOB_COMPLETION_INDEX", "4"),
                ("SWARMCHECK_SHARD_COUNT", "4")
            ]))
            .is_err()
        );
        assert!(
            shard_from_env(env(&[("JOB_COMPLETION_INDEX", "1")]))
                .unwrap_err()
                .contains("SWARMCHECK_SHARD_COUNT")
        );
        assert!(
            shard_from_env(env(&[("CI_NODE_INDEX", "x"), ("CI_NODE_TOTAL", "3")]))
                .unwrap_err()
                .contains("\"x\"")
        );
        assert!(
            shard_from_env(env(&[]))
                .unwrap_err()
                .contains("no shard index")
        );
    }

    #[test]
    fn shards_partition_the_seeds() {
        let mut c = Campaign {
            scenarios: vec![],
            seeds: 5..105,
            shard: (1, 1),
            schedule: "shuffle".into(),
            faults: vec![],
            random_faults_ppm: 0,
            random_fault_kinds: crate::fault::ALL_KINDS,
            check: CheckMode::Fast,
            corpus: PathBuf::from("unused"),
        };
        let all: Vec<u64> = c.shard_seeds().collect();
        assert_eq!(c.shard_len(), 100);
        let mut union = Vec::new();
        for i in 1..=3 {
            c.shard = (i, 3);
            union.extend(c.shard_seeds());
            assert_eq!(c.shard_len(), c.shard_seeds().count() as u64);
        }
        union.sort_unstable();
        assert_eq!(union, all);
        assert_eq!(all, (5..105).collect::<Vec<_>>());
        // A huge range is streamed, not listed.
        c.seeds = 0..u64::MAX;
        c.shard = (2, 2);
        assert_eq!(c.shard_len(), u64::MAX / 2);
        assert_eq!(c.shard_seeds().take(3).collect::<Vec<_>>(), vec![1, 3, 5]);
        c.seeds = 0..1;
        assert_eq!((c.shard_len(), c.shard_seeds().count()), (0, 0));
    }

    #[test]
    fn parses_seeds_and_shards() {
        assert_eq!(parse_seeds("0..10"), Ok(0..10));
        assert!(parse_seeds("10..10").is_err() && parse_seeds("3").is_err());
        assert_eq!(parse_shard("2/3"), Ok((2, 3)));
        assert!(parse_shard("0/3").is_err() && parse_shard("4/3").is_err());
    }
}
