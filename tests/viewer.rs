//! `render --svg` and `view`: the SVG frame, the HTML page, and the page in a real browser
//! (headless Chromium, driven through URL hash parameters and read back with `--dump-dom`).
//!
//! Every test records its own trace through the binary, so none depends on `corpus/`.
//! Browser tests need `chromium` on PATH: under CI (`CI=true`) a missing browser fails the
//! test; elsewhere the test says so and passes.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::sync::Mutex;
use swarmcheck::engine::EventKind;
use swarmcheck::trace::Trace;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_swarmcheck"))
}

fn spec(name: &str) -> String {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("specs")
        .join(name)
        .display()
        .to_string()
}

/// Runs the binary in `dir` (so a failing run's corpus lands there, never in the repo).
fn cli(args: &[&str], dir: &Path) -> Output {
    bin().args(args).current_dir(dir).output().unwrap()
}

/// Records `run SPEC --seed S` into `dir/name` and returns the path and the trace.
fn record(dir: &Path, spec_file: &str, extra: &[&str], name: &str) -> (PathBuf, Trace) {
    let path = dir.join(name);
    let mut args = vec!["run", spec_file, "--trace", path.to_str().unwrap()];
    args.extend_from_slice(extra);
    let out = cli(&args, dir);
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let trace = Trace::load(&path).unwrap();
    (path, trace)
}

/// The ring's seed 0 ends in a violation today; if the controller changes so that it no
/// longer does, look for a seed that does, so the failure tests keep testing a failure.
fn violating_trace(dir: &Path) -> (PathBuf, Trace) {
    for seed in 0..40 {
        let s = seed.to_string();
        let (p, t) = record(
            dir,
            &spec("ring.toml"),
            &["--seed", &s],
            &format!("ring-{seed}.trace"),
        );
        if t.outcome.name() == "violation" {
            return (p, t);
        }
    }
    panic!("no violating ring run in seeds 0..40");
}

/// Blocks at frame `k` (the state after `k` ticks), counted from the trace's drop events.
fn blocks_at(t: &Trace, k: u64) -> usize {
    let mut cells = std::collections::BTreeSet::new();
    for rec in t.ticks.iter().take(k as usize) {
        for e in rec.events {
            if let EventKind::Drop { at } = e.kind {
                cells.insert(at);
            }
        }
    }
    cells.len()
}

fn failure_tick(t: &Trace) -> u64 {
    match &t.outcome {
        swarmcheck::Outcome::Violation { tick, .. }
        | swarmcheck::Outcome::Deadlock { tick, .. } => *tick,
        o => panic!("not a failure: {o:?}"),
    }
}

/// Where tests leave files for people to look at (the failure screenshot, the figures).
fn out_dir() -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("viewer");
    std::fs::create_dir_all(&d).unwrap();
    d
}

#[test]
fn svg_frame_parses_and_has_the_traces_blocks() {
    let d = tempfile::tempdir().unwrap();
    let (trace_path, t) = violating_trace(d.path());
    let n = t.ticks.len() as u64;
    let f = failure_tick(&t);
    for k in [0, 1, n / 3, n / 2, f, n] {
        let svg = d.path().join(format!("f{k}.svg"));
        let out = cli(
            &[
                "render",
                trace_path.to_str().unwrap(),
                "--svg",
                svg.to_str().unwrap(),
                "--at",
                &k.to_string(),
            ],
            d.path(),
        );
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
        let text = std::fs::read_to_string(&svg).unwrap();
        let doc = roxmltree::Document::parse(&text).unwrap_or_else(|e| panic!("frame {k}: {e}"));
        assert_eq!(doc.root_element().tag_name().name(), "svg");
        let class = |c: &str| {
            doc.descendants()
                .filter(|n| n.attribute("class") == Some(c))
                .count()
        };
        assert_eq!(class("block"), blocks_at(&t, k), "blocks at frame {k}");
        // The same count as the ASCII picture rebuilt from the events.
        if k > 0 {
            let pic = swarmcheck::trace::picture_from_events(&t, Some(k - 1));
            assert_eq!(class("block"), pic.matches('#').count(), "frame {k}");
        }
        let bots = t.scenario.starts.len();
        assert_eq!(class("bot"), bots, "every bot is drawn (none removed)");
        // Failure highlights from the failure's own frame on, never before.
        let named = if let swarmcheck::Outcome::Violation { cells, .. } = &t.outcome {
            cells.len()
        } else {
            0
        };
        assert_eq!(
            class("named-cell"),
            if k >= f { named } else { 0 },
            "frame {k}"
        );
        assert!(text.contains(&format!("frame {k} of {n}")));
    }
    // The default frame is the end.
    let svg = d.path().join("end.svg");
    let out = cli(
        &[
            "render",
            trace_path.to_str().unwrap(),
            "--svg",
            svg.to_str().unwrap(),
        ],
        d.path(),
    );
    assert_eq!(out.status.code(), Some(0));
    let text = std::fs::read_to_string(&svg).unwrap();
    assert!(text.contains(&format!("frame {n} of {n}")));
}

