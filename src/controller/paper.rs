//! The paper's controller (Algorithm 1 with the placement of §III.B and the rules of
//! §III.C), decided on the bot's own map, in two variants:
//!
//! - `paper-literal`: the algorithm as written, with only the readings the text forces
//!   (listed in `docs/CHOICES.md`, each with the sentence it reads).
//! - `paper`: the practical variant — the same algorithm plus this project's additions for
//!   what the paper leaves unsaid (jams, stale maps). Each addition is a named [`Options`]
//!   flag, on by default, switchable from the command line and the scenario
//!   (`paper:give-way=off`), and recorded in traces through [`Controller::spec`], so a
//!   replay rebuilds the variant that was run. Without them the paper's own algorithm
//!   deadlocks on most runs of the pentagram (docs/FINDINGS.md), which is why they exist.
//!
//! One activation is cheap when nothing changes: follow the stored path one step. Path
//! searches (O(cells)) happen only when a goal changes, the next step is blocked, or a move
//! bumped; the placement and the rule checks run once per delivery.

use super::nav;
use super::placement;
use super::{Action, Controller, Decision, Feedback, View};
use crate::schedule::rng::{Rng, SplitMix64};
use crate::world::{Arena, BotId, CellId};
use serde::{Deserialize, Serialize};

/// How many consecutive waits a carrying bot accepts before it gives up its drop cell and
/// chooses another (the `patience` option; the paper does not say what a blocked bot does).
pub const PATIENCE: u32 = 6;

/// How many ticks a bot that stepped aside stays aside, at most (drawn uniformly in
/// `1..=HOLD_MAX`).
pub const HOLD_MAX: u64 = 4;

/// `paper-literal`'s `stuck` (Algorithm 1, line 4: "if stuck … set bot finished"): the
/// consecutive activations in which a bot could do nothing but wait before it counts as
/// stuck. A bot cannot tell a jam that will clear from one that will not; what it can know
/// is how long it has been unable to act. 48 lies below the wait-for cycle bound (64
/// ticks), so with every bot activated every tick a jammed swarm gives up before the
/// oracle calls the deadlock.
pub const STUCK_AFTER: u32 = 48;

/// `paper`'s `stuck`: four times longer, so that its jam handling (patience, give-way)
/// has its chances first, and a crowd queueing at a one-cell passage does not give up its
/// workers (at 48, 16 bots in specs/corridor.toml finished 3 of 20 runs; docs/FINDINGS.md).
pub const STUCK_AFTER_PRACTICAL: u32 = 192;

/// The practical variant's additions to the paper, each on by default in `paper` and off
/// in `paper-literal`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Options {
    /// A carrying bot that waited `2 · PATIENCE` times in a row rejects its drop cell.
    pub patience: bool,
    /// A bot that waited `3 · PATIENCE` times beside a bot steps, on a coin flip, to a random
    /// free neighbour and holds there 1–`HOLD_MAX` ticks.
    pub give_way: bool,
    /// A carrying bot with no way round a bot in its way, or with every drop cell rejected,
    /// walks off the shape (to a cell not on or beside it) and holds there.
    pub step_aside: bool,
    /// Rules 3 and 4 distrust the remembered map: a drop that splits its neighbourhood into
    /// pieces that do not rejoin within view, two of which hold something of value, is
    /// refused even when the map shows the pieces joined far away.
    pub cautious: bool,
    /// Waits in a row after which a bot is stuck and leaves the work to finish (the
    /// paper's line 4; the number is this project's reading of "stuck").
    pub stuck: u32,
}

impl Options {
    /// `paper`: every addition on.
    pub const PRACTICAL: Options = Options {
        patience: true,
        give_way: true,
        step_aside: true,
        cautious: true,
        stuck: STUCK_AFTER_PRACTICAL,
    };
    /// `paper-literal`: none.
    pub const LITERAL: Options = Options {
        patience: false,
        give_way: false,
        step_aside: false,
        cautious: false,
        stuck: STUCK_AFTER,
    };
    /// The on/off options' names in specs and reports, in this order; then `stuck=N`.
    pub const NAMES: [&'static str; 4] = ["patience", "give-way", "step-aside", "cautious"];

    fn flag(&mut self, i: usize) -> &mut bool {
        match i {
            0 => &mut self.patience,
            1 => &mut self.give_way,
            2 => &mut self.step_aside,
            _ => &mut self.cautious,
        }
    }

    /// How many options differ from `base` (the spec names the nearer base).
    fn differences(&self, base: Options) -> usize {
        let flags = self
            .flags()
            .iter()
            .zip(base.flags())
            .filter(|(a, b)| **a != *b)
            .count();
        flags + usize::from(self.stuck != base.stuck)
    }

    /// The flags in [`Options::NAMES`] order.
    pub fn flags(&self) -> [bool; 4] {
        [self.patience, self.give_way, self.step_aside, self.cautious]
    }

    /// Applies a list `name=on|off,...` (also `true|false`, `1|0`) and `stuck=N`.
    pub fn apply(&mut self, list: &str) -> Result<(), String> {
        for item in list.split(',').map(str::trim).filter(|s| !s.is_empty()) {
            let (name, value) = item
                .split_once('=')
                .ok_or_else(|| format!("option {item:?} needs a value: {item}=on or {item}=off"))?;
            if name.trim() == "stuck" {
                self.stuck = match value.trim().parse::<u32>() {
                    Ok(n) if (1..=1_000_000).contains(&n) => n,
                    _ => {
                        return Err(format!(
                            "option stuck: {value:?} is not a count in 1..=1000000"
                        ));
                    }
                };
                continue;
            }
            let i = Self::NAMES
                .iter()
                .position(|&n| n == name.trim())
                .ok_or_else(|| {
                    format!(
                        "unknown option {:?} of the paper controller: expected {} or stuck",
                        name.trim(),
                        Self::NAMES.join(", ")
                    )
                })?;
            *self.flag(i) = match value.trim() {
                "on" | "true" | "1" => true,
                "off" | "false" | "0" => false,
                v => return Err(format!("option {name}: {v:?} is not on or off")),
            };
        }
        Ok(())
    }
}

/// The `paper` and `paper-literal` controllers. Each bot's state is its [`PaperMemory`].
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Paper {
    /// Which of the practical additions are on, and the `stuck` bound. [`Paper::DEFAULT`] and
    /// [`Paper::LITERAL`] are the two presets; a spec names the preset nearer to these options
    /// and the ones that differ, and a trace records that spec.
    pub options: Options,
}

impl Default for Paper {
    fn default() -> Self {
        Paper::DEFAULT
    }
}

impl Paper {
    /// `paper`: the practical variant.
    pub const DEFAULT: Paper = Paper {
        options: Options::PRACTICAL,
    };
    /// `paper-literal`: Algorithm 1 as written.
    pub const LITERAL: Paper = Paper {
        options: Options::LITERAL,
    };

