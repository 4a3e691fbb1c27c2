//! The controllers a binary offers, by name.
//!
//! Every command that runs a controller is generic over [`Controller`], but a command line
//! names its controller at run time, and traces record it as a spec string. A [`Registry`]
//! bridges the two: each entry parses a spec of its family into a controller and hands it
//! back type-erased as a [`DynController`], which runs any of the generic library
//! operations for it. So a crate with its own controller gets the whole command line in a
//! few lines:
//!
//! ```no_run
//! use swarmcheck::registry::Registry;
//! # use swarmcheck::Paper as MyController;
//! fn main() {
//!     let controllers = Registry::builtin().with("mine", |_spec: &str| Ok(MyController::DEFAULT));
//!     std::process::exit(swarmcheck::cli::main_with(&controllers));
//! }
//! ```
//!
//! Adding a built-in controller is one [`Registry::with`] line in [`Registry::builtin`].

use crate::controller::{Baseline, Controller, Paper};
use crate::engine::{Outcome, Sim};
use crate::explore::{Campaign, CampaignRun, RunResult, journal::Journal};
use crate::fault::FaultPlan;
use crate::oracle::CheckMode;
use crate::report::RunRecord;
use crate::scenario::Scenario;
use crate::schedule::Schedule;
use crate::trace::Trace;
use crate::trace::replay::ReplayReport;
use std::collections::BTreeMap;

/// What an ordinary simulation (no recording) came to: enough for outcome tables.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Simulated {
    /// How the run ended.
    pub outcome: Outcome,
    /// Ticks run.
    pub ticks: u64,
    /// The controller's named counters, in its order, summed over the bots.
    pub rules: Vec<(&'static str, u64)>,
}

/// A controller with its type erased: every generic operation the command line runs, for
/// one concrete controller. Built by a [`Registry`]; implemented for every [`Controller`].
pub trait DynController: Send + Sync {
    /// The spec, as traces record it ([`Controller::spec`]).
    fn spec(&self) -> String;
    /// The names of its counters ([`Controller::tally_names`]).
    fn tally_names(&self) -> &'static [&'static str];
    /// Runs a scenario, recording it always or only if it fails
    /// ([`crate::report::record_run`]); `on_picture` gets the picture after every tick `t`
    /// for which `draw(t)` holds. `draw` is asked at every tick of the re-run that records
    /// a failed run too (it may move a progress bar), which draws no pictures.
    #[allow(clippy::too_many_arguments)]
    fn record_run(
        &self,
        scenario: &Scenario,
        schedule: &dyn Fn() -> Box<dyn Schedule>,
        faults: FaultPlan,
        seed: u64,
        check: CheckMode,
        always: bool,
        draw: &dyn Fn(u64) -> bool,
        on_picture: &mut dyn FnMut(String),
    ) -> RunRecord;
    /// Runs without recording ([`Sim::run`]).
    fn simulate(
        &self,
        scenario: &Scenario,
        schedule: Box<dyn Schedule>,
        faults: FaultPlan,
        seed: u64,
    ) -> Simulated;
    /// Runs a campaign ([`crate::explore::run_campaign_journaled`]).
    fn campaign(
        &self,
        campaign: &Campaign,
        jobs: usize,
        progress: &(dyn Fn() + Sync),
        journal: Option<&mut Journal>,
        done: BTreeMap<(usize, u64), RunResult>,
    ) -> Result<CampaignRun, String>;
    /// Replays a trace ([`crate::trace::replay::replay`]); `on_picture` gets the re-run
    /// picture after every tick `t` for which `draw(t)` holds.
    fn replay(
        &self,
        trace: &Trace,
        draw: &dyn Fn(u64) -> bool,
        on_picture: &mut dyn FnMut(String),
    ) -> ReplayReport;
    /// Shrinks a failing trace ([`crate::explore::shrink::shrink_observed`]).
    fn shrink(
        &self,
        trace: &Trace,
        budget: u64,
        progress: &dyn Fn(u64),
    ) -> Result<crate::explore::shrink::Shrunk, String>;
    /// Benchmarks on one scenario ([`crate::analysis::bench::bench_controller`]).
    #[cfg(feature = "analysis")]
    fn bench(
        &self,
        scenario: &Scenario,
        bots: &[u32],
        seeds: u64,
        progress: &(dyn Fn() + Sync),
    ) -> Result<crate::analysis::bench::ControllerBench, String>;
    /// Explores every schedule of a small world ([`crate::verify::verify`]).
    fn verify(&self, scenario: &Scenario, cfg: &crate::verify::Config) -> crate::verify::Report;
}

struct Erased<C>(C);

