//! Heap use, counted by a global allocator of this test binary alone: the memory estimate
//! that `run` and `check` hold scenarios to (`limits::run_bytes`) must err on the high side
//! for every built-in controller, or a scenario it accepts can still abort the process on
//! a failed allocation.

use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::Mutex;
use std::sync::atomic::{AtomicUsize, Ordering};

use swarmcheck::controller::{Baseline, Controller, Paper, Safe};
use swarmcheck::fault::FaultPlan;
use swarmcheck::schedule::Shuffle;
use swarmcheck::{Scenario, Sim};

struct Counting;

static NOW: AtomicUsize = AtomicUsize::new(0);
static PEAK: AtomicUsize = AtomicUsize::new(0);
static CALLS: AtomicUsize = AtomicUsize::new(0);

/// One allocation call that adds `grow` bytes to the heap.
fn grew(grow: usize) {
    CALLS.fetch_add(1, Ordering::Relaxed);
    let now = NOW.fetch_add(grow, Ordering::Relaxed) + grow;
    PEAK.fetch_max(now, Ordering::Relaxed);
}

// SAFETY: every call is forwarded to the system allocator unchanged; the counters only
// observe sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        grew(l.size());
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        grew(l.size());
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        NOW.fetch_sub(l.size(), Ordering::Relaxed);
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        if new >= l.size() {
            grew(new - l.size());
        } else {
            CALLS.fetch_add(1, Ordering::Relaxed);
            NOW.fetch_sub(l.size() - new, Ordering::Relaxed);
        }
        unsafe { System.realloc(p, l, new) }
    }
}

#[global_allocator]
static COUNTING: Counting = Counting;

/// The counters are global: tests that read them take turns.
static TURN: Mutex<()> = Mutex::new(());

/// A filled square of side `n` with `bots` bots.
fn square(n: u32, bots: u32, max_ticks: u64) -> Scenario {
    let m = n - 1;
    let text = format!(
        "name = \"square-{n}\"\nbots = {bots}\nmax_ticks = {max_ticks}\n[shape]\npolygon = [[0,0],[{m},0],[{m},{m}],[0,{m}]]\n"
    );
    Scenario::from_toml(
        "square.toml",
        &text,
        std::path::Path::new("."),
        "square".into(),
    )
    .unwrap()
}

/// The heap's peak, above what was in use before, over a run of `ticks` ticks of `s`
/// (recording its events as `run` does, but not a trace: that is spooled to disk).
fn peak_of<C: Controller>(ctrl: &C, s: &Scenario, ticks: u64) -> usize {
    let base = NOW.load(Ordering::Relaxed);
    PEAK.store(base, Ordering::Relaxed);
    {
        let mut sim = Sim::new(ctrl, s, Box::new(Shuffle::new(1)), FaultPlan::default(), 1);
        let mut events = Vec::new();
        while sim.state.outcome.is_none() && sim.state.tick < ticks {
            events.clear();
            sim.tick(&mut events);
        }
    }
    PEAK.load(Ordering::Relaxed) - base
}

#[test]
fn the_memory_estimate_errs_high_for_every_builtin_controller() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    for (n, bots, ticks) in [(160, 16, 1500), (300, 4, 2500), (64, 32, 800)] {
        let s = square(n, bots, ticks);
        // These runs keep no recording, as `run`, which spools it to disk.
        let estimate = swarmcheck::limits::spooled_run_bytes(&s);
        assert!(estimate <= swarmcheck::limits::run_bytes(&s));
        let cells = u128::from(s.arena.len());
        let peaks = [
            ("paper", peak_of(&Paper::DEFAULT, &s, ticks)),
            ("paper-literal", peak_of(&Paper::LITERAL, &s, ticks)),
            ("random-order", peak_of(&Baseline::RandomOrder, &s, ticks)),
            ("safe", peak_of(&Safe, &s, ticks)),
        ];
        for (name, peak) in peaks {
            let peak = peak as u128;
            eprintln!(
                "side {n}, {bots} bots, {ticks} ticks, {name}: peak {peak} B ({} B per cell per bot), estimate {estimate} B",
                peak / cells / u128::from(bots)
            );
            assert!(
                peak <= estimate,
                "side {n}, {bots} bots, {name}: the heap peaked at {peak} B, over the estimate of {estimate} B"
            );
            // An estimate many times the truth refuses scenarios that would fit.
            assert!(
                estimate <= 4 * peak,
                "side {n}, {bots} bots, {name}: the estimate {estimate} B is over 4× the peak {peak} B"
            );
        }
    }
}

