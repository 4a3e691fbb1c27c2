//! Plays back recorded decisions (a trace's orders); after them, round-robin. Replay and
//! shrinking drive runs with it.

use super::{RoundRobin, Schedule};
use crate::world::BotId;

#[derive(Clone, Debug)]
/// Plays back recorded orders (a trace's).
pub struct Recorded {
    orders: Vec<Vec<BotId>>,
}

impl Recorded {
    /// Plays `orders`, one per tick.
    pub fn new(orders: Vec<Vec<BotId>>) -> Self {
        Recorded { orders }
    }
}

impl Schedule for Recorded {
    fn name(&self) -> String {
        format!("recorded(ticks={})", self.orders.len())
    }

    /// The recorded order of this tick, keeping only bots that are active now (so an edited
    /// recording stays a valid schedule).
    fn order(&mut self, tick: u64, active: &[BotId], out: &mut Vec<BotId>) {
        match self.orders.get(tick as usize) {
            Some(o) => {
                out.clear();
                out.extend(o.iter().copied().filter(|b| active.contains(b)));
            }
            None => RoundRobin.order(tick, active, out),
        }
    }
}
