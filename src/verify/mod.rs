//! `swarmcheck verify`: exhaustive, bounded exploration of every schedule (and, with
//! `--faults K`, every placement of up to K fault events) of a small world.
//!
//! - [`model`]: the state space: nodes, decisions, successors and the canonical key;
//! - [`checker`]: the breadth-first and depth-first searches;
//! - [`reduce`]: the symmetry and partial-order reductions, with their soundness arguments;
//! - [`report`]: verdicts, coverage, figures, the counterexample trace, JSON and text;
//! - [`ant`]: a test controller equivariant under the grid's symmetries.
//!
//! Why a checker of its own rather than stateright 0.31: see `docs/VERIFY.md`.

pub mod ant;
pub mod checker;
pub mod explore;
pub mod model;
pub mod reduce;
pub mod report;

use crate::controller::Controller;
use crate::engine::State;
use crate::oracle::CheckMode;
use crate::scenario::Scenario;
pub use model::{FaultKinds, ScheduleSpace};
pub use report::{Report, Verdict};

/// Everything a verification run is asked to do (the scenario carries the bots, radius
/// and tick bound).
#[derive(Clone, Debug)]
pub struct Config {
    /// The orders a tick may have.
    pub schedule: ScheduleSpace,
    /// Fault events to place, at most.
    pub faults: u32,
    /// Which kinds of fault events (`--fault-kinds`; all by default).
    pub fault_kinds: model::FaultKinds,
    /// Reduce by bot symmetry (where the controller is identity-free).
    pub symmetry: bool,
    /// Reduce by the arena's rotations and reflections (where the controller declares
    /// itself equivariant under them).
    pub grid: bool,
    /// Partial-order reduction within a tick.
    pub por: bool,
    /// Depth-first search.
    pub dfs: bool,
    /// Threads per breadth-first level.
    pub threads: usize,
    /// Stop (inconclusive) after this many states.
    pub max_states: u64,
    /// Stop (inconclusive) once the search is estimated to hold more than this many bytes
    /// (see [`checker::Params::memory_limit`]); default 4 GiB, as `--memory-limit`.
    pub memory_limit: u64,
    /// How drops are judged.
    pub check: CheckMode,
    /// The seed of the controllers' memories (their random streams).
    pub seed: u64,
    /// Keep the sorted list of reached keys in the report (for the equivalence tests).
    pub collect_keys: bool,
    /// Record the explored graph and write it as a page (`Report::explore_html`).
    pub explore: bool,
    /// Count a reachable `incomplete` end (every bot finished, crashed or removed, work
    /// left) as a failure (see [`checker::Params::fail_incomplete`]).
    pub fail_incomplete: bool,
    /// Say on standard error how far the search is (see [`checker::Params::progress`]).
    pub progress: bool,
}

impl Default for Config {
    fn default() -> Self {
        Config {
            schedule: ScheduleSpace::Permutations,
            faults: 0,
            fault_kinds: model::FaultKinds::ALL,
            symmetry: false,
            grid: false,
            por: false,
            dfs: false,
            threads: 1,
            max_states: 50_000_000,
            memory_limit: crate::limits::DEFAULT_MEMORY_LIMIT,
            check: CheckMode::Fast,
            seed: 0,
            collect_keys: false,
            explore: false,
            fail_incomplete: false,
            progress: false,
        }
    }
}

/// The largest bot count for which the symmetry reduction is sound (see [`reduce`]).
pub const SYMMETRY_MAX_BOTS: usize = 3;

/// Verifies `scenario` (up to its `max_ticks`) with `ctrl`.
pub fn verify<C: Controller>(ctrl: &C, scenario: &Scenario, cfg: &Config) -> Report {
    let started = std::time::Instant::now();
    let mut notes = Vec::new();
    let mut symmetric = cfg.symmetry;
    if symmetric && !ctrl.identity_free() {
        notes.push(format!(
            "symmetry off: controller {} does not declare its decisions free of bot identity",
            ctrl.spec()
        ));
        symmetric = false;
    }
    if symmetric && scenario.starts.len() > SYMMETRY_MAX_BOTS {
        notes.push(format!(
            "symmetry off: sound only up to {SYMMETRY_MAX_BOTS} bots (one wait-for cycle at most)"
        ));
        symmetric = false;
    }
    let mut grid = Vec::new();
    if cfg.grid {
        if !ctrl.grid_equivariant() {
            notes.push(format!(
                "grid symmetry off: controller {} does not declare itself equivariant under the grid's rotations and reflections",
                ctrl.spec()
            ));
        } else {
            grid = model::arena_symmetries(&scenario.arena);
            if grid.is_empty() {
                notes.push(
                    "grid symmetry: the arena has no rotation or reflection onto itself".into(),
                );
            }
        }
    }
    let canon = model::Canon {
        bots: symmetric,
        grid,
    };
    let collect = if cfg.collect_keys && canon.is_trivial() {
        let g = model::arena_symmetries(&scenario.arena);
        vec![
            model::Canon::bots(),
            model::Canon {
                bots: false,
                grid: g.clone(),
            },
            model::Canon {
                bots: true,
                grid: g,
            },
        ]
    } else {
        Vec::new()
    };
    let init = model::Node {
        state: Box::new(State::new(ctrl, scenario, cfg.seed)),
        faults_left: cfg.faults,
    };
    let root_sound = crate::oracle::full_check(&*init.state, None).is_none();
    let params = checker::Params {
        space: model::Space {
            schedule: cfg.schedule,
            por: cfg.por,
            check: cfg.check,
            kinds: cfg.fault_kinds,
            root_sound,
        },
        canon,
        collect,
        dfs: cfg.dfs,
        threads: cfg.threads,
        max_states: cfg.max_states,
        collect_keys: cfg.collect_keys,
        explore: cfg.explore,
        memory_limit: cfg.memory_limit,
        state_bytes: crate::limits::verify_state_bytes(scenario),
        fail_incomplete: cfg.fail_incomplete,
        progress: cfg.progress,
    };
    let search = checker::search(ctrl, init, &params);
    if let Some(est) = search.hit_memory_limit {
        notes.push(format!(
            "stopped at the memory limit: the search was estimated to hold {}, over the limit of {} (raise it with --memory-limit, or search depth-first with --dfs)",
            crate::limits::show(est.into()),
            crate::limits::show(cfg.memory_limit.into())
        ));
    }
    let secs = started.elapsed().as_secs_f64();
    report::build(ctrl, scenario, cfg, &params, search, secs, notes)
}
