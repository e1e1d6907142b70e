//! A railway line (docs/lines.md): segments in order along the line's
//! chainage s \[m\] — bridges (a bridge TOML or a model package each) and
//! at-grade or embankment stretches (track on shaken ground, no bridge
//! modes) — each fed by a station of the line (and standbys), and the
//! trains on it, each with its id, its track and where its head is. Read
//! and checked here: the segments follow one another without overlap or
//! gap (to [`JOINT_TOLERANCE_M`]), every segment names a station the line
//! has, train ids are unique and every train is on a track the line has,
//! its head on the line. What the engines make of it is not built yet
//! (docs/lines.md says what is).

use std::path::{Path, PathBuf};

use serde::Deserialize;

/// Two segments whose ends are closer than this meet \[m\].
pub const JOINT_TOLERANCE_M: f64 = 1e-3;

/// Why a line was refused; each names the file and what is wrong by name.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum LineError {
    /// The file could not be read.
    #[error("cannot read {path}: {cause}")]
    Io {
        /// The file.
        path: PathBuf,
        /// Why.
        cause: String,
    },
    /// Not TOML, a field of the wrong type or unknown.
    #[error("in {path}: {reason}")]
    Toml {
        /// The file.
        path: PathBuf,
        /// The parser's message.
        reason: String,
    },
    /// No segment.
    #[error("{0}: a line needs at least one segment")]
    NoSegments(PathBuf),
    /// A segment that does not run forward.
    #[error("{path}: segment {segment}: from_m = {from} is not before to_m = {to}")]
    Backwards {
        /// The file.
        path: PathBuf,
        /// The segment.
        segment: String,
        /// Its start \[m\].
        from: f64,
        /// Its end \[m\].
        to: f64,
    },
    /// Two segments that overlap.
    #[error("{path}: segments {first} and {second} overlap: {first} ends at {end} m, {second} starts at {start} m")]
    Overlap {
        /// The file.
        path: PathBuf,
        /// The earlier segment.
        first: String,
        /// The later one.
        second: String,
        /// Where the first ends \[m\].
        end: f64,
        /// Where the second starts \[m\].
        start: f64,
    },
    /// Two segments with track between them that no segment holds.
    #[error("{path}: a gap between segments {first} and {second}: {first} ends at {end} m, {second} starts at {start} m")]
    Gap {
        /// The file.
        path: PathBuf,
        /// The earlier segment.
        first: String,
        /// The later one.
        second: String,
        /// Where the first ends \[m\].
        end: f64,
        /// Where the second starts \[m\].
        start: f64,
    },
    /// A bridge segment without its model, or an embankment with one.
    #[error("{path}: segment {segment}: {why}")]
    Model {
        /// The file.
        path: PathBuf,
        /// The segment.
        segment: String,
        /// What is wrong.
        why: &'static str,
    },
    /// A segment without a station.
    #[error("{path}: segment {0} has no station (give `station`)", path = .1.display())]
    NoStation(String, PathBuf),
    /// A segment naming a station the line does not have.
    #[error(
        "{path}: segment {segment}: station {station} is not one of the line's stations ({known})"
    )]
    UnknownStation {
        /// The file.
        path: PathBuf,
        /// The segment.
        segment: String,
        /// The id given.
        station: u32,
        /// The line's station ids.
        known: String,
    },
    /// Two stations or two trains with one id.
    #[error("{path}: {what} id {id} is used twice")]
    DuplicateId {
        /// The file.
        path: PathBuf,
        /// `station` or `train`.
        what: &'static str,
        /// The id.
        id: u32,
    },
    /// A train on a track the line does not have.
    #[error("{path}: train {train}: track {track:?} is not one of the line's tracks ({known})")]
    UnknownTrack {
        /// The file.
        path: PathBuf,
        /// The train id.
        train: u32,
        /// The track given.
        track: String,
        /// The line's tracks.
        known: String,
    },
    /// A train whose head is off the line, or a speed not ≥ 0.
    #[error("{path}: train {train}: {field} = {value} {why}")]
    TrainState {
        /// The file.
        path: PathBuf,
        /// The train id.
        train: u32,
        /// The field.
        field: &'static str,
        /// The value.
        value: f64,
        /// What it must be.
        why: String,
    },
}

/// What a segment carries the track on.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum SegmentKind {
    /// A bridge: its modes under the track.
    Bridge,
    /// Track at grade: on the shaken ground itself.
    Grade,
    /// Track on an embankment: on the shaken ground (its own response is
    /// not modelled).
    Embankment,
}

/// A station of the line.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LineStation {
    /// Station id (its ground and health services').
    pub id: u32,
    /// Where it stands along the line \[m\].
    pub at_m: f64,
}

/// One segment.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Segment {
    /// Its name (a bridge's advisory service's).
    pub name: String,
    /// Bridge, grade or embankment.
    pub kind: SegmentKind,
    /// Where it starts and ends along the line \[m\].
    pub from_m: f64,
    /// …
    pub to_m: f64,
    /// A bridge's TOML, relative to the line file …
    #[serde(default)]
    pub bridge: Option<PathBuf>,
    /// … or its model package.
    #[serde(default)]
    pub package: Option<PathBuf>,
    /// The station that feeds it.
    #[serde(default)]
    pub station: Option<u32>,
    /// Stations that take over, in this order.
    #[serde(default)]
    pub standby_stations: Vec<u32>,
}

