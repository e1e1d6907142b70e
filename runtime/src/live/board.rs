//! The operators' board: per bridge, the state of its last advisory, the
//! last minute of its indicators and ground motion, and its advisory
//! history, built from the service's feed (`telemetry::Observation`) and
//! given to the page as JSON: a snapshot when a page connects, then an
//! update per tick with what is new.
//!
//! Traces are kept in bins of [`BIN_S`] of model time, each bin the worst of
//! its advisories (the largest indicator values; the ground component of
//! largest magnitude, with its sign), so that a peak between two bins is
//! never lost to decimation.

use std::collections::VecDeque;

use railquake_core::advisory::{Level, Reasons};
use railquake_core::package::{LIMIT_COUNT, LIMIT_NAMES};
use serde::Serialize;

use super::telemetry::Observation;
use crate::ingest::health::flag_text;
use crate::monitor::{health_name, reason_text};
use crate::payload::{INDICATORS, PREDICTION_CURRENT, PREDICTION_REFUSED};

/// Width of a trace bin \[s of model time\].
pub const BIN_S: f64 = 0.05;
/// Length of the traces kept \[s of model time\].
pub const WINDOW_S: f64 = 60.0;
/// Advisory changes kept per bridge.
pub const HISTORY: usize = 200;

/// Traced indicators: the instantaneous D, O, U, H/H_lim and the car-body
/// accelerations (indices in [`INDICATORS`]).
pub const TRACED: [usize; 6] = [0, 1, 2, 3, 4, 5];

/// Units of each indicator, in [`INDICATORS`]' order.
pub const UNITS: [&str; LIMIT_COUNT] =
    ["–", "–", "–", "–", "m/s²", "m/s²", "–", "–", "–", "–", "–"];

/// What a bridge is, for the page's headings and axes.
#[derive(Clone, Debug, Serialize)]
pub struct BridgeInfo {
    /// Bridge name.
    pub name: String,
    /// Track on the bridge \[m\].
    pub track_length_m: f64,
    /// Train length \[m\].
    pub train_length_m: f64,
    /// Indicator short names ([`INDICATORS`]).
    pub indicators: [&'static str; LIMIT_COUNT],
    /// Their long names (the package's limits).
    pub indicator_names: [&'static str; LIMIT_COUNT],
    /// Units.
    pub units: [&'static str; LIMIT_COUNT],
    /// The package's limit on each.
    pub limits: [f64; LIMIT_COUNT],
    /// Indices of the traced indicators.
    pub traced: [usize; 6],
}

impl BridgeInfo {
    /// A bridge's description.
    pub fn new(
        name: &str,
        track_length_m: f64,
        train_length_m: f64,
        limits: [f64; LIMIT_COUNT],
    ) -> Self {
        Self {
            name: name.to_string(),
            track_length_m,
            train_length_m,
            indicators: INDICATORS,
            indicator_names: LIMIT_NAMES,
            units: UNITS,
            limits,
            traced: TRACED,
        }
    }
}

/// A station's state on the page.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StationState {
    /// Station id.
    pub id: u32,
    /// `OK`, the ingest's flags (`GAP|LATE`…), `STALE` or `NO DATA`.
    pub status: String,
    /// Healthy and sending.
    pub healthy: bool,
    /// The one in use.
    pub active: bool,
}

/// A bridge's last advisory, as shown.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct BridgeState {
    /// Model time \[s\].
    pub t: f64,
    /// Published level.
    pub level: &'static str,
    /// `Ok` or `Degraded`.
    pub health: &'static str,
    /// The reactive level (the engine's alone).
    pub reactive: &'static str,
    /// The outlook's recommended level, if one is in force.
    pub predicted: Option<&'static str>,
    /// `none`, `current` or `refused`.
    pub prediction: &'static str,
    /// Who gave the prediction: `table` or `look-ahead`.
    pub prediction_source: Option<&'static str>,
    /// P of a safety exceedance per action (Continue … EmergencyBrake).
    pub p_danger: Option<[f64; 4]>,
    /// Members the outlook rests on.
    pub members: u16,
    /// The reasons, by name.
    pub reasons: String,
    /// Indicator values at this step.
    pub current: Vec<f64>,
    /// Their peaks.
    pub peak: Vec<f64>,
    /// The form decided on: `standard` or `instantaneous`.
    pub decided_on: &'static str,
    /// Ground acceleration (x, y, z) \[m/s²\].
    pub ground: [f64; 3],
    /// Train head position \[m\] and speed \[km/h\].
    pub train: [f64; 2],
    /// Stations.
    pub stations: Vec<StationState>,
}

/// One trace bin.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Point {
    /// Bin start \[s of model time\].
    pub t: f64,
    /// The worst of each traced indicator in the bin.
    pub v: [f64; 6],
    /// The ground component of largest magnitude (x, y, z) \[m/s²\].
    pub g: [f64; 3],
}

