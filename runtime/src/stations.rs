//! The stations that feed one bridge: the one in use and its standbys.
//!
//! The engine takes one ground motion (uniform support excitation), so
//! several stations on a bridge are redundancy, not a spatial field: the
//! first in the configuration is used; a standby's packets are kept (the
//! newest [`HELD`]) while it is healthy; when the station in use goes stale
//! or reports any health flag, the first healthy standby takes over, and its
//! kept packets replay from the engine's last sample on, so the switch
//! loses nothing the standby delivered. The stations must share the sample
//! clock (the same `--origin` to their ingests). A station is left only
//! when it fails: one that recovers becomes a standby.

use std::collections::VecDeque;

use crate::live::telemetry::StationView;
use crate::payload::GroundPacket;

/// Packets kept per standby (with 10-sample packets at 200 Hz, 12.8 s:
/// more than a stale deadline and a health report's second).
pub const HELD: usize = 256;

/// One station's state.
#[derive(Clone, Debug)]
struct Feed {
    id: u32,
    next_sequence: Option<u64>,
    flags: u32,
    stale: bool,
    seen: bool,
    held: VecDeque<GroundPacket>,
}

impl Feed {
    fn healthy(&self) -> bool {
        self.seen && !self.stale && self.flags == 0
    }
}

/// A bridge's stations, the one in use first until it fails.
#[derive(Clone, Debug)]
pub struct StationSet {
    feeds: Vec<Feed>,
    active: usize,
}

/// A switch from one station to another.
#[derive(Clone, Debug, PartialEq)]
pub struct Switch {
    /// The station left.
    pub from: u32,
    /// The station now in use.
    pub to: u32,
    /// Its kept packets, oldest first, to replay.
    pub held: Vec<GroundPacket>,
}

impl StationSet {
    /// `primary` in use, `standby` in order of preference.
    pub fn new(primary: u32, standby: &[u32]) -> Self {
        let feed = |id: u32| Feed {
            id,
            next_sequence: None,
            flags: 0,
            stale: false,
            seen: false,
            held: VecDeque::new(),
        };
        Self {
            feeds: std::iter::once(primary)
                .chain(standby.iter().copied())
                .map(feed)
                .collect(),
            active: 0,
        }
    }

    /// The station ids, in configuration order (the index of each is the
    /// `j` of the other calls).
    pub fn ids(&self) -> Vec<u32> {
        self.feeds.iter().map(|f| f.id).collect()
    }

    /// Whether station `j` is the one in use.
    pub fn is_active(&self, j: usize) -> bool {
        j == self.active
    }

    /// The next sequence number expected from the station in use.
    pub fn next_sequence(&mut self) -> &mut Option<u64> {
        &mut self.feeds[self.active].next_sequence
    }

    /// A packet arrived from station `j` (it is no longer stale); kept if
    /// `j` is a standby.
    pub fn arrived(&mut self, j: usize, p: &GroundPacket) {
        let Some(f) = self.feeds.get_mut(j) else {
            return;
        };
        f.stale = false;
        f.seen = true;
        if j != self.active {
            if f.held.len() == HELD {
                f.held.pop_front();
            }
            f.held.push_back(*p);
        }
    }

    /// Station `j`'s stream missed its deadline.
    pub fn stale(&mut self, j: usize) {
        if let Some(f) = self.feeds.get_mut(j) {
            f.stale = true;
        }
    }

    /// Every station's state, in configuration order, into `out` (as many
    /// as fit); how many were written.
    pub fn views(&self, out: &mut [StationView]) -> usize {
        for ((k, f), o) in self.feeds.iter().enumerate().zip(out.iter_mut()) {
            *o = StationView {
                id: f.id,
                flags: f.flags,
                stale: f.stale,
                seen: f.seen,
                active: k == self.active,
            };
        }
        self.feeds.len().min(out.len())
    }

    /// Station `j`'s last health flags.
    pub fn flags(&self, j: usize) -> u32 {
        self.feeds.get(j).map_or(0, |f| f.flags)
    }

    /// Station `j`'s health flags (0: healthy).
    pub fn health(&mut self, j: usize, flags: u32) {
        if let Some(f) = self.feeds.get_mut(j) {
            f.flags = flags;
        }
    }

    /// If the station in use is unhealthy and a standby is healthy, the
    /// first such takes over.
    pub fn fail_over(&mut self) -> Option<Switch> {
        if self.feeds[self.active].healthy() {
            return None;
        }
        let to = (0..self.feeds.len()).find(|&k| k != self.active && self.feeds[k].healthy())?;
        let from = self.feeds[self.active].id;
        self.active = to;
        let f = &mut self.feeds[to];
        let held: Vec<GroundPacket> = f.held.drain(..).collect();
        f.next_sequence = held.first().map(|p| p.sequence);
        Some(Switch {
            from,
            to: f.id,
            held,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn packet(station: u32, sequence: u64) -> GroundPacket {
        let mut p = GroundPacket::new(station, sequence, sequence as i64 * 50_000_000, 200.0);
        p.n = 10;
        p
    }

    /// The primary in use; a standby's packets kept; a stale primary hands
    /// over to the healthy standby with its kept packets; the old primary,
    /// back, is a standby and takes over again only when the other fails.
    #[test]
    fn a_failing_station_hands_over_to_a_healthy_standby() {
        let mut s = StationSet::new(1, &[2, 3]);
        assert_eq!(s.ids(), vec![1, 2, 3]);
        for q in 0..3 {
            s.arrived(0, &packet(1, q));
            s.arrived(1, &packet(2, q));
        }
        assert_eq!(s.fail_over(), None, "the primary is healthy");
        s.stale(0);
        let switch = s.fail_over().unwrap_or_else(|| panic!("no switch"));
        assert_eq!((switch.from, switch.to), (1, 2));
        assert_eq!(switch.held.len(), 3);
        assert_eq!(*s.next_sequence(), Some(0));
        assert!(s.is_active(1) && !s.is_active(0));
        s.arrived(0, &packet(1, 3));
        assert_eq!(s.fail_over(), None, "2 is healthy: it stays");
        s.health(1, crate::ingest::health::GAP);
        let back = s.fail_over().unwrap_or_else(|| panic!("no switch"));
        assert_eq!((back.from, back.to, back.held.len()), (2, 1, 1));
    }

    /// Without a healthy standby the station in use stays (its faults
    /// degrade the advisory); a standby keeps only the newest packets.
    #[test]
    fn without_a_healthy_standby_nothing_switches() {
        let mut s = StationSet::new(1, &[2]);
        s.arrived(0, &packet(1, 0));
        s.stale(0);
        assert_eq!(s.fail_over(), None, "2 has sent nothing");
        for q in 0..(HELD as u64 + 5) {
            s.arrived(1, &packet(2, q));
        }
        s.health(1, crate::ingest::health::LATE);
        assert_eq!(s.fail_over(), None, "2 is late");
        s.health(1, 0);
        let switch = s.fail_over().unwrap_or_else(|| panic!("no switch"));
        assert_eq!(switch.held.len(), HELD);
        assert_eq!(switch.held[0].sequence, 5);
    }
}
