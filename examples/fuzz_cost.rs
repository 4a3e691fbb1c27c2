//! What a `schedule` fuzz case costs, natively: decodes every input of a corpus directory
//! as the fuzz target does, and times `check_case` (the target's whole work: a run under
//! the fast check beside one under the full check). For profiling the target without libFuzzer's
//! instrumentation (`valgrind --tool=callgrind` on this example), and for seeing which
//! outcomes the corpus's time goes to.
//!
//!     cargo run --release --example fuzz_cost -- fuzz/corpus/schedule
use std::collections::BTreeMap;
use swarmcheck::Paper;
use swarmcheck::explore::fuzz::{Input, check_case};

fn main() {
    let Some(dir) = std::env::args().nth(1) else {
        eprintln!("usage: fuzz_cost CORPUS_DIR");
        std::process::exit(2);
    };
    let mut paths: Vec<_> = match std::fs::read_dir(&dir) {
        Ok(d) => d.filter_map(|e| e.ok().map(|e| e.path())).collect(),
        Err(e) => {
            eprintln!("{dir}: {e}");
            std::process::exit(2);
        }
    };
    paths.sort();
    // (microseconds, ticks, outcome) per case that decodes to a scenario.
    let mut rows = Vec::new();
    let start = std::time::Instant::now();
    for p in &paths {
        let Ok(data) = std::fs::read(p) else { continue };
        let Some(case) = Input::from_bytes(&data).and_then(|i| i.case()) else {
            continue;
        };
        let t = std::time::Instant::now();
        let (ticks, outcome) = match check_case(&Paper::DEFAULT, &case) {
            Ok(st) => (
                st.tick as usize,
                st.outcome.as_ref().map_or("none", |o| o.name()).to_string(),
            ),
            Err(e) => (0, format!("FAILS: {e}")),
        };
        rows.push((t.elapsed().as_micros(), ticks, outcome));
    }
    let n = rows.len();
    if n == 0 {
        println!("{dir}: no input decodes to a case");
        return;
    }
    let total: u128 = rows.iter().map(|r| r.0).sum();
    let mut times: Vec<u128> = rows.iter().map(|r| r.0).collect();
    times.sort_unstable();
    println!(
        "{n} cases of {} inputs in {:.2} s: {:.0} cases/s; per case mean {} us, median {} us, 90th percentile {} us",
        paths.len(),
        start.elapsed().as_secs_f64(),
        n as f64 / start.elapsed().as_secs_f64(),
        total / n as u128,
        times[n / 2],
        times[n * 9 / 10]
    );
    let mut by: BTreeMap<&str, (usize, u128, usize)> = BTreeMap::new();
    for (us, ticks, o) in &rows {
        let e = by.entry(o.as_str()).or_default();
        e.0 += 1;
        e.1 += us;
        e.2 += ticks;
    }
    for (o, (k, us, ticks)) in by {
        println!(
            "  {o}: {k} cases, {:.0} % of the time, mean {} ticks",
            100.0 * us as f64 / total as f64,
            ticks / k
        );
    }
}