/// A train on the line.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct LineTrain {
    /// Its id (its train-state packets').
    pub id: u32,
    /// Its train TOML, relative to the line file.
    pub train: PathBuf,
    /// The track it runs on.
    pub track: String,
    /// Its head's position along the line at the start \[m\].
    pub s_head_m: f64,
    /// Its speed at the start \[km/h\].
    pub speed_kmh: f64,
}

/// A line, checked.
#[derive(Clone, Debug, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct Line {
    /// Its name.
    pub name: String,
    /// Its tracks (e.g. "up", "down").
    pub tracks: Vec<String>,
    /// Its stations.
    pub stations: Vec<LineStation>,
    /// Its segments, in order along the line.
    pub segments: Vec<Segment>,
    /// Its trains.
    #[serde(default)]
    pub trains: Vec<LineTrain>,
}

impl Line {
    /// Reads and checks a line file.
    pub fn read(path: &Path) -> Result<Self, LineError> {
        let text = std::fs::read_to_string(path).map_err(|e| LineError::Io {
            path: path.to_path_buf(),
            cause: e.to_string(),
        })?;
        Self::parse(&text, path)
    }

    /// Parses and checks a line file's text (`path` names it in errors).
    pub fn parse(text: &str, path: &Path) -> Result<Self, LineError> {
        let line: Self = toml::from_str(text).map_err(|e| LineError::Toml {
            path: path.to_path_buf(),
            reason: e.to_string(),
        })?;
        line.check(path)?;
        Ok(line)
    }

    /// Length of the line \[m\].
    pub fn length_m(&self) -> f64 {
        match (self.segments.first(), self.segments.last()) {
            (Some(a), Some(b)) => b.to_m - a.from_m,
            _ => 0.0,
        }
    }

    /// The segment holding position `s` \[m\] (a joint belongs to the
    /// segment after it).
    pub fn segment_at(&self, s: f64) -> Option<&Segment> {
        self.segments
            .iter()
            .rev()
            .find(|g| g.from_m <= s && s <= g.to_m)
    }

    fn check(&self, path: &Path) -> Result<(), LineError> {
        let path = || path.to_path_buf();
        if self.segments.is_empty() {
            return Err(LineError::NoSegments(path()));
        }
        unique(self.stations.iter().map(|s| s.id), "station", path)?;
        unique(self.trains.iter().map(|t| t.id), "train", path)?;
        let known: Vec<u32> = self.stations.iter().map(|s| s.id).collect();
        for g in &self.segments {
            if !(g.from_m.is_finite() && g.to_m.is_finite() && g.from_m < g.to_m) {
                return Err(LineError::Backwards {
                    path: path(),
                    segment: g.name.clone(),
                    from: g.from_m,
                    to: g.to_m,
                });
            }
            let model = |why| LineError::Model {
                path: path(),
                segment: g.name.clone(),
                why,
            };
            match (g.kind, g.bridge.is_some(), g.package.is_some()) {
                (SegmentKind::Bridge, true, true) => {
                    return Err(model("give one of `bridge` and `package`, not both"))
                }
                (SegmentKind::Bridge, false, false) => {
                    return Err(model("a bridge needs its `bridge` TOML or its `package`"))
                }
                (SegmentKind::Grade | SegmentKind::Embankment, a, b) if a || b => {
                    return Err(model(
                        "track on the ground has no bridge model: drop `bridge`/`package`",
                    ))
                }
                _ => {}
            }
            let station = g
                .station
                .ok_or_else(|| LineError::NoStation(g.name.clone(), path()))?;
            for id in std::iter::once(station).chain(g.standby_stations.iter().copied()) {
                if !known.contains(&id) {
                    return Err(LineError::UnknownStation {
                        path: path(),
                        segment: g.name.clone(),
                        station: id,
                        known: list(&known),
                    });
                }
            }
        }
        for w in self.segments.windows(2) {
            let (a, b) = (&w[0], &w[1]);
            let joint = |overlap: bool| {
                let (first, second, end, start) =
                    (a.name.clone(), b.name.clone(), a.to_m, b.from_m);
                if overlap {
                    LineError::Overlap {
                        path: path(),
                        first,
                        second,
                        end,
                        start,
                    }
                } else {
                    LineError::Gap {
                        path: path(),
                        first,
                        second,
                        end,
                        start,
                    }
                }
            };
            if b.from_m < a.to_m - JOINT_TOLERANCE_M {
                return Err(joint(true));
            }
            if b.from_m > a.to_m + JOINT_TOLERANCE_M {
                return Err(joint(false));
            }
        }
        let (start, end) = (
            self.segments[0].from_m,
            self.segments[self.segments.len() - 1].to_m,
        );
        for t in &self.trains {
            if !self.tracks.contains(&t.track) {
                return Err(LineError::UnknownTrack {
                    path: path(),
                    train: t.id,
                    track: t.track.clone(),
                    known: self.tracks.join(", "),
                });
            }
            let state = |field, value, why: String| LineError::TrainState {
                path: path(),
                train: t.id,
                field,
                value,
                why,
            };
            if !(t.s_head_m.is_finite() && (start..=end).contains(&t.s_head_m)) {
                return Err(state(
                    "s_head_m",
                    t.s_head_m,
                    format!("is not on the line ({start} to {end} m)"),
                ));
            }
            if !(t.speed_kmh.is_finite() && t.speed_kmh >= 0.0) {
                return Err(state(
                    "speed_kmh",
                    t.speed_kmh,
                    "is not a speed >= 0".into(),
                ));
            }
        }
        Ok(())
    }
}