/// A change of level or health.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Change {
    /// Model time \[s\].
    pub t: f64,
    /// Level after it.
    pub level: &'static str,
    /// Health after it.
    pub health: &'static str,
    /// Reasons in force.
    pub reasons: String,
}

/// What the page is sent of a bridge when it connects.
#[derive(Clone, Debug, Serialize)]
pub struct BridgeSnapshot<'a> {
    /// What it is.
    pub info: &'a BridgeInfo,
    /// Its last advisory (None before the first).
    pub state: Option<&'a BridgeState>,
    /// Its traces.
    pub points: Vec<Point>,
    /// Its history.
    pub changes: Vec<Change>,
}

/// What the page is sent of a bridge at a tick.
#[derive(Clone, Debug, Serialize)]
pub struct BridgeUpdate<'a> {
    /// Its last advisory.
    pub state: Option<&'a BridgeState>,
    /// Bins completed since the last tick.
    pub points: Vec<Point>,
    /// Changes since the last tick.
    pub changes: Vec<Change>,
}

/// One bridge on the board.
#[derive(Debug)]
struct BridgeBoard {
    info: BridgeInfo,
    state: Option<BridgeState>,
    /// Completed bins, oldest first, within [`WINDOW_S`].
    points: VecDeque<Point>,
    /// The bin being filled.
    open: Option<Point>,
    changes: VecDeque<Change>,
    /// Bins and changes not yet sent in an update.
    unsent_points: usize,
    unsent_changes: usize,
}

/// Every bridge the service serves.
#[derive(Debug)]
pub struct Board {
    bridges: Vec<BridgeBoard>,
}

fn level_name(code: u8) -> &'static str {
    Level::ALL
        .get(usize::from(code))
        .map_or("EmergencyBrake", |l| l.name())
}

impl Board {
    /// A board of these bridges, empty.
    pub fn new(infos: Vec<BridgeInfo>) -> Self {
        Self {
            bridges: infos
                .into_iter()
                .map(|info| BridgeBoard {
                    info,
                    state: None,
                    points: VecDeque::new(),
                    open: None,
                    changes: VecDeque::new(),
                    unsent_points: 0,
                    unsent_changes: 0,
                })
                .collect(),
        }
    }

    /// The bridges' descriptions and last states.
    pub fn states(&self) -> impl Iterator<Item = (&BridgeInfo, Option<&BridgeState>)> {
        self.bridges.iter().map(|b| (&b.info, b.state.as_ref()))
    }

    /// Takes one observation (of an unknown bridge: ignored).
    pub fn apply(&mut self, o: &Observation) {
        let Some(b) = self.bridges.get_mut(o.bridge) else {
            return;
        };
        let state = state_of(o);
        let changed = b
            .state
            .as_ref()
            .is_none_or(|s| s.level != state.level || s.health != state.health);
        if changed {
            if b.changes.len() == HISTORY {
                b.changes.pop_front();
                b.unsent_changes = b.unsent_changes.min(HISTORY - 1);
            }
            b.changes.push_back(Change {
                t: state.t,
                level: state.level,
                health: state.health,
                reasons: state.reasons.clone(),
            });
            b.unsent_changes += 1;
        }
        b.bin(state.t, &o.advisory.current, state.ground);
        b.state = Some(state);
    }

