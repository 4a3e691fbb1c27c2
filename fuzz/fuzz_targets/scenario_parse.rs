//! Scenario bytes (TOML, or a PBM bitmap) must load or be refused with an error, never panic.
#![no_main]

use libfuzzer_sys::fuzz_target;
use std::path::Path;
use swarmcheck::Scenario;
use swarmcheck::scenario::pbm;

fuzz_target!(|data: &[u8]| {
    let _ = pbm::parse(data);
    if let Ok(text) = std::str::from_utf8(data) {
        // `pbm = "..."` paths resolve under a folder that does not exist: no file is read.
        let _ = Scenario::from_toml(
            "fuzz.toml",
            text,
            Path::new("/nonexistent-swarmcheck-fuzz"),
            "fuzz".into(),
        );
    }
});
