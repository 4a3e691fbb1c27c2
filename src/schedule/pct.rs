//! PCT, probabilistic concurrency testing (Burckhardt, Kothari, Musuvathi, Nagarakatte,
//! ASPLOS 2010), adapted to lockstep ticks.
//!
//! Every bot gets a distinct random priority from `d + 1 ..= d + n`; `d − 1` change points
//! are drawn uniformly among the ticks `1..horizon`. Each tick the active bots act in order
//! of priority, highest first. At the `i`-th change point the bot that would act first has
//! its priority lowered to `d − i`, below every initial priority. A bug that needs `d`
//! ordering constraints to show is hit with probability at least `1 / (n · horizon^(d−1))`
//! per run, as in the paper.

use super::Schedule;
use super::rng::Rng;
use crate::world::BotId;

#[derive(Clone, Debug)]
/// PCT: random priorities with a few priority-change points, for bugs of small depth.
pub struct Pct {
    seed: u64,
    depth: u32,
    /// Priority of each bot (index = id); larger acts first.
    priority: Vec<u64>,
    /// Change points, ascending.
    changes: Vec<u64>,
    next_change: usize,
    rng: Rng,
}

impl Pct {
    /// `depth` is PCT's `d` (at least 1); `horizon` the number of ticks over which change
    /// points are spread (the expected run length).
    pub fn new(seed: u64, depth: u32, horizon: u64) -> Self {
        let mut rng = Rng::new(Rng::derive(seed, 3));
        let depth = depth.max(1);
        let mut changes: Vec<u64> = (1..depth)
            .map(|_| 1 + rng.below(horizon.max(2) - 1))
            .collect();
        changes.sort_unstable();
        Pct {
            seed,
            depth,
            priority: Vec::new(),
            changes,
            next_change: 0,
            rng,
        }
    }

    fn ensure_priorities(&mut self, n: usize) {
        if self.priority.len() >= n {
            return;
        }
        // Drawn once, for the largest id seen: a random permutation of d+1 ..= d+n.
        let mut p: Vec<u64> = (0..n as u64)
            .map(|i| u64::from(self.depth) + 1 + i)
            .collect();
        self.rng.shuffle(&mut p);
        self.priority = p;
    }
}

impl Schedule for Pct {
    fn name(&self) -> String {
        format!("pct(d={},seed={})", self.depth, self.seed)
    }

    fn order(&mut self, tick: u64, active: &[BotId], out: &mut Vec<BotId>) {
        out.clear();
        let n = active.iter().map(|&b| b as usize + 1).max().unwrap_or(0);
        self.ensure_priorities(n);
        out.extend_from_slice(active);
        out.sort_by_key(|&b| std::cmp::Reverse(self.priority[b as usize]));
        while self.next_change < self.changes.len() && self.changes[self.next_change] <= tick {
            self.next_change += 1;
            if let Some(&first) = out.first() {
                self.priority[first as usize] = u64::from(self.depth) - self.next_change as u64;
                out.sort_by_key(|&b| std::cmp::Reverse(self.priority[b as usize]));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixed_order_between_change_points_and_demotion_at_them() {
        let mut p = Pct::new(5, 3, 100);
        let active: Vec<BotId> = (0..4).collect();
        let mut out = Vec::new();
        let mut orders = Vec::new();
        for t in 0..100 {
            p.order(t, &active, &mut out);
            let mut s = out.clone();
            s.sort_unstable();
            assert_eq!(s, active, "every active bot once");
            orders.push(out.clone());
        }
        let changes = p.changes.clone();
        assert_eq!(changes.len(), 2);
        // The order only changes at change points, and there the first bot drops to last.
        for t in 1..100 {
            if orders[t] != orders[t - 1] {
                assert!(changes.contains(&(t as u64)), "order changed at tick {t}");
                assert_eq!(*orders[t].last().unwrap(), orders[t - 1][0]);
            }
        }
    }
}
