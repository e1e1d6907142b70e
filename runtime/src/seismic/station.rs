//! A strong-motion station's metadata as a TOML file, or as the FDSN
//! StationXML its network publishes (docs/ground-motion-input.md):
//! per channel its sensitivity (counts per unit of ground motion), its units,
//! its orientation (azimuth clockwise from north, dip down from the
//! horizontal, SEED's convention: an upward vertical has dip −90°) and
//! location code. Validated as read; every inconsistency is named with the
//! file and the channel.

use serde::Deserialize;

use super::station_xml::{self, Choice};

/// Why a station file was refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum StationError {
    /// Not TOML, or a field of the wrong type or unknown.
    #[error("{file}: {message}")]
    Toml {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A channel without a positive, finite sensitivity.
    #[error("{file}: channel {channel} has no usable sensitivity ({value} counts per unit)")]
    Sensitivity {
        /// The file.
        file: String,
        /// The channel code.
        channel: String,
        /// What was given.
        value: f64,
    },
    /// A full scale that is not a positive number of counts.
    #[error("{file}: channel {channel} has full_scale_counts {value}, not a positive number")]
    FullScale {
        /// The file.
        file: String,
        /// The channel code.
        channel: String,
        /// What was given.
        value: f64,
    },
    /// Units that are not an acceleration the project knows.
    #[error(
        "{file}: channel {channel} is in {units:?}, not an acceleration (m/s**2, cm/s**2 or g)"
    )]
    Units {
        /// The file.
        file: String,
        /// The channel code.
        channel: String,
        /// What was given.
        units: String,
    },
    /// A StationXML document without the station, or with a channel that
    /// lacks an element the ingest needs.
    #[error("{file}: {message}")]
    Xml {
        /// The file.
        file: String,
        /// What is missing or wrong.
        message: String,
    },
    /// An azimuth that is not a number.
    #[error("{file}: channel {channel} has azimuth {azimuth}°")]
    Azimuth {
        /// The file.
        file: String,
        /// The channel code.
        channel: String,
        /// Its azimuth.
        azimuth: f64,
    },
    /// An orientation that is neither horizontal nor vertical.
    #[error("{file}: channel {channel} has dip {dip}°: the ingest takes horizontal (0°) and vertical (±90°) channels")]
    Dip {
        /// The file.
        file: String,
        /// The channel code.
        channel: String,
        /// Its dip.
        dip: f64,
    },
    /// A StationXML document in which the choice leaves several
    /// accelerometers.
    #[error("{file}: several accelerometers{when}: {candidates}; choose one with --select NET.STA.LOC.CHA,... (its three channels)")]
    Ambiguous {
        /// The file.
        file: String,
        /// The time chosen at, as words (empty: any).
        when: String,
        /// The candidates, NET.STA.LOC.XX?.
        candidates: String,
    },
    /// A StationXML document in which the choice leaves no accelerometer.
    #[error("{file}: no accelerometer (two horizontals and a vertical of one location and instrument, in acceleration units){when}; the document has {found}")]
    NoAccelerometer {
        /// The file.
        file: String,
        /// The time chosen at, as words (empty: any).
        when: String,
        /// Its channel epochs, NET.STA.LOC.CHA (units).
        found: String,
    },
    /// Not two horizontals and one vertical.
    #[error("{file}: station {station} needs two horizontal channels and one vertical; it has {horizontal} horizontal and {vertical} vertical")]
    Channels {
        /// The file.
        file: String,
        /// The station code.
        station: String,
        /// Horizontal channels found.
        horizontal: usize,
        /// Vertical channels found.
        vertical: usize,
    },
}

/// The size in m/s² of a unit of acceleration as station files write it
/// (`m/s**2`, `cm/s**2` or `gal`, `g`; any case); None for anything else
/// (a velocity, counts).
pub(crate) fn acceleration_unit_mps2(units: &str) -> Option<f64> {
    match units.trim().to_ascii_lowercase().as_str() {
        "m/s**2" | "m/s^2" | "m/s/s" => Some(1.0),
        "cm/s**2" | "cm/s^2" | "gal" => Some(0.01),
        "g" => Some(railquake_core::G),
        _ => None,
    }
}

/// A channel as a station file gives it, before validation.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct ChannelToml {
    pub(crate) code: String,
    #[serde(default)]
    pub(crate) location: String,
    pub(crate) sensitivity: f64,
    pub(crate) units: String,
    pub(crate) azimuth_deg: f64,
    pub(crate) dip_deg: f64,
    /// The digitiser's full scale \[counts\] (optional).
    #[serde(default)]
    pub(crate) full_scale_counts: Option<f64>,
}

/// A station as a station file gives it, before validation.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub(crate) struct StationToml {
    pub(crate) network: String,
    pub(crate) station: String,
    pub(crate) channels: Vec<ChannelToml>,
}