    /// Parses a spec: `paper`, `paper-literal`, either followed by `:name=on|off,...`.
    /// `None` when the name is not of this family.
    pub fn parse(spec: &str) -> Option<Result<Paper, String>> {
        let (name, list) = spec.split_once(':').unwrap_or((spec, ""));
        let mut p = match name {
            "paper" => Paper::DEFAULT,
            "paper-literal" => Paper::LITERAL,
            _ => return None,
        };
        Some(p.options.apply(list).map(|()| p))
    }
}

/// Slots of the `paper` controllers' counters ([`Controller::tally_names`]).
pub mod tally {
    /// Rule 1: a seen bot stood on the next step and the bot planned round it.
    pub const RULE1_REROUTES: usize = 0;
    /// Rule 2: the planned drop cell was found filled and the next position recomputed.
    pub const RULE2_RENEWS: usize = 1;
    /// Rule 3: a drop refused because it would wall in the dropper or a bot it sees.
    pub const RULE3_REFUSALS: usize = 2;
    /// Rule 4: a drop that would cut cells off replaced by a drop into a cut-off cell.
    pub const RULE4_SUBSTITUTIONS: usize = 3;
    /// Rule 4: a drop refused because it would cut cells off that the bot cannot reach.
    pub const RULE4_REFUSALS: usize = 4;
    /// Algorithm 1 line 4: a stuck bot finished.
    pub const STUCK_FINISHES: usize = 5;
    /// Option `patience`: a drop cell given up after too many waits.
    pub const PATIENCE_REJECTIONS: usize = 6;
    /// Option `give-way`: a coin-flip step aside.
    pub const GIVE_WAYS: usize = 7;
    /// Option `step-aside`: a loaded bot walked off the shape.
    pub const STEP_ASIDES: usize = 8;
    /// Option `cautious`: a drop the map allowed, refused because it splits the view.
    pub const CAUTIOUS_REFUSALS: usize = 9;
    /// Fig. 2: a drop cell chosen with three or more block neighbours.
    pub const THREE_NEIGHBOUR_PLACEMENTS: usize = 10;
    /// The names, by slot.
    pub const NAMES: [&str; 11] = [
        "rule1_reroutes",
        "rule2_renews",
        "rule3_refusals",
        "rule4_substitutions",
        "rule4_refusals",
        "stuck_finishes",
        "patience_rejections",
        "give_ways",
        "step_asides",
        "cautious_refusals",
        "three_neighbour_placements",
    ];
}

/// The baselines: everything as in [`Paper`] — navigation, rules 1–4, jam handling — except
/// where the next block goes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Baseline {
    /// `raster`: target cells in row order (y, then x).
    Raster,
    /// `random-order`: target cells in a random order drawn from the run's seed (the same
    /// order for every bot).
    RandomOrder,
}

/// Which placement a delivery uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Placement {
    CentreOut,
    Raster,
    RandomOrder,
}

/// Where a stored path leads.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub enum Goal {
    /// No goal: no stored path is followed and the next step plans afresh (at the start,
    /// after a drop, when a step aside is over, when a bot starts leaving the work).
    #[default]
    None,
    /// Any loading cell.
    Loading,
    /// Any cell N4-adjacent to this drop cell.
    Beside(CellId),
    /// Any cell off the target and not beside it: where a loaded bot that blocks a passage
    /// steps out to.
    Aside,
    /// Any cell off the target, not beside it and not a loading cell: where a stuck bot
    /// goes to finish.
    Leave,
}

