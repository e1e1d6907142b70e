//! FDSN StationXML as networks publish it (docs/ground-motion-input.md,
//! "Station metadata"): several networks and stations in one document, a
//! station's channels under several location codes (`""` and `"2C"`, say),
//! several epochs of a channel (`startDate`/`endDate`: a sensor replaced or
//! recalibrated), and other instruments beside the accelerometers
//! (broadband HH? in m/s). The ingest needs one accelerometer: two
//! horizontals and a vertical of one network, station, location and
//! instrument (the channel code's first two letters) in force at the data's
//! time. This module lists every channel epoch and chooses that set, by the
//! data's streams and time (or the user's `--select`); a choice that stays
//! ambiguous is refused naming the candidates, and none at all naming what
//! the document has.

use super::station::{acceleration_unit_mps2, ChannelToml, StationError, StationToml};

/// What the channels are chosen by.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Choice {
    /// Streams to take, NET.STA.LOC.CHA (empty: any).
    pub streams: Vec<String>,
    /// Time the epochs must hold \[s since 1970\] (None: any epoch).
    pub at_s: Option<f64>,
}

impl Choice {
    /// Any stream, at the wall clock's time now.
    pub fn now() -> Self {
        let now = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64());
        Self {
            streams: Vec::new(),
            at_s: Some(now),
        }
    }
}

/// One channel epoch of the document.
#[derive(Clone, Debug)]
struct Epoch {
    network: String,
    station: String,
    start_s: Option<f64>,
    end_s: Option<f64>,
    channel: ChannelToml,
}

impl Epoch {
    fn id(&self) -> String {
        format!(
            "{}.{}.{}.{}",
            self.network, self.station, self.channel.location, self.channel.code
        )
    }

    /// The accelerometer it belongs to: NET.STA.LOC and the instrument's
    /// two letters, `?` for the orientation.
    fn instrument(&self) -> String {
        let prefix: String = self.channel.code.chars().take(2).collect();
        format!(
            "{}.{}.{}.{prefix}?",
            self.network, self.station, self.channel.location
        )
    }

    fn holds(&self, t: f64) -> bool {
        self.start_s.is_none_or(|s| s <= t) && self.end_s.is_none_or(|e| t < e)
    }
}

/// Seconds since 1970 of an ISO 8601 date-time as StationXML writes it
/// (`2019-06-30T12:34:56`, with optional fractional seconds and `Z`; a date
/// alone is its midnight): UTC, as [`crate::forecast::parse_utc`] reads it
/// once completed. None if it does not parse.
pub fn epoch_seconds(text: &str) -> Option<f64> {
    let t = text.trim().trim_end_matches('Z');
    let full = if t.contains('T') {
        format!("{t}Z")
    } else {
        format!("{t}T00:00:00Z")
    };
    crate::forecast::parse_utc(&full)
}

/// Every channel epoch of the document, in its order.
fn epochs(text: &str, file: &str) -> Result<Vec<Epoch>, StationError> {
    let fail = |message: String| StationError::Xml {
        file: file.to_string(),
        message,
    };
    let doc = roxmltree::Document::parse(text).map_err(|e| fail(e.to_string()))?;
    fn named<'a, 'i>(n: roxmltree::Node<'a, 'i>, tag: &str) -> Option<roxmltree::Node<'a, 'i>> {
        n.children()
            .find(|c| c.is_element() && c.tag_name().name() == tag)
    }
    fn elements<'a, 'i: 'a>(
        n: roxmltree::Node<'a, 'i>,
        tag: &'a str,
    ) -> impl Iterator<Item = roxmltree::Node<'a, 'i>> + 'a {
        n.children()
            .filter(move |c| c.is_element() && c.tag_name().name() == tag)
    }
    let date = |n: roxmltree::Node<'_, '_>, attr: &str| -> Result<Option<f64>, StationError> {
        match n.attribute(attr) {
            None => Ok(None),
            Some(t) => epoch_seconds(t)
                .map(Some)
                .ok_or_else(|| fail(format!("{attr}=\"{t}\" is not an ISO 8601 date"))),
        }
    };
    let mut out = Vec::new();
    let root = doc.root_element();
    if elements(root, "Network").next().is_none() {
        return Err(fail("no <Network>".into()));
    }
    for network in elements(root, "Network") {
        for station in elements(network, "Station") {
            for ch in elements(station, "Channel") {
                let code = ch.attribute("code").unwrap_or("").to_string();
                let number = |tag: &str| -> Result<f64, StationError> {
                    named(ch, tag)
                        .and_then(|n| n.text())
                        .and_then(|t| t.trim().parse().ok())
                        .ok_or_else(|| fail(format!("channel {code} has no numeric <{tag}>")))
                };
                let sensitivity =
                    named(ch, "Response").and_then(|r| named(r, "InstrumentSensitivity"));
                let value = sensitivity
                    .and_then(|s| named(s, "Value"))
                    .and_then(|n| n.text())
                    .and_then(|t| t.trim().parse().ok())
                    .unwrap_or(f64::NAN);
                let units = sensitivity
                    .and_then(|s| named(s, "InputUnits"))
                    .and_then(|u| named(u, "Name"))
                    .and_then(|n| n.text())
                    .unwrap_or("")
                    .trim()
                    .to_string();
                out.push(Epoch {
                    network: network.attribute("code").unwrap_or("").to_string(),
                    station: station.attribute("code").unwrap_or("").to_string(),
                    start_s: date(ch, "startDate")?,
                    end_s: date(ch, "endDate")?,
                    channel: ChannelToml {
                        location: ch.attribute("locationCode").unwrap_or("").to_string(),
                        sensitivity: value,
                        units,
                        azimuth_deg: number("Azimuth")?,
                        dip_deg: number("Dip")?,
                        full_scale_counts: None,
                        code,
                    },
                });
            }
        }
    }
    Ok(out)
}