    /// Everything, for a page that connects.
    pub fn snapshot(&self) -> Vec<BridgeSnapshot<'_>> {
        self.bridges
            .iter()
            .map(|b| BridgeSnapshot {
                info: &b.info,
                state: b.state.as_ref(),
                points: b.points.iter().copied().collect(),
                changes: b.changes.iter().cloned().collect(),
            })
            .collect()
    }

    /// What is new since the last update (marked sent).
    pub fn update(&mut self) -> Vec<BridgeUpdate<'_>> {
        self.bridges
            .iter_mut()
            .map(|b| {
                let points = b
                    .points
                    .iter()
                    .skip(b.points.len() - b.unsent_points.min(b.points.len()))
                    .copied()
                    .collect();
                let changes = b
                    .changes
                    .iter()
                    .skip(b.changes.len() - b.unsent_changes.min(b.changes.len()))
                    .cloned()
                    .collect();
                b.unsent_points = 0;
                b.unsent_changes = 0;
                BridgeUpdate {
                    state: b.state.as_ref(),
                    points,
                    changes,
                }
            })
            .collect()
    }
}

impl BridgeBoard {
    /// Adds one advisory's values to its bin; a later bin closes the open
    /// one, and bins older than the window go.
    fn bin(&mut self, t: f64, current: &[f64; LIMIT_COUNT], ground: [f64; 3]) {
        let start = (t / BIN_S).floor() * BIN_S;
        let mut v = [0.0; 6];
        for (x, &k) in v.iter_mut().zip(&TRACED) {
            *x = current[k];
        }
        match &mut self.open {
            Some(p) if (p.t - start).abs() < 1e-9 => {
                for (a, b) in p.v.iter_mut().zip(v) {
                    *a = a.max(b);
                }
                for (a, b) in p.g.iter_mut().zip(ground) {
                    if b.abs() > a.abs() || a.is_nan() {
                        *a = b;
                    }
                }
            }
            _ => {
                if let Some(p) = self.open.take() {
                    self.points.push_back(p);
                    self.unsent_points += 1;
                }
                self.open = Some(Point {
                    t: start,
                    v,
                    g: ground,
                });
            }
        }
        while self.points.front().is_some_and(|p| p.t < t - WINDOW_S) {
            self.points.pop_front();
        }
        self.unsent_points = self.unsent_points.min(self.points.len());
    }
}

