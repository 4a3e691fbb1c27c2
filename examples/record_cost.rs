//! One pentagram run (4 bots, seed 0), plain or recorded, for counting instructions:
//!
//!     valgrind --tool=callgrind target/release/examples/record_cost plain
//!     valgrind --tool=callgrind target/release/examples/record_cost recorded

use std::path::Path;
use swarmcheck::engine::Sim;
use swarmcheck::fault::FaultPlan;
use swarmcheck::oracle::CheckMode;
use swarmcheck::schedule::Shuffle;
use swarmcheck::{Paper, Scenario, trace};

fn main() {
    let mode = std::env::args().nth(1).unwrap_or_default();
    let s = Scenario::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join("specs/pentagram.toml"))
        .unwrap();
    match mode.as_str() {
        "plain" => {
            let mut sim = Sim::new(
                &Paper::DEFAULT,
                &s,
                Box::new(Shuffle::new(0)),
                FaultPlan::default(),
                0,
            );
            println!("{}", sim.run(|_, _| {}).name());
        }
        "recorded" => {
            let (_, t) = trace::record(
                &Paper::DEFAULT,
                &s,
                Box::new(Shuffle::new(0)),
                FaultPlan::default(),
                0,
                CheckMode::Fast,
            );
            println!("{} {} bytes", t.outcome.name(), t.encode().len());
        }
        _ => eprintln!("usage: record_cost plain|recorded"),
    }
}