/// The accelerometer `choice` picks in the document: its station and its
/// three channels, to be validated as any station file's.
pub(crate) fn choose(text: &str, file: &str, choice: &Choice) -> Result<StationToml, StationError> {
    let all = epochs(text, file)?;
    let wanted = |e: &Epoch| {
        choice.at_s.is_none_or(|t| e.holds(t))
            && (choice.streams.is_empty() || choice.streams.contains(&e.id()))
    };
    let mut kept: Vec<&Epoch> = all.iter().filter(|e| wanted(e)).collect();
    // Other instruments (a broadband seismometer in m/s) are not what the
    // ingest takes; a chosen stream that is not an acceleration is still
    // refused by its units.
    if choice.streams.is_empty() {
        kept.retain(|e| acceleration_unit_mps2(&e.channel.units).is_some());
    }
    let mut instruments: Vec<String> = Vec::new();
    for e in &kept {
        if !instruments.contains(&e.instrument()) {
            instruments.push(e.instrument());
        }
    }
    let complete: Vec<&String> = instruments
        .iter()
        .filter(|i| {
            let of: Vec<&&Epoch> = kept.iter().filter(|e| e.instrument() == **i).collect();
            let vertical = of
                .iter()
                .filter(|e| (e.channel.dip_deg.abs() - 90.0).abs() < 1e-9)
                .count();
            let mut codes: Vec<&str> = of.iter().map(|e| e.channel.code.as_str()).collect();
            codes.sort_unstable();
            codes.dedup();
            // One epoch per channel: two of one channel in force at once
            // is a choice left open.
            of.len() == 3 && vertical == 1 && codes.len() == 3
        })
        .collect();
    let when = choice.at_s.map_or(String::new(), |t| {
        format!(" in force at {t:.0} s since 1970")
    });
    match complete.as_slice() {
        [one] => {
            let mut chosen = kept.into_iter().filter(|e| e.instrument() == **one);
            let first = chosen.next().ok_or_else(|| StationError::Xml {
                file: file.to_string(),
                message: "no channel".into(),
            })?;
            let mut channels = vec![first.channel.clone()];
            channels.extend(chosen.map(|e| e.channel.clone()));
            Ok(StationToml {
                network: first.network.clone(),
                station: first.station.clone(),
                channels,
            })
        }
        [] => {
            let found: Vec<String> = all
                .iter()
                .map(|e| format!("{} ({})", e.id(), e.channel.units))
                .collect();
            Err(StationError::NoAccelerometer {
                file: file.to_string(),
                when,
                found: found.join(", "),
            })
        }
        several => Err(StationError::Ambiguous {
            file: file.to_string(),
            when,
            candidates: several
                .iter()
                .map(|s| s.to_string())
                .collect::<Vec<_>>()
                .join(", "),
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Against Python's `calendar.timegm` of the same dates (a leap day,
    /// the epoch, fractional seconds, a date alone); nonsense refused.
    #[test]
    fn iso_dates_become_epoch_seconds() {
        for (text, seconds) in [
            ("1970-01-01T00:00:00", 0.0),
            ("2000-01-01T00:00:00Z", 946_684_800.0),
            ("2019-06-30T12:34:56.25", 1_561_898_096.25),
            ("2024-02-29T23:59:59", 1_709_251_199.0),
            ("2026-12-25", 1_798_156_800.0),
        ] {
            assert_eq!(epoch_seconds(text), Some(seconds), "{text}");
        }
        for bad in [
            "2019-13-01T00:00:00",
            "yesterday",
            "2019-06-30T25:00:00",
            "",
        ] {
            assert_eq!(epoch_seconds(bad), None, "{bad}");
        }
    }
}
