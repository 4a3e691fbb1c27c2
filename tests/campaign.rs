//! Campaigns that survive a kill and a full disk: the journal, resuming, and the report an
//! interrupted campaign ends with (byte-identical to an uninterrupted one's).

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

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

/// The campaign's arguments, with its corpus and report in `dir`.
fn args(dir: &Path, seeds: &str) -> Vec<String> {
    vec![
        "check".into(),
        spec("ring.toml"),
        spec("corridor.toml"),
        "--seeds".into(),
        seeds.into(),
        "--jobs".into(),
        "2".into(),
        "--corpus".into(),
        dir.join("corpus").display().to_string(),
        "--json-report".into(),
        dir.join("report.json").display().to_string(),
    ]
}

fn journal_in(dir: &Path) -> Option<PathBuf> {
    std::fs::read_dir(dir.join("corpus"))
        .ok()?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .find(|p| p.extension().is_some_and(|e| e == "journal"))
}

fn lines(p: &Path) -> usize {
    std::fs::read(p).map_or(0, |b| b.iter().filter(|&&c| c == b'\n').count())
}

fn reference(seeds: &str) -> (Vec<u8>, Duration) {
    let d = tempfile::tempdir().unwrap();
    let t = Instant::now();
    let out = bin().args(args(d.path(), seeds)).output().unwrap();
    let took = t.elapsed();
    assert_eq!(
        out.status.code(),
        Some(1),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(
        journal_in(d.path()).is_none(),
        "a finished campaign removes its journal"
    );
    (std::fs::read(d.path().join("report.json")).unwrap(), took)
}

#[test]
fn a_killed_campaign_resumes_to_the_same_report() {
    let seeds = "0..400";
    let (want, full) = reference(seeds);
    let d = tempfile::tempdir().unwrap();
    let started = Instant::now();
    let mut child = bin()
        .args(args(d.path(), seeds))
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    // Wait for some finished runs in the journal, then SIGKILL.
    let journal = loop {
        if let Some(j) = journal_in(d.path()).filter(|j| lines(j) > 40) {
            break j;
        }
        assert!(
            child.try_wait().unwrap().is_none(),
            "the campaign finished before the kill"
        );
        assert!(started.elapsed() < Duration::from_secs(120));
        std::thread::sleep(Duration::from_millis(5));
    };
    child.kill().unwrap();
    child.wait().unwrap();
    let killed_at = started.elapsed();
    let kept = lines(&journal) - 1;
    // A line torn by the kill (here made by hand) is dropped on resume.
    {
        use std::io::Write;
        let mut f = std::fs::OpenOptions::new()
            .append(true)
            .open(&journal)
            .unwrap();
        f.write_all(br#"{"scenario":"specs/ri"#).unwrap();
    }
    assert!(kept < 800, "killed mid-way ({kept} of 800 runs)");
    assert!(
        !d.path().join("report.json").exists(),
        "no report from a killed campaign"
    );

    // A resume against a different campaign is refused, and changes nothing.
    let mut other = args(d.path(), "0..401");
    other.extend(["--resume".into(), journal.display().to_string()]);
    let out = bin().args(&other).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("different campaign"), "{err}");
    assert_eq!(lines(&journal) - 1, kept);

    // A journal whose runs this build does not make (as an older build's would not) is
    // refused before any run, and kept as it was.
    let orig = std::fs::read(&journal).unwrap();
    let text = String::from_utf8(orig.clone()).unwrap();
    let bumped = text
        .split_inclusive('\n')
        .map(|l| match l.split_once("\"ticks\":") {
            Some((a, b)) => {
                let n = b.find(|c: char| !c.is_ascii_digit()).unwrap();
                let t: u64 = b[..n].parse().unwrap();
                format!("{a}\"ticks\":{}{}", t + 1, &b[n..])
            }
            None => l.to_string(),
        })
        .collect::<String>();
    assert_ne!(bumped, text);
    std::fs::write(&journal, &bumped).unwrap();
    let out = bin().args(args(d.path(), seeds)).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("written by another build"), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    // Every whole line is kept (opening it drops the torn one, as a resume does).
    let whole = &bumped[..=bumped.rfind('\n').unwrap()];
    assert!(
        std::fs::read_to_string(&journal).unwrap() == whole,
        "the refused journal was changed"
    );
    std::fs::write(&journal, &orig).unwrap();

    // The same command goes on from the journal.
    let t = Instant::now();
    let out = bin().args(args(d.path(), seeds)).output().unwrap();
    let resumed = t.elapsed();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains(&format!("{kept} more resumed")), "{err}");
    let got = std::fs::read(d.path().join("report.json")).unwrap();
    assert!(
        got == want,
        "the resumed report differs from the uninterrupted one"
    );
    assert!(!journal.exists());
    eprintln!(
        "kill/resume: uninterrupted {:.2} s; killed after {:.2} s with {kept} of 800 runs journaled; resumed in {:.2} s",
        full.as_secs_f64(),
        killed_at.as_secs_f64(),
        resumed.as_secs_f64()
    );
}

