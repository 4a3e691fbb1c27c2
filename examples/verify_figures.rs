//! Figures for `swarmcheck verify`: distinct states per second on one core, bytes per
//! stored state, and each reduction's factor on a few tiny worlds.
//!
//! `cargo run --release --example verify_figures`

use std::path::Path;
use swarmcheck::controller::paper::PaperMemory;
use swarmcheck::controller::{Action, Controller, Decision, View};
use swarmcheck::verify::ant::Ant;
use swarmcheck::verify::{Config, Report, ScheduleSpace, verify};
use swarmcheck::world::{Arena, BotId, CellId, Dir};
use swarmcheck::{Paper, Scenario};

/// `paper` with one random stream for every bot: identity-free (see tests/verify.rs).
struct Anon(Paper);

impl Controller for Anon {
    type Memory = PaperMemory;
    fn name(&self) -> &'static str {
        "anon-paper"
    }
    fn identity_free(&self) -> bool {
        true
    }
    fn init(&self, arena: &Arena, _id: BotId, start: CellId, seed: u64) -> PaperMemory {
        self.0.init(arena, 0, start, seed)
    }
    fn decide(&self, view: &View<'_>, mem: &mut PaperMemory) -> Decision {
        self.0.decide(view, mem)
    }
    fn encode_memory(&self, m: &PaperMemory, out: &mut Vec<u8>) {
        self.0.encode_memory(m, out)
    }
}

/// A cheap, memoryless controller, to measure the checker and the engine without path
/// planning, and to show the symmetry reduction at work: every bot circles the grid's
/// border clockwise (interior cells head up), waiting when the next cell is taken. Bots'
/// records then differ only by cell and feedback, so a state whose bots sit on each
/// other's cells is a renaming of it.
struct Walker;

impl Controller for Walker {
    type Memory = ();
    fn name(&self) -> &'static str {
        "walker"
    }
    fn identity_free(&self) -> bool {
        true
    }
    fn init(&self, _: &Arena, _: BotId, _: CellId, _: u64) {}
    fn decide(&self, v: &View<'_>, _: &mut ()) -> Decision {
        let p = v.arena.pos(v.at);
        let (w, h) = (v.arena.width(), v.arena.height());
        let d = if p.y == 0 && p.x + 1 < w {
            Dir::Right
        } else if p.x + 1 == w && p.y + 1 < h {
            Dir::Down
        } else if p.y + 1 == h && p.x > 0 {
            Dir::Left
        } else {
            Dir::Up
        };
        match v.arena.step(v.at, d) {
            Some(n) if v.passable(n) && !v.sees_bot_at(n) => Decision::new(Action::Move(d)),
            n => Decision {
                wants: n,
                ..Decision::new(Action::Wait)
            },
        }
    }
}

fn scenario(name: &str, map: &str, extra: &str) -> Scenario {
    let text = format!("name = \"{name}\"\n{extra}\n[shape]\nmap = \"\"\"\n{map}\"\"\"\n");
    Scenario::from_toml("x.toml", &text, Path::new("."), name.into()).unwrap()
}

fn row(label: &str, r: &Report) {
    println!(
        "| {label} | {} | {} | {} | {} | {:.2} | {:.0} | {:.0} |",
        r.verdict.name(),
        r.failure.as_deref().unwrap_or("-"),
        r.states,
        r.transitions,
        r.seconds,
        r.states_per_second(),
        r.bytes_per_state
    );
}

fn main() {
    let small = "deadlock_ticks = 6\nlivelock_ticks = 12\ncycle_ticks = 4";
    let worlds = [
        (
            "ring3 (2 bots, r1, permutations)",
            scenario(
                "ring3",
                "F....\n.###.\n.#.#.\n.###.\n.....\n",
                "bots = 2\nradius = 1",
            ),
            ScheduleSpace::Permutations,
        ),
        (
            "sq4 (2 bots, r1, subsets, small bounds)",
            scenario(
                "sq4",
                "F...\n.##.\n.##.\n....\n",
                &format!("bots = 2\nradius = 1\n{small}"),
            ),
            ScheduleSpace::Subsets,
        ),
        (
            "sq4 (3 bots, r3, permutations, small bounds)",
            scenario(
                "sq4",
                "F...\n.##.\n.##.\n....\n",
                &format!("bots = 3\nradius = 3\n{small}"),
            ),
            ScheduleSpace::Permutations,
        ),
    ];
    println!(
        "| world / reduction | verdict | failure | states | transitions | s | states/s | bytes/state |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (label, s, sch) in &worlds {
        for (red, por, sym) in [
            ("none", false, false),
            ("por", true, false),
            ("sym", false, true),
            ("sym+por", true, true),
        ] {
            let cfg = Config {
                schedule: *sch,
                por,
                symmetry: sym,
                ..Config::default()
            };
            let r = verify(&Anon(Paper::default()), s, &cfg);
            row(&format!("{label}, anon-paper, {red}"), &r);
        }
        let r = verify(
            &Paper::default(),
            s,
            &Config {
                schedule: *sch,
                ..Config::default()
            },
        );
        row(&format!("{label}, paper, none"), &r);
    }
    // The checker's own speed: a cheap controller on an open 5x5 world with 3 bots.
    let open = scenario(
        "open",
        "......\n......\n..#...\n...F..\n......\n......\n",
        "bots = 3\nradius = 1\nlivelock_ticks = 1000000\nmax_ticks = 10",
    );
    for (red, sym, por) in [
        ("none", false, false),
        ("por", false, true),
        ("sym", true, false),
        ("sym+por", true, true),
    ] {
        let cfg = Config {
            schedule: ScheduleSpace::Subsets,
            symmetry: sym,
            por,
            max_states: 300_000,
            ..Config::default()
        };
        let r = verify(&Walker, &open, &cfg);
        row(
            &format!("open 6x6 (3 bots), walker, subsets, max_ticks 10, {red}"),
            &r,
        );
    }
    // The grid's symmetry, with `ant` (equivariant under it): each reduction alone and
    // together.
    let ant_worlds = [
        (
            "ring3 (2 bots, r1, permutations), ant",
            scenario(
                "ring3",
                "F....\n.###.\n.#.#.\n.###.\n.....\n",
                "bots = 2\nradius = 1",
            ),
            ScheduleSpace::Permutations,
        ),
        (
            "sq4 (2 bots, r1, subsets, small bounds), ant",
            scenario(
                "sq4",
                "F...\n.##.\n.##.\n....\n",
                &format!("bots = 2\nradius = 1\n{small}"),
            ),
            ScheduleSpace::Subsets,
        ),
        (
            "ring3 (2 bots, r1, subsets, small bounds), ant",
            scenario(
                "ring3",
                "F....\n.###.\n.#.#.\n.###.\n.....\n",
                &format!("bots = 2\nradius = 1\n{small}"),
            ),
            ScheduleSpace::Subsets,
        ),
    ];
    for (label, s, sch) in &ant_worlds {
        for (red, por, sym, grid) in [
            ("none", false, false, false),
            ("por", true, false, false),
            ("sym", false, true, false),
            ("grid", false, false, true),
            ("sym+grid", false, true, true),
            ("sym+grid+por", true, true, true),
        ] {
            let cfg = Config {
                schedule: *sch,
                por,
                symmetry: sym,
                grid,
                ..Config::default()
            };
            let r = verify(&Ant, s, &cfg);
            row(&format!("{label}, {red}"), &r);
        }
    }
}