fn list(ids: &[u32]) -> String {
    ids.iter()
        .map(u32::to_string)
        .collect::<Vec<_>>()
        .join(", ")
}

fn unique(
    ids: impl Iterator<Item = u32>,
    what: &'static str,
    path: impl Fn() -> PathBuf,
) -> Result<(), LineError> {
    let mut seen = Vec::new();
    for id in ids {
        if seen.contains(&id) {
            return Err(LineError::DuplicateId {
                path: path(),
                what,
                id,
            });
        }
        seen.push(id);
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const LINE: &str = r#"
name = "test"
tracks = ["up", "down"]

[[stations]]
id = 1
at_m = 0.0

[[stations]]
id = 2
at_m = 1200.0

[[segments]]
name = "approach"
kind = "embankment"
from_m = 0.0
to_m = 1000.0
station = 1

[[segments]]
name = "ss32"
kind = "bridge"
bridge = "ss32.toml"
from_m = 1000.0
to_m = 1032.0
station = 2
standby_stations = [1]

[[segments]]
name = "beyond"
kind = "grade"
from_m = 1032.0
to_m = 3000.0
station = 2

[[trains]]
id = 1
train = "t.toml"
track = "up"
s_head_m = 500.0
speed_kmh = 200.0

[[trains]]
id = 2
train = "t.toml"
track = "down"
s_head_m = 2500.0
speed_kmh = 200.0
"#;

    fn parsed(text: &str) -> Result<Line, String> {
        Line::parse(text, Path::new("l.toml")).map_err(|e| e.to_string())
    }

    #[test]
    fn a_line_reads_and_finds_its_segments() {
        let l = parsed(LINE).unwrap();
        assert_eq!(l.length_m(), 3000.0);
        assert_eq!(
            l.segment_at(999.0).map(|g| g.name.as_str()),
            Some("approach")
        );
        assert_eq!(l.segment_at(1000.0).map(|g| g.name.as_str()), Some("ss32"));
        assert_eq!(
            l.segment_at(1032.0).map(|g| g.name.as_str()),
            Some("beyond")
        );
        assert!(l.segment_at(3000.5).is_none());
    }

    /// Each bad line is refused naming the file and what is wrong.
    #[test]
    fn bad_lines_are_refused_by_name() {
        let cases = [
            ("to_m = 1032.0\nstation = 2\nstandby", "to_m = 1040.0\nstation = 2\nstandby", "l.toml: segments ss32 and beyond overlap: ss32 ends at 1040 m, beyond starts at 1032 m"),
            ("from_m = 1032.0", "from_m = 1033.0", "l.toml: a gap between segments ss32 and beyond: ss32 ends at 1032 m, beyond starts at 1033 m"),
            ("standby_stations = [1]", "standby_stations = [9]", "segment ss32: station 9 is not one of the line's stations (1, 2)"),
            ("to_m = 3000.0\nstation = 2\n", "to_m = 3000.0\n", "l.toml: segment beyond has no station"),
            ("id = 2\ntrain", "id = 1\ntrain", "l.toml: train id 1 is used twice"),
            ("id = 2\nat_m", "id = 1\nat_m", "l.toml: station id 1 is used twice"),
            ("track = \"down\"", "track = \"sideways\"", "train 2: track \"sideways\" is not one of the line's tracks (up, down)"),
            ("s_head_m = 2500.0", "s_head_m = 3500.0", "train 2: s_head_m = 3500 is not on the line (0 to 3000 m)"),
            ("bridge = \"ss32.toml\"\n", "", "segment ss32: a bridge needs its `bridge` TOML or its `package`"),
            ("kind = \"grade\"", "kind = \"grade\"\npackage = \"p.rqmp\"", "segment beyond: track on the ground has no bridge model"),
            ("from_m = 1032.0\nto_m = 3000.0", "from_m = 1032.0\nto_m = 1032.0", "segment beyond: from_m = 1032 is not before to_m = 1032"),
            ("kind = \"grade\"", "kind = \"tunnel\"", "in l.toml: "),
        ];
        for (from, to, said) in cases {
            assert!(LINE.contains(from), "{from}");
            let e = parsed(&LINE.replacen(from, to, 1)).unwrap_err();
            assert!(e.contains(said), "{said}\n  got: {e}");
        }
    }
}
