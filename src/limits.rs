//! Resource limits: what a run or a campaign is expected to hold in memory, checked against
//! a limit before any work starts, so that a scenario too big for the machine is refused
//! with a clear error instead of aborting half-way on a failed allocation.
//!
//! The estimate (see [`run_bytes`]) is deliberately simple and errs on the high side: each
//! bot keeps [`BOT_BYTES_PER_CELL`] bytes per cell of the grid (its map, and the
//! controller's search buffers and plans, which are sized by the grid, not by the work),
//! the engine and the oracle keep a few words per cell, and the trace grows by a
//! fingerprint, the activation order and about two events per bot per tick, over the ticks
//! a healthy run takes (`2 · (w + h)` per block per bot, the figure behind the default tick
//! limit). `tests/alloc.rs` counts the heap of real runs of every built-in controller and
//! holds the estimate to between 1× and 4× of their peak.

use crate::scenario::Scenario;

/// The default limit, 4 GiB; `--memory-limit` raises (or lowers) it.
pub const DEFAULT_MEMORY_LIMIT: u64 = 4 << 30;
/// Bytes a bot holds per cell of the grid, covering every built-in controller. Measured
/// (tests/alloc.rs, filled squares of side 64 to 300): `paper` 26 to 29 (the map's bit, a
/// search record of four `u32`s and a `u32` target stamp, the table of the bound towards the
/// factories, the candidate frontier's bit sets, and since stop 26 up to 17 bit sets of
/// kept floods and groupings: 22 to 25 measured then, these squares' runs stalling little),
/// the baselines 21 to 24, `safe` 21 to 29
/// (its static plan is shared by the bots of an arena). A controller of your own that keeps more per cell
/// needs a higher `--memory-limit` than the estimate suggests.
pub const BOT_BYTES_PER_CELL: u128 = 48;
/// Bytes one state waiting in `verify`'s frontier is counted as: the world, and each bot's
/// map and memory with the search buffers its last decision filled, plus allocation
/// overhead. Measured by stopping searches at `--memory-limit 1G` and reading their peak
/// RSS (release build): 4.8 to 5.9 KiB per waiting state on tiny worlds of 21 to 25 cells
/// with 2 and 3 bots (`paper` under `subsets`, `safe`); this gives 6.1 to 8.1 KiB there,
/// 1.26 to 1.39 times that (three such searches peaked at 0.73 to 0.86 GiB), so the limit
/// holds with room for the allocator's slack.
pub fn verify_state_bytes(s: &Scenario) -> u64 {
    let cells = u64::from(s.arena.len());
    let bots = s.starts.len() as u64;
    let per_bot = 800 + cells * BOT_BYTES_PER_CELL as u64;
    2048 + cells * 8 + bots * per_bot
}

/// Bytes a campaign's report holds per finished run (in memory, and as JSON).
pub const REPORT_BYTES_PER_RUN: u64 = 512;

/// `N`, `NK`, `NM`, `NG` or `NT` (powers of 1024; an optional trailing `B` or `iB`).
pub fn parse_size(s: &str) -> Result<u64, String> {
    let bad =
        || format!("bad size {s:?}: expected a number of bytes, optionally with K, M, G or T");
    let t = s.trim();
    let t = t
        .strip_suffix("iB")
        .or_else(|| t.strip_suffix('B'))
        .unwrap_or(t);
    let (num, shift) = match t.chars().last() {
        Some('K' | 'k') => (&t[..t.len() - 1], 10),
        Some('M' | 'm') => (&t[..t.len() - 1], 20),
        Some('G' | 'g') => (&t[..t.len() - 1], 30),
        Some('T' | 't') => (&t[..t.len() - 1], 40),
        _ => (t, 0),
    };
    let n: u64 = num.trim().parse().map_err(|_| bad())?;
    n.checked_mul(1u64 << shift).ok_or_else(bad)
}

/// A size for people: `3.2 GiB`.
pub fn show(bytes: u128) -> String {
    let units = ["B", "KiB", "MiB", "GiB", "TiB", "PiB", "EiB"];
    let mut v = bytes as f64;
    let mut u = 0;
    while v >= 1024.0 && u + 1 < units.len() {
        v /= 1024.0;
        u += 1;
    }
    if u == 0 {
        format!("{bytes} B")
    } else {
        format!("{v:.1} {}", units[u])
    }
}

/// The expected peak memory of one run of `s` whose recording is held in memory (a
/// campaign's runs), in bytes (never wraps: u128).
pub fn run_bytes(s: &Scenario) -> u128 {
    let a = &s.arena;
    let bots = u128::from(s.bot_count());
    let (w, h) = (u128::from(a.width()), u128::from(a.height()));
    let targets = a.targets().len() as u128;
    let ticks = (2 * (w + h) * targets.div_ceil(bots.max(1)) + 1024).min(u128::from(s.max_ticks));
    let per_tick = 24 + bots * (4 + 2 * 24);
    spooled_run_bytes(s) + ticks * per_tick
}

/// The expected peak memory of one run of `s` whose recording is spooled to disk as it
/// goes (`run`, see [`crate::trace::spool`]): the bots and the world, flat in the run's
/// length.
pub fn spooled_run_bytes(s: &Scenario) -> u128 {
    let cells = u128::from(s.arena.len());
    let bots = u128::from(s.bot_count());
    let per_bot = cells * BOT_BYTES_PER_CELL + 1024;
    let world = cells * 48;
    bots * per_bot + world
}

/// Most random draws (ticks × bots) a `--faults random:RATE` plan may take, about a
/// minute of drawing.
pub const MAX_FAULT_DRAWS: u128 = 1 << 32;

/// Refuses a random fault plan over `horizon` ticks for `bots` bots that would take too
/// long to draw, or hold more events than `limit` bytes (24 bytes an event).
pub fn random_faults(horizon: u64, bots: u32, rate_ppm: u64, limit: u64) -> Result<(), String> {
    if rate_ppm == 0 {
        return Ok(());
    }
    let draws = u128::from(horizon) * u128::from(bots);
    if draws > MAX_FAULT_DRAWS {
        return Err(format!(
            "--faults: a random plan over {horizon} ticks for {bots} bots takes {draws} draws, over {MAX_FAULT_DRAWS}; lower --livelock-ticks or --max-ticks"
        ));
    }
    check(
        "--faults: the random fault plan",
        draws * u128::from(rate_ppm) / 1_000_000 * 24,
        limit,
    )
}

/// Refuses `need` bytes over `limit`, saying what needs them and how to allow it.
pub fn check(what: &str, need: u128, limit: u64) -> Result<(), String> {
    if need > u128::from(limit) {
        Err(format!(
            "{what} needs about {} of memory, over the limit of {} (raise it with --memory-limit)",
            show(need),
            show(u128::from(limit))
        ))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sizes_parse_and_never_wrap() {
        assert_eq!(parse_size("4096"), Ok(4096));
        assert_eq!(parse_size("4G"), Ok(4 << 30));
        assert_eq!(parse_size("512MiB"), Ok(512 << 20));
        assert_eq!(parse_size("1k"), Ok(1024));
        assert!(parse_size("99999999999T").is_err());
        assert!(parse_size("-1").is_err() && parse_size("").is_err() && parse_size("G").is_err());
    }
}