/// The page's view of an observation.
fn state_of(o: &Observation) -> BridgeState {
    let a = &o.advisory;
    let current = a.prediction == PREDICTION_CURRENT && a.prediction_members > 0;
    BridgeState {
        t: a.time(),
        level: a.level().name(),
        health: health_name(a.health),
        reactive: level_name(a.reactive_level),
        predicted: current.then(|| level_name(a.predicted)),
        prediction: match a.prediction {
            PREDICTION_CURRENT => "current",
            PREDICTION_REFUSED => "refused",
            _ => "none",
        },
        prediction_source: match (current, a.prediction_source) {
            (true, 1) => Some("table"),
            (true, 2) => Some("look-ahead"),
            _ => None,
        },
        p_danger: current.then_some(a.p_danger),
        members: a.prediction_members,
        reasons: reason_text(Reasons::from_bits(a.reasons)),
        current: a.current.to_vec(),
        peak: a.peak.to_vec(),
        decided_on: if a.decided_on == 0 {
            "standard"
        } else {
            "instantaneous"
        },
        ground: o.ground,
        train: [o.train[0], o.train[1] * 3.6],
        stations: o.stations[..o.n_stations.min(o.stations.len())]
            .iter()
            .map(|s| {
                let status = if !s.seen {
                    "NO DATA".to_string()
                } else if s.stale {
                    if s.flags == 0 {
                        "STALE".to_string()
                    } else {
                        format!("STALE|{}", flag_text(s.flags))
                    }
                } else {
                    flag_text(s.flags)
                };
                StationState {
                    id: s.id,
                    healthy: s.seen && !s.stale && s.flags == 0,
                    status,
                    active: s.active,
                }
            })
            .collect(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::live::telemetry::{StationView, MAX_STATIONS};
    use crate::payload::AdvisoryPacket;

    fn observation(t: f64, d: f64, level: u8, ground_y: f64) -> Observation {
        let mut advisory = AdvisoryPacket {
            t_ns: (t * 1e9).round() as i64,
            level,
            ..AdvisoryPacket::default()
        };
        advisory.current[0] = d;
        let mut stations = [StationView::default(); MAX_STATIONS];
        stations[0] = StationView {
            id: 7,
            flags: 0,
            stale: false,
            seen: true,
            active: true,
        };
        Observation {
            bridge: 0,
            advisory,
            ground: [0.0, ground_y, 0.0],
            train: [10.0, 50.0],
            stations,
            n_stations: 1,
        }
    }

    fn board() -> Board {
        Board::new(vec![BridgeInfo::new("b", 100.0, 200.0, [1.0; LIMIT_COUNT])])
    }

    /// A bin holds the worst of its advisories: the largest D and the
    /// ground sample of largest magnitude with its sign (−3 beats +2), and
    /// it is sent once, when a later bin opens.
    #[test]
    fn a_bin_keeps_the_worst_of_its_advisories() {
        let mut b = board();
        b.apply(&observation(0.000, 0.1, 0, 2.0));
        b.apply(&observation(0.010, 0.4, 0, -3.0));
        b.apply(&observation(0.020, 0.2, 0, 1.0));
        assert!(b.update()[0].points.is_empty(), "the open bin is not sent");
        b.apply(&observation(0.060, 0.0, 0, 0.0));
        let u = b.update();
        assert_eq!(u[0].points.len(), 1);
        assert_eq!(u[0].points[0].v[0], 0.4);
        assert_eq!(u[0].points[0].g[1], -3.0);
        assert!(b.update()[0].points.is_empty(), "sent once");
    }

    /// Bins older than the window go: after 100 s at 20 bins a second the
    /// board holds the last 60 s (1200 bins), the oldest at 40 s.
    #[test]
    fn the_traces_keep_the_last_minute() {
        let mut b = board();
        for i in 0..=20_000 {
            b.apply(&observation(i as f64 * 0.005, 0.1, 0, 0.0));
        }
        let s = b.snapshot();
        assert_eq!(s[0].points.len(), 1200);
        assert!((s[0].points[0].t - 40.0).abs() < 1e-9);
    }

    /// The history holds each change of level or health once, with the
    /// reasons in force: Clear, then Caution; repeats are not changes.
    #[test]
    fn the_history_holds_changes_only() {
        let mut b = board();
        b.apply(&observation(0.0, 0.1, 0, 0.0));
        b.apply(&observation(0.005, 0.1, 0, 0.0));
        b.apply(&observation(0.010, 0.6, 1, 0.0));
        b.apply(&observation(0.015, 0.6, 1, 0.0));
        let levels: Vec<_> = b.snapshot()[0].changes.iter().map(|c| c.level).collect();
        assert_eq!(levels, ["Clear", "Caution"]);
        assert_eq!(b.update()[0].changes.len(), 2);
        assert!(b.update()[0].changes.is_empty());
    }

    /// Several bridges on one board: an advisory of the second shows on
    /// the second only.
    #[test]
    fn each_bridge_keeps_its_own_state() {
        let info = |n: &str| BridgeInfo::new(n, 100.0, 200.0, [1.0; LIMIT_COUNT]);
        let mut b = Board::new(vec![info("a"), info("b")]);
        let mut o = observation(0.0, 0.3, 2, 0.0);
        o.bridge = 1;
        b.apply(&o);
        o.bridge = 7;
        b.apply(&o);
        let u = b.update();
        assert!(u[0].state.is_none());
        assert_eq!(u[1].state.map(|s| s.level), Some("ServiceBrake"));
        assert_eq!(u.len(), 2);
    }

    /// A stale station and one never heard from are named as such.
    #[test]
    fn a_station_fault_is_named() {
        let mut o = observation(0.0, 0.0, 1, 0.0);
        o.stations[0].stale = true;
        o.stations[1] = StationView {
            id: 8,
            flags: crate::ingest::health::LATE,
            stale: false,
            seen: true,
            active: false,
        };
        o.stations[2] = StationView {
            id: 9,
            ..StationView::default()
        };
        o.n_stations = 3;
        let s = state_of(&o);
        let status: Vec<_> = s.stations.iter().map(|s| s.status.as_str()).collect();
        assert_eq!(status, ["STALE", "LATE", "NO DATA"]);
        assert!(s.stations.iter().all(|s| !s.healthy));
    }
}
