//! The paper's controller (Algorithm 1 with SPEC §5 placement and §6 rules), decided on the
//! bot's own map. Choices SPEC leaves open are listed in `docs/CHOICES.md`; the ones that
//! shape behaviour are also named here where they are made.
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
/// chooses another (an open choice: the paper does not say what a blocked bot does).
pub const PATIENCE: u32 = 6;

/// How many ticks a bot that stepped aside stays aside, at most (drawn uniformly in
/// `1..=HOLD_MAX`).
pub const HOLD_MAX: u64 = 4;

/// The `paper` controller. Stateless itself; each bot's state is its [`PaperMemory`].
#[derive(Clone, Copy, Debug, Default)]
pub struct Paper;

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
    #[default]
    None,
    /// Any loading cell.
    Loading,
    /// Any cell N4-adjacent to this drop cell.
    Beside(CellId),
    /// Any cell off the target and not beside it: where a loaded bot that blocks a passage
    /// steps out to.
    Aside,
}

/// One bot's memory beyond its map of blocks (which the engine keeps, as sensing does).
#[derive(Clone, Debug, Default, PartialEq, Eq, Hash, Serialize, Deserialize)]
pub struct PaperMemory {
    /// The planned drop cell ("next position").
    pub drop_at: Option<CellId>,
    /// Remaining steps, last step first.
    pub path: Vec<CellId>,
    pub path_goal: Goal,
    /// Step 2's preferred candidates.
    pub remembered: Vec<CellId>,
    /// Drop cells the rules rejected since the last drop.
    pub excluded: Vec<CellId>,
    pub last: Option<Action>,
    /// Consecutive waits.
    pub waits: u32,
    /// Ticks left to stay aside after giving way.
    pub hold: u32,
    /// This bot's own random stream, for breaking symmetric stand-offs.
    pub rng: SplitMix64,
    /// The seed of the `random-order` baseline's cell order (0 for the other controllers).
    pub order_seed: u64,
}

/// The result of checking rules 3 and 4 for one drop on the bot's map.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Verdict {
    Ok,
    /// Rule 3: the drop would cut a visible bot (or the dropper) off from every loading cell.
    WallsIn,
    /// Rule 4: the drop would leave these empty target cells unreachable.
    Orphans(Vec<CellId>),
}

/// Rules 3 and 4 for filling `d`, judged on the bot's map with the bots it sees now.
///
/// The map far from the bot can be stale: a path it remembers may have been closed since.
/// So a drop that splits `d`'s neighbourhood is accepted as harmless only when the pieces
/// stay connected through the window the bot has just sensed, or when every piece but one
/// holds no seen bot and no empty target cell within view; the remembered map then serves
/// to look for bots and empty cells cut off out of view. (An open choice: SPEC leaves how
/// a bot weighs its stale memory to the project; see docs/CHOICES.md.)
pub fn check_drop(view: &View<'_>, d: CellId) -> Verdict {
    let (arena, known) = (view.arena, view.known_blocks);
    if !arena.is_loading(d) {
        // A drop whose neighbourhood stays in one piece cannot disconnect anything. At
        // radius 2 or more the 3x3 around `d` is within view, so this holds in the real
        // world too; at radius 1 its corners may be remembered, and so stale.
        if nav::locally_simple(arena, known, d) {
            return Verdict::Ok;
        }
        let groups = nav::window_groups(arena, known, view.at, view.radius, d);
        if groups.len() <= 1 {
            return Verdict::Ok;
        }
        let valuable = |g: &Vec<CellId>| {
            g.iter().any(|&c| {
                view.sees_bot_at(c)
                    || c == view.at
                    || (arena.is_target(c) && !known.contains(c as usize))
            })
        };
        if groups.iter().filter(|g| valuable(g)).count() > 1 {
            return Verdict::WallsIn;
        }
    }
    let reach = nav::reachable_from_loading(arena, known, d);
    let me = std::iter::once(&view.at);
    if me
        .chain(view.bots_seen)
        .any(|&b| b == d || !reach.contains(b as usize))
    {
        return Verdict::WallsIn;
    }
    let orphans: Vec<CellId> = arena
        .targets()
        .iter()
        .copied()
        .filter(|&c| c != d && !known.contains(c as usize) && !reach.contains(c as usize))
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
        "paper"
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
        out.extend_from_slice(&m.hold.to_le_bytes());
        out.extend_from_slice(&m.rng.0.to_le_bytes());
    }

    fn decide(&self, view: &View<'_>, mem: &mut PaperMemory) -> Decision {
        decide_with(view, mem, Placement::CentreOut)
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
            ..Paper.init(arena, id, start, seed)
        }
    }

    fn encode_memory(&self, m: &PaperMemory, out: &mut Vec<u8>) {
        Paper.encode_memory(m, out);
        out.extend_from_slice(&m.order_seed.to_le_bytes());
    }

    fn decide(&self, view: &View<'_>, mem: &mut PaperMemory) -> Decision {
        let p = match self {
            Baseline::Raster => Placement::Raster,
            Baseline::RandomOrder => Placement::RandomOrder,
        };
        decide_with(view, mem, p)
    }
}