#[test]
fn outputs_are_checked_before_any_run() {
    let d = tempfile::tempdir().unwrap();
    // The report's folder does not exist: refused, nothing created.
    let mut a = args(d.path(), "0..4");
    let i = a.iter().position(|x| x == "--json-report").unwrap();
    a[i + 1] = d.path().join("missing/report.json").display().to_string();
    let out = bin().args(&a).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains("missing/report.json") && err.contains("does not exist"),
        "{err}"
    );
    assert!(!d.path().join("missing").exists() && !d.path().join("corpus").exists());
    // The report is a folder.
    std::fs::create_dir(d.path().join("report.json")).unwrap();
    let out = bin().args(args(d.path(), "0..4")).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&out.stderr).contains("is a folder"));
    std::fs::remove_dir(d.path().join("report.json")).unwrap();
    // --resume of a journal that does not exist.
    let mut a = args(d.path(), "0..4");
    a.extend([
        "--resume".into(),
        d.path().join("none.journal").display().to_string(),
    ]);
    let out = bin().args(&a).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains("none.journal"), "{err}");
    // The corpus's parent does not exist.
    let mut a = args(d.path(), "0..4");
    let i = a.iter().position(|x| x == "--corpus").unwrap();
    a[i + 1] = d.path().join("a/b/corpus").display().to_string();
    let out = bin().args(&a).output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    assert!(!d.path().join("a").exists());
}

#[cfg(target_os = "linux")]
#[test]
fn a_full_disk_stops_the_campaign_and_keeps_the_journal() {
    let seeds = "0..300";
    let (want, _) = reference(seeds);
    let d = tempfile::tempdir().unwrap();
    // A 64 KiB file-size limit (SIGXFSZ ignored, so writes fail with EFBIG): the saved
    // traces fit, the journal outgrows it part-way.
    let cmd = "trap '' XFSZ; ulimit -f 64; exec \"$0\" \"$@\"";
    let out: Output = Command::new("bash")
        .arg("-c")
        .arg(cmd)
        .arg(env!("CARGO_BIN_EXE_swarmcheck"))
        .args(args(d.path(), seeds))
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert_eq!(
        out.status.code(),
        Some(5),
        "a failure found and a write failed: {err}"
    );
    assert!(
        err.contains("stopped after") && err.contains("journal"),
        "{err}"
    );
    assert!(
        stdout.contains("specs/ring.toml"),
        "the table of what finished: {stdout}"
    );
    assert!(!d.path().join("report.json").exists());
    let journal = journal_in(d.path()).expect("the journal is kept");
    let kept = lines(&journal) - 1;
    assert!(kept > 10 && kept < 600, "{kept}");
    // Nothing saved is damaged: every trace in the corpus decodes.
    for e in std::fs::read_dir(d.path().join("corpus")).unwrap() {
        let p = e.unwrap().path();
        if p.extension().is_some_and(|e| e == "trace") {
            swarmcheck::trace::Trace::load(&p).unwrap();
        }
    }
    // With room again, the same command finishes from the journal.
    let out = bin().args(args(d.path(), seeds)).output().unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(err.contains("more resumed"), "{err}");
    assert!(std::fs::read(d.path().join("report.json")).unwrap() == want);
}