/// One bot's memory beyond its map of blocks (which the engine keeps, as sensing does).
#[derive(Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct PaperMemory {
    /// The planned drop cell ("next position").
    pub drop_at: Option<CellId>,
    /// Remaining steps, last step first.
    pub path: Vec<CellId>,
    /// What `path` leads to; a stored path is followed only while this equals the goal asked
    /// for. `Goal::Aside` also marks the step-aside mode: while it is set the bot walks off the
    /// shape (or holds there) instead of delivering.
    pub path_goal: Goal,
    /// Step 2's preferred candidates.
    pub remembered: Vec<CellId>,
    /// Drop cells the rules rejected since the last drop.
    pub excluded: Vec<CellId>,
    /// The action chosen in the previous activation (`None` before the first). Read with the
    /// engine's [`Feedback`]: a drop that took effect starts step 2's remembered candidates and
    /// clears the rejected cells.
    pub last: Option<Action>,
    /// Consecutive waits (the `patience` and `give-way` options count them).
    pub waits: u32,
    /// Consecutive activations that ended in an involuntary wait (see [`Options::stuck`]).
    pub stuck: u32,
    /// Stuck: walking out of the work area to finish.
    pub leaving: bool,
    /// Ticks left to stay aside after giving way.
    pub hold: u32,
    /// This bot's own random stream, for breaking symmetric stand-offs.
    pub rng: SplitMix64,
    /// The seed of the `random-order` baseline's cell order (0 for the other controllers).
    pub order_seed: u64,
    /// Search buffers: no part of the state (ignored by equality, hashing and serde).
    #[serde(skip)]
    pub scratch: nav::ScratchBox,
}

/// By hand for `clone_from`, which reuses the destination's lists and search buffers
/// (its caches forgotten, as a clone starts without them): `verify` makes most successors
/// in the allocations of spent states. The destructuring names every field, so a new one
/// fails to compile here rather than going uncopied.
impl Clone for PaperMemory {
    fn clone(&self) -> Self {
        let mut m = PaperMemory::default();
        m.clone_from(self);
        m
    }

    fn clone_from(&mut self, src: &Self) {
        let PaperMemory {
            drop_at,
            path,
            path_goal,
            remembered,
            excluded,
            last,
            waits,
            stuck,
            leaving,
            hold,
            rng,
            order_seed,
            scratch: _,
        } = src;
        self.drop_at = *drop_at;
        self.path.clone_from(path);
        self.path_goal = *path_goal;
        self.remembered.clone_from(remembered);
        self.excluded.clone_from(excluded);
        self.last = *last;
        self.waits = *waits;
        self.stuck = *stuck;
        self.leaving = *leaving;
        self.hold = *hold;
        self.rng = *rng;
        self.order_seed = *order_seed;
        self.scratch.forget();
    }
}

/// The result of checking rules 3 and 4 for one drop on the bot's map.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Verdict {
    /// Rules 3 and 4 allow the drop on the bot's map. The map may be incomplete, so the
    /// oracle, which reads the world, can still find the drop unsafe.
    Ok,
    /// Rule 3: the drop would cut a visible bot (or the dropper) off from every loading cell.
    WallsIn,
    /// Rule 4: the drop would leave these empty target cells unreachable.
    Orphans(Vec<CellId>),
    /// The `cautious` option: the map allows the drop, but it splits the sensed window into
    /// pieces of value that rejoin only through remembered, possibly stale, cells.
    Unsure,
}

/// Rules 3 and 4 for filling `d`, judged on the bot's map with the bots it sees now.
///
/// The rules' own reading (both variants) floods the map from the loading cells with `d`
/// filled. Two exact shortcuts skip the flood: a drop whose 3×3 neighbourhood stays in one
/// piece, or whose open neighbours stay joined inside the window just sensed, disconnects
/// nothing on the map (and a map never shows a way that reality lacks in a sound world).
///
/// With `cautious` the map far from the bot is distrusted: a drop whose neighbourhood
/// splits into pieces that do not rejoin within view, more than one holding a seen bot, the
/// dropper or an empty target cell in view, is [`Verdict::Unsure`] even when the remembered
/// map shows them joined.
///
/// `s` keeps floods and groupings keyed by `view.known_count` (see [`nav::Scratch`]): pass
/// the scratch of the bot whose map `view` shows.
pub fn check_drop(view: &View<'_>, d: CellId, cautious: bool, s: &mut nav::Scratch) -> Verdict {
    let (arena, known) = (view.arena, view.known_blocks);
    if !arena.is_loading(d) {
        if nav::locally_simple(arena, known, d) {
            return Verdict::Ok;
        }
        let groups = s.kept_window_groups(arena, known, view.known_count, view.at, view.radius, d);
        if groups.len() <= 1 {
            return Verdict::Ok;
        }
        let valuable = |g: &[CellId]| {
            g.iter().any(|&c| {
                view.sees_bot_at(c)
                    || c == view.at
                    || (arena.is_target(c) && !known.contains(c as usize))
            })
        };
        if cautious && groups.iter().filter(|g| valuable(g)).count() > 1 {
            return match check_on_map(view, d, s) {
                Verdict::Ok => Verdict::Unsure,
                v => v,
            };
        }
    }
    check_on_map(view, d, s)
}

/// Rules 3 and 4 by a flood of the bot's map from the loading cells, `d` filled.
fn check_on_map(view: &View<'_>, d: CellId, s: &mut nav::Scratch) -> Verdict {
    let (arena, known) = (view.arena, view.known_blocks);
    let reached = s.reached_from_loading(arena, known, view.known_count, d);
    let me = std::iter::once(&view.at);
    if me
        .chain(view.bots_seen)
        .any(|&b| b == d || !reached.contains(b as usize))
    {
        return Verdict::WallsIn;
    }
    let orphans: Vec<CellId> = arena
        .targets()
        .iter()
        .copied()
        .filter(|&c| c != d && !known.contains(c as usize) && !reached.contains(c as usize))
        .collect();
    if orphans.is_empty() {
        Verdict::Ok
    } else {
        Verdict::Orphans(orphans)
    }
}