/// Allocation calls made inside the controller's `decide` (the rest of a tick is the
/// engine's and the oracle's).
static IN_DECIDE: AtomicUsize = AtomicUsize::new(0);

/// `paper`, counting the allocations its decisions make.
struct Counted(Paper);

impl Controller for Counted {
    type Memory = <Paper as Controller>::Memory;
    fn name(&self) -> &'static str {
        "paper"
    }
    fn init(
        &self,
        a: &swarmcheck::world::Arena,
        id: swarmcheck::world::BotId,
        at: swarmcheck::world::CellId,
        seed: u64,
    ) -> Self::Memory {
        self.0.init(a, id, at, seed)
    }
    fn decide(
        &self,
        v: &swarmcheck::controller::View<'_>,
        m: &mut Self::Memory,
    ) -> swarmcheck::controller::Decision {
        let before = CALLS.load(Ordering::Relaxed);
        let d = self.0.decide(v, m);
        IN_DECIDE.fetch_add(CALLS.load(Ordering::Relaxed) - before, Ordering::Relaxed);
        d
    }
}

/// A tick of a mid-build pentagram with 16 bots: sensing, the moves, the oracle's judgement
/// and the progress checks (the wait-for graph included) allocate nothing; their lists live
/// in buffers kept from tick to tick. The controller's own allocations are counted apart:
/// `paper`'s search buffers still grow with the structure in mid-build (about one
/// allocation in 40 activations), which this test bounds so that a per-activation
/// allocation shows.
#[test]
fn a_mid_build_tick_allocates_nothing_outside_the_controller() {
    let _turn = TURN.lock().unwrap_or_else(|e| e.into_inner());
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/pentagram.toml");
    let mut s = Scenario::load(&path).unwrap();
    s.set_bots(16).unwrap();
    // Seeds 1 and 2: on seed 1 more bots first wait on each other at tick 794, inside the
    // measured ticks, which once grew the oracle's wait-for buffers until they were sized
    // for every bot up front.
    for seed in [1u64, 2] {
        let ctrl = Counted(Paper::DEFAULT);
        let mut sim = Sim::new(
            &ctrl,
            &s,
            Box::new(Shuffle::new(seed)),
            FaultPlan::default(),
            seed,
        );
        let mut events = Vec::with_capacity(1024);
        while sim.state.tick < 600 {
            events.clear();
            sim.tick(&mut events);
        }
        assert!(
            sim.state.outcome.is_none(),
            "the run ended before mid-build"
        );
        let (mut total, mut decide, mut worst) = (0, 0, (0, 0));
        for _ in 0..200 {
            events.clear();
            let calls = CALLS.load(Ordering::Relaxed);
            IN_DECIDE.store(0, Ordering::Relaxed);
            let t = sim.state.tick;
            sim.tick(&mut events);
            let n = CALLS.load(Ordering::Relaxed) - calls;
            total += n;
            decide += IN_DECIDE.load(Ordering::Relaxed);
            if n > worst.1 {
                worst = (t, n);
            }
        }
        assert!(
            sim.state.outcome.is_none(),
            "the run ended during the measured ticks"
        );
        let what = format!(
            "seed {seed}: 200 ticks from tick 600 made {total} allocation calls, {decide} of them in decide; the most, {}, in tick {}",
            worst.1, worst.0
        );
        eprintln!("{what}");
        assert_eq!(total - decide, 0, "{what}");
        // 3,200 activations: one allocation each would be 3,200.
        assert!(decide <= 200, "{what}");
    }
}
