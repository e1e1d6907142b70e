//! miniSEED files in (v2 and v3, Steim-1/2, integer and float encodings,
//! decoded by the `miniseed-rs` crate), merged by a station's metadata into
//! three-component ground acceleration (docs/ground-motion-input.md).
//!
//! Records are grouped by channel and ordered by start time; each channel
//! must be continuous (a gap or an overlap of more than half a sample is
//! named), the three channels must share their sample rate, and the samples
//! kept are the ones all three cover. Counts become m/s² by the station's
//! sensitivities; the output's components are the station's first
//! horizontal, its second and the vertical (up), for the rotation to track
//! axes by the horizontals' azimuths.

use miniseed_rs::{MseedReader, MseedRecord, NanoTime, Samples};

use super::station::{Channel, Station};

/// Why a miniSEED file could not be read into ground motion.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum MseedError {
    /// A record the decoder refused (bad header, CRC, Steim frame).
    #[error("record {index}: {message}")]
    Record {
        /// Its index in the file.
        index: usize,
        /// The decoder's message.
        message: String,
    },
    /// A channel the station names is not in the file.
    #[error("channel {0} of the station is not in the file")]
    MissingChannel(String),
    /// Channels of different sample rates.
    #[error("channels sample at different rates: {0} and {1} Hz")]
    Rates(f64, f64),
    /// An impossible sample rate.
    #[error("channel {channel} samples at {rate} Hz")]
    Rate {
        /// The channel.
        channel: String,
        /// Its rate.
        rate: f64,
    },
    /// A gap or overlap inside a channel.
    #[error("channel {channel} has a gap of {seconds} s at sample {at}")]
    Gap {
        /// The channel.
        channel: String,
        /// Where (its sample index).
        at: usize,
        /// Its length (negative: an overlap) \[s\].
        seconds: f64,
    },
    /// A sample that is not a finite number (a float encoding's NaN or inf).
    #[error("channel {channel} has a non-finite sample at {at}")]
    NonFinite {
        /// The channel.
        channel: String,
        /// Its sample index.
        at: usize,
    },
    /// The channels do not overlap in time.
    #[error("the three channels share no time")]
    NoOverlap,
}

/// Seconds since 1970-01-01 of a miniSEED time.
pub fn epoch_seconds(t: &NanoTime) -> f64 {
    let leap = |y: i64| (y % 4 == 0 && y % 100 != 0) || y % 400 == 0;
    let year = i64::from(t.year);
    let days: i64 = (1970..year)
        .map(|y| if leap(y) { 366 } else { 365 })
        .sum::<i64>()
        + i64::from(t.day)
        - 1;
    (days * 86_400 + i64::from(t.hour) * 3600 + i64::from(t.minute) * 60 + i64::from(t.second))
        as f64
        + f64::from(t.nanosecond) * 1e-9
}

/// A channel's continuous trace.
#[derive(Clone, Debug, PartialEq)]
pub struct Trace {
    /// Start of its first sample \[s since 1970\].
    pub start: f64,
    /// Sample rate \[Hz\].
    pub rate: f64,
    /// Counts (or the encoding's floats).
    pub values: Vec<f64>,
}

fn values(s: &Samples) -> Vec<f64> {
    match s {
        Samples::Int(v) => v.iter().map(|x| f64::from(*x)).collect(),
        Samples::Float(v) => v.iter().map(|x| f64::from(*x)).collect(),
        Samples::Double(v) => v.clone(),
    }
}

/// Every record of `bytes`, decoded.
pub fn records(bytes: &[u8]) -> Result<Vec<MseedRecord>, MseedError> {
    MseedReader::new(bytes)
        .enumerate()
        .map(|(index, r)| {
            r.map_err(|e| MseedError::Record {
                index,
                message: e.to_string(),
            })
        })
        .collect()
}

/// The continuous trace of `station`'s `channel` (and its location) in
/// `records`.
pub fn trace(
    records: &[MseedRecord],
    station: &Station,
    channel: &Channel,
) -> Result<Trace, MseedError> {
    let mut mine: Vec<&MseedRecord> = records
        .iter()
        .filter(|r| {
            r.network.trim() == station.network
                && r.station.trim() == station.station
                && r.channel.trim() == channel.code
                && r.location.trim() == channel.location
        })
        .collect();
    if mine.is_empty() {
        return Err(MseedError::MissingChannel(channel.code.clone()));
    }
    mine.sort_by(|a, b| epoch_seconds(&a.start_time).total_cmp(&epoch_seconds(&b.start_time)));
    let rate = mine[0].sample_rate;
    if !(rate.is_finite() && rate > 0.0 && rate <= 10_000.0) {
        return Err(MseedError::Rate {
            channel: channel.code.clone(),
            rate,
        });
    }
    let start = epoch_seconds(&mine[0].start_time);
    let mut out = Trace {
        start,
        rate,
        values: Vec::new(),
    };
    for r in mine {
        if r.sample_rate != rate {
            return Err(MseedError::Rates(rate, r.sample_rate));
        }
        let expected = start + out.values.len() as f64 / rate;
        let seconds = epoch_seconds(&r.start_time) - expected;
        if seconds.abs() > 0.5 / rate {
            return Err(MseedError::Gap {
                channel: channel.code.clone(),
                at: out.values.len(),
                seconds,
            });
        }
        out.values.extend(values(&r.samples));
    }
    if let Some(at) = out.values.iter().position(|v| !v.is_finite()) {
        return Err(MseedError::NonFinite {
            channel: channel.code.clone(),
            at,
        });
    }
    Ok(out)
}

/// Ground acceleration from a station's three channels in `bytes`: the
/// start of the first common sample \[s since 1970\], the sample interval
/// \[s\], and per sample (first horizontal, second horizontal, up) \[m/s²\].
pub fn ground(bytes: &[u8], station: &Station) -> Result<(f64, f64, Vec<[f64; 3]>), MseedError> {
    let all = records(bytes)?;
    let channels = [
        &station.horizontals[0],
        &station.horizontals[1],
        &station.vertical,
    ];
    let traces = channels
        .iter()
        .map(|c| trace(&all, station, c))
        .collect::<Result<Vec<_>, _>>()?;
    let rate = traces[0].rate;
    if let Some(t) = traces.iter().find(|t| t.rate != rate) {
        return Err(MseedError::Rates(rate, t.rate));
    }
    let start = traces
        .iter()
        .map(|t| t.start)
        .fold(f64::NEG_INFINITY, f64::max);
    let end = traces
        .iter()
        .map(|t| t.start + t.values.len() as f64 / rate)
        .fold(f64::INFINITY, f64::min);
    let n = ((end - start) * rate + 1e-6).floor();
    if n.is_nan() || n < 2.0 {
        return Err(MseedError::NoOverlap);
    }
    let offsets: Vec<usize> = traces
        .iter()
        .map(|t| ((start - t.start) * rate).round() as usize)
        .collect();
    let samples = (0..n as usize)
        .map(|k| {
            std::array::from_fn(|c| channels[c].acceleration(traces[c].values[offsets[c] + k]))
        })
        .collect();
    Ok((start, 1.0 / rate, samples))
}
