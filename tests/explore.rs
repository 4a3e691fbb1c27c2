//! Campaigns, shards, reports, JUnit and shrinking, through the command line.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use swarmcheck::explore::shrink::{Size, failure_kind};
use swarmcheck::trace::Trace;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn spec(name: &str) -> String {
    root().join("specs").join(name).display().to_string()
}

fn cli(args: &[&str], cwd: &Path) -> Output {
    Command::new(env!("CARGO_BIN_EXE_swarmcheck"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

/// All files of a folder, sorted, with their bytes.
fn folder(p: &Path) -> Vec<(PathBuf, Vec<u8>)> {
    let mut v: Vec<_> = std::fs::read_dir(p)
        .map(|d| {
            d.map(|e| e.unwrap().path())
                .map(|p| (p.clone(), std::fs::read(&p).unwrap()))
                .collect()
        })
        .unwrap_or_default();
    v.sort();
    v.into_iter()
        .map(|(p, b)| (PathBuf::from(p.file_name().unwrap()), b))
        .collect()
}

fn campaign(d: &Path, tag: &str, extra: &[&str]) -> (Output, String) {
    let (ring, square, corridor) = (
        spec("ring.toml"),
        spec("square.toml"),
        spec("corridor.toml"),
    );
    let report = format!("{tag}.json");
    let corpus = format!("{tag}-corpus");
    let mut args = vec![
        "check",
        &ring,
        &square,
        &corridor,
        "--seeds",
        "0..12",
        "--corpus",
        &corpus,
        "--json-report",
        &report,
    ];
    args.extend_from_slice(extra);
    let out = cli(&args, d);
    (out, std::fs::read_to_string(d.join(&report)).unwrap())
}

#[test]
fn reports_and_traces_do_not_depend_on_the_thread_count() {
    let d = tempfile::tempdir().unwrap();
    let (o1, r1) = campaign(d.path(), "j1", &["--jobs", "1"]);
    let (o2, r2) = campaign(d.path(), "j2", &["--jobs", "2"]);
    assert_eq!(
        o1.status.code(),
        Some(1),
        "the ring fails: {}",
        String::from_utf8_lossy(&o1.stderr)
    );
    assert_eq!(o1.status.code(), o2.status.code());
    let summary = |o: &Output, tag: &str| {
        String::from_utf8_lossy(&o.stdout).replace(&format!("{tag}-corpus"), "CORPUS")
    };
    assert_eq!(summary(&o1, "j1"), summary(&o2, "j2"), "the summary");
    assert_eq!(r1, r2, "the reports");
    let (c1, c2) = (
        folder(&d.path().join("j1-corpus")),
        folder(&d.path().join("j2-corpus")),
    );
    assert!(!c1.is_empty());
    assert_eq!(c1, c2, "the saved traces");
    let v: serde_json::Value = serde_json::from_str(&r1).unwrap();
    assert_eq!(v["runs"].as_array().unwrap().len(), 36);
    assert!(
        !r1.contains("elapsed") && !r1.contains("per_sec"),
        "no wall-clock figures"
    );
    // Every failing run names its saved trace, and the trace replays.
    for run in v["runs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| r["outcome"] == "violation")
    {
        let name = run["trace"].as_str().unwrap();
        let out = cli(&["replay", &format!("j1-corpus/{name}")], d.path());
        assert_eq!(out.status.code(), Some(0), "{name}");
    }
}

#[test]
fn shards_cover_the_campaign_once_each_and_merge_back() {
    let d = tempfile::tempdir().unwrap();
    let (_, whole) = campaign(d.path(), "whole", &[]);
    let mut seen: Vec<(String, u64)> = Vec::new();
    let mut files = Vec::new();
    for i in 1..=3 {
        let shard = format!("{i}/3");
        let (_, r) = campaign(d.path(), &format!("s{i}"), &["--shard", &shard]);
        let v: serde_json::Value = serde_json::from_str(&r).unwrap();
        assert_eq!(v["shard"], shard);
        for run in v["runs"].as_array().unwrap() {
            seen.push((
                run["scenario"].as_str().unwrap().to_string(),
                run["seed"].as_u64().unwrap(),
            ));
        }
        files.push(format!("s{i}.json"));
    }
    let w: serde_json::Value = serde_json::from_str(&whole).unwrap();
    let mut all: Vec<(String, u64)> = w["runs"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| {
            (
                r["scenario"].as_str().unwrap().to_string(),
                r["seed"].as_u64().unwrap(),
            )
        })
        .collect();
    seen.sort();
    all.sort();
    assert_eq!(
        seen, all,
        "the shards together run every (scenario, seed) exactly once"
    );
    let mut args = vec!["merge"];
    args.extend(files.iter().map(String::as_str));
    args.extend(["-o", "merged.json"]);
    let out = cli(&args, d.path());
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        std::fs::read_to_string(d.path().join("merged.json")).unwrap(),
        whole,
        "merged shards = the whole campaign"
    );
    // Reports of different campaigns do not merge.
    campaign(d.path(), "other", &["--schedule", "round-robin"]);
    let out = cli(&["merge", "whole.json", "other.json"], d.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("different campaign"));
}

#[test]
fn junit_parses_with_one_testcase_per_run() {
    let d = tempfile::tempdir().unwrap();
    let (_, r) = campaign(d.path(), "j", &["--junit", "j.xml"]);
    let xml = std::fs::read_to_string(d.path().join("j.xml")).unwrap();
    let doc = roxmltree::Document::parse(&xml).unwrap();
    let cases: Vec<_> = doc
        .descendants()
        .filter(|n| n.has_tag_name("testcase"))
        .collect();
    let v: serde_json::Value = serde_json::from_str(&r).unwrap();
    let runs = v["runs"].as_array().unwrap();
    assert_eq!(cases.len(), runs.len());
    let failures = cases
        .iter()
        .filter(|c| c.children().any(|k| k.has_tag_name("failure")))
        .count();
    assert_eq!(
        failures,
        runs.iter()
            .filter(|r| r["outcome"] == "violation"
                || r["outcome"] == "deadlock"
                || r["outcome"] == "livelock")
            .count()
    );
    assert_eq!(
        doc.root_element().attribute("tests"),
        Some(runs.len().to_string().as_str())
    );
}

#[test]
fn other_schedules_and_random_faults_run_and_are_reproducible() {
    let d = tempfile::tempdir().unwrap();
    for sched in ["pct:3", "lag:0.2", "round-robin"] {
        let (a, ra) = campaign(
            d.path(),
            "a",
            &["--schedule", sched, "--faults", "random:0.001"],
        );
        let (_, rb) = campaign(
            d.path(),
            "b",
            &["--schedule", sched, "--faults", "random:0.001"],
        );
        assert_ne!(
            a.status.code(),
            Some(2),
            "{sched}: {}",
            String::from_utf8_lossy(&a.stderr)
        );
        assert_eq!(ra, rb, "{sched}");
        let v: serde_json::Value = serde_json::from_str(&ra).unwrap();
        assert_eq!(v["schedule"], sched);
        assert_eq!(v["faults"], "random:0.001");
    }
    // Random faults of some kinds only: the report names them.
    let (a, ra) = campaign(d.path(), "k", &["--faults", "random:0.01:pause,blind"]);
    assert_ne!(
        a.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&a.stderr)
    );
    let v: serde_json::Value = serde_json::from_str(&ra).unwrap();
    assert_eq!(v["faults"], "random:0.01:pause,blind");
    for bad in [
        ["--schedule", "pct:0"],
        ["--schedule", "lag:1.5"],
        ["--faults", "often"],
        ["--faults", "random:0.01:pause,fire"],
        ["--seeds", "9..3"],
    ] {
        let (o, _) = (
            cli(&["check", &spec("square.toml"), bad[0], bad[1]], d.path()),
            (),
        );
        assert_eq!(o.status.code(), Some(2), "{bad:?}");
        assert_eq!(
            String::from_utf8_lossy(&o.stderr)
                .trim_end()
                .lines()
                .count(),
            1
        );
    }
}

#[test]
fn a_failing_trace_shrinks_and_still_fails_the_same_way() {
    let d = tempfile::tempdir().unwrap();
    for name in [
        "corridor-deadlock-7fd52cca9706658a.trace",
        "ring-violation-232cd1ccd18d0644.trace",
    ] {
        let src = root().join("corpus").join(name);
        let orig = Trace::load(&src).unwrap();
        let out = cli(
            &[
                "shrink",
                src.to_str().unwrap(),
                "-o",
                "small.trace",
                "--budget",
                "600",
            ],
            d.path(),
        );
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(
            text.contains("before: ") && text.contains("after: "),
            "{text}"
        );
        let small = Trace::load(&d.path().join("small.trace")).unwrap();
        assert!(
            small.ticks.len() <= orig.ticks.len(),
            "no longer than the original"
        );
        let (a, b) = (Size::of(&orig), Size::of(&small));
        assert!(
            b.decisions < a.decisions || b.activations < a.activations || b.ticks < a.ticks,
            "{a} -> {b}"
        );
        assert_eq!(failure_kind(&small.outcome), failure_kind(&orig.outcome));
        let out = cli(&["replay", "small.trace"], d.path());
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stdout)
        );
        assert!(
            String::from_utf8_lossy(&out.stdout)
                .contains(&format!("outcome {}", orig.outcome.name()))
        );
    }
    // A trace that did not fail cannot be shrunk.
    let out = cli(
        &["run", &spec("square.toml"), "--trace", "ok.trace"],
        d.path(),
    );
    assert_eq!(out.status.code(), Some(0));
    let out = cli(&["shrink", "ok.trace"], d.path());
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("did not fail"));
}

#[test]
fn a_fuzz_input_becomes_an_ordinary_trace() {
    let d = tempfile::tempdir().unwrap();
    let seed = root().join("fuzz/seeds/schedule/seed-3");
    let out = cli(
        &["from-fuzz", seed.to_str().unwrap(), "-o", "f.trace"],
        d.path(),
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stdout)
    );
    let out = cli(&["replay", "f.trace"], d.path());
    assert_eq!(out.status.code(), Some(0));
    assert!(String::from_utf8_lossy(&out.stdout).starts_with("identical over "));
    // Bytes that make no scenario are bad input.
    std::fs::write(d.path().join("tiny"), [0u8]).unwrap();
    let out = cli(&["from-fuzz", "tiny"], d.path());
    assert_eq!(out.status.code(), Some(2));
}
