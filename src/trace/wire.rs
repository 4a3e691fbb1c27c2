//! The bincode 2 standard encoding of what a recording writes every tick (schedule orders,
//! events, counters, fingerprints), written by hand: the spool runs after every tick of
//! every `run`, and serde's generic path cost about 600 instructions a tick, as much as a
//! whole activation should. The bytes are exactly bincode's (varint integers, enum variants
//! as varint u32 indices, fields in declaration order); `the_hand_encoding_is_bincodes`
//! holds every event kind and every varint width to that.

use crate::engine::{Event, EventKind};
use crate::fault::FaultKind;

/// bincode's varint: below 251 one byte; else a marker byte (251, 252, 253) and the value as
/// a little-endian u16, u32 or u64.
#[inline]
pub fn put_varint(out: &mut Vec<u8>, v: u64) {
    if v < 251 {
        out.push(v as u8);
    } else if v <= u64::from(u16::MAX) {
        out.push(251);
        out.extend_from_slice(&(v as u16).to_le_bytes());
    } else if v <= u64::from(u32::MAX) {
        out.push(252);
        out.extend_from_slice(&(v as u32).to_le_bytes());
    } else {
        out.push(253);
        out.extend_from_slice(&v.to_le_bytes());
    }
}

/// An [`Event`] as bincode encodes it: tick, bot, the kind's variant index, then its one
/// field, if any (a fault kind is itself a variant index and an optional count).
pub fn put_event(out: &mut Vec<u8>, e: &Event) {
    put_varint(out, e.tick);
    put_varint(out, u64::from(e.bot));
    let (variant, field) = match e.kind {
        EventKind::Move { to } => (0, Some(to)),
        EventKind::Load { factory } => (1, Some(factory)),
        EventKind::Drop { at } => (2, Some(at)),
        EventKind::Bump { at } => (3, Some(at)),
        EventKind::Finish => (4, None),
        EventKind::Fault(_) => (5, None),
    };
    out.push(variant);
    if let Some(v) = field {
        put_varint(out, u64::from(v));
    }
    if let EventKind::Fault(k) = e.kind {
        let (variant, ticks) = match k {
            FaultKind::Crash => (0, None),
            FaultKind::Remove => (1, None),
            FaultKind::Pause(n) => (2, Some(n)),
            FaultKind::Blind(n) => (3, Some(n)),
        };
        out.push(variant);
        if let Some(n) = ticks {
            put_varint(out, u64::from(n));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bincode_of<T: serde::Serialize>(v: &T) -> Vec<u8> {
        bincode::serde::encode_to_vec(v, bincode::config::standard()).unwrap()
    }

    const WIDTHS: [u64; 10] = [
        0,
        1,
        250,
        251,
        65_535,
        65_536,
        u32::MAX as u64 - 1,
        u32::MAX as u64,
        u32::MAX as u64 + 1,
        u64::MAX,
    ];

    #[test]
    fn the_hand_encoding_is_bincodes() {
        for &v in &WIDTHS {
            let mut out = Vec::new();
            put_varint(&mut out, v);
            assert_eq!(out, bincode_of(&v), "u64 {v}");
            if let Ok(v32) = u32::try_from(v) {
                assert_eq!(out, bincode_of(&v32), "u32 {v}");
            }
        }
        let kinds = |c: u32| {
            [
                EventKind::Move { to: c },
                EventKind::Load { factory: c },
                EventKind::Drop { at: c },
                EventKind::Bump { at: c },
                EventKind::Finish,
                EventKind::Fault(FaultKind::Crash),
                EventKind::Fault(FaultKind::Remove),
                EventKind::Fault(FaultKind::Pause(c)),
                EventKind::Fault(FaultKind::Blind(c)),
            ]
        };
        let small: Vec<u32> = WIDTHS
            .iter()
            .filter_map(|&v| u32::try_from(v).ok())
            .collect();
        for &tick in &WIDTHS {
            for &bot in &small {
                for &c in &small {
                    for kind in kinds(c) {
                        let e = Event { tick, bot, kind };
                        let mut out = Vec::new();
                        put_event(&mut out, &e);
                        assert_eq!(out, bincode_of(&e), "{e:?}");
                    }
                }
            }
        }
    }
}
