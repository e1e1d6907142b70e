//! The replay publisher: a record (already mapped to track axes and scaled)
//! sent as ground packets of 1–64 samples, paced at real time, at a multiple
//! of it, or as fast as possible, with faults injected on request: drop,
//! duplicate, reorder, NaN, pause, kill (stop publishing for good).

use std::time::{Duration, Instant};

use crate::payload::{GroundPacket, MAX_SAMPLES};
use crate::services::{Sender, TransportError};

/// A fault injected at a packet (by sequence number).
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Fault {
    /// The packet is not sent (a sequence gap).
    Drop(u64),
    /// The packet is sent twice.
    Duplicate(u64),
    /// The packet is held back and sent after the next one.
    Reorder(u64),
    /// Its first sample's lateral acceleration is NaN.
    Nan(u64),
    /// Publishing stops for this many seconds before the packet.
    Pause(u64, f64),
    /// Publishing stops for good before the packet (a killed publisher).
    Kill(u64),
}

impl Fault {
    /// From `drop@N`, `duplicate@N`, `reorder@N`, `nan@N`, `pause@N:SECONDS`,
    /// `kill@N`.
    pub fn parse(text: &str) -> Option<Self> {
        let (kind, at) = text.split_once('@')?;
        let (at, arg) = match at.split_once(':') {
            Some((a, b)) => (a, Some(b)),
            None => (at, None),
        };
        let n: u64 = at.trim().parse().ok()?;
        match (kind.trim(), arg) {
            ("drop", None) => Some(Self::Drop(n)),
            ("duplicate", None) => Some(Self::Duplicate(n)),
            ("reorder", None) => Some(Self::Reorder(n)),
            ("nan", None) => Some(Self::Nan(n)),
            ("kill", None) => Some(Self::Kill(n)),
            ("pause", Some(s)) => s
                .trim()
                .parse()
                .ok()
                .filter(|v: &f64| *v >= 0.0 && v.is_finite())
                .map(|s| Self::Pause(n, s)),
            _ => None,
        }
    }
}

/// How to replay.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayOptions {
    /// Station id of the packets.
    pub station: u32,
    /// Samples per packet (1–64).
    pub samples_per_packet: usize,
    /// Record seconds per wall second (1 = real time); `None`: as fast as
    /// possible.
    pub speedup: Option<f64>,
    /// Faults to inject.
    pub faults: Vec<Fault>,
}

/// What was sent.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct ReplayReport {
    /// Packets published (duplicates counted twice).
    pub sent: u64,
    /// Whether a kill fault ended the replay.
    pub killed: bool,
}

/// Replays equally spaced samples (t, a) through `sender`. The sample rate is
/// taken from the first two times.
pub fn replay(
    sender: &Sender<GroundPacket>,
    samples: &[(f64, [f64; 3])],
    opts: &ReplayOptions,
) -> Result<ReplayReport, TransportError> {
    let mut report = ReplayReport::default();
    let (Some(first), Some(second)) = (samples.first(), samples.get(1)) else {
        return Ok(report);
    };
    let rate = 1.0 / (second.0 - first.0);
    let k = opts.samples_per_packet.clamp(1, MAX_SAMPLES);
    let started = Instant::now();
    let mut paused = Duration::ZERO;
    let mut held: Option<GroundPacket> = None;
    for (sequence, chunk) in samples.chunks(k).enumerate() {
        let sequence = sequence as u64;
        let mut p = GroundPacket::new(
            opts.station,
            sequence,
            (chunk[0].0 * 1e9).round() as i64,
            rate,
        );
        p.n = chunk.len() as u32;
        for (slot, (_, a)) in p.samples.iter_mut().zip(chunk) {
            *slot = *a;
        }
        let fault = |f: &dyn Fn(&Fault) -> bool| opts.faults.iter().any(f);
        if fault(&|f| *f == Fault::Kill(sequence)) {
            report.killed = true;
            return Ok(report);
        }
        for f in &opts.faults {
            if let Fault::Pause(at, s) = *f {
                if at == sequence {
                    std::thread::sleep(Duration::from_secs_f64(s));
                    paused += Duration::from_secs_f64(s);
                }
            }
        }
        if let Some(speedup) = opts.speedup {
            // The packet leaves when its last sample has been recorded.
            let due =
                Duration::from_secs_f64(((p.time_of(p.n as usize) - first.0) / speedup).max(0.0))
                    + paused;
            if let Some(wait) = due.checked_sub(started.elapsed()) {
                std::thread::sleep(wait);
            }
        }
        if fault(&|f| *f == Fault::Nan(sequence)) {
            p.samples[0][1] = f64::NAN;
        }
        if fault(&|f| *f == Fault::Drop(sequence)) {
            continue;
        }
        if fault(&|f| *f == Fault::Reorder(sequence)) {
            held = Some(p);
            continue;
        }
        sender.send(p)?;
        report.sent += 1;
        if fault(&|f| *f == Fault::Duplicate(sequence)) {
            sender.send(p)?;
            report.sent += 1;
        }
        if let Some(h) = held.take() {
            sender.send(h)?;
            report.sent += 1;
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_parse() {
        assert_eq!(Fault::parse("drop@12"), Some(Fault::Drop(12)));
        assert_eq!(Fault::parse("pause@5:1.5"), Some(Fault::Pause(5, 1.5)));
        assert_eq!(Fault::parse("pause@5"), None);
        assert_eq!(Fault::parse("explode@5"), None);
        assert_eq!(Fault::parse("nan@x"), None);
    }
}
