//! Every active bot, every tick, with the starting bot rotating (bot `t mod n` first), so
//! that no bot always acts first and wins every race for a cell.

use super::Schedule;
use crate::world::BotId;

#[derive(Clone, Copy, Debug, Default)]
/// Everyone every tick, in id order, the first bot rotating.
pub struct RoundRobin;

impl Schedule for RoundRobin {
    fn name(&self) -> String {
        "round-robin".into()
    }

    fn order(&mut self, tick: u64, active: &[BotId], out: &mut Vec<BotId>) {
        out.clear();
        if active.is_empty() {
            return;
        }
        let k = (tick % active.len() as u64) as usize;
        out.extend_from_slice(&active[k..]);
        out.extend_from_slice(&active[..k]);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotates() {
        let mut out = Vec::new();
        RoundRobin.order(1, &[0, 1, 2], &mut out);
        assert_eq!(out, vec![1, 2, 0]);
        RoundRobin.order(3, &[0, 1, 2], &mut out);
        assert_eq!(out, vec![0, 1, 2]);
    }
}