impl Controller for Paper {
    type Memory = PaperMemory;

    fn name(&self) -> &'static str {
        if self.options.differences(Options::LITERAL) < self.options.differences(Options::PRACTICAL)
        {
            "paper-literal"
        } else {
            "paper"
        }
    }

    /// `paper` or `paper-literal`, followed by the options that differ from that base
    /// (the base with fewer differences; `paper` on a tie).
    fn spec(&self) -> String {
        let diff = |base: Options| -> Vec<String> {
            let mut d: Vec<String> = Options::NAMES
                .iter()
                .zip(self.options.flags().iter().zip(base.flags()))
                .filter(|(_, (a, b))| *a != b)
                .map(|(n, (a, _))| format!("{n}={}", if *a { "on" } else { "off" }))
                .collect();
            if self.options.stuck != base.stuck {
                d.push(format!("stuck={}", self.options.stuck));
            }
            d
        };
        let base = self.name();
        let d = diff(if base == "paper" {
            Options::PRACTICAL
        } else {
            Options::LITERAL
        });
        if d.is_empty() {
            base.to_string()
        } else {
            format!("{base}:{}", d.join(","))
        }
    }

    fn tally_names(&self) -> &'static [&'static str] {
        &tally::NAMES
    }

    fn init(&self, _arena: &Arena, id: BotId, _start: CellId, seed: u64) -> PaperMemory {
        PaperMemory {
            rng: SplitMix64(Rng::derive(seed, 0x1000 + u64::from(id))),
            ..PaperMemory::default()
        }
    }

    /// Every field, fixed-width little-endian, lists length-prefixed.
    fn encode_memory(&self, m: &PaperMemory, out: &mut Vec<u8>) {
        let cell = crate::trace::put_opt_cell;
        let cells = crate::trace::put_cells;
        cell(out, m.drop_at);
        cells(out, &m.path);
        match m.path_goal {
            Goal::None => out.push(0),
            Goal::Loading => out.push(1),
            Goal::Beside(d) => {
                out.push(2);
                out.extend_from_slice(&d.to_le_bytes());
            }
            Goal::Aside => out.push(3),
            Goal::Leave => out.push(4),
        }
        cells(out, &m.remembered);
        cells(out, &m.excluded);
        match m.last {
            None => out.push(0),
            Some(Action::Move(d)) => out.extend_from_slice(&[1, d as u8]),
            Some(Action::Load) => out.push(2),
            Some(Action::Drop(c)) => {
                out.push(3);
                out.extend_from_slice(&c.to_le_bytes());
            }
            Some(Action::Wait) => out.push(4),
            Some(Action::Finish) => out.push(5),
        }
        out.extend_from_slice(&m.waits.to_le_bytes());
        out.extend_from_slice(&m.stuck.to_le_bytes());
        out.push(u8::from(m.leaving));
        out.extend_from_slice(&m.hold.to_le_bytes());
        out.extend_from_slice(&m.rng.0.to_le_bytes());
    }

    fn decide(&self, view: &View<'_>, mem: &mut PaperMemory) -> Decision {
        decide_with(view, mem, Placement::CentreOut, self.options)
    }

    /// The search buffers: a fresh set is what a clone starts with.
    fn shed_memory(&self, mem: &mut PaperMemory) -> Option<Box<nav::Scratch>> {
        mem.scratch.take()
    }

    fn refit_memory(
        &self,
        mem: &mut PaperMemory,
        spare: Box<nav::Scratch>,
    ) -> Option<Box<nav::Scratch>> {
        mem.scratch.refit(spare)
    }
}

impl Controller for Baseline {
    type Memory = PaperMemory;

    fn name(&self) -> &'static str {
        match self {
            Baseline::Raster => "raster",
            Baseline::RandomOrder => "random-order",
        }
    }

    fn init(&self, arena: &Arena, id: BotId, start: CellId, seed: u64) -> PaperMemory {
        let order_seed = match self {
            Baseline::Raster => 0,
            Baseline::RandomOrder => Rng::derive(seed, 0x2000),
        };
        PaperMemory {
            order_seed,
            ..Paper::DEFAULT.init(arena, id, start, seed)
        }
    }

    fn tally_names(&self) -> &'static [&'static str] {
        &tally::NAMES
    }

    fn encode_memory(&self, m: &PaperMemory, out: &mut Vec<u8>) {
        Paper::DEFAULT.encode_memory(m, out);
        out.extend_from_slice(&m.order_seed.to_le_bytes());
    }

    fn decide(&self, view: &View<'_>, mem: &mut PaperMemory) -> Decision {
        let p = match self {
            Baseline::Raster => Placement::Raster,
            Baseline::RandomOrder => Placement::RandomOrder,
        };
        decide_with(view, mem, p, Options::PRACTICAL)
    }

    fn shed_memory(&self, mem: &mut PaperMemory) -> Option<Box<nav::Scratch>> {
        Paper::DEFAULT.shed_memory(mem)
    }

    fn refit_memory(
        &self,
        mem: &mut PaperMemory,
        spare: Box<nav::Scratch>,
    ) -> Option<Box<nav::Scratch>> {
        Paper::DEFAULT.refit_memory(mem, spare)
    }
}