impl<C: Controller + Send> DynController for Erased<C> {
    fn spec(&self) -> String {
        self.0.spec()
    }
    fn tally_names(&self) -> &'static [&'static str] {
        self.0.tally_names()
    }
    fn record_run(
        &self,
        scenario: &Scenario,
        schedule: &dyn Fn() -> Box<dyn Schedule>,
        faults: FaultPlan,
        seed: u64,
        check: CheckMode,
        always: bool,
        draw: &dyn Fn(u64) -> bool,
        on_picture: &mut dyn FnMut(String),
    ) -> RunRecord {
        // `draw` also moves the progress bar, so it is asked on the re-run too.
        let on_tick = |st: &crate::engine::State<C::Memory>, again: bool| {
            if draw(st.tick - 1) && st.outcome.is_none() && !again {
                on_picture(crate::report::state_picture(st));
            }
        };
        crate::report::record_run(
            &self.0, scenario, schedule, faults, seed, check, always, on_tick,
        )
    }
    fn simulate(
        &self,
        scenario: &Scenario,
        schedule: Box<dyn Schedule>,
        faults: FaultPlan,
        seed: u64,
    ) -> Simulated {
        let mut sim = Sim::new(&self.0, scenario, schedule, faults, seed);
        let outcome = sim.run(|_, _| {}).clone();
        let t = sim.state.totals();
        Simulated {
            outcome,
            ticks: sim.state.tick,
            rules: self
                .0
                .tally_names()
                .iter()
                .zip(t.tally)
                .map(|(&n, v)| (n, v))
                .collect(),
        }
    }
    fn campaign(
        &self,
        campaign: &Campaign,
        jobs: usize,
        progress: &(dyn Fn() + Sync),
        journal: Option<&mut Journal>,
        done: BTreeMap<(usize, u64), RunResult>,
    ) -> Result<CampaignRun, String> {
        crate::explore::run_campaign_journaled(&self.0, campaign, jobs, progress, journal, done)
    }
    fn replay(
        &self,
        trace: &Trace,
        draw: &dyn Fn(u64) -> bool,
        on_picture: &mut dyn FnMut(String),
    ) -> ReplayReport {
        crate::trace::replay::replay(&self.0, trace, |st| {
            if draw(st.tick - 1) {
                on_picture(crate::report::state_picture(st));
            }
        })
    }
    fn shrink(
        &self,
        trace: &Trace,
        budget: u64,
        progress: &dyn Fn(u64),
    ) -> Result<crate::explore::shrink::Shrunk, String> {
        crate::explore::shrink::shrink_observed(&self.0, trace, budget, progress)
    }
    #[cfg(feature = "analysis")]
    fn bench(
        &self,
        scenario: &Scenario,
        bots: &[u32],
        seeds: u64,
        progress: &(dyn Fn() + Sync),
    ) -> Result<crate::analysis::bench::ControllerBench, String> {
        crate::analysis::bench::bench_controller_observed(&self.0, scenario, bots, seeds, progress)
    }
    fn verify(&self, scenario: &Scenario, cfg: &crate::verify::Config) -> crate::verify::Report {
        crate::verify::verify(&self.0, scenario, cfg)
    }
}

/// Parses a spec of one family into a type-erased controller.
type Parser = Box<dyn Fn(&str) -> Result<Box<dyn DynController>, String> + Send + Sync>;

struct Entry {
    family: String,
    parse: Parser,
}

/// The controllers a binary offers, by family name: the part of a spec before any `:`
/// (`paper` in `paper:give-way=off`). Entries keep the order they were added in, which is
/// the order help and messages list them in.
#[derive(Default)]
pub struct Registry {
    entries: Vec<Entry>,
}

impl Registry {
    /// No controllers at all: for a binary that offers only its own.
    pub fn new() -> Self {
        Registry::default()
    }

    /// The controllers this crate ships: `paper`, `paper-literal`, `raster`,
    /// `random-order`.
    pub fn builtin() -> Self {
        fn paper(spec: &str) -> Result<Paper, String> {
            Paper::parse(spec)
                .unwrap_or_else(|| Err("not a paper spec".into()))
                .map_err(|e| format!("controller {spec:?}: {e}"))
        }
        fn plain<C: Copy>(c: C) -> impl Fn(&str) -> Result<C, String> {
            move |spec: &str| match spec.split_once(':') {
                None => Ok(c),
                Some((name, _)) => Err(format!("controller {spec:?}: {name} takes no options")),
            }
        }
        Registry::new()
            .with("paper", paper)
            .with("paper-literal", paper)
            .with("raster", plain(Baseline::Raster))
            .with("random-order", plain(Baseline::RandomOrder))
            .with("safe", plain(crate::controller::Safe))
    }

    /// Adds (or replaces) the family `family`: `parse` gets the whole spec (`family` or
    /// `family:options`) and returns the controller or a one-line reason.
    pub fn with<C, F>(mut self, family: &str, parse: F) -> Self
    where
        C: Controller + Send + 'static,
        F: Fn(&str) -> Result<C, String> + Send + Sync + 'static,
    {
        let entry = Entry {
            family: family.to_string(),
            parse: Box::new(move |spec| {
                parse(spec).map(|c| Box::new(Erased(c)) as Box<dyn DynController>)
            }),
        };
        match self.entries.iter_mut().find(|e| e.family == family) {
            Some(e) => *e = entry,
            None => self.entries.push(entry),
        }
        self
    }

    /// The family names, in order.
    pub fn families(&self) -> Vec<&str> {
        self.entries.iter().map(|e| e.family.as_str()).collect()
    }

    /// Whether a spec names a family this registry offers (its options unchecked).
    pub fn knows(&self, spec: &str) -> bool {
        let family = spec.split_once(':').map_or(spec, |(f, _)| f);
        self.entries.iter().any(|e| e.family == family)
    }

    /// The controller a spec names, or why not (one line).
    pub fn get(&self, spec: &str) -> Result<Box<dyn DynController>, String> {
        let family = spec.split_once(':').map_or(spec, |(f, _)| f);
        match self.entries.iter().find(|e| e.family == family) {
            Some(e) => (e.parse)(spec),
            None => Err(format!(
                "unknown controller {spec:?}: expected {}",
                self.expected()
            )),
        }
    }

    /// The families as a message lists them: `a, b or c`.
    pub fn expected(&self) -> String {
        let f = self.families();
        match f.split_last() {
            None => "none (this binary registers no controller)".into(),
            Some((last, [])) => last.to_string(),
            Some((last, rest)) => format!("{} or {last}", rest.join(", ")),
        }
    }
}
