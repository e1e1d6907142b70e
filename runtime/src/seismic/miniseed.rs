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

use miniseed_rs::{
    ByteOrder, EncodingFormat, FormatVersion, MseedReader, MseedRecord, NanoTime, Samples,
};

use super::station::{Channel, Station};
use super::station_xml::Choice;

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
    /// Counts beyond the channel's full scale (a clipped sensor).
    #[error(
        "channel {channel} is over range at sample {at}: {counts} counts, full scale {full_scale}"
    )]
    OverRange {
        /// The channel.
        channel: String,
        /// Its sample index.
        at: usize,
        /// The sample.
        counts: f64,
        /// The station file's full scale.
        full_scale: f64,
    },
    /// The channels do not overlap in time.
    #[error("the three channels share no time")]
    NoOverlap,
    /// Counts the encoder refused (not even one sample fits a record).
    #[error("cannot encode {channel}: {message}")]
    Encode {
        /// The channel.
        channel: String,
        /// The encoder's message.
        message: String,
    },
}

/// Days in year `y` (Gregorian).
fn days_in(y: i64) -> i64 {
    if (y % 4 == 0 && y % 100 != 0) || y % 400 == 0 {
        366
    } else {
        365
    }
}

/// Seconds since 1970-01-01 of a miniSEED time.
pub fn epoch_seconds(t: &NanoTime) -> f64 {
    let year = i64::from(t.year);
    let days: i64 = (1970..year).map(days_in).sum::<i64>() + i64::from(t.day) - 1;
    (days * 86_400 + i64::from(t.hour) * 3600 + i64::from(t.minute) * 60 + i64::from(t.second))
        as f64
        + f64::from(t.nanosecond) * 1e-9
}

/// The miniSEED time of `ns` nanoseconds since 1970 (from 1970 on).
pub fn nano_time(ns: i64) -> NanoTime {
    let in_day = ns.rem_euclid(86_400_000_000_000);
    let (mut year, mut day) = (1970_i64, ns.div_euclid(86_400_000_000_000));
    while day >= days_in(year) {
        day -= days_in(year);
        year += 1;
    }
    NanoTime {
        year: year as u16,
        day: (day + 1) as u16,
        hour: (in_day / 3_600_000_000_000) as u8,
        minute: (in_day / 60_000_000_000 % 60) as u8,
        second: (in_day / 1_000_000_000 % 60) as u8,
        nanosecond: (in_day % 1_000_000_000) as u32,
    }
}

