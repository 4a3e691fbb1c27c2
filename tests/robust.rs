//! Hostile and careless input to the command line: refused with exit 2 and one line naming
//! the file, never a panic; resources bounded; write failures reported with the outcome.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use xxhash_rust::xxh3::xxh3_64;

fn spec(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("specs")
        .join(name)
}

fn run_in(cwd: &Path, args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_swarmcheck"))
        .args(args)
        .current_dir(cwd)
        .output()
        .unwrap()
}

fn bad(out: &Output, want: &str) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains(want), "{want:?} not in {err}");
    assert!(!err.contains("panicked"), "{err}");
    err
}

fn tiny(d: &Path) -> PathBuf {
    let p = d.join("tiny.toml");
    std::fs::write(
        &p,
        "bots = 2\nradius = 1\n[shape]\nmap = \"\"\"\nF....\n.##..\n.#..X\n....F\n\"\"\"\n",
    )
    .unwrap();
    p
}

#[test]
fn flags_out_of_range_are_refused() {
    let d = tempfile::tempdir().unwrap();
    let sq = spec("square.toml");
    let sq = sq.to_str().unwrap();
    let c = d.path().join("c");
    let c = c.to_str().unwrap();
    bad(
        &run_in(d.path(), &["run", sq, "--radius", "4294967295"]),
        "at most 4096",
    );
    bad(
        &run_in(d.path(), &["run", sq, "--radius", "4097"]),
        "at most 4096",
    );
    bad(
        &run_in(d.path(), &["run", sq, "--render", "ascii", "--every", "0"]),
        "--every 0",
    );
    bad(
        &run_in(
            d.path(),
            &["bench", sq, "--bots", "1", "--seeds", "1", "--sides", "8"],
        ),
        "--sides",
    );
    bad(
        &run_in(
            d.path(),
            &[
                "check",
                sq,
                "--seeds",
                "0..18446744073709551615",
                "--corpus",
                c,
            ],
        ),
        "--memory-limit",
    );
    bad(
        &run_in(d.path(), &["run", sq, "--memory-limit", "12X"]),
        "--memory-limit",
    );
    // A random fault plan over 2^64 ticks would never finish drawing.
    let huge = [
        "--faults",
        "random:0.5",
        "--livelock-ticks",
        "18446744073709551615",
    ];
    let huge2 = ["--max-ticks", "18446744073709551615"];
    let mut a = vec!["run", sq];
    a.extend(huge);
    a.extend(huge2);
    bad(&run_in(d.path(), &a), "--faults");
    // The largest radius is accepted (and cannot wrap the sensing window).
    let out = run_in(
        d.path(),
        &["run", sq, "--radius", "4096", "--corpus", c, "--json"],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["outcome"], "complete");
    // --jobs 0 is one thread per core.
    let out = run_in(
        d.path(),
        &["check", sq, "--seeds", "0..2", "--jobs", "0", "--corpus", c],
    );
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(0), "{err}");
    assert!(!err.contains("on 0 threads"), "{err}");
}

#[test]
fn memory_is_estimated_before_the_run() {
    let d = tempfile::tempdir().unwrap();
    let big = d.path().join("big.toml");
    std::fs::write(
        &big,
        "bots = 65536\nwidth = 1024\nheight = 1024\n[shape]\npolygon = [[0,0],[9,0],[9,9],[0,9]]\n",
    )
    .unwrap();
    let err = bad(
        &run_in(d.path(), &["run", big.to_str().unwrap()]),
        "--memory-limit",
    );
    assert!(err.contains("big.toml"), "{err}");
    let c = d.path().join("c");
    bad(
        &run_in(
            d.path(),
            &[
                "check",
                big.to_str().unwrap(),
                "--seeds",
                "0..1",
                "--corpus",
                c.to_str().unwrap(),
            ],
        ),
        "--memory-limit",
    );
}

#[test]
fn replay_at_past_the_end_and_a_sealed_but_inconsistent_trace() {
    let d = tempfile::tempdir().unwrap();
    let s = tiny(d.path());
    let t = d.path().join("t.trace");
    let out = run_in(
        d.path(),
        &[
            "run",
            s.to_str().unwrap(),
            "--trace",
            t.to_str().unwrap(),
            "--corpus",
            "c",
        ],
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let ts = t.to_str().unwrap();
    bad(
        &run_in(
            d.path(),
            &["replay", ts, "--render", "ascii", "--at", "100000"],
        ),
        "--at",
    );
    bad(
        &run_in(
            d.path(),
            &["replay", ts, "--render", "ascii", "--every", "0"],
        ),
        "--every",
    );
    let out = run_in(d.path(), &["replay", ts, "--render", "ascii", "--at", "0"]);
    assert_eq!(out.status.code(), Some(0));
    // Make the first bot start off the grid, reseal the checksum: refused by every reader.
    let trace = swarmcheck::trace::Trace::load(&t).unwrap();
    let mut evil = trace.clone();
    evil.scenario.starts[0] = swarmcheck::world::Pos::new(999, 0);
    let mut bytes = evil.encode();
    let n = bytes.len() - 8;
    let sum = xxh3_64(&bytes[..n]);
    bytes[n..].copy_from_slice(&sum.to_le_bytes());
    let e = d.path().join("evil.trace");
    std::fs::write(&e, &bytes).unwrap();
    let es = e.to_str().unwrap();
    for args in [
        vec!["replay", es],
        vec!["diff", es, ts],
        vec!["export", es, "--jsonl"],
        vec!["shrink", es, "-o", "x.trace"],
    ] {
        let err = bad(&run_in(d.path(), &args), "off the grid");
        assert!(err.contains("evil.trace"), "{err}");
    }
}

#[cfg(target_os = "linux")]
#[test]
fn a_write_that_fails_at_the_end_still_reports_the_outcome() {
    let d = tempfile::tempdir().unwrap();
    let ring = spec("ring.toml");
    // Seed 0 of the ring is a violation; a 1 KiB file-size limit makes the recording (kept
    // in temporary files), and with it the --trace and the corpus save, fail.
    let out = Command::new("bash")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 1; exec \"$0\" \"$@\"")
        .arg(env!("CARGO_BIN_EXE_swarmcheck"))
        .args([
            "run",
            ring.to_str().unwrap(),
            "--seed",
            "0",
            "--trace",
            "t.trace",
        ])
        .args(["--corpus", "c", "--json"])
        .current_dir(d.path())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(
        out.status.code(),
        Some(5),
        "violation (1) + write failed (4): {err}"
    );
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["outcome"], "violation");
    assert!(err.contains("t.trace: cannot write"), "{err}");
    assert!(err.contains("cannot save the failing run"), "{err}");
    assert!(!d.path().join("t.trace").exists());
}
