//! `examples/greedy.rs`, a controller written from scratch against the public API, gets the
//! whole command line through `cli::main_with`: this builds that example and drives it as a
//! user would (run, check with a failing run saved, replay of the saved trace), and checks
//! that the stock binary, which does not know `greedy`, still draws its traces.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

/// Builds the example with the profile this test was built with, and returns its path.
fn greedy() -> PathBuf {
    let exe = std::env::current_exe().unwrap();
    // target/<profile>/deps/greedy-HASH
    let profile_dir = exe.parent().unwrap().parent().unwrap().to_path_buf();
    // `debug` is where the dev and test profiles build; any other folder is its profile.
    let profile = profile_dir.file_name().unwrap().to_str().unwrap();
    let mut build = Command::new(env!("CARGO"));
    build
        .args(["build", "--quiet", "--example", "greedy"])
        .current_dir(root());
    if profile != "debug" {
        build.args(["--profile", profile]);
    }
    let status = build.status().unwrap();
    assert!(status.success(), "building examples/greedy.rs failed");
    profile_dir.join("examples").join("greedy")
}

fn ok(out: &Output) -> String {
    String::from_utf8_lossy(&out.stdout).into_owned()
}

fn err(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn an_example_controller_gets_run_check_and_replay() {
    let bin = greedy();
    let d = tempfile::tempdir().unwrap();
    let ring = root().join("specs/ring.toml");
    let square = root().join("specs/square.toml");
    let run = |args: &[&str]| {
        Command::new(&bin)
            .args(args)
            .current_dir(d.path())
            .output()
            .unwrap()
    };

    // run: the controller is offered by name, and its spec is listed in --help.
    let help = run(&["run", "--help"]);
    assert!(ok(&help).contains("greedy"), "{}", ok(&help));
    let t = d.path().join("g.trace");
    let out = run(&[
        "run",
        square.to_str().unwrap(),
        "--controller",
        "greedy",
        "--json",
        "--trace",
        t.to_str().unwrap(),
        "--corpus",
        d.path().to_str().unwrap(),
    ]);
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).expect("one JSON object");
    assert_eq!(v["controller"], "greedy");
    assert!(t.exists());
    // Greedy filling from the nearest cell walls in empty target cells: the oracle says so.
    assert_eq!(v["outcome"], "violation", "{}", err(&out));
    assert_eq!(out.status.code(), Some(1));

    // check: a campaign whose failing runs are saved as traces.
    let corpus = d.path().join("found");
    let out = run(&[
        "check",
        ring.to_str().unwrap(),
        "--controller",
        "greedy",
        "--seeds",
        "0..4",
        "--corpus",
        corpus.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1), "{}", err(&out));
    assert!(ok(&out).contains("4 runs, 4 failed"), "{}", ok(&out));
    let mut saved: Vec<PathBuf> = std::fs::read_dir(&corpus)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "trace"))
        .collect();
    saved.sort();
    assert_eq!(saved.len(), 4, "{saved:?}");

    // replay: the saved trace reproduces, and the failure is explained.
    let out = run(&["replay", saved[0].to_str().unwrap()]);
    assert_eq!(out.status.code(), Some(0), "{}", err(&out));
    let text = ok(&out);
    assert!(text.starts_with("identical over "), "{text}");
    assert!(text.contains("no-unreachable-hole at tick"), "{text}");

    // The stock binary refuses to re-run a greedy trace, naming the file...
    let stock = |args: &[&str]| {
        Command::new(env!("CARGO_BIN_EXE_swarmcheck"))
            .args(args)
            .current_dir(d.path())
            .output()
            .unwrap()
    };
    let s = saved[0].to_str().unwrap();
    let out = stock(&["replay", s]);
    assert_eq!(out.status.code(), Some(2));
    assert!(
        err(&out).contains(s) && err(&out).contains("unknown controller \"greedy\""),
        "{}",
        err(&out)
    );
    // ...but draws, exports and views it, since none of that needs the controller.
    let out = stock(&["replay", s, "--render", "ascii"]);
    assert_eq!(out.status.code(), Some(0), "{}", err(&out));
    assert!(ok(&out).contains("recorded (not re-run)"), "{}", ok(&out));
    assert!(ok(&out).contains('!'), "the failure's cells are marked");
    for args in [
        vec!["export", s],
        vec!["view", s, "-o", "g.html"],
        vec!["diff", s, s],
    ] {
        let out = stock(&args);
        assert_eq!(out.status.code(), Some(0), "{args:?}: {}", err(&out));
    }
}