#[test]
fn svg_of_a_deadlock_draws_wait_for_arrows_among_its_bots() {
    let d = tempfile::tempdir().unwrap();
    // A corridor shared both ways deadlocks for some seeds; use the first that does.
    let mut found = None;
    for seed in 0..60 {
        let s = seed.to_string();
        let (p, t) = record(
            d.path(),
            &spec("corridor.toml"),
            &["--seed", &s, "--cycle-ticks", "8"],
            &format!("c{seed}.trace"),
        );
        if let swarmcheck::Outcome::Deadlock { bots, .. } = &t.outcome {
            if bots.len() >= 2 {
                found = Some((p, t));
                break;
            }
        }
    }
    let Some((p, t)) = found else {
        panic!("no corridor deadlock in seeds 0..60");
    };
    let svg = d.path().join("dl.svg");
    let out = cli(
        &[
            "render",
            p.to_str().unwrap(),
            "--svg",
            svg.to_str().unwrap(),
        ],
        d.path(),
    );
    assert_eq!(out.status.code(), Some(0));
    let text = std::fs::read_to_string(&svg).unwrap();
    let doc = roxmltree::Document::parse(&text).unwrap();
    let swarmcheck::Outcome::Deadlock { bots, .. } = &t.outcome else {
        unreachable!()
    };
    let named: Vec<u32> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("named-bot"))
        .map(|n| n.attribute("data-bot").unwrap().parse().unwrap())
        .collect();
    assert_eq!(&named, bots, "the deadlocked bots are highlighted");
    // Every arrow joins two deadlocked bots standing side by side.
    let f = swarmcheck::view::frame::Frame::at(&t, t.ticks.len() as u64);
    let a = &t.scenario.arena;
    let arrows: Vec<_> = doc
        .descendants()
        .filter(|n| n.attribute("class") == Some("wait"))
        .collect();
    assert!(!arrows.is_empty(), "a wait-for cycle stands side by side");
    for n in arrows {
        let from: u32 = n.attribute("data-from").unwrap().parse().unwrap();
        let to: u32 = n.attribute("data-to").unwrap().parse().unwrap();
        assert!(bots.contains(&from) && bots.contains(&to));
        assert!(a.adjacent(f.bots[from as usize].at, f.bots[to as usize].at));
    }
}

