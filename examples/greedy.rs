//! A controller written from scratch, and the whole swarmcheck command line for it.
//!
//! `greedy` is what a first attempt looks like: fetch a block, carry it to the nearest
//! empty target cell, drop it, repeat; no rules about walls or holes. The oracle finds out
//! what that costs:
//!
//!     cargo run --release --example greedy -- run specs/square.toml --controller greedy
//!     cargo run --release --example greedy -- check specs/ring.toml --controller greedy --seeds 0..20
//!     cargo run --release --example greedy -- replay corpus/ring-violation-....trace
//!
//! Everything else the `swarmcheck` binary does (shrink, bench, verify, view, the built-in
//! controllers) works here too: `main` is the library's, with one more controller
//! registered. `tests/greedy.rs` builds and runs this file.

use std::collections::VecDeque;
use swarmcheck::controller::{Action, Controller, Decision, View};
use swarmcheck::registry::Registry;
use swarmcheck::world::{Arena, BotId, CellId};

/// Nearest-first building, no safety rules.
#[derive(Clone, Copy, Debug, Default)]
struct Greedy;

impl Greedy {
    /// The first step of a shortest path on the bot's map from its cell to a cell for which
    /// `goal` holds, avoiding the bots it sees; `None` when there is none.
    fn step_towards(view: &View<'_>, goal: impl Fn(CellId) -> bool) -> Option<CellId> {
        let a = view.arena;
        let mut first: Vec<Option<CellId>> = vec![None; a.len() as usize];
        let mut queue = VecDeque::from([view.at]);
        first[view.at as usize] = Some(view.at);
        while let Some(c) = queue.pop_front() {
            if c != view.at && goal(c) {
                return first[c as usize];
            }
            for n in a.n4(c) {
                if first[n as usize].is_none() && view.passable(n) && !view.sees_bot_at(n) {
                    first[n as usize] = if c == view.at {
                        Some(n)
                    } else {
                        first[c as usize]
                    };
                    queue.push_back(n);
                }
            }
        }
        None
    }

    fn empty_target(view: &View<'_>, c: CellId) -> bool {
        view.arena.is_target(c) && !view.known_blocks.contains(c as usize)
    }
}

impl Controller for Greedy {
    // Nothing to remember: every decision is made afresh from the view.
    type Memory = ();

    fn name(&self) -> &'static str {
        "greedy"
    }

    fn init(&self, _: &Arena, _: BotId, _: CellId, _: u64) -> Self::Memory {}

    fn decide(&self, view: &View<'_>, _: &mut ()) -> Decision {
        let a = view.arena;
        if view.known_complete() {
            return Decision::new(Action::Finish);
        }
        let step = if view.carrying {
            // Drop into any empty target cell next to us that no bot stands on...
            if let Some(c) = a
                .n4(view.at)
                .find(|&c| Self::empty_target(view, c) && !view.sees_bot_at(c))
            {
                return Decision::new(Action::Drop(c));
            }
            // ...else walk to the nearest cell next to one (off the target cells).
            Self::step_towards(view, |c| {
                !a.is_target(c) && a.n4(c).any(|n| Self::empty_target(view, n))
            })
        } else if a.is_loading(view.at) {
            return Decision::new(Action::Load);
        } else {
            Self::step_towards(view, |c| a.is_loading(c))
        };
        match step.and_then(|s| a.dir_to(view.at, s)) {
            Some(d) => Decision::new(Action::Move(d)),
            None => Decision::new(Action::Wait),
        }
    }
}

fn main() {
    let controllers = Registry::builtin().with("greedy", |spec: &str| match spec {
        "greedy" => Ok(Greedy),
        _ => Err(format!("controller {spec:?}: greedy takes no options")),
    });
    std::process::exit(swarmcheck::cli::main_with(&controllers));
}
