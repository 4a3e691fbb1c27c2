//! The bench: the lower bound holds, and the JSON carries every figure.

use std::path::Path;
use std::process::Command;
use swarmcheck::analysis::bench::lower_bound;
use swarmcheck::engine::{Outcome, Sim};
use swarmcheck::fault::FaultPlan;
use swarmcheck::schedule::Shuffle;
use swarmcheck::{Paper, Scenario};

#[test]
fn the_lower_bound_never_exceeds_a_measured_makespan() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs");
    let mut checked = 0;
    for e in std::fs::read_dir(&dir).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_none_or(|x| x != "toml") {
            continue;
        }
        for bots in [1, 4, 16] {
            let mut s = Scenario::load(&p).unwrap();
            s.set_bots(bots).unwrap();
            let lb = lower_bound(&s, bots);
            assert!(lb > 0);
            for seed in 0..20 {
                let mut sim = Sim::new(
                    &Paper::DEFAULT,
                    &s,
                    Box::new(Shuffle::new(seed)),
                    FaultPlan::default(),
                    seed,
                );
                if *sim.run(|_, _| {}) == Outcome::Complete {
                    assert!(
                        lb <= sim.state.tick,
                        "{}: {bots} bots, seed {seed}: bound {lb} > makespan {}",
                        s.name,
                        sim.state.tick
                    );
                    checked += 1;
                }
            }
        }
    }
    assert!(checked > 400, "only {checked} completed runs checked");
}

#[test]
fn the_lower_bound_is_tight_for_one_bot_on_an_open_square() {
    let s =
        Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/square.toml")).unwrap();
    let mut one = s.clone();
    one.set_bots(1).unwrap();
    let lb = lower_bound(&one, 1);
    let mut sim = Sim::new(
        &Paper::DEFAULT,
        &one,
        Box::new(Shuffle::new(0)),
        FaultPlan::default(),
        0,
    );
    sim.run(|_, _| {});
    // Within 5 %: the bound counts every trip the lone bot must make.
    assert!(
        (sim.state.tick as f64) < 1.05 * lb as f64,
        "{} vs {lb}",
        sim.state.tick
    );
    assert!(lower_bound(&s, 16) < lower_bound(&s, 4));
}

#[test]
fn bench_json_carries_every_figure() {
    let d = tempfile::tempdir().unwrap();
    let sq = Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/square.toml");
    let out = Command::new(env!("CARGO_BIN_EXE_swarmcheck"))
        .args([
            "bench",
            sq.to_str().unwrap(),
            "--bots",
            "1,2,4",
            "--seeds",
            "2",
            "--sides",
            "16,32,64",
            "--json",
            "--svg",
        ])
        .arg(d.path())
        .output()
        .unwrap();
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let sc = &v["scenarios"][0];
    let names: Vec<&str> = sc["controllers"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["controller"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["paper", "raster", "random-order"]);
    let paper = &sc["controllers"][0];
    assert!(paper["serial_fraction"].as_f64().is_some());
    for r in paper["rows"].as_array().unwrap() {
        for k in [
            "makespan",
            "lower_bound",
            "speedup",
            "efficiency",
            "bumps_per_block",
            "replans_per_block",
            "makespan_over_lower_bound",
        ] {
            assert!(!r[k].is_null(), "paper row lacks {k}: {r}");
        }
        assert!(r["makespan"]["median"].as_f64().unwrap() >= r["lower_bound"].as_f64().unwrap());
    }
    assert_eq!(paper["rows"][0]["speedup"], 1.0);
    assert!(sc["ratios"][0].get("paper_over_raster").is_some());
    let e = &v["engine"];
    for k in ["activations_per_second", "fast_exponent", "full_exponent"] {
        assert!(e[k].as_f64().is_some(), "engine lacks {k}");
    }
    assert_eq!(e["check_cost"].as_array().unwrap().len(), 3);
    // The exponents are timings: the bench measures them; a test does not assert on them.
    for f in ["makespan-square.svg", "check-cost.svg"] {
        let svg = std::fs::read_to_string(d.path().join(f)).unwrap();
        roxmltree::Document::parse(&svg).unwrap_or_else(|e| panic!("{f}: {e}"));
        assert!(svg.contains("<polyline"));
    }
}