/// One pass of Algorithm 1 with the given placement.
fn decide_with(view: &View<'_>, mem: &mut PaperMemory, placement: Placement) -> Decision {
    let mut replans = 0;
    learn(view, mem);
    // Staying aside is a wait that does not try the bot's patience.
    let holding = mem.hold > 0 && !view.known_complete();
    let action = if view.known_complete() {
        Action::Finish
    } else if holding {
        mem.hold -= 1;
        Action::Wait
    } else if let Some(step) = give_way(view, mem) {
        step
    } else if mem.path_goal == Goal::Aside {
        if !out_of_the_way(view.arena, view.at) {
            navigate(view, mem, Goal::Aside, &mut replans)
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
            navigate(view, mem, Goal::Loading, &mut replans)
        }
    } else {
        deliver(view, mem, &mut replans, placement)
    };
    if action != Action::Wait {
        mem.waits = 0;
    } else if !holding {
        mem.waits += 1;
    }
    mem.last = Some(action);
    // A bot that waits with a bot on the next step of its path waits for that cell.
    let wants = mem.path.last().copied().filter(|&n| {
        action == Action::Wait && view.arena.adjacent(view.at, n) && view.sees_bot_at(n)
    });
    Decision {
        action,
        replans,
        wants,
    }
}

/// The paper does not say what a bot does when another stands in its way for good (two
/// bots meeting in a one-cell passage, both planning through each other). Our choice: a
/// bot that has waited `3 * PATIENCE` times with a bot next to it steps aside, with probability
/// 1/2 (its own seeded stream), to a random free neighbour, then stays there 1 to
/// `HOLD_MAX` ticks before planning again. The coin flip breaks the symmetry that would
/// otherwise make both give way, or neither, forever.
fn give_way(view: &View<'_>, mem: &mut PaperMemory) -> Option<Action> {
    let arena = view.arena;
    if mem.waits < 3 * PATIENCE || !arena.n4(view.at).any(|n| view.sees_bot_at(n)) {
        return None;
    }
    if mem.rng.below(2) == 0 {
        return None;
    }
    let free: Vec<CellId> = arena
        .n4(view.at)
        .filter(|&n| view.passable(n) && !view.sees_bot_at(n))
        .collect();
    if free.is_empty() {
        return None;
    }
    let to = free[mem.rng.below(free.len() as u64) as usize];
    mem.hold = mem.rng.below(HOLD_MAX) as u32 + 1;
    mem.path.clear();
    arena.dir_to(view.at, to).map(Action::Move)
}

