//! The progress bar (`cli::Progress`): drawn on a terminal once the work has run for a
//! second, and kept out of logs. `check` and `bench` run under util-linux `script`, which
//! gives the binary a pseudo-terminal and copies what it draws to our stdout, and again with
//! stderr piped, as in a CI log or a redirect.
//!
//! These tests need `script`: under CI (`CI=true`) a missing `script` fails them; elsewhere
//! they say so and pass. `TERM` is set to `xterm` for every run: with `TERM` unset or
//! `dumb`, indicatif treats even a terminal as one it must not draw on, so a test that
//! inherited such an environment would prove nothing either way. `RAYON_NUM_THREADS` is 1
//! (bench's runs use rayon's global pool; `check` gets `--jobs 1`), so every run uses one
//! core and lasts about as long each time.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// One command at a time: the runs must last over a second, and two cores are shared.
static ONE_AT_A_TIME: Mutex<()> = Mutex::new(());

/// `check` on the pentagram: about 3 s in a release build on one thread of an idle
/// machine (80 seeds took 0.8 s once runs went unrecorded, and drew no bar).
const CHECK_SEEDS: u64 = 300;
/// `bench` on the pentagram with 4 bots on one thread: about 3 s, all but the last
/// third of a second (the engine's cost, measured after the runs) under the bar.
const BENCH_SEEDS: u64 = 300;

/// `script`, or `None` (and a note) when it is missing outside CI. Under CI a missing
/// `script` fails the test.
fn script() -> Option<PathBuf> {
    let on_path = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|p| p.join("script"))
            .find(|p| p.is_file())
    });
    let found = on_path.or_else(|| {
        let p = PathBuf::from("/usr/bin/script");
        p.is_file().then_some(p)
    });
    if found.is_none() {
        let ci = std::env::var("CI").is_ok_and(|v| v == "true" || v == "1");
        assert!(
            !ci,
            "script (util-linux) is not on PATH; under CI it must be"
        );
        eprintln!("note: script (util-linux) not on PATH; skipping this terminal test");
    }
    found
}

fn spec(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("specs")
        .join(name)
        .display()
        .to_string()
}

/// `s` quoted for `sh -c`, which is how `script -c` runs its command.
fn sh_quote(s: &str) -> String {
    format!("'{}'", s.replace('\'', r"'\''"))
}

/// Runs the binary with `args` in `dir` on a pseudo-terminal (stdin, stdout and stderr all
/// on it); returns everything the terminal received, stdout and stderr interleaved.
fn on_terminal(script: &Path, dir: &Path, args: &[String]) -> (Output, String) {
    let mut line = sh_quote(env!("CARGO_BIN_EXE_swarmcheck"));
    for a in args {
        line.push(' ');
        line.push_str(&sh_quote(a));
    }
    let out = Command::new(script)
        // -q: no "Script started" lines; -e: exit with the command's status; -c: the
        // command; /dev/null: no typescript file (what it drew arrives on our stdout).
        .args(["-q", "-e", "-c", &line, "/dev/null"])
        .env("TERM", "xterm")
        .env("RAYON_NUM_THREADS", "1")
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let seen = String::from_utf8_lossy(&out.stdout).into_owned();
    (out, seen)
}

/// Runs the binary with `args` in `dir`, stdout and stderr piped; returns the output and
/// how long it took.
fn piped(dir: &Path, args: &[String]) -> (Output, Duration) {
    let started = Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_swarmcheck"))
        .args(args)
        .env("TERM", "xterm")
        .env("RAYON_NUM_THREADS", "1")
        .current_dir(dir)
        .stdin(Stdio::null())
        .output()
        .unwrap();
    (out, started.elapsed())
}

/// The bar's own text for `len` units of `unit` (the template is
/// `elapsed [bar] pos/len unit (per_sec, eta …)`); no summary line contains it.
fn bar_text(len: u64, unit: &str) -> String {
    format!("/{len} {unit} (")
}

/// What a drawn and then cleared bar leaves in the terminal's stream.
fn assert_bar_drawn(seen: &str, len: u64, unit: &str) {
    assert!(
        seen.contains(&bar_text(len, unit)),
        "no bar ({:?}) on the terminal:\n{seen}",
        bar_text(len, unit)
    );
    assert!(
        seen.contains("[="),
        "no bar characters on the terminal:\n{seen}"
    );
    // indicatif redraws in place: carriage returns and "erase line" (ESC [ 2 K), which
    // `finish_and_clear` also uses to leave the terminal clean.
    assert!(seen.contains('\r'), "no carriage return on the terminal");
    assert!(
        seen.contains("\x1b[2K"),
        "no erase-line sequence on the terminal"
    );
}