/// One pass of Algorithm 1 with the given placement and options. `dec` collects the
/// replans and the rules that acted on the way.
fn decide_with(
    view: &View<'_>,
    mem: &mut PaperMemory,
    placement: Placement,
    opts: Options,
) -> Decision {
    let mut dec = Decision::new(Action::Wait);
    learn(view, mem, placement);
    // Staying aside is a wait that does not try the bot's patience.
    let holding = mem.hold > 0 && !view.known_complete();
    let leaving = if mem.leaving && !view.known_complete() {
        leave(view, mem, &mut dec)
    } else {
        None
    };
    let mut action = if view.known_complete() {
        Action::Finish
    } else if let Some(a) = leaving {
        a
    } else if holding {
        mem.hold -= 1;
        Action::Wait
    } else if let Some(step) = give_way(view, mem, opts, &mut dec) {
        step
    } else if mem.path_goal == Goal::Aside {
        if !out_of_the_way(view.arena, view.at) {
            navigate(view, mem, Goal::Aside, opts, &mut dec)
        } else {
            // Out of the way: stay a while, then take up the delivery again.
            mem.path_goal = Goal::None;
            mem.path.clear();
            mem.hold = mem.rng.below(2 * u64::from(PATIENCE)) as u32 + 1;
            Action::Wait
        }
    } else if !view.carrying {
        if view.arena.is_loading(view.at) {
            Action::Load
        } else {
            navigate(view, mem, Goal::Loading, opts, &mut dec)
        }
    } else {
        deliver(view, mem, placement, opts, &mut dec)
    };
    // Algorithm 1, line 4: a bot that could only wait for too long is stuck, and finishes
    // after walking out of the work area. While no way out is open it goes on with its work;
    // if the work moves again, it was not stuck after all.
    if leaving.is_none() {
        if action != Action::Wait {
            mem.stuck = 0;
            mem.leaving = false;
        } else if !holding {
            mem.stuck += 1;
            if mem.stuck >= opts.stuck && !mem.leaving {
                mem.leaving = true;
                mem.path.clear();
                mem.path_goal = Goal::None;
                if let Some(a) = leave(view, mem, &mut dec) {
                    action = a;
                }
            }
        }
    }
    if action != Action::Wait {
        mem.waits = 0;
    } else if !holding {
        mem.waits += 1;
    }
    mem.last = Some(action);
    // A bot that waits with a bot on the next step of its path waits for that cell.
    dec.wants = mem.path.last().copied().filter(|&n| {
        action == Action::Wait && view.arena.adjacent(view.at, n) && view.sees_bot_at(n)
    });
    dec.action = action;
    dec
}

/// A stuck bot's way out: to a cell off the target, not beside it, not a loading cell and
/// not a passage (standing there splits no neighbourhood on its map, so nobody needs to
/// pass through it), round the bots it sees, then [`Action::Finish`]. `None` while no such
/// way is open: a bot that finished where it stands could cork a passage for good, so it
/// finishes nowhere but on such a cell.
fn leave(view: &View<'_>, mem: &mut PaperMemory, dec: &mut Decision) -> Option<Action> {
    let (arena, at) = (view.arena, view.at);
    let clear = |c: CellId| {
        out_of_the_way(arena, c)
            && !arena.is_loading(c)
            && nav::locally_simple(arena, view.known_blocks, c)
    };
    if clear(at) {
        dec.tally.bump(tally::STUCK_FINISHES);
        mem.path.clear();
        mem.path_goal = Goal::None;
        return Some(Action::Finish);
    }
    let usable = mem.path_goal == Goal::Leave
        && mem
            .path
            .last()
            .is_some_and(|&n| arena.adjacent(at, n) && view.passable(n) && !view.sees_bot_at(n));
    if !usable {
        if plan_round_bots(view, mem, Goal::Leave, clear) {
            mem.path_goal = Goal::Leave;
        } else {
            if mem.path_goal == Goal::Leave {
                mem.path.clear();
                mem.path_goal = Goal::None;
            }
            return None;
        }
    }
    mem.path
        .last()
        .and_then(|&n| arena.dir_to(at, n))
        .map(Action::Move)
}

/// The `give-way` option. The paper does not say what a bot does when another stands in
/// its way for good (two bots meeting in a one-cell passage, both planning through each
/// other). A bot that has waited `3 * PATIENCE` times with a bot next to it steps aside, with
/// probability 1/2 (its own seeded stream), to a random free neighbour, then stays there 1
/// to `HOLD_MAX` ticks before planning again. The coin flip breaks the symmetry that would
/// otherwise make both give way, or neither, forever.
fn give_way(
    view: &View<'_>,
    mem: &mut PaperMemory,
    opts: Options,
    dec: &mut Decision,
) -> Option<Action> {
    let arena = view.arena;
    if !opts.give_way || mem.waits < 3 * PATIENCE || !arena.n4(view.at).any(|n| view.sees_bot_at(n))
    {
        return None;
    }
    if mem.rng.below(2) == 0 {
        return None;
    }
    let (mut free, mut n) = ([0; 4], 0);
    for c in arena
        .n4(view.at)
        .filter(|&c| view.passable(c) && !view.sees_bot_at(c))
    {
        free[n] = c;
        n += 1;
    }
    if n == 0 {
        return None;
    }
    let to = free[mem.rng.below(n as u64) as usize];
    mem.hold = mem.rng.below(HOLD_MAX) as u32 + 1;
    mem.path.clear();
    dec.tally.bump(tally::GIVE_WAYS);
    arena.dir_to(view.at, to).map(Action::Move)
}