/// One channel, validated.
#[derive(Clone, Debug, PartialEq)]
pub struct Channel {
    /// SEED channel code (e.g. HNE).
    pub code: String,
    /// Location code.
    pub location: String,
    /// m/s² per count: the units' size in m/s² over the sensitivity.
    pub mps2_per_count: f64,
    /// Azimuth \[degrees clockwise from north\].
    pub azimuth_deg: f64,
    /// Dip \[degrees down from the horizontal\].
    pub dip_deg: f64,
    /// The digitiser's full scale \[counts\]: a sample of this magnitude or
    /// more is over range (a clipped digitiser holds its extreme). `None`:
    /// not stated.
    pub full_scale_counts: Option<f64>,
}

impl Channel {
    /// Whether it is the vertical (dip ±90°).
    pub fn is_vertical(&self) -> bool {
        (self.dip_deg.abs() - 90.0).abs() < 1e-9
    }

    /// Upward ground acceleration \[m/s²\] of a sample of `counts` (a vertical
    /// of dip −90° points up, one of +90° down; a horizontal along its
    /// azimuth).
    pub fn acceleration(&self, counts: f64) -> f64 {
        let sign = if self.dip_deg > 45.0 { -1.0 } else { 1.0 };
        sign * counts * self.mps2_per_count
    }
}

/// A station: its two horizontals (in the file's order) and its vertical.
#[derive(Clone, Debug, PartialEq)]
pub struct Station {
    /// Network code.
    pub network: String,
    /// Station code.
    pub station: String,
    /// The horizontals.
    pub horizontals: [Channel; 2],
    /// The vertical.
    pub vertical: Channel,
}

impl Station {
    /// Its channels in the order of the ground motion's components: the
    /// first horizontal, the second, the vertical.
    pub fn channels(&self) -> [&Channel; 3] {
        [&self.horizontals[0], &self.horizontals[1], &self.vertical]
    }

    /// Each channel's counts of the ground acceleration `samples` \[m/s², the
    /// ground motion's components\]: acceleration = sign × counts × size, so
    /// counts = acceleration / (sign × size), plus the channel's digitiser
    /// offset. A missing component counts as still ground.
    pub fn counts(
        &self,
        samples: &[railquake_core::records::Sample],
        offsets: [i32; 3],
    ) -> [Vec<i32>; 3] {
        let channels = self.channels();
        core::array::from_fn(|c| {
            let per_count = channels[c].acceleration(1.0);
            samples
                .iter()
                .map(|s| {
                    let a = if usize::from(s.components) > c {
                        s.a[c]
                    } else {
                        0.0
                    };
                    (a / per_count + f64::from(offsets[c])).round() as i32
                })
                .collect()
        })
    }

    /// The azimuths of its horizontals \[degrees clockwise from north\].
    pub fn azimuths(&self) -> [f64; 2] {
        [
            self.horizontals[0].azimuth_deg,
            self.horizontals[1].azimuth_deg,
        ]
    }

    /// Reads and validates a station file's text, TOML or StationXML (by
    /// its first element; of a StationXML document the accelerometer in
    /// force now, see [`Station::from_text_choosing`]); `file` names it in
    /// errors.
    pub fn from_text(text: &str, file: &str) -> Result<Self, StationError> {
        Self::from_text_choosing(text, file, &Choice::now())
    }

    /// As [`Station::from_text`], a StationXML document's channels chosen
    /// by `choice` (`station_xml`: the data's streams and time). A TOML
    /// station file is one station: `choice` does not apply.
    pub fn from_text_choosing(
        text: &str,
        file: &str,
        choice: &Choice,
    ) -> Result<Self, StationError> {
        if text.trim_start().starts_with('<') {
            Self::validated(station_xml::choose(text, file, choice)?, file)
        } else {
            Self::from_toml(text, file)
        }
    }