/// Steim-2 records of 512 bytes of one channel's `counts` from `start_ns`
/// \[ns since 1970\] at `rate` \[Hz\], as many samples each as fit.
pub fn encode_steim2(
    (network, station, location, channel): (&str, &str, &str, &str),
    start_ns: i64,
    rate: f64,
    counts: &[i32],
) -> Result<Vec<Vec<u8>>, MseedError> {
    let mut out = Vec::new();
    let mut from = 0;
    while from < counts.len() {
        let mut n = counts.len() - from;
        loop {
            let t = start_ns + ((from as f64 / rate) * 1e9).round() as i64;
            let record = MseedRecord::new()
                .with_nslc(network, station, location, channel)
                .with_start_time(nano_time(t))
                .with_sample_rate(rate)
                .with_encoding(EncodingFormat::Steim2)
                .with_record_length(512)
                .with_samples(Samples::Int(counts[from..from + n].to_vec()));
            match miniseed_rs::encode(&record) {
                Ok(bytes) => {
                    out.push(bytes);
                    break;
                }
                Err(_) if n > 1 => n = n.div_ceil(2),
                Err(e) => {
                    return Err(MseedError::Encode {
                        channel: channel.to_string(),
                        message: e.to_string(),
                    })
                }
            }
        }
        from += n;
    }
    Ok(out)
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

/// Every record of `bytes`, decoded (a header that makes the decoder give
/// up is an error, never a panic). Beyond the decoder's own checks
/// (header, v3 CRC, Steim frame structure), a Steim record's last sample
/// must equal its reverse integration constant X_n (a corrupt difference
/// in a frame shows there and nowhere else), and no bytes may trail the
/// last whole record (a truncated record).
pub fn records(bytes: &[u8]) -> Result<Vec<MseedRecord>, MseedError> {
    // The crate slices by header fields it has not checked (a data offset
    // beyond the record panics it): its panic is this record's error.
    let decoded = std::panic::catch_unwind(|| {
        MseedReader::new(bytes).collect::<Vec<miniseed_rs::Result<MseedRecord>>>()
    })
    .map_err(|_| MseedError::Record {
        index: 0,
        message: "a header field points outside the record (the decoder gave up)".into(),
    })?;
    let mut out = Vec::new();
    let mut offset = 0;
    for (index, r) in decoded.into_iter().enumerate() {
        let fail = |message: String| MseedError::Record { index, message };
        let r = r.map_err(|e| fail(e.to_string()))?;
        let here = &bytes[offset..];
        let length = record_length(here, &r).filter(|n| *n > 0 && *n <= here.len());
        let length = length.ok_or_else(|| fail("record length beyond the data".into()))?;
        check_reverse_constant(&here[..length], &r).map_err(fail)?;
        offset += length;
        out.push(r);
    }
    if offset < bytes.len() {
        return Err(MseedError::Record {
            index: out.len(),
            message: format!(
                "{} bytes after the last whole record (a truncated record)",
                bytes.len() - offset
            ),
        });
    }
    Ok(out)
}

fn u16_le(b: &[u8], at: usize) -> Option<usize> {
    Some(usize::from(u16::from_le_bytes(
        b.get(at..at + 2)?.try_into().ok()?,
    )))
}

/// Where a record's data begin: v2 from its fixed header's field (big
/// endian, as the decoder reads it), v3 after the identifier and the extra
/// headers.
fn data_offset(b: &[u8], r: &MseedRecord) -> Option<usize> {
    match r.format_version {
        FormatVersion::V2 => Some(usize::from(u16::from_be_bytes(
            b.get(44..46)?.try_into().ok()?,
        ))),
        FormatVersion::V3 => Some(40 + usize::from(*b.get(33)?) + u16_le(b, 34)?),
    }
}

/// The record's length in bytes.
fn record_length(b: &[u8], r: &MseedRecord) -> Option<usize> {
    match r.format_version {
        FormatVersion::V2 => Some(r.record_length as usize),
        FormatVersion::V3 => {
            let data = u32::from_le_bytes(b.get(36..40)?.try_into().ok()?) as usize;
            Some(data_offset(b, r)? + data)
        }
    }
}

/// A Steim record's last sample against X_n, frame 0's third word.
fn check_reverse_constant(b: &[u8], r: &MseedRecord) -> Result<(), String> {
    if !matches!(r.encoding, EncodingFormat::Steim1 | EncodingFormat::Steim2) {
        return Ok(());
    }
    let Samples::Int(samples) = &r.samples else {
        return Ok(());
    };
    let Some(&last) = samples.last() else {
        return Ok(());
    };
    let word = data_offset(b, r)
        .and_then(|at| b.get(at + 8..at + 12))
        .and_then(|w| <[u8; 4]>::try_from(w).ok())
        .ok_or("a Steim record too short for its first frame")?;
    let xn = match (r.format_version, r.byte_order) {
        (FormatVersion::V2, ByteOrder::Little) => i32::from_le_bytes(word),
        _ => i32::from_be_bytes(word),
    };
    if xn == last {
        Ok(())
    } else {
        Err(format!(
            "Steim reverse integration constant {xn} but the samples end at {last}: a corrupt frame"
        ))
    }
}

/// Whether `r` is of `station`'s `channel` (network, station, channel
/// and location codes).
fn is_channel(r: &MseedRecord, station: &Station, channel: &Channel) -> bool {
    r.network.trim() == station.network
        && r.station.trim() == station.station
        && r.channel.trim() == channel.code
        && r.location.trim() == channel.location
}

/// The first sample at or beyond the channel's full scale (a clipped
/// digitiser holds its extreme): (index, counts).
fn over_range(values: &[f64], channel: &Channel) -> Option<(usize, f64)> {
    let full = channel.full_scale_counts?;
    values
        .iter()
        .position(|v| v.abs() >= full)
        .map(|at| (at, values[at]))
}

/// One streamed record of a station's, in m/s².
#[derive(Clone, Debug, PartialEq)]
pub struct StationRecord {
    /// 0 and 1: the station's horizontals; 2: its vertical (up).
    pub channel: usize,
    /// Start of its first sample \[s since 1970\].
    pub start_s: f64,
    /// Sample rate \[Hz\] (as recorded: the stream checks it).
    pub rate_hz: f64,
    /// Acceleration \[m/s²\] (up for the vertical).
    pub values: Vec<f64>,
    /// Some counts pass the channel's full scale.
    pub over_range: bool,
}

/// `record` as one of `station`'s channels (`None`: another station's or
/// channel's). A sample that is not finite is refused by name.
pub fn station_record(
    record: &MseedRecord,
    station: &Station,
) -> Result<Option<StationRecord>, MseedError> {
    let channels = station.channels();
    let Some(k) = channels.iter().position(|c| is_channel(record, station, c)) else {
        return Ok(None);
    };
    let counts = values(&record.samples);
    if let Some(at) = counts.iter().position(|v| !v.is_finite()) {
        return Err(MseedError::NonFinite {
            channel: channels[k].code.clone(),
            at,
        });
    }
    Ok(Some(StationRecord {
        channel: k,
        start_s: epoch_seconds(&record.start_time),
        rate_hz: record.sample_rate,
        over_range: over_range(&counts, channels[k]).is_some(),
        values: counts
            .iter()
            .map(|c| channels[k].acceleration(*c))
            .collect(),
    }))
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
        .filter(|r| is_channel(r, station, channel))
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
    if let Some((at, counts)) = over_range(&out.values, channel) {
        return Err(MseedError::OverRange {
            channel: channel.code.clone(),
            at,
            counts,
            full_scale: channel.full_scale_counts.unwrap_or(f64::INFINITY),
        });
    }
    Ok(out)
}

/// What a station's channels are chosen by for the records of `bytes`
/// (`station_xml`): their streams, NET.STA.LOC.CHA, and the first record's
/// start.
pub fn data_choice(bytes: &[u8]) -> Result<Choice, MseedError> {
    let all = records(bytes)?;
    let mut streams: Vec<String> = Vec::new();
    let mut first = f64::INFINITY;
    for r in &all {
        let id = format!("{}.{}.{}.{}", r.network, r.station, r.location, r.channel);
        if !streams.contains(&id) {
            streams.push(id);
        }
        first = first.min(epoch_seconds(&r.start_time));
    }
    Ok(Choice {
        streams,
        at_s: first.is_finite().then_some(first),
    })
}

/// Ground acceleration from a station's three channels in `bytes`: the
/// start of the first common sample \[s since 1970\], the sample interval
/// \[s\], and per sample (first horizontal, second horizontal, up) \[m/s²\].
pub fn ground(bytes: &[u8], station: &Station) -> Result<(f64, f64, Vec<[f64; 3]>), MseedError> {
    let all = records(bytes)?;
    let channels = station.channels();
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
