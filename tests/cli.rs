//! The command line as a user meets it: exit codes, one-line errors, JSON output.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_swarmcheck"))
}

fn spec(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("specs")
        .join(name)
}

fn write(dir: &tempfile::TempDir, name: &str, text: &[u8]) -> PathBuf {
    let p = dir.path().join(name);
    std::fs::write(&p, text).unwrap();
    p
}

/// Runs the binary in a fresh empty folder, so that a failing run's default `corpus/`
/// never lands in the repository.
fn run(args: &[&str]) -> Output {
    let cwd = tempfile::tempdir().unwrap();
    bin().args(args).current_dir(cwd.path()).output().unwrap()
}

/// Asserts exit 2 with exactly one line on stderr that names `file` and contains `want`.
fn assert_bad_input(out: &Output, file: &Path, want: &str) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert_eq!(
        err.trim_end().lines().count(),
        1,
        "one line expected: {err}"
    );
    assert!(
        err.contains(&file.display().to_string()),
        "does not name {}: {err}",
        file.display()
    );
    assert!(err.contains(want), "{want:?} not in: {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

const SHAPE: &str = "[shape]\npolygon = [[0,0],[4,0],[4,4],[0,4]]\n";

/// Writes `contents` to a fresh file `name`, runs it, and expects bad input naming it.
fn bad_file(name: &str, contents: &[u8], want: &str) -> String {
    let d = tempfile::tempdir().unwrap();
    let f = write(&d, name, contents);
    assert_bad_input(&run(&["run", f.to_str().unwrap()]), &f, want)
}

/// Runs a spec with extra flags and expects bad input naming the spec.
fn bad_flags(spec_name: &str, flags: &[&str], want: &str) {
    let p = spec(spec_name);
    let mut args = vec!["run", p.to_str().unwrap()];
    args.extend_from_slice(flags);
    assert_bad_input(&run(&args), &p, want);
}

#[test]
fn malformed_toml_names_line_and_column() {
    let err = bad_file("bad.toml", b"name = \"x\"\nbots = = 3\n", "bad.toml:2:");
    assert!(err.starts_with("error: "), "{err}");
}

#[test]
fn unknown_key_is_rejected_with_its_place() {
    bad_file(
        "typo.toml",
        format!("robots = 3\n{SHAPE}").as_bytes(),
        "typo.toml:1:1:",
    );
}

#[test]
fn malformed_pbm_names_line_and_column() {
    bad_file(
        "bad.pbm",
        b"P1\n3 2\n1 0 1\n0 7 0\n",
        "bad.pbm:4:3: expected pixel 0 or 1",
    );
    bad_file("short.pbm", b"P4\n16 4\n\x01\x02", "expected 8");
}

#[test]
fn pbm_shape_referenced_from_toml_names_the_bitmap() {
    let d = tempfile::tempdir().unwrap();
    let bitmap = write(&d, "s.pbm", b"P1\n2 2\n1 1\n1 x\n");
    let f = write(&d, "s.toml", b"[shape]\npbm = \"s.pbm\"\n");
    let out = run(&["run", f.to_str().unwrap()]);
    assert_bad_input(&out, &bitmap, "s.pbm:4:3:");
}

#[test]
fn shape_off_the_grid() {
    let text = format!("width = 6\nheight = 12\n{SHAPE}");
    bad_file("off.toml", text.as_bytes(), "off the 6x12 grid");
}

#[test]
fn factory_on_the_target() {
    let text = format!("factories = [[4, 4]]\n{SHAPE}");
    bad_file(
        "fac.toml",
        text.as_bytes(),
        "fac.toml:1:13: factory (4,4) is on the target",
    );
}

#[test]
fn no_room_for_the_bots() {
    let text = b"bots = 3\n[shape]\nmap = \"\"\"\nF#\n#.\n\"\"\"\n";
    bad_file("room.toml", text, "no room for 3 bots");
    bad_flags(
        "square.toml",
        &["--bots", "60000"],
        "no room for 60000 bots",
    );
    bad_flags("square.toml", &["--bots", "100000"], "at most 65536");
}

#[test]
fn zero_bots() {
    let text = format!("bots = 0\n{SHAPE}");
    bad_file(
        "zero.toml",
        text.as_bytes(),
        "zero.toml:1:8: bots must be at least 1",
    );
    bad_flags("square.toml", &["--bots", "0"], "bots must be at least 1");
}

#[test]
fn radius_zero() {
    let text = format!("radius = 0\n{SHAPE}");
    bad_file(
        "r.toml",
        text.as_bytes(),
        "r.toml:1:10: radius must be at least 1",
    );
    bad_flags(
        "square.toml",
        &["--radius", "0"],
        "radius must be at least 1",
    );
}

#[test]
fn missing_file_and_binary_garbage() {
    let d = tempfile::tempdir().unwrap();
    let missing = d.path().join("nope.toml");
    assert_bad_input(
        &run(&["run", missing.to_str().unwrap()]),
        &missing,
        "cannot read",
    );
    let f = write(&d, "junk.toml", &[0xff, 0xfe, 0x00, 0x41]);
    assert_bad_input(&run(&["run", f.to_str().unwrap()]), &f, "not UTF-8");
}

#[test]
fn usage_errors_exit_2() {
    let out = run(&[
        "run",
        spec("square.toml").to_str().unwrap(),
        "--schedule",
        "chaos",
    ]);
    assert_eq!(out.status.code(), Some(2));
    let out = run(&["frobnicate"]);
    assert_eq!(out.status.code(), Some(2));
}

#[test]
fn bad_faults_exit_2() {
    let sq = spec("square.toml");
    for (f, want) in [
        ("crash@10:9", "there is no bot 9"),
        ("melt@1:0", "bad fault"),
    ] {
        let out = run(&["run", sq.to_str().unwrap(), "--fault", f]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{err}");
        assert!(
            err.contains(want) && err.trim_end().lines().count() == 1,
            "{err}"
        );
    }
    let out = run(&[
        "run",
        sq.to_str().unwrap(),
        "--fault",
        "crash@10:1",
        "--json",
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["bots"][1]["status"], "crashed");
}

#[test]
fn json_output_is_deterministic_and_complete() {
    let p = spec("pentagram.toml");
    let a = run(&["run", p.to_str().unwrap(), "--seed", "5", "--json"]);
    let b = run(&["run", p.to_str().unwrap(), "--seed", "5", "--json"]);
    assert_eq!(a.status.code(), Some(0));
    assert_eq!(a.stdout, b.stdout, "same inputs must print the same bytes");
    let v: serde_json::Value = serde_json::from_slice(&a.stdout).unwrap();
    for k in [
        "outcome", "ticks", "placed", "moves", "bumps", "loads", "replans", "bots",
    ] {
        assert!(v.get(k).is_some(), "missing key {k}");
    }
    assert_eq!(v["outcome"], "complete");
    assert_eq!(v["bots"].as_array().unwrap().len(), 4);
    let moves: u64 = v["bots"]
        .as_array()
        .unwrap()
        .iter()
        .map(|b| b["moves"].as_u64().unwrap())
        .sum();
    assert_eq!(moves, v["moves"].as_u64().unwrap());
}

#[test]
fn render_draws_the_finished_shape() {
    let out = run(&[
        "run",
        spec("square.toml").to_str().unwrap(),
        "--render",
        "ascii",
    ]);
    assert_eq!(out.status.code(), Some(0));
    let text = String::from_utf8(out.stdout).unwrap();
    let grid: Vec<&str> = text
        .lines()
        .filter(|l| !l.starts_with("legend") && !l.starts_with("tick"))
        .collect();
    assert_eq!(grid.len(), 20, "{text}");
    let blocks: usize = grid.iter().map(|l| l.matches('#').count()).sum();
    assert_eq!(blocks, 144, "{text}");
    assert!(
        grid.iter().all(|l| !l.contains('o')),
        "no empty target cell should remain:\n{text}"
    );
}

#[test]
fn bare_pbm_gets_the_default_world() {
    let out = run(&["run", spec("shapes/cross.pbm").to_str().unwrap(), "--json"]);
    assert_eq!(out.status.code(), Some(0));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["targets"], 125);
    assert_eq!(v["bot_count"], 4);
}

#[test]
fn a_walled_off_target_is_bad_input_at_load() {
    // No controller can build this: the target is walled off by obstacles. It is refused at
    // load (exit 2), not run until a progress bound and blamed on the controller.
    let text = b"[shape]\nmap = \"\"\"\nF.......\n..XXX...\n..X#X...\n..XXX...\n........\n\"\"\"\n";
    let err = bad_file("walled.toml", text, "cannot be reached");
    assert!(err.contains("(3,2)"), "{err}");
    // Also behind factories, and in a bare bitmap's default world it cannot happen.
    let text = b"[shape]\nmap = \"\"\"\n.F...\nF#F..\n.F...\n\"\"\"\n";
    bad_file("fenced.toml", text, "cannot be reached");
}

#[test]
fn a_stuck_swarm_is_a_failure_exit_1() {
    // The only bot is paused for longer than the deadlock bound: no progress.
    let out = run(&[
        "run",
        spec("square.toml").to_str().unwrap(),
        "--bots",
        "1",
        "--fault",
        "pause=100000@0:0",
        "--json",
    ]);
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["outcome"], "deadlock");
    assert_eq!(v["placed"], 0);
}

#[test]
fn a_violation_exits_1_names_itself_and_marks_its_cells() {
    // Seed 88 cuts off target cells (corpus/README.md).
    let ring = spec("ring.toml");
    let d = tempfile::tempdir().unwrap();
    let c = d.path().to_str().unwrap();
    let fast = run(&[
        "run",
        ring.to_str().unwrap(),
        "--seed",
        "88",
        "--json",
        "--corpus",
        c,
    ]);
    assert_eq!(fast.status.code(), Some(1));
    let v: serde_json::Value = serde_json::from_slice(&fast.stdout).unwrap();
    assert_eq!(v["outcome"], "violation");
    assert_eq!(v["invariant"], "no-unreachable-hole");
    let tick = v["failed_at_tick"].as_u64().unwrap();
    assert_eq!(
        v["ticks"].as_u64().unwrap(),
        tick + 1,
        "the run stops in the tick of the violation"
    );
    let cells = v["cells"].as_array().unwrap().clone();
    assert!(
        cells.len() >= 2,
        "the drop cell and at least one cut-off cell"
    );
    // The full check finds the same thing at the same tick.
    let full = run(&[
        "run",
        ring.to_str().unwrap(),
        "--seed",
        "88",
        "--json",
        "--check",
        "full",
    ]);
    assert_eq!(full.stdout, fast.stdout);
    // The picture marks every named cell.
    let pic = run(&[
        "run",
        ring.to_str().unwrap(),
        "--seed",
        "88",
        "--render",
        "ascii",
    ]);
    let text = String::from_utf8(pic.stdout).unwrap();
    let grid: Vec<&str> = text
        .lines()
        .skip(1)
        .take_while(|l| !l.starts_with("legend"))
        .collect();
    for c in &cells {
        let (x, y) = (
            c[0].as_u64().unwrap() as usize,
            c[1].as_u64().unwrap() as usize,
        );
        assert_eq!(
            grid[y].as_bytes()[x],
            b'!',
            "cell ({x},{y}) not marked:\n{text}"
        );
    }
}

#[test]
fn the_controller_comes_from_the_flag_else_the_scenario_and_bad_specs_exit_2() {
    let d = tempfile::tempdir().unwrap();
    let map = "[shape]\nmap = \"\"\"\nF.......\n..###...\n..###...\n........\n\"\"\"\n";
    let lit = write(
        &d,
        "lit.toml",
        format!("controller = \"paper-literal\"\n{map}").as_bytes(),
    );
    let plain = write(&d, "plain.toml", map.as_bytes());
    let controller = |args: &[&str]| {
        let out = run(args);
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
        assert!(
            v["rules"]["stuck_finishes"].is_u64(),
            "rule counters in --json"
        );
        v["controller"].as_str().unwrap().to_string()
    };
    let (l, p) = (lit.to_str().unwrap(), plain.to_str().unwrap());
    assert_eq!(controller(&["run", l, "--json"]), "paper-literal");
    assert_eq!(controller(&["run", p, "--json"]), "paper");
    assert_eq!(
        controller(&["run", l, "--json", "--controller", "paper:give-way=off"]),
        "paper:give-way=off"
    );
    // A trace records the variant, and replay runs it.
    let t = d.path().join("t.trace");
    let out = run(&["run", l, "--trace", t.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0));
    let out = run(&["replay", t.to_str().unwrap()]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    // Two scenarios that ask for different controllers need the flag.
    let c = d.path().join("c");
    let out = run(&[
        "check",
        l,
        p,
        "--seeds",
        "0..2",
        "--corpus",
        c.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("--controller") && err.contains("plain.toml"),
        "{err}"
    );
    // Bad specs, on the command line and in a scenario.
    let out = run(&["run", p, "--controller", "paper:nerve=off"]);
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("unknown option \"nerve\""));
    let bad = write(
        &d,
        "bad.toml",
        format!("controller = \"greedy\"\n{map}").as_bytes(),
    );
    let out = run(&["run", bad.to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("bad.toml") && err.contains("unknown controller"),
        "{err}"
    );
}

/// The grid lines of a picture: after its `tick T` header, up to the legend.
fn grid_of(text: &str) -> (String, Vec<String>) {
    let mut lines = text.lines();
    let header = lines.next().unwrap_or_default().to_string();
    let grid = lines
        .take_while(|l| !l.starts_with("legend"))
        .map(str::to_string)
        .collect();
    (header, grid)
}

#[test]
fn replay_explains_a_corpus_violation_as_run_does() {
    let trace =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/ring-violation-232cd1ccd18d0644.trace");
    let t = trace.to_str().unwrap();
    // The run that recorded it (corpus/README.md).
    let d = tempfile::tempdir().unwrap();
    let ran = run(&[
        "run",
        spec("ring.toml").to_str().unwrap(),
        "--seed",
        "88",
        "--json",
        "--corpus",
        d.path().to_str().unwrap(),
    ]);
    let r: serde_json::Value = serde_json::from_slice(&ran.stdout).unwrap();
    let replayed = run(&["replay", t, "--json"]);
    assert_eq!(replayed.status.code(), Some(0));
    let p: serde_json::Value = serde_json::from_slice(&replayed.stdout).unwrap();
    assert_eq!(p["identical"], true);
    for key in [
        "outcome",
        "ticks",
        "invariant",
        "failed_at_tick",
        "offending_bots",
        "cells",
        "detail",
    ] {
        assert!(!p[key].is_null(), "replay --json lacks {key}: {p}");
        assert_eq!(p[key], r[key], "{key}: replay and run disagree");
    }
    assert_eq!(p["invariant"], "no-unreachable-hole");
    let tick = p["failed_at_tick"].as_u64().unwrap();
    assert_eq!(p["ticks"].as_u64().unwrap(), tick + 1);

    // The text names the invariant, the tick, the bots and the cells.
    let text = String::from_utf8(run(&["replay", t]).stdout).unwrap();
    assert!(
        text.contains(&format!("no-unreachable-hole at tick {tick}:")),
        "{text}"
    );
    assert!(
        text.contains("bots [2]") && text.contains("cells (10,12)"),
        "{text}"
    );

    // The picture marks every named cell, and its tick is the text's.
    let pic = String::from_utf8(run(&["replay", t, "--render", "ascii"]).stdout).unwrap();
    let (header, grid) = grid_of(&pic);
    assert_eq!(header, format!("tick {tick} (violation)"), "{pic}");
    let cells = p["cells"].as_array().unwrap();
    for c in cells {
        let (x, y) = (
            c[0].as_u64().unwrap() as usize,
            c[1].as_u64().unwrap() as usize,
        );
        assert_eq!(grid[y].as_bytes()[x], b'!', "({x},{y}) not marked:\n{pic}");
    }
    let marked: usize = grid.iter().map(|l| l.matches('!').count()).sum();
    assert_eq!(
        marked,
        cells.len(),
        "only the named cells are marked:\n{pic}"
    );
    // And `run --render` draws the same picture under the same header.
    let rpic = String::from_utf8(
        run(&[
            "run",
            spec("ring.toml").to_str().unwrap(),
            "--seed",
            "88",
            "--render",
            "ascii",
            "--corpus",
            d.path().to_str().unwrap(),
        ])
        .stdout,
    )
    .unwrap();
    assert_eq!(grid_of(&rpic), (header, grid));
    // `--at T` draws the state after tick T, labelled T.
    let at = run(&["replay", t, "--render", "ascii", "--at", "100"]);
    assert!(
        String::from_utf8(at.stdout)
            .unwrap()
            .starts_with("tick 100\n")
    );
}

#[test]
fn replay_of_a_deadlock_marks_the_deadlocked_bots() {
    let trace = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("corpus/corridor-deadlock-7fd52cca9706658a.trace");
    let out = run(&["replay", trace.to_str().unwrap(), "--json"]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["outcome"], "deadlock");
    assert_eq!(v["failed_at_tick"], 184);
    assert_eq!(v["offending_bots"], serde_json::json!([0, 3]));
    assert_eq!(v["cells"].as_array().unwrap().len(), 2);
    let pic = run(&["replay", trace.to_str().unwrap(), "--render", "ascii"]);
    let (header, grid) = grid_of(&String::from_utf8(pic.stdout).unwrap());
    assert_eq!(header, "tick 184 (deadlock)");
    for c in v["cells"].as_array().unwrap() {
        let (x, y) = (
            c[0].as_u64().unwrap() as usize,
            c[1].as_u64().unwrap() as usize,
        );
        assert_eq!(grid[y].as_bytes()[x], b'!');
    }
}

#[test]
fn every_argument_has_help_and_the_choices_are_listed() {
    fn walk(cmd: &clap::Command, path: &str, missing: &mut Vec<String>) {
        for a in cmd.get_arguments() {
            let id = a.get_id().as_str();
            if id == "help" || id == "version" {
                continue;
            }
            if a.get_help().is_none() && a.get_long_help().is_none() {
                missing.push(format!("{path} {id}"));
            }
        }
        for s in cmd.get_subcommands() {
            walk(s, &format!("{path} {}", s.get_name()), missing);
        }
    }
    let cmd = swarmcheck::cli::command(&swarmcheck::registry::Registry::builtin());
    let mut missing = Vec::new();
    walk(&cmd, "swarmcheck", &mut missing);
    assert!(missing.is_empty(), "arguments without help: {missing:?}");
    for sub in ["run", "check"] {
        let help = String::from_utf8(run(&[sub, "--help"]).stdout).unwrap();
        for want in [
            "paper-literal",
            "random-order",
            "round-robin",
            "pct:D",
            "full:",
        ] {
            assert!(help.contains(want), "{sub} --help lacks {want}:\n{help}");
        }
    }
}

#[test]
fn completions_and_man_page() {
    for shell in ["bash", "zsh", "fish", "elvish", "powershell"] {
        let out = run(&["completions", shell]);
        assert_eq!(out.status.code(), Some(0), "{shell}");
        let text = String::from_utf8(out.stdout).unwrap();
        assert!(
            text.contains("swarmcheck") && text.contains("replay"),
            "{shell}"
        );
    }
    let out = run(&["completions", "tcsh"]);
    assert_eq!(out.status.code(), Some(2));
    let man = String::from_utf8(run(&["man"]).stdout).unwrap();
    assert!(man.contains(".TH swarmcheck 1"), "{man}");
    assert!(man.contains("replay"), "the subcommands are listed");
}

#[test]
fn export_needs_no_format_flag_and_keeps_the_old_form() {
    let t = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("corpus/tiny7-42-violation-f8d237a0f606d65f.trace");
    let t = t.to_str().unwrap();
    let plain = run(&["export", t]);
    let old = run(&["export", t, "--jsonl"]);
    assert_eq!(plain.status.code(), Some(0));
    assert!(!plain.stdout.is_empty());
    assert_eq!(plain.stdout, old.stdout);
}

#[test]
fn a_scenario_given_twice_is_run_once_and_said_so() {
    let d = tempfile::tempdir().unwrap();
    let sq = spec("square.toml");
    let s = sq.to_str().unwrap();
    let c = d.path().join("c");
    let out = run(&[
        "check",
        s,
        s,
        "--seeds",
        "0..3",
        "--corpus",
        c.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("3 runs, 0 failed"), "{text}");
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("given more than once"), "{err}");
}

#[test]
fn shrink_says_when_its_budget_ended_it() {
    // 736 candidate runs shrink this one to the end of the search.
    let t =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus/ring3-violation-b659c48b5304113b.trace");
    let d = tempfile::tempdir().unwrap();
    let o = d.path().join("s.trace");
    let out = run(&[
        "shrink",
        t.to_str().unwrap(),
        "--budget",
        "5",
        "-o",
        o.to_str().unwrap(),
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("stopped by the budget (5 runs)"), "{text}");
    let out = run(&["shrink", t.to_str().unwrap(), "-o", o.to_str().unwrap()]);
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(text.contains("ran to its end within the budget"), "{text}");
}

#[test]
fn bench_says_why_nothing_completed() {
    let d = tempfile::tempdir().unwrap();
    let f = write(
        &d,
        "short.toml",
        format!("max_ticks = 3\n{SHAPE}").as_bytes(),
    );
    let out = run(&[
        "bench",
        f.to_str().unwrap(),
        "--bots",
        "1,2",
        "--seeds",
        "0..2",
        "--controller",
        "paper",
        "--sides",
        "8,16",
    ]);
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let text = String::from_utf8(out.stdout).unwrap();
    assert!(
        text.contains("none of 2 runs completed: 2 timeout"),
        "{text}"
    );
}

/// Without --corpus a failing run goes to ./corpus, except where ./corpus is committed to
/// git: then to target/corpus, and the committed corpus is left alone.
#[test]
fn failing_runs_never_land_in_a_committed_corpus_unasked() {
    let ring = spec("ring.toml");
    let r = ring.to_str().unwrap();
    // Not a checkout: ./corpus.
    let d = tempfile::tempdir().unwrap();
    let out = bin()
        .args(["run", r])
        .current_dir(d.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        std::fs::read_dir(d.path().join("corpus")).unwrap().count(),
        1
    );
    // A checkout with a committed corpus/.
    let g = tempfile::tempdir().unwrap();
    let git = |args: &[&str]| {
        let s = Command::new("git")
            .args(["-c", "user.name=t", "-c", "user.email=t@t"])
            .args(args)
            .current_dir(g.path())
            .output()
            .expect("git on PATH");
        assert!(s.status.success(), "git {args:?}");
    };
    git(&["init", "-q"]);
    std::fs::create_dir(g.path().join("corpus")).unwrap();
    std::fs::write(g.path().join("corpus/README.md"), "kept\n").unwrap();
    git(&["add", "corpus"]);
    git(&["commit", "-qm", "corpus"]);
    let out = bin()
        .args(["run", r])
        .current_dir(g.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    let err = String::from_utf8(out.stderr).unwrap();
    assert!(err.contains("saved target/corpus/ring-violation-"), "{err}");
    assert_eq!(
        std::fs::read_dir(g.path().join("corpus")).unwrap().count(),
        1
    );
    // Asked for explicitly, it goes there.
    let out = bin()
        .args(["run", r, "--corpus", "corpus"])
        .current_dir(g.path())
        .output()
        .unwrap();
    assert_eq!(out.status.code(), Some(1));
    assert_eq!(
        std::fs::read_dir(g.path().join("corpus")).unwrap().count(),
        2
    );
}

/// A failing run is run twice, the second time to record it: its frames are drawn once,
/// and the trace it saves replays to the same failure.
#[test]
fn a_failing_run_draws_its_frames_once_and_saves_a_replayable_trace() {
    let dir = tempfile::tempdir().unwrap();
    let corpus = dir.path().join("corpus");
    let out = run(&[
        "run",
        spec("corridor.toml").to_str().unwrap(),
        "--seed",
        "11",
        "--render",
        "ascii",
        "--every",
        "20",
        "--corpus",
        corpus.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1), "{out:?}");
    let text = String::from_utf8(out.stdout).unwrap();
    let frames: Vec<&str> = text.lines().filter(|l| l.starts_with("tick ")).collect();
    // Every 20th tick, then the final picture.
    let mut want: Vec<String> = (1..=9).map(|k| format!("tick {}", 20 * k - 1)).collect();
    want.push("tick 184 (deadlock)".into());
    assert_eq!(frames, want, "{text}");
    let saved: Vec<_> = std::fs::read_dir(&corpus).unwrap().collect();
    assert_eq!(saved.len(), 1);
    let trace = saved[0].as_ref().unwrap().path();
    let replay = run(&["replay", trace.to_str().unwrap()]);
    let said = String::from_utf8_lossy(&replay.stdout);
    assert!(
        said.contains("identical over 185 ticks, outcome deadlock"),
        "{said}"
    );
}
