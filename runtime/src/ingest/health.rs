//! A station stream's health as its ingest sees it: named states, each a
//! bit of [`StationHealthPacket::flags`](crate::payload::StationHealthPacket).
//!
//! Two kinds: conditions (disconnected, late, channel missing) hold while
//! they last; events (a gap, a corrupt record, over-range counts, a wrong
//! rate, a duplicate) are reported once, in the next report after they
//! happened, and then cleared.

/// No connection to the SeedLink server (connecting or reconnecting).
pub const DISCONNECTED: u32 = 1 << 0;
/// Samples are missing from the station's merged stream (a gap in a
/// channel, or samples lost while a channel was missing).
pub const GAP: u32 = 1 << 1;
/// The newest record arrived later after its last sample than the bound.
pub const LATE: u32 = 1 << 2;
/// A channel of the station has sent nothing while the others ran ahead.
pub const CHANNEL_MISSING: u32 = 1 << 3;
/// A record that did not decode (bad header, CRC, Steim frame).
pub const CORRUPT_RECORD: u32 = 1 << 4;
/// Counts beyond the digitiser's full scale (a clipped sensor).
pub const OVER_RANGE: u32 = 1 << 5;
/// A record at an impossible rate or at another rate than the station's.
pub const BAD_RATE: u32 = 1 << 6;
/// Samples the stream had already delivered came again (dropped).
pub const DUPLICATE: u32 = 1 << 7;

/// A record dated ahead of the wall clock beyond the bound was refused (a
/// datalogger's clock gone wrong).
pub const FUTURE_RECORD: u32 = 1 << 8;

/// The bits that are events (cleared once reported).
pub const EVENTS: u32 = GAP | CORRUPT_RECORD | OVER_RANGE | BAD_RATE | DUPLICATE | FUTURE_RECORD;

/// The names of the bits, in bit order.
pub const NAMES: [(u32, &str); 9] = [
    (DISCONNECTED, "DISCONNECTED"),
    (GAP, "GAP"),
    (LATE, "LATE"),
    (CHANNEL_MISSING, "CHANNEL_MISSING"),
    (CORRUPT_RECORD, "CORRUPT_RECORD"),
    (OVER_RANGE, "OVER_RANGE"),
    (BAD_RATE, "BAD_RATE"),
    (DUPLICATE, "DUPLICATE"),
    (FUTURE_RECORD, "FUTURE_RECORD"),
];

/// The flags as names joined by `|`, or `OK` when none is set.
pub fn flag_text(flags: u32) -> String {
    let names: Vec<&str> = NAMES
        .iter()
        .filter(|(bit, _)| flags & bit != 0)
        .map(|(_, n)| *n)
        .collect();
    if names.is_empty() {
        "OK".into()
    } else {
        names.join("|")
    }
}

/// Conditions in force and events not yet reported, as the flags the next
/// report carries (the two kinds are disjoint bits: [`EVENTS`]).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct HealthFlags(u32);

impl HealthFlags {
    /// Sets or clears a condition bit.
    pub fn set_condition(&mut self, bit: u32, on: bool) {
        if on {
            self.0 |= bit;
        } else {
            self.0 &= !bit;
        }
    }

    /// Records an event bit until the next report.
    pub fn event(&mut self, bit: u32) {
        self.0 |= bit;
    }

    /// What the next report says, without clearing it.
    pub fn peek(&self) -> u32 {
        self.0
    }

    /// What the next report says; its events are cleared.
    pub fn report(&mut self) -> u32 {
        let flags = self.0;
        self.0 &= !EVENTS;
        flags
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn events_are_reported_once_and_conditions_while_they_last() {
        let mut h = HealthFlags::default();
        assert_eq!(flag_text(h.report()), "OK");
        h.set_condition(DISCONNECTED, true);
        h.event(GAP);
        assert_eq!(flag_text(h.report()), "DISCONNECTED|GAP");
        assert_eq!(h.report(), DISCONNECTED);
        h.set_condition(DISCONNECTED, false);
        assert_eq!(h.report(), 0);
        assert_eq!(EVENTS & (DISCONNECTED | LATE | CHANNEL_MISSING), 0);
    }
}
