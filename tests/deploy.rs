//! `deploy/` holds files that run elsewhere (a Slurm script, GitHub workflows, Kubernetes
//! manifests, a Dockerfile), so nothing here executes them. What can be checked without the
//! systems they are for: every shell script parses (`bash -n`, or `sh -n` for a `/bin/sh`
//! script), and every file in `deploy/` is of a kind this test knows, so that a new script
//! cannot slip in unchecked.
//!
//! YAML and the Dockerfile are not parsed: the crate has no YAML parser among its
//! dependencies, and none is added for this. The shell commands inside the workflows and
//! manifests are therefore not checked either.
//!
//! The shell must be on PATH: under CI (`CI=true`) a missing `bash` fails the test;
//! elsewhere the test says so and passes.

use std::path::{Path, PathBuf};
use std::process::Command;

/// What a file in `deploy/` is, by its name and first line.
#[derive(Debug, PartialEq, Eq)]
enum Kind {
    /// Run by this interpreter (`bash` or `sh`), checked with `-n`.
    Shell(&'static str),
    /// YAML (workflows, manifests): not parsed, see the module doc.
    Yaml,
    /// Not parsed, see the module doc.
    Dockerfile,
    /// Documentation.
    Markdown,
}

fn kind(path: &Path) -> Option<Kind> {
    let name = path.file_name()?.to_str()?;
    let text = std::fs::read_to_string(path).ok()?;
    let first = text.lines().next().unwrap_or("");
    if let Some(shebang) = first.strip_prefix("#!") {
        let interpreter = shebang.split_whitespace().collect::<Vec<_>>();
        // `#!/bin/bash`, `#!/usr/bin/env bash`, `#!/bin/sh`.
        let program = match interpreter.as_slice() {
            [env, prog, ..] if env.ends_with("/env") => *prog,
            [prog, ..] => prog.rsplit('/').next().unwrap_or(*prog),
            [] => return None,
        };
        return match program {
            "bash" => Some(Kind::Shell("bash")),
            "sh" => Some(Kind::Shell("sh")),
            _ => None,
        };
    }
    if name.ends_with(".sh") || name.ends_with(".sbatch") {
        // A script without a shebang: sbatch and sh run it with /bin/sh.
        return Some(Kind::Shell("sh"));
    }
    if name.ends_with(".yml") || name.ends_with(".yaml") {
        return Some(Kind::Yaml);
    }
    if name == "Dockerfile" {
        return Some(Kind::Dockerfile);
    }
    if name.ends_with(".md") {
        return Some(Kind::Markdown);
    }
    None
}

/// Every file under `dir`, sorted.
fn files(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut todo = vec![dir.to_path_buf()];
    while let Some(d) = todo.pop() {
        for e in std::fs::read_dir(&d).unwrap() {
            let p = e.unwrap().path();
            if p.is_dir() {
                todo.push(p);
            } else {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}

fn deploy() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("deploy")
}

/// Whether `program` runs at all; `false` (and a note) when it is missing outside CI. Under
/// CI a missing shell fails the test.
fn have(program: &str) -> bool {
    let found = Command::new(program)
        .args(["-c", "true"])
        .output()
        .is_ok_and(|o| o.status.success());
    if !found {
        let ci = std::env::var("CI").is_ok_and(|v| v == "true" || v == "1");
        assert!(!ci, "{program} is not on PATH; under CI it must be");
        eprintln!("note: {program} not on PATH; skipping the syntax check of its scripts");
    }
    found
}

#[test]
fn every_file_in_deploy_is_of_a_kind_that_is_checked_or_known() {
    let all = files(&deploy());
    assert!(!all.is_empty(), "deploy/ is empty");
    let unknown: Vec<&PathBuf> = all.iter().filter(|p| kind(p).is_none()).collect();
    assert!(
        unknown.is_empty(),
        "files in deploy/ of no kind tests/deploy.rs knows (add a check): {unknown:?}"
    );
    // The Slurm script is the one shell script today; it must be found as one.
    let slurm = deploy().join("slurm/campaign.sbatch");
    assert_eq!(kind(&slurm), Some(Kind::Shell("bash")));
}

#[test]
fn every_shell_script_in_deploy_parses() {
    let scripts: Vec<(PathBuf, &str)> = files(&deploy())
        .into_iter()
        .filter_map(|p| match kind(&p) {
            Some(Kind::Shell(sh)) => Some((p, sh)),
            _ => None,
        })
        .collect();
    assert!(!scripts.is_empty(), "no shell script found in deploy/");
    for (path, sh) in scripts {
        if !have(sh) {
            continue;
        }
        let out = Command::new(sh).arg("-n").arg(&path).output().unwrap();
        assert!(
            out.status.success(),
            "{sh} -n {}: {}",
            path.display(),
            String::from_utf8_lossy(&out.stderr)
        );
    }
}

/// The check itself catches a broken script (so a pass above means something).
#[test]
fn the_syntax_check_refuses_a_broken_script() {
    if !have("bash") {
        return;
    }
    let d = tempfile::tempdir().unwrap();
    let p = d.path().join("broken.sbatch");
    std::fs::write(&p, "#!/bin/bash\nif true; then\n  echo unclosed\n").unwrap();
    assert_eq!(kind(&p), Some(Kind::Shell("bash")));
    let out = Command::new("bash").arg("-n").arg(&p).output().unwrap();
    assert!(!out.status.success(), "bash -n accepted an unclosed `if`");
}