/// Takes in what the last action did.
fn learn(view: &View<'_>, mem: &mut PaperMemory, placement: Placement) {
    match (mem.last, view.feedback) {
        (Some(Action::Drop(d)), Feedback::Done) => {
            placement::remember_after_drop(view.arena, view.known_blocks, d, &mut mem.remembered);
            mem.excluded.clear();
            mem.drop_at = None;
            mem.path.clear();
            mem.path_goal = Goal::None;
        }
        (_, Feedback::Bumped(_)) => mem.path.clear(),
        _ => {}
    }
    if mem.path.last() == Some(&view.at) {
        mem.path.pop();
    }
    // Every activation, so that new blocks are found in the window just sensed (in a kept
    // frontier; placement builds one that is not); only the centre-out placement reads
    // the frontier (the baselines scan the targets in order).
    if placement == Placement::CentreOut {
        mem.scratch.frontier.sync(
            view.arena,
            view.known_blocks,
            view.known_count,
            view.at,
            view.radius,
        );
    }
}

fn deliver(
    view: &View<'_>,
    mem: &mut PaperMemory,
    placement: Placement,
    opts: Options,
    dec: &mut Decision,
) -> Action {
    let arena = view.arena;
    if opts.patience && mem.waits >= 2 * PATIENCE {
        if let Some(d) = mem.drop_at {
            reject(mem, d);
            dec.tally.bump(tally::PATIENCE_REJECTIONS);
        }
        mem.waits = 0;
    }
    // Each round either returns or rejects one more cell, so this ends; the cap bounds the
    // cost of one activation. The bot does not move in between, so one search of its map
    // serves every placement it computes here.
    let mut dist: Option<Vec<u32>> = None;
    for _ in 0..8 {
        // Rule 2: a planned cell that is now known to hold a block is replaced.
        if mem
            .drop_at
            .is_some_and(|d| view.known_blocks.contains(d as usize))
        {
            mem.drop_at = None;
            dec.tally.bump(tally::RULE2_RENEWS);
        }
        let d = match mem.drop_at {
            Some(d) => d,
            None => {
                let (known, ex) = (view.known_blocks, &mem.excluded);
                let next = match placement {
                    Placement::CentreOut => placement::next_position_searched(
                        arena,
                        known,
                        view.known_count,
                        view.at,
                        &mem.remembered,
                        ex,
                        &mut mem.scratch,
                    ),
                    Placement::Raster => {
                        let dist =
                            dist.get_or_insert_with(|| nav::distances(arena, known, view.at));
                        placement::next_in_order(arena, known, dist, ex, u64::from)
                    }
                    Placement::RandomOrder => {
                        let dist =
                            dist.get_or_insert_with(|| nav::distances(arena, known, view.at));
                        let seed = mem.order_seed;
                        placement::next_in_order(arena, known, dist, ex, |c| {
                            SplitMix64(seed ^ u64::from(c)).next_u64()
                        })
                    }
                };
                match next {
                    Some(d) => {
                        if placement::block_neighbours(arena, known, d) >= 3 {
                            dec.tally.bump(tally::THREE_NEIGHBOUR_PLACEMENTS);
                        }
                        mem.drop_at = Some(d);
                        d
                    }
                    None => {
                        // Everything left was rejected: forget the rejections and try again
                        // next time, when the bots around will have moved.
                        mem.excluded.clear();
                        if opts.step_aside {
                            if let Some(step) = step_aside(view, mem) {
                                dec.tally.bump(tally::STEP_ASIDES);
                                return step;
                            }
                        }
                        return Action::Wait;
                    }
                }
            }
        };
        if !arena.adjacent(view.at, d) {
            return navigate(view, mem, Goal::Beside(d), opts, dec);
        }
        if view.sees_bot_at(d) {
            reject(mem, d);
            continue;
        }
        match check_drop(view, d, opts.cautious, &mut mem.scratch) {
            Verdict::Ok => return Action::Drop(d),
            Verdict::WallsIn => {
                reject(mem, d);
                dec.tally.bump(tally::RULE3_REFUSALS);
            }
            Verdict::Unsure => {
                reject(mem, d);
                dec.tally.bump(tally::CAUTIOUS_REFUSALS);
            }
            Verdict::Orphans(cells) => {
                // Rule 4: "place the block in that empty space instead". The cut-off cells
                // are still reachable (`d` is not filled yet): go to the nearest one and drop
                // there. Its own drop is judged by the same rules when the bot gets there,
                // so a pocket deeper than one cell is filled from the inside out.
                reject(mem, d);
                let open: Vec<CellId> = cells
                    .iter()
                    .copied()
                    .filter(|&u| !mem.excluded.contains(&u) && !view.sees_bot_at(u))
                    .collect();
                let sub =
                    nav::closest_of(arena, view.known_blocks, view.at, &open, &mut mem.scratch);
                match sub {
                    Some(u) => {
                        mem.drop_at = Some(u);
                        dec.tally.bump(tally::RULE4_SUBSTITUTIONS);
                    }
                    None => dec.tally.bump(tally::RULE4_REFUSALS),
                }
            }
        }
    }
    Action::Wait
}