/// Asserts exit 2 and one line on stderr naming `file`.
fn assert_bad(out: &Output, file: &Path, want: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains(&file.display().to_string()), "{err}");
    assert!(err.contains(want), "{want:?} not in {err}");
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn bad_input_exits_2_with_one_line_naming_the_file() {
    let d = tempfile::tempdir().unwrap();
    let (good, t) = record(d.path(), &spec("square.toml"), &[], "ok.trace");
    let missing = d.path().join("missing.trace");
    let garbage = d.path().join("garbage.trace");
    std::fs::write(&garbage, b"this is not a trace at all").unwrap();
    let truncated = d.path().join("truncated.trace");
    let bytes = std::fs::read(&good).unwrap();
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    let flipped = d.path().join("flipped.trace");
    let mut b = bytes.clone();
    let mid = b.len() / 2;
    b[mid] ^= 0x55;
    std::fs::write(&flipped, &b).unwrap();
    let svg = d.path().join("x.svg");
    let html = d.path().join("x.html");
    for (file, want) in [
        (&missing, "cannot read"),
        (&garbage, "not a swarmcheck trace"),
        (&truncated, "truncated"),
        (&flipped, "checksum"),
    ] {
        let f = file.to_str().unwrap();
        assert_bad(
            &cli(&["render", f, "--svg", svg.to_str().unwrap()], d.path()),
            file,
            want,
        );
        assert_bad(
            &cli(&["view", f, "-o", html.to_str().unwrap()], d.path()),
            file,
            want,
        );
    }
    assert!(
        !svg.exists() && !html.exists(),
        "nothing written on bad input"
    );
    let n = t.ticks.len();
    let past = (n + 1).to_string();
    assert_bad(
        &cli(
            &[
                "render",
                good.to_str().unwrap(),
                "--svg",
                svg.to_str().unwrap(),
                "--at",
                &past,
            ],
            d.path(),
        ),
        &good,
        "past the end",
    );
    // The last frame itself is fine.
    let out = cli(
        &[
            "render",
            good.to_str().unwrap(),
            "--svg",
            svg.to_str().unwrap(),
            "--at",
            &n.to_string(),
        ],
        d.path(),
    );
    assert_eq!(out.status.code(), Some(0));
    // Usage errors are exit 2 as well.
    let out = cli(&["render", good.to_str().unwrap()], d.path());
    assert_eq!(out.status.code(), Some(2), "--svg is required");
}

