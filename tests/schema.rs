//! docs/schema/trace-jsonl.schema.json describes the JSON Lines export: every line of
//! every committed corpus trace (and of a run with every fault kind) must validate, and the
//! schema must be strict enough to refuse lines that break it.

use std::collections::BTreeSet;
use std::path::Path;
use swarmcheck::fault::{FaultEvent, FaultPlan};
use swarmcheck::oracle::CheckMode;
use swarmcheck::schedule::Shuffle;
use swarmcheck::trace::{self, Trace, jsonl};
use swarmcheck::{Paper, Scenario};

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn validator() -> jsonschema::Validator {
    let text = std::fs::read_to_string(root().join("docs/schema/trace-jsonl.schema.json"))
        .expect("the schema exists");
    let schema: serde_json::Value = serde_json::from_str(&text).expect("the schema is JSON");
    jsonschema::validator_for(&schema).expect("the schema is a valid JSON Schema")
}

/// Validates every line of a trace's export; returns the line kinds seen.
fn check_export(v: &jsonschema::Validator, name: &str, t: &Trace) -> BTreeSet<String> {
    let mut kinds = BTreeSet::new();
    for (i, line) in jsonl::export(t).lines().enumerate() {
        let value: serde_json::Value = serde_json::from_str(line).unwrap();
        let errors: Vec<String> = v.iter_errors(&value).map(|e| e.to_string()).collect();
        assert!(
            errors.is_empty(),
            "{name}:{}: {line}\n{}",
            i + 1,
            errors.join("\n")
        );
        kinds.insert(value["type"].as_str().unwrap().to_string());
    }
    kinds
}

#[test]
fn every_exported_line_of_the_corpus_and_of_faulty_runs_validates() {
    let v = validator();
    let mut kinds = BTreeSet::new();
    let mut files: Vec<_> = std::fs::read_dir(root().join("corpus"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|e| e == "trace"))
        .collect();
    files.sort();
    assert!(files.len() >= 9, "{files:?}");
    for p in &files {
        let t = Trace::load(p).unwrap();
        kinds.extend(check_export(&v, &p.display().to_string(), &t));
    }
    // Few corpus traces have faults (safe's two); record runs with every kind, and a complete run.
    let s = Scenario::load(&root().join("specs/square.toml")).unwrap();
    let faults: Vec<FaultEvent> = ["crash@30:0", "remove@40:1", "pause=5@10:2", "blind=7@12:3"]
        .iter()
        .map(|f| f.parse().unwrap())
        .collect();
    for plan in [FaultPlan::new(faults), FaultPlan::default()] {
        let (_, t) = trace::record(
            &Paper::DEFAULT,
            &s,
            Box::new(Shuffle::new(1)),
            plan,
            1,
            CheckMode::Fast,
        );
        kinds.extend(check_export(&v, "square", &t));
    }
    let all: BTreeSet<String> = [
        "header",
        "move",
        "load",
        "drop",
        "fault",
        "violation",
        "end",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    assert_eq!(kinds, all, "every line kind is exercised");
}

#[test]
fn the_schema_refuses_lines_that_break_it() {
    let v = validator();
    let bad = [
        r#"{"type":"move","tick":3,"bot":0}"#,
        r#"{"type":"move","tick":-1,"bot":0,"to":[1,2]}"#,
        r#"{"type":"drop","tick":3,"bot":0,"at":[1]}"#,
        r#"{"type":"fault","tick":3,"bot":0,"kind":"pause"}"#,
        r#"{"type":"fault","tick":3,"bot":0,"kind":"melt"}"#,
        r#"{"type":"end","tick":3,"outcome":"deadlock","placed":2}"#,
        r#"{"type":"end","tick":3,"outcome":"finished","placed":2}"#,
        r#"{"type":"teleport","tick":3,"bot":0}"#,
        r#"{"tick":3}"#,
    ];
    for line in bad {
        let value: serde_json::Value = serde_json::from_str(line).unwrap();
        assert!(!v.is_valid(&value), "accepted: {line}");
    }
    // Extra fields are allowed everywhere (docs/MODEL.md, "Traces").
    let extra: serde_json::Value =
        serde_json::from_str(r#"{"type":"move","tick":3,"bot":0,"to":[1,2],"note":"x"}"#).unwrap();
    assert!(v.is_valid(&extra));
}