/// What directs the search for a goal's path (which of several shortest paths is taken;
/// never its length).
fn bound(arena: &Arena, goal: Goal) -> nav::Bound<'_> {
    match goal {
        Goal::Loading => nav::Bound::loading(arena),
        Goal::Beside(d) => nav::Bound::Beside(d),
        Goal::Aside | Goal::Leave | Goal::None => nav::Bound::Zero,
    }
}

/// A goal as a number, for the failed-search cache.
fn goal_key(goal: Goal) -> u64 {
    match goal {
        Goal::None => 0,
        Goal::Loading => 1,
        Goal::Beside(d) => 2 + u64::from(d),
        Goal::Aside => u64::MAX,
        Goal::Leave => u64::MAX - 1,
    }
}

fn reject(mem: &mut PaperMemory, d: CellId) {
    mem.excluded.push(d);
    mem.drop_at = None;
}

/// Off the target and not next to it, so a bot waiting there blocks no passage of the shape.
fn out_of_the_way(arena: &Arena, c: CellId) -> bool {
    !arena.is_target(c) && !arena.n4(c).any(|n| arena.is_target(n))
}

/// Starts walking out of the way (to a cell off the target and not beside it), if the bot is
/// in the way and such a cell can be reached round the bots it sees.
fn step_aside(view: &View<'_>, mem: &mut PaperMemory) -> Option<Action> {
    let (arena, at) = (view.arena, view.at);
    if out_of_the_way(arena, at) {
        return None;
    }
    if !plan_round_bots(view, mem, Goal::Aside, |c| out_of_the_way(arena, c)) {
        return None;
    }
    mem.path_goal = Goal::Aside;
    let next = *mem.path.last().expect("a planned path has a step");
    arena.dir_to(at, next).map(Action::Move)
}

/// Plans a shortest path round the bots in view to a cell satisfying `reached` (rule 1's
/// "treating that bot as an obstacle"; also the ways aside and out), into `mem.path`.
/// Returns whether there is one with at least one step; without one, `mem.path` is left as
/// it was. A search that failed is not repeated while the bot's cell, its map, the goal
/// and the bots it sees are the same: in a jam a bot asks every activation, and the
/// answer, a search of everything reachable, cannot have changed.
fn plan_round_bots(
    view: &View<'_>,
    mem: &mut PaperMemory,
    goal: Goal,
    reached: impl Fn(CellId) -> bool,
) -> bool {
    let (at, known_count, key) = (view.at, view.known_count, goal_key(goal));
    // The way out, the way aside and the way to work each keep their own record.
    let slot = match goal {
        Goal::Leave => 0,
        Goal::Aside => 1,
        Goal::Loading | Goal::Beside(_) | Goal::None => 2,
    };
    let again = mem.scratch.failed[slot]
        .as_ref()
        .is_some_and(|(c, k, g, bots)| {
            *c == at && *k == known_count && *g == key && bots.as_slice() == view.bots_seen
        });
    if again {
        return false;
    }
    let mut tmp = std::mem::take(&mut mem.scratch.tmp);
    let found = nav::path_into(
        view.arena,
        view.known_blocks,
        at,
        reached,
        bound(view.arena, goal),
        |c| view.sees_bot_at(c),
        &mut mem.scratch,
        &mut tmp,
    ) && !tmp.is_empty();
    if found {
        std::mem::swap(&mut mem.path, &mut tmp);
    } else {
        let mut bots = mem.scratch.failed[slot]
            .take()
            .map(|f| f.3)
            .unwrap_or_default();
        bots.clear();
        bots.extend_from_slice(view.bots_seen);
        mem.scratch.failed[slot] = Some((at, known_count, key, bots));
    }
    mem.scratch.tmp = tmp;
    found
}