#[test]
fn the_page_is_deterministic_and_self_contained() {
    let d = tempfile::tempdir().unwrap();
    let (p, t) = violating_trace(d.path());
    let a = d.path().join("a.html");
    let b = d.path().join("b.html");
    for o in [&a, &b] {
        let out = cli(
            &["view", p.to_str().unwrap(), "-o", o.to_str().unwrap()],
            d.path(),
        );
        assert_eq!(
            out.status.code(),
            Some(0),
            "{}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    let (ha, hb) = (std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
    assert_eq!(ha, hb, "the same bytes each time");
    let html = String::from_utf8(ha).unwrap();
    for bad in [
        "http://", "https://", "src=\"", "src='", "<link", "@import", "url(", "//cdn",
    ] {
        assert!(!html.contains(bad), "the page refers outside: {bad:?}");
    }
    assert!(html.contains(&t.scenario.name));
    // The default output name: the trace's stem plus .html, in the current folder.
    let out = cli(&["view", p.to_str().unwrap()], d.path());
    assert_eq!(out.status.code(), Some(0));
    let stem = p.file_stem().unwrap().to_string_lossy();
    let default = d.path().join(format!("{stem}.html"));
    assert_eq!(std::fs::read(&default).unwrap(), hb);
}

#[test]
fn check_prints_the_view_command_of_each_failing_run() {
    let d = tempfile::tempdir().unwrap();
    let out = cli(
        &[
            "check",
            &spec("ring.toml"),
            "--seeds",
            "0..4",
            "--corpus",
            "cc",
            "--json-report",
            "r.json",
        ],
        d.path(),
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    let report: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.path().join("r.json")).unwrap()).unwrap();
    let failing: Vec<&str> = report["runs"]
        .as_array()
        .unwrap()
        .iter()
        .filter(|r| {
            matches!(
                r["outcome"].as_str(),
                Some("violation" | "deadlock" | "livelock")
            )
        })
        .map(|r| r["trace"].as_str().unwrap())
        .collect();
    assert!(!failing.is_empty(), "the ring fails for some seed in 0..4");
    let lines: Vec<&str> = stdout
        .lines()
        .filter(|l| l.contains("swarmcheck view"))
        .collect();
    assert_eq!(lines.len(), failing.len(), "{stdout}");
    for name in failing {
        let line = lines
            .iter()
            .find(|l| l.contains(name))
            .unwrap_or_else(|| panic!("no view line for {name}: {stdout}"));
        // The printed command works as printed.
        let cmd = line.trim().trim_start_matches("view:").trim();
        let args: Vec<&str> = cmd.split_whitespace().skip(1).collect();
        let out = cli(&args, d.path());
        assert_eq!(
            out.status.code(),
            Some(0),
            "{cmd}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
        let page = args[args.len() - 1];
        assert!(d.path().join(page).exists(), "{page}");
    }
}

// ---- In a real browser.

static BROWSER: Mutex<()> = Mutex::new(());

/// The browser, or `None` (and a note) when it is missing outside CI. Under CI a missing
/// browser fails the test.
fn chromium() -> Option<PathBuf> {
    let found = std::env::var_os("PATH").and_then(|paths| {
        std::env::split_paths(&paths)
            .map(|p| p.join("chromium"))
            .find(|p| p.is_file())
    });
    if found.is_none() {
        let ci = std::env::var("CI").is_ok_and(|v| v == "true" || v == "1");
        assert!(
            !ci,
            "chromium is not on PATH; under CI it must be (.ci/run installs it)"
        );
        eprintln!("note: chromium not on PATH; skipping the browser part of this test");
    }
    found
}

/// Runs headless Chromium on `page` with `hash`, with extra flags; returns stdout.
fn browse(chrome: &Path, page: &Path, hash: &str, flags: &[&str]) -> String {
    let _one_at_a_time = BROWSER.lock().unwrap_or_else(|e| e.into_inner());
    let profile = tempfile::tempdir().unwrap();
    let url = format!("file://{}#{hash}", page.canonicalize().unwrap().display());
    let out = Command::new(chrome)
        .args([
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--no-first-run",
            "--hide-scrollbars",
            &format!("--user-data-dir={}", profile.path().display()),
        ])
        .args(flags)
        .arg(&url)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "chromium failed on {url}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// The page's state (`<pre id="state">`) after loading `page#hash`.
fn page_state(chrome: &Path, page: &Path, hash: &str) -> serde_json::Value {
    let dom = browse(
        chrome,
        page,
        hash,
        &["--virtual-time-budget=5000", "--dump-dom"],
    );
    let start = dom
        .find("<pre id=\"state\">")
        .unwrap_or_else(|| panic!("no state in the dumped page for #{hash}"))
        + "<pre id=\"state\">".len();
    let end = start + dom[start..].find("</pre>").unwrap();
    let text = dom[start..end]
        .replace("&lt;", "<")
        .replace("&gt;", ">")
        .replace("&quot;", "\"")
        .replace("&amp;", "&");
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("state {text:?}: {e}"))
}

fn assert_no_errors(state: &serde_json::Value) {
    assert_eq!(
        state["errors"], 0,
        "console errors: {}",
        state["errorMessages"]
    );
}

fn view(dir: &Path, trace: &Path, name: &str) -> PathBuf {
    let page = dir.join(name);
    let out = cli(
        &[
            "view",
            trace.to_str().unwrap(),
            "-o",
            page.to_str().unwrap(),
        ],
        dir,
    );
    assert_eq!(
        out.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    page
}

#[test]
fn browser_slider_shows_the_tick_and_the_traces_block_count() {
    let Some(chrome) = chromium() else { return };
    let d = tempfile::tempdir().unwrap();
    let (p, t) = violating_trace(d.path());
    let page = view(d.path(), &p, "run.html");
    let n = t.ticks.len() as u64;
    // The first frame, with no hash: frame 0, nothing placed.
    let s = page_state(&chrome, &page, "");
    assert_no_errors(&s);
    assert_eq!(s["frame"], 0);
    assert_eq!(s["ticks"], n);
    assert_eq!(s["blocks"], 0);
    assert!(s["firstFrameMs"].as_f64().is_some());
    for k in [1, 40, n / 2, n - 1, n] {
        let s = page_state(&chrome, &page, &format!("tick={k}"));
        assert_no_errors(&s);
        assert_eq!(s["slider"], k, "the slider moved");
        assert_eq!(s["frame"], k, "the frame shown");
        assert_eq!(s["blocks"], blocks_at(&t, k) as u64, "blocks at frame {k}");
    }
    // Past the end is clamped to the last frame, not an error.
    let s = page_state(&chrome, &page, &format!("tick={}", n + 50));
    assert_no_errors(&s);
    assert_eq!(s["frame"], n);
    // Following a bot is reflected in the state.
    let s = page_state(&chrome, &page, "tick=10&follow=1");
    assert_no_errors(&s);
    assert_eq!(s["followed"], 1);
}

#[test]
fn browser_faults_and_a_removed_bot_replay_without_errors() {
    let Some(chrome) = chromium() else { return };
    let d = tempfile::tempdir().unwrap();
    let (p, t) = record(
        d.path(),
        &spec("square.toml"),
        &[
            "--seed",
            "3",
            "--fault",
            "pause=20@10:0",
            "--fault",
            "remove@30:2",
            "--fault",
            "crash@12:1",
            "--fault",
            "blind=9@5:3",
        ],
        "faults.trace",
    );
    let page = view(d.path(), &p, "faults.html");
    let n = t.ticks.len() as u64;
    for hash in [
        "bench".to_string(),
        "tick=29&follow=2".to_string(),
        "tick=31&follow=2".to_string(),
        format!("tick={n}&follow=1"),
    ] {
        let s = page_state(&chrome, &page, &hash);
        assert_no_errors(&s);
        let k = s["frame"].as_u64().unwrap();
        assert_eq!(s["blocks"], blocks_at(&t, k) as u64, "#{hash}");
        let f = swarmcheck::view::frame::Frame::at(&t, k);
        assert_eq!(s["carried"], f.carried(), "#{hash}");
        assert_eq!(s["lost"], f.lost, "#{hash}");
    }
    // No failure: the button is there but does nothing.
    let s = page_state(&chrome, &page, "tick=5&failure");
    assert_no_errors(&s);
    assert_eq!(s["frame"], 5);
    assert_eq!(s["failureFrame"], serde_json::Value::Null);
}

#[test]
fn browser_go_to_failure_lands_one_tick_before_the_violation_and_screenshots_it() {
    let Some(chrome) = chromium() else { return };
    let d = tempfile::tempdir().unwrap();
    let (p, t) = violating_trace(d.path());
    let f = failure_tick(&t);
    let page = view(d.path(), &p, "run.html");
    let s = page_state(&chrome, &page, "failure");
    assert_no_errors(&s);
    assert_eq!(s["failureFrame"], f);
    assert_eq!(
        s["frame"], f,
        "frame F = the state before the failing tick F"
    );
    assert_eq!(s["slider"], f);
    assert_eq!(s["blocks"], blocks_at(&t, f) as u64);
    // A screenshot of that frame, next to the test output.
    let shot = out_dir().join("failure.png");
    let _ = std::fs::remove_file(&shot);
    browse(
        &chrome,
        &page,
        "failure",
        &[
            "--virtual-time-budget=5000",
            "--window-size=1500,1000",
            &format!("--screenshot={}", shot.display()),
        ],
    );
    let png = std::fs::read(&shot).expect("the screenshot is written");
    assert!(png.starts_with(b"\x89PNG\r\n\x1a\n") && png.len() > 10_000);
    eprintln!("failure screenshot: {}", shot.display());
}

/// Page weight, time to first frame and the time of a jump, for one trace; one line.
fn figures(chrome: &Path, dir: &Path, trace: &Path, t: &Trace, label: &str) -> String {
    let page = view(dir, trace, &format!("{label}.html"));
    let bytes = std::fs::metadata(&page).unwrap().len();
    let trace_bytes = std::fs::metadata(trace).unwrap().len();
    let n = t.ticks.len() as u64;
    let started = std::time::Instant::now();
    let s = page_state(chrome, &page, "");
    let wall = started.elapsed();
    assert_no_errors(&s);
    let first = s["firstFrameMs"].as_f64().expect("a first frame");
    let b = page_state(chrome, &page, "bench");
    assert_no_errors(&b);
    let mid = page_state(chrome, &page, &format!("tick={}", n / 2));
    assert_no_errors(&mid);
    assert_eq!(mid["blocks"], blocks_at(t, n / 2) as u64);
    let line = format!(
        "{label}: {} bots, {n} ticks; trace {trace_bytes} bytes, page {bytes} bytes; first frame at {first} ms after navigation start (decoding {} ms of it); 50 slider jumps: median {} ms, max {} ms; chromium run {:.2} s wall",
        t.scenario.starts.len(),
        s["initMs"],
        b["bench"]["medianMs"],
        b["bench"]["maxMs"],
        wall.as_secs_f64()
    );
    // Generous bounds: a page this heavy or this slow would be broken.
    assert!(bytes < 200_000_000, "{line}");
    assert!(first < 20_000.0, "{line}");
    line
}

#[test]
fn browser_page_weight_and_time_to_first_frame_pentagram_and_1000_bots() {
    let Some(chrome) = chromium() else { return };
    let d = tempfile::tempdir().unwrap();
    let (pentagram, tp) = record(
        d.path(),
        &spec("pentagram.toml"),
        &["--seed", "0"],
        "pentagram.trace",
    );
    let toml = d.path().join("big-square.toml");
    std::fs::write(
        &toml,
        "name = \"big-square\"\nmargin = 12\nbots = 4\n[shape]\npolygon = [[0, 0], [80, 0], [80, 80], [0, 80]]\n",
    )
    .unwrap();
    let (big, tb) = record(
        d.path(),
        toml.to_str().unwrap(),
        &[
            "--bots",
            "1000",
            "--max-ticks",
            "300",
            "--cycle-ticks",
            "1000",
            "--deadlock-ticks",
            "1000",
        ],
        "big.trace",
    );
    assert_eq!(tb.scenario.starts.len(), 1000);
    let lines = [
        figures(&chrome, d.path(), &pentagram, &tp, "pentagram"),
        figures(&chrome, d.path(), &big, &tb, "big-square-1000-bots"),
    ]
    .join("\n");
    eprintln!("{lines}");
    std::fs::write(out_dir().join("figures.txt"), lines + "\n").unwrap();
}

/// A long run, made up: 100 bots stepping back and forth for 100,000 ticks (10^7 events).
/// Heavy, so not run by default: `cargo test --profile checked --test viewer -- --ignored`.
#[test]
#[ignore]
fn browser_a_100000_tick_run_stays_responsive() {
    use swarmcheck::engine::Event;
    let Some(chrome) = chromium() else { return };
    let d = tempfile::tempdir().unwrap();
    let mut scenario = swarmcheck::Scenario::load(Path::new(&spec("square.toml"))).unwrap();
    scenario.set_bots(100).unwrap();
    let a = scenario.arena.clone();
    let starts: Vec<u32> = scenario.starts.iter().map(|&p| a.id(p)).collect();
    let mut ticks = swarmcheck::trace::Ticks::default();
    let order: Vec<u32> = (0..100).collect();
    let mut events = Vec::with_capacity(100);
    for t in 0..100_000u64 {
        events.clear();
        for (b, &c) in starts.iter().enumerate() {
            // Each bot steps to a free neighbour of its start and back.
            let n = a.n4(c).find(|&n| a.is_open(n)).unwrap_or(c);
            let to = if t % 2 == 0 { n } else { c };
            events.push(Event {
                tick: t,
                bot: b as u32,
                kind: EventKind::Move { to },
            });
        }
        ticks.push(&order, &events, t);
    }
    let trace = Trace {
        scenario,
        controller: "synthetic".into(),
        seed: 0,
        schedule: "synthetic".into(),
        check: swarmcheck::oracle::CheckMode::Fast,
        faults: swarmcheck::fault::FaultPlan::new(Vec::new()),
        initial: 0,
        ticks,
        outcome: swarmcheck::Outcome::Timeout,
    };
    let p = d.path().join("long.trace");
    std::fs::write(&p, trace.encode()).unwrap();
    let line = figures(
        &chrome,
        d.path(),
        &p,
        &trace,
        "synthetic-100-bots-100000-ticks",
    );
    eprintln!("{line}");
    std::fs::write(out_dir().join("figures-long.txt"), line + "\n").unwrap();
}