    /// Reads and validates a station TOML's text; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Self, StationError> {
        let raw: StationToml = toml::from_str(text).map_err(|e| StationError::Toml {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        Self::validated(raw, file)
    }

    /// The station of `raw`'s channels, each checked.
    fn validated(raw: StationToml, file: &str) -> Result<Self, StationError> {
        let mut channels = Vec::new();
        for c in &raw.channels {
            let named = |c: &ChannelToml| (file.to_string(), c.code.clone());
            let Some(size) = acceleration_unit_mps2(&c.units) else {
                let (file, channel) = named(c);
                return Err(StationError::Units {
                    file,
                    channel,
                    units: c.units.clone(),
                });
            };
            if !(c.sensitivity.is_finite() && c.sensitivity > 0.0) {
                let (file, channel) = named(c);
                return Err(StationError::Sensitivity {
                    file,
                    channel,
                    value: c.sensitivity,
                });
            }
            let horizontal = c.dip_deg.abs() < 1e-9;
            let vertical = (c.dip_deg.abs() - 90.0).abs() < 1e-9;
            if !c.azimuth_deg.is_finite() {
                let (file, channel) = named(c);
                return Err(StationError::Azimuth {
                    file,
                    channel,
                    azimuth: c.azimuth_deg,
                });
            }
            if !(horizontal || vertical) {
                let (file, channel) = named(c);
                return Err(StationError::Dip {
                    file,
                    channel,
                    dip: c.dip_deg,
                });
            }
            if let Some(value) = c.full_scale_counts.filter(|v| !(v.is_finite() && *v > 0.0)) {
                let (file, channel) = named(c);
                return Err(StationError::FullScale {
                    file,
                    channel,
                    value,
                });
            }
            channels.push(Channel {
                code: c.code.clone(),
                location: c.location.clone(),
                mps2_per_count: size / c.sensitivity,
                azimuth_deg: c.azimuth_deg,
                dip_deg: c.dip_deg,
                full_scale_counts: c.full_scale_counts,
            });
        }
        let (vertical, horizontal): (Vec<Channel>, Vec<Channel>) =
            channels.into_iter().partition(Channel::is_vertical);
        match (
            <[Channel; 2]>::try_from(horizontal),
            <[Channel; 1]>::try_from(vertical),
        ) {
            (Ok(horizontals), Ok([vertical])) => Ok(Self {
                network: raw.network,
                station: raw.station,
                horizontals,
                vertical,
            }),
            (h, v) => Err(StationError::Channels {
                file: file.to_string(),
                station: raw.station,
                horizontal: h.map_or_else(|v| v.len(), |a| a.len()),
                vertical: v.map_or_else(|v| v.len(), |a| a.len()),
            }),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const STATION: &str = include_str!("../../tests/data/station-brg1.toml");

    /// Counts become m/s² through sensitivity and units; an upward
    /// vertical (dip −90°) keeps its sign, a downward one (+90°) flips it.
    #[test]
    fn counts_become_accelerations() {
        let s = Station::from_toml(STATION, "s.toml").unwrap();
        assert_eq!(s.horizontals[0].code, "HNN");
        assert!((s.horizontals[1].acceleration(41943.04) - 1.0).abs() < 1e-15);
        assert!((s.vertical.acceleration(419.4304) - 0.01).abs() < 1e-15);
        let down =
            Station::from_toml(&STATION.replace("dip_deg = -90.0", "dip_deg = 90.0"), "s").unwrap();
        assert!((down.vertical.acceleration(419.4304) + 0.01).abs() < 1e-15);
    }

    /// Each inconsistency is named with the file and the channel.
    #[test]
    fn inconsistencies_are_named() {
        let cases = [
            ("sensitivity = 419.4304", "sensitivity = 0.0", "s.toml: channel HNZ has no usable sensitivity"),
            ("units = \"cm/s**2\"", "units = \"m/s\"", "s.toml: channel HNZ is in \"m/s\""),
            ("dip_deg = -90.0", "dip_deg = -45.0", "s.toml: channel HNZ has dip -45°"),
            ("dip_deg = -90.0", "dip_deg = 0.0", "needs two horizontal channels and one vertical; it has 3 horizontal and 0 vertical"),
        ];
        for (from, to, said) in cases {
            let e = Station::from_toml(&STATION.replace(from, to), "s.toml").unwrap_err();
            assert!(e.to_string().contains(said), "{e}");
        }
        let missing = STATION.replacen("sensitivity = 41943.04\n", "", 1);
        let e = Station::from_toml(&missing, "s.toml").unwrap_err();
        assert!(
            e.to_string().starts_with("s.toml: ") && e.to_string().contains("sensitivity"),
            "{e}"
        );
    }

    /// The same station as FDSN StationXML reads to the same channels; a
    /// channel without its sensitivity is named.
    #[test]
    fn station_xml_reads_like_the_toml() {
        let channel = |code: &str, az: f64, dip: f64, value: &str| {
            format!(
                r#"<Channel code="{code}" locationCode="00"><Azimuth>{az}</Azimuth><Dip>{dip}</Dip>
                <SampleRate>100</SampleRate><Response><InstrumentSensitivity>{value}
                <InputUnits><Name>M/S**2</Name></InputUnits><OutputUnits><Name>COUNTS</Name></OutputUnits>
                </InstrumentSensitivity></Response></Channel>"#
            )
        };
        let doc = |z: &str| {
            format!(
                r#"<?xml version="1.0" encoding="UTF-8"?>
<FDSNStationXML xmlns="http://www.fdsn.org/xml/station/1" schemaVersion="1.1">
<Source>test</Source><Network code="XX"><Station code="BRG1">{}{}{}</Station></Network>
</FDSNStationXML>"#,
                channel("HNN", 0.0, 0.0, "<Value>41943.04</Value>"),
                channel("HNE", 90.0, 0.0, "<Value>41943.04</Value>"),
                channel("HNZ", 0.0, -90.0, z),
            )
        };
        let xml = Station::from_text(&doc("<Value>4194304</Value>"), "s.xml").unwrap();
        let toml = Station::from_toml(
            &STATION.replace(
                "sensitivity = 419.4304\nunits = \"cm/s**2\"",
                "sensitivity = 4194304\nunits = \"m/s**2\"",
            ),
            "s.toml",
        )
        .unwrap();
        assert_eq!(xml, toml);
        let e = Station::from_text(&doc(""), "s.xml").unwrap_err();
        assert!(
            e.to_string()
                .contains("s.xml: channel HNZ has no usable sensitivity"),
            "{e}"
        );
    }
}
