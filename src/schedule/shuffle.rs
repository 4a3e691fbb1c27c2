//! A fresh uniformly random permutation of the active bots every tick, from a seed.

use super::Schedule;
use super::rng::Rng;
use crate::world::BotId;

#[derive(Clone, Debug)]
/// A fresh uniform permutation every tick.
pub struct Shuffle {
    seed: u64,
    rng: Rng,
}

impl Shuffle {
    /// A shuffle drawn from `seed`.
    pub fn new(seed: u64) -> Self {
        Shuffle {
            seed,
            rng: Rng::new(Rng::derive(seed, 1)),
        }
    }
}

impl Schedule for Shuffle {
    fn name(&self) -> String {
        format!("shuffle(seed={})", self.seed)
    }

    fn order(&mut self, _tick: u64, active: &[BotId], out: &mut Vec<BotId>) {
        out.clear();
        out.extend_from_slice(active);
        self.rng.shuffle(out);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_seed_same_orders_and_every_bot_once() {
        let (mut a, mut b, mut c) = (Shuffle::new(3), Shuffle::new(3), Shuffle::new(4));
        let active: Vec<BotId> = (0..6).collect();
        let (mut oa, mut ob, mut oc) = (vec![], vec![], vec![]);
        let mut differs = false;
        for t in 0..20 {
            a.order(t, &active, &mut oa);
            b.order(t, &active, &mut ob);
            c.order(t, &active, &mut oc);
            assert_eq!(oa, ob);
            let mut sorted = oa.clone();
            sorted.sort_unstable();
            assert_eq!(sorted, active);
            differs |= oa != oc;
        }
        assert!(differs);
    }
}