/// One step towards `goal`, planning when needed (rule 1 for bots in the way).
fn navigate(
    view: &View<'_>,
    mem: &mut PaperMemory,
    goal: Goal,
    opts: Options,
    dec: &mut Decision,
) -> Action {
    let arena = view.arena;
    let at = view.at;
    let reached = |c: CellId| match goal {
        Goal::Loading => arena.is_loading(c),
        Goal::Beside(d) => arena.adjacent(c, d),
        Goal::Aside => out_of_the_way(arena, c),
        Goal::Leave | Goal::None => false,
    };
    let usable = mem.path_goal == goal
        && mem
            .path
            .last()
            .is_some_and(|&n| arena.adjacent(at, n) && view.passable(n));
    let known = view.known_blocks;
    if !usable {
        if mem.path_goal == goal {
            dec.replans += 1;
        }
        mem.path_goal = goal;
        // Not repeated while the bot and its goal are the same: the answer, a search of
        // everything reachable, cannot have changed, nor can it on a larger map, since a
        // bot's map only gains blocks (its block count names it) and every goal here is a
        // set of cells fixed by the arena or by a drop cell. (6 of the 41 failed plans of
        // a 16-bot pentagram run were such repeats on a grown map.)
        let (count, key) = (view.known_count, goal_key(goal));
        let again = mem
            .scratch
            .failed_plan
            .is_some_and(|(c, k, g)| c == at && g == key && k <= count);
        let found = !again
            && nav::plan_into(
                arena,
                known,
                at,
                reached,
                bound(arena, goal),
                &mut mem.scratch,
                &mut mem.path,
            );
        if !found || mem.path.is_empty() {
            if !found {
                mem.scratch.failed_plan = Some((at, count, key));
            }
            mem.path.clear();
            return Action::Wait;
        }
    }
    let mut next = *mem.path.last().expect("non-empty path");
    if view.sees_bot_at(next) {
        // Rule 1: plan again, treating the bots in view as obstacles. A search that failed
        // is not repeated while the bot, its map, its goal and the bots it sees are the same.
        dec.replans += 1;
        dec.tally.bump(tally::RULE1_REROUTES);
        let found = plan_round_bots(view, mem, goal, reached);
        if found {
            next = *mem.path.last().expect("a planned path has a step");
        }
        if !found {
            {
                // No way round. With `step-aside`, a loaded bot standing in the shape steps
                // out of it, so that it never corks a passage that an empty bot needs to
                // leave by; the paper's bot waits.
                if opts.step_aside && view.carrying && goal != Goal::Aside {
                    // The drop cell lies beyond a jam: choose another one (rule 2's "compute
                    // the next position") once out of the way.
                    if let Goal::Beside(d) = goal {
                        reject(mem, d);
                    }
                    if let Some(step) = step_aside(view, mem) {
                        dec.tally.bump(tally::STEP_ASIDES);
                        return step;
                    }
                }
                return Action::Wait;
            }
        }
    }
    match arena.dir_to(at, next) {
        Some(d) => Action::Move(d),
        None => Action::Wait,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use fixedbitset::FixedBitSet;
    use std::path::Path;

    /// A filled square of target cells `side` wide, in a margin of 2.
    fn square(side: u32) -> Scenario {
        let m = side - 1;
        let text = format!(
            "name = \"box\"\nmargin = 2\n[shape]\npolygon = [[0, 0], [{m}, 0], [{m}, {m}], [0, {m}]]\n"
        );
        Scenario::from_toml("box.toml", &text, Path::new("."), "box".into()).unwrap()
    }

    /// Decides again with `mem`, which its records must answer without a search, and with
    /// a clone of it, which starts without them and so searches: both must decide the same
    /// and be left equal. The first activation must have searched `at_least` times.
    fn decides_again_without_searching(
        mem: &mut PaperMemory,
        decide: impl Fn(&mut PaperMemory) -> Decision,
        at_least: u32,
    ) {
        let begun = mem.scratch.begun;
        assert!(
            begun >= at_least,
            "the first activation searched {begun} times"
        );
        let mut fresh = mem.clone();
        let second = decide(mem);
        assert_eq!(mem.scratch.begun, begun, "the activation searched again");
        let again = decide(&mut fresh);
        assert!(
            fresh.scratch.begun >= 1,
            "the memory without records searched"
        );
        assert_eq!(second, again);
        assert!(*mem == fresh, "the records decided something");
    }

    /// A loaded bot whose drop cell is walled in on its map waits, and its failed plan is
    /// not searched again from the same cell when its map has grown since: a map only gains
    /// blocks, so a goal out of reach stays out of reach. It decides as a memory without
    /// the record does (the search is made there, and fails).
    #[test]
    fn a_failed_plan_is_not_searched_again_on_a_grown_map() {
        let s = square(8);
        let a = &s.arena;
        let t = a.targets();
        let d = t[t.len() / 2];
        let mut map = FixedBitSet::with_capacity(a.len() as usize);
        for n in a.n4(d) {
            map.insert(n as usize);
        }
        let at = t[0];
        assert!(!a.adjacent(at, d) && !map.contains(at as usize));
        let paper = Paper::DEFAULT;
        let mut mem = paper.init(a, 0, at, 7);
        mem.drop_at = Some(d);
        let decide = |mem: &mut PaperMemory, map: &FixedBitSet| {
            let view = View {
                carrying: true,
                ..View::new(a, map, 0, at)
            };
            paper.decide(&view, mem)
        };
        let first = decide(&mut mem, &map);
        assert_eq!(first.action, Action::Wait);
        assert_eq!(mem.path_goal, Goal::Beside(d));
        // A block learnt far from both: the map has grown, the goal is no nearer.
        let far = *t.last().expect("targets");
        assert!(far != at && !a.adjacent(far, d) && !map.contains(far as usize));
        map.insert(far as usize);
        decides_again_without_searching(&mut mem, |m| decide(m, &map), 1);
    }

    /// A stuck bot boxed in by bots on all four sides asks, every activation, for its way
    /// out and then for its way to a factory, and neither search can succeed while nothing
    /// changes. Each answer is kept in its own record, so the second activation searches
    /// nothing (with one record shared by both, each overwrote the other and both were
    /// searched again) and decides as a memory without the records does.
    #[test]
    fn a_boxed_in_stuck_bot_does_not_search_again() {
        let s = square(6);
        let a = &s.arena;
        let at = a.targets()[a.targets().len() / 2];
        let mut bots: Vec<CellId> = a.n4(at).collect();
        bots.sort_unstable();
        assert_eq!(bots.len(), 4);
        let map = FixedBitSet::with_capacity(a.len() as usize);
        let view = View {
            bots_seen: &bots,
            ..View::new(a, &map, 0, at)
        };
        let paper = Paper::DEFAULT;
        let mut mem = paper.init(a, 0, at, 7);
        mem.leaving = true;
        mem.stuck = paper.options.stuck;
        let first = paper.decide(&view, &mut mem);
        assert_eq!(first.action, Action::Wait);
        assert_eq!(
            mem.path_goal,
            Goal::Loading,
            "the bot planned its way to work"
        );
        decides_again_without_searching(&mut mem, |m| paper.decide(&view, m), 2);
    }
}