/// Nothing of the bar in a captured stream.
fn assert_no_bar(what: &str, text: &[u8], len: u64, unit: &str) {
    let text = String::from_utf8_lossy(text);
    assert!(
        !text.contains(&bar_text(len, unit)) && !text.contains("[="),
        "a bar in {what}:\n{text}"
    );
    assert!(!text.contains('\r'), "a carriage return in {what}:\n{text}");
    assert!(
        !text.contains('\x1b'),
        "an escape sequence in {what}:\n{text}"
    );
}

/// The piped run must itself last over the bar's one-second delay, or "no bar" would hold
/// for the wrong reason. The same work drew its bar on the terminal just before, which it
/// does only after a second, so this holds unless the machine's speed changed under us.
fn assert_long_enough(took: Duration, what: &str) {
    assert!(
        took > Duration::from_secs(1),
        "{what} took only {took:?}: too short to show that a pipe, not the one-second delay, \
         keeps the bar out; raise its seed count"
    );
}

fn check_args(corpus: &Path, seeds: u64) -> Vec<String> {
    vec![
        "check".into(),
        spec("pentagram.toml"),
        "--seeds".into(),
        format!("0..{seeds}"),
        "--jobs".into(),
        "1".into(),
        "--corpus".into(),
        corpus.display().to_string(),
    ]
}

#[test]
fn check_draws_its_bar_on_a_terminal_and_not_into_a_pipe() {
    let Some(script) = script() else { return };
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let args = check_args(&dir.path().join("corpus"), CHECK_SEEDS);

    let (out, seen) = on_terminal(&script, dir.path(), &args);
    assert_eq!(out.status.code(), Some(0), "on a terminal:\n{seen}");
    assert_bar_drawn(&seen, CHECK_SEEDS, "runs");
    assert!(
        seen.contains(&format!("{CHECK_SEEDS} runs, 0 failed")),
        "the summary is missing on the terminal:\n{seen}"
    );

    let (out, took) = piped(dir.path(), &args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "piped: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_long_enough(took, "check, piped,");
    assert_no_bar("check's piped stderr", &out.stderr, CHECK_SEEDS, "runs");
    assert_no_bar("check's piped stdout", &out.stdout, CHECK_SEEDS, "runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains(&format!("{CHECK_SEEDS} runs, 0 failed")),
        "the summary is missing from the piped stdout:\n{stdout}"
    );
}

#[test]
fn check_that_ends_within_a_second_draws_no_bar_even_on_a_terminal() {
    let Some(script) = script() else { return };
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    let args = check_args(&dir.path().join("corpus"), 2);
    let started = Instant::now();
    let (out, seen) = on_terminal(&script, dir.path(), &args);
    let took = started.elapsed();
    assert_eq!(out.status.code(), Some(0), "{seen}");
    assert!(
        took < Duration::from_millis(900),
        "two runs took {took:?}; the test needs them under the bar's one-second delay"
    );
    assert!(
        !seen.contains(&bar_text(2, "runs")) && !seen.contains("[="),
        "a bar for work that ended within a second:\n{seen}"
    );
    assert!(seen.contains("2 runs, 0 failed"), "{seen}");
}

#[test]
fn bench_draws_its_bar_on_a_terminal_and_not_into_a_pipe() {
    let Some(script) = script() else { return };
    let _one = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let dir = tempfile::tempdir().unwrap();
    // One controller and one bot count: the bar counts seeds; two small sides keep the
    // engine-cost part after it short.
    let args: Vec<String> = [
        "bench",
        &spec("pentagram.toml"),
        "--bots",
        "4",
        "--seeds",
        &BENCH_SEEDS.to_string(),
        "--controller",
        "paper",
        "--sides",
        "8,16",
    ]
    .map(String::from)
    .to_vec();

    let (out, seen) = on_terminal(&script, dir.path(), &args);
    assert_eq!(out.status.code(), Some(0), "on a terminal:\n{seen}");
    assert_bar_drawn(&seen, BENCH_SEEDS, "runs");
    assert!(
        seen.contains("fitted exponent"),
        "no report on the terminal:\n{seen}"
    );

    let (out, took) = piped(dir.path(), &args);
    assert_eq!(
        out.status.code(),
        Some(0),
        "piped: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_long_enough(took, "bench, piped,");
    assert_no_bar("bench's piped stderr", &out.stderr, BENCH_SEEDS, "runs");
    assert_no_bar("bench's piped stdout", &out.stdout, BENCH_SEEDS, "runs");
}
