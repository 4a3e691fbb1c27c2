//! `check --shard auto`: a 4-shard campaign split by environment variables alone — as a
//! Slurm array, a Kubernetes Indexed Job and a CI matrix set them — merges back to the whole
//! campaign's report, byte for byte.

use std::path::Path;
use std::process::Command;

const VARS: &[&str] = &[
    "SWARMCHECK_SHARD_INDEX",
    "SWARMCHECK_SHARD_COUNT",
    "SLURM_ARRAY_TASK_ID",
    "SLURM_ARRAY_TASK_MIN",
    "SLURM_ARRAY_TASK_COUNT",
    "JOB_COMPLETION_INDEX",
    "CI_NODE_INDEX",
    "CI_NODE_TOTAL",
];

/// Runs `check` on two specs and 12 seeds (a ring seed fails, so reports carry failures),
/// with only `env` among the shard variables set; returns the report's bytes.
fn check(dir: &Path, shard: &str, env: &[(&str, String)], report: &str) -> Vec<u8> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_swarmcheck"));
    cmd.args(["check"])
        .arg(root.join("specs/square.toml"))
        .arg(root.join("specs/ring.toml"))
        .args(["--seeds", "0..12", "--shard", shard, "--jobs", "2"])
        .args(["--corpus", "c", "--json-report", report])
        .current_dir(dir);
    for v in VARS {
        cmd.env_remove(v);
    }
    for (k, v) in env {
        cmd.env(k, v);
    }
    let out = cmd.output().unwrap();
    assert!(
        matches!(out.status.code(), Some(0 | 1)),
        "{shard} {env:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    std::fs::read(dir.join(report)).unwrap()
}

/// The variables an engine sets for shard `k` (from 0) of 4.
type ShardEnv = fn(u64) -> Vec<(&'static str, String)>;

#[test]
fn four_shards_from_the_environment_merge_to_the_whole_campaign() {
    let d = tempfile::tempdir().unwrap();
    let whole = check(d.path(), "1/1", &[], "whole.json");
    let systems: [(&str, ShardEnv); 3] = [
        ("slurm", |k| {
            // `sbatch --array=1-4`: ids from 1.
            vec![
                ("SLURM_ARRAY_TASK_ID", (k + 1).to_string()),
                ("SLURM_ARRAY_TASK_MIN", "1".into()),
                ("SLURM_ARRAY_TASK_COUNT", "4".into()),
            ]
        }),
        ("k8s", |k| {
            vec![
                ("JOB_COMPLETION_INDEX", k.to_string()),
                ("SWARMCHECK_SHARD_COUNT", "4".into()),
            ]
        }),
        ("ci", |k| {
            vec![
                ("SWARMCHECK_SHARD_INDEX", (k + 1).to_string()),
                ("SWARMCHECK_SHARD_COUNT", "4".into()),
            ]
        }),
    ];
    for (name, env) in systems {
        let mut reports = Vec::new();
        for k in 0..4 {
            let r = format!("{name}-{k}.json");
            let bytes = check(d.path(), "auto", &env(k), &r);
            let v: serde_json::Value = serde_json::from_slice(&bytes).unwrap();
            assert_eq!(v["shard"], format!("{}/4", k + 1), "{name} shard {k}");
            reports.push(r);
        }
        // Merge in a shuffled order: the result does not depend on it.
        reports.swap(0, 3);
        let merged = format!("{name}-merged.json");
        let out = Command::new(env!("CARGO_BIN_EXE_swarmcheck"))
            .arg("merge")
            .args(&reports)
            .args(["-o", &merged])
            .current_dir(d.path())
            .output()
            .unwrap();
        assert!(matches!(out.status.code(), Some(0 | 1)));
        let merged = std::fs::read(d.path().join(&merged)).unwrap();
        assert!(
            merged == whole,
            "{name}: merged shards differ from the whole campaign"
        );
    }
    let v: serde_json::Value = serde_json::from_slice(&whole).unwrap();
    assert_eq!(v["runs"].as_array().unwrap().len(), 24);
}

#[test]
fn shard_auto_without_an_index_is_bad_input() {
    let d = tempfile::tempdir().unwrap();
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_swarmcheck"));
    cmd.arg("check")
        .arg(root.join("specs/square.toml"))
        .args(["--shard", "auto", "--corpus", "c"])
        .current_dir(d.path());
    for v in VARS {
        cmd.env_remove(v);
    }
    let out = cmd.env("JOB_COMPLETION_INDEX", "2").output().unwrap();
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains("SWARMCHECK_SHARD_COUNT"), "{err}");
}
