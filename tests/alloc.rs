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

// SAFETY: every call is forwarded to the system allocator unchanged; the counters only
// observe sizes.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, l: Layout) -> *mut u8 {
        CALLS.fetch_add(1, Ordering::Relaxed);
        let now = NOW.fetch_add(l.size(), Ordering::Relaxed) + l.size();
        PEAK.fetch_max(now, Ordering::Relaxed);
        unsafe { System.alloc(l) }
    }
    unsafe fn alloc_zeroed(&self, l: Layout) -> *mut u8 {
        CALLS.fetch_add(1, Ordering::Relaxed);
        let now = NOW.fetch_add(l.size(), Ordering::Relaxed) + l.size();
        PEAK.fetch_max(now, Ordering::Relaxed);
        unsafe { System.alloc_zeroed(l) }
    }
    unsafe fn dealloc(&self, p: *mut u8, l: Layout) {
        NOW.fetch_sub(l.size(), Ordering::Relaxed);
        unsafe { System.dealloc(p, l) }
    }
    unsafe fn realloc(&self, p: *mut u8, l: Layout, new: usize) -> *mut u8 {
        CALLS.fetch_add(1, Ordering::Relaxed);
        if new >= l.size() {
            let now = NOW.fetch_add(new - l.size(), Ordering::Relaxed) + (new - l.size());
            PEAK.fetch_max(now, Ordering::Relaxed);
        } else {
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
        let estimate = swarmcheck::limits::run_bytes(&s);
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