/// Takes in what the last action did.
fn learn(view: &View<'_>, mem: &mut PaperMemory) {
    match (mem.last, view.feedback) {
        (Some(Action::Drop(d)), Feedback::Done) => {
            mem.remembered = placement::remember_after_drop(view.arena, view.known_blocks, d);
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
}

fn deliver(
    view: &View<'_>,
    mem: &mut PaperMemory,
    replans: &mut u32,
    placement: Placement,
) -> Action {
    let arena = view.arena;
    if mem.waits >= 2 * PATIENCE {
        if let Some(d) = mem.drop_at {
            reject(mem, d);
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
        }
        let d = match mem.drop_at {
            Some(d) => d,
            None => {
                let dist =
                    dist.get_or_insert_with(|| nav::distances(arena, view.known_blocks, view.at));
                let (known, ex) = (view.known_blocks, &mem.excluded);
                let next = match placement {
                    Placement::CentreOut => {
                        placement::next_position(arena, known, dist, &mem.remembered, ex)
                    }
                    Placement::Raster => {
                        placement::next_in_order(arena, known, dist, ex, u64::from)
                    }
                    Placement::RandomOrder => {
                        let seed = mem.order_seed;
                        placement::next_in_order(arena, known, dist, ex, |c| {
                            SplitMix64(seed ^ u64::from(c)).next_u64()
                        })
                    }
                };
                match next {
                    Some(d) => {
                        mem.drop_at = Some(d);
                        d
                    }
                    None => {
                        // Everything left was rejected: forget the rejections and try again
                        // next time, when the bots around will have moved.
                        mem.excluded.clear();
                        return step_aside(view, mem).unwrap_or(Action::Wait);
                    }
                }
            }
        };
        if !arena.adjacent(view.at, d) {
            return navigate(view, mem, Goal::Beside(d), replans);
        }
        if view.sees_bot_at(d) {
            reject(mem, d);
            continue;
        }
        match check_drop(view, d) {
            Verdict::Ok => return Action::Drop(d),
            Verdict::WallsIn => reject(mem, d),
            Verdict::Orphans(cells) => {
                // Rule 4: drop into the cell that would be cut off, if the bot can.
                let fill = cells.iter().copied().find(|&u| {
                    arena.adjacent(view.at, u)
                        && !view.sees_bot_at(u)
                        && check_drop(view, u) == Verdict::Ok
                });
                match fill {
                    Some(u) => return Action::Drop(u),
                    None => reject(mem, d),
                }
            }
        }
    }
    Action::Wait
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
    let p = nav::path_to(
        arena,
        view.known_blocks,
        at,
        |c| out_of_the_way(arena, c),
        |c| view.sees_bot_at(c),
    )?;
    let next = *p.last()?;
    mem.path = p;
    mem.path_goal = Goal::Aside;
    arena.dir_to(at, next).map(Action::Move)
}

/// One step towards `goal`, planning when needed (rule 1 for bots in the way).
fn navigate(view: &View<'_>, mem: &mut PaperMemory, goal: Goal, replans: &mut u32) -> Action {
    let arena = view.arena;
    let at = view.at;
    let reached = |c: CellId| match goal {
        Goal::Loading => arena.is_loading(c),
        Goal::Beside(d) => arena.adjacent(c, d),
        Goal::Aside => out_of_the_way(arena, c),
        Goal::None => false,
    };
    let usable = mem.path_goal == goal
        && mem
            .path
            .last()
            .is_some_and(|&n| arena.adjacent(at, n) && view.passable(n));
    if !usable {
        if mem.path_goal == goal {
            *replans += 1;
        }
        mem.path_goal = goal;
        match nav::path_to(arena, view.known_blocks, at, reached, |_| false) {
            Some(p) if !p.is_empty() => mem.path = p,
            _ => {
                mem.path.clear();
                return Action::Wait;
            }
        }
    }
    let mut next = *mem.path.last().expect("non-empty path");
    if view.sees_bot_at(next) {
        *replans += 1;
        match nav::path_to(arena, view.known_blocks, at, reached, |c| {
            view.sees_bot_at(c)
        }) {
            Some(p) if !p.is_empty() => {
                mem.path = p;
                next = *mem.path.last().expect("non-empty path");
            }
            _ => {
                // No way round. A loaded bot standing in the shape steps out of it, so that
                // it never corks a passage that an empty bot needs to leave by.
                if view.carrying && goal != Goal::Aside {
                    // The drop cell lies beyond a jam: choose another one (rule 2's "compute
                    // the next position") once out of the way.
                    if let Goal::Beside(d) = goal {
                        reject(mem, d);
                    }
                    return step_aside(view, mem).unwrap_or(Action::Wait);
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
