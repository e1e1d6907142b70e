//! The shared-memory payloads (docs/services.md): `#[repr(C)]`, self-contained
//! (no pointers), ZeroCopySend, and validated before anything reaches the
//! core.

use iceoryx2::prelude::ZeroCopySend;
use railquake_core::advisory::{Advisory, Health, Level, Reasons};
use railquake_core::engine::Peaks;
use railquake_core::forecast::{Forecast, LogNormal, MAX_FORECAST_PERIODS};
use railquake_core::package::{DecisionForm, LIMIT_COUNT};

/// Samples a ground packet can carry.
pub const MAX_SAMPLES: usize = 64;

/// Accelerations from one station: n samples at `sample_rate_hz` from `t0_ns`.
#[derive(Clone, Copy, Debug, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct GroundPacket {
    /// Station id.
    pub station: u32,
    /// Samples used (1–64).
    pub n: u32,
    /// Packet sequence number (consecutive per station from 0).
    pub sequence: u64,
    /// Time of the first sample \[ns\] (record time).
    pub t0_ns: i64,
    /// Sample rate \[Hz\].
    pub sample_rate_hz: f64,
    /// (a_x, a_y, a_z) in track axes \[m/s²\].
    pub samples: [[f64; 3]; MAX_SAMPLES],
}

/// A station stream's health, from its ingest (`ingest::health` names the
/// flag bits). Published at every change and at least once a second.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct StationHealthPacket {
    /// Sequence number.
    pub sequence: u64,
    /// Station id (the ground packets').
    pub station: u32,
    /// Health bits in force (0: OK).
    pub flags: u32,
    /// Wall-clock time of the report \[ns since 1970\].
    pub wall_ns: i64,
    /// The newest record's latency: its arrival after its last sample
    /// \[s\] (NaN before the first record).
    pub latency_s: f64,
    /// Samples missing from the merged stream, since the ingest started.
    pub gap_samples: u64,
    /// Records that did not decode.
    pub corrupt_records: u64,
    /// Reconnections to the server.
    pub reconnects: u64,
    /// Repeated samples dropped.
    pub duplicate_samples: u64,
    /// Records with counts beyond full scale.
    pub over_range_records: u64,
    /// Channels missing now (bit 0, 1: the horizontals; bit 2: vertical).
    pub missing_channels: u32,
    /// Padding (zero).
    pub reserved: u32,
}

/// The train on a track.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct TrainStatePacket {
    /// Sequence number.
    pub sequence: u64,
    /// Time \[ns\].
    pub t_ns: i64,
    /// Consist id.
    pub consist: u32,
    /// Padding (zero).
    pub reserved: u32,
    /// Head position along the track \[m\].
    pub s_head: f64,
    /// Speed \[m/s\].
    pub speed: f64,
    /// Acceleration \[m/s²\].
    pub acceleration: f64,
}

/// Indicator order in [`AdvisoryPacket`]'s arrays: the six instantaneous
/// values, then the five standard forms (the core's `LIMIT_NAMES` order,
/// docs/indicators.md).
pub const INDICATORS: [&str; LIMIT_COUNT] = [
    "D",
    "O",
    "U",
    "H/Hlim",
    "carbody_z",
    "carbody_y",
    "YQ_2m",
    "SumY_2m",
    "JNR",
    "U_20Hz",
    "O_20Hz",
];

/// The decision service's output for a bridge.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct AdvisoryPacket {
    /// Sequence number.
    pub sequence: u64,
    /// Model time \[ns\].
    pub t_ns: i64,
    /// Level (0 Clear … 3 EmergencyBrake).
    pub level: u8,
    /// Health (0 Ok, 1 Degraded).
    pub health: u8,
    /// The reactive level alone (the engine's, before a prediction raises
    /// it), as `level`.
    pub reactive_level: u8,
    /// The form of the indicators the level was decided on (0 standard,
    /// 1 instantaneous: the core's `DecisionForm`).
    pub decided_on: u8,
    /// `Reasons` bits.
    pub reasons: u32,
    /// Model id (the package's).
    pub model: u32,
    /// Padding (zero).
    pub reserved2: u32,
    /// Worst values of every indicator ([`INDICATORS`]) at this step.
    pub current: [f64; LIMIT_COUNT],
    /// Their peaks since the start.
    pub peak: [f64; LIMIT_COUNT],
    /// Car and wheelset (or car-body point) of each current value.
    pub current_at: [[u16; 2]; LIMIT_COUNT],
    /// Legacy PGA \[m/s²\] and SI \[cm/s\] so far.
    pub legacy: [f64; 2],
    /// The look-ahead's probability of a safety exceedance per action
    /// (Continue, Caution, ServiceBrake, EmergencyBrake), when `prediction`
    /// is [`PREDICTION_CURRENT`].
    pub p_danger: [f64; 4],
    /// Fork time of that outlook \[ns\].
    pub prediction_t_ns: i64,
    /// Members the outlook rests on.
    pub prediction_members: u16,
    /// The outlook's recommended action (0 Continue … 3 EmergencyBrake).
    pub predicted: u8,
    /// [`PREDICTION_NONE`], [`PREDICTION_CURRENT`] or [`PREDICTION_REFUSED`].
    pub prediction: u8,
    /// Who gave the prediction in force: 0 none, 1 the decision table,
    /// 2 a look-ahead (`predictive::Source`).
    pub prediction_source: u8,
    /// Padding (zero).
    pub reserved3: [u8; 3],
}

/// No forecast in force: the advisory is the reactive one.
pub const PREDICTION_NONE: u8 = 0;
/// A look-ahead outlook is in force (its level may raise the advisory).
pub const PREDICTION_CURRENT: u8 = 1;
/// The forecast or its look-ahead was refused: reactive, degraded.
pub const PREDICTION_REFUSED: u8 = 2;

/// A forecast of the shaking at a site (the core's `Forecast` in shared
/// memory). Times on the stream's clock \[ns\]; intensities SI.
#[derive(Clone, Copy, Debug, Default, PartialEq, ZeroCopySend)]
#[repr(C)]
pub struct ForecastPacket {
    /// Sequence number.
    pub sequence: u64,
    /// Issue time \[ns\].
    pub issued_ns: i64,
    /// Origin time \[ns\].
    pub origin_ns: i64,
    /// Expected S arrival at the site \[ns\].
    pub s_arrival_ns: i64,
    /// PGA median \[m/s²\] and σ_ln.
    pub pga: [f64; 2],
    /// PGV median \[m/s\] and σ_ln.
    pub pgv: [f64; 2],
    /// Spectral accelerations: period \[s\] (0: none), median \[m/s²\],
    /// σ_ln.
    pub psa: [[f64; 3]; MAX_FORECAST_PERIODS],
    /// Strong-motion duration \[s\].
    pub duration_s: f64,
}

impl ForecastPacket {
    /// The packet of a forecast.
    pub fn from_forecast(sequence: u64, f: &Forecast) -> Self {
        let ns = |t: f64| (t * 1e9).round() as i64;
        Self {
            sequence,
            issued_ns: ns(f.issued),
            origin_ns: ns(f.origin_time),
            s_arrival_ns: ns(f.s_arrival),
            pga: [f.pga.median, f.pga.sigma_ln],
            pgv: [f.pgv.median, f.pgv.sigma_ln],
            psa: f
                .psa
                .map(|p| p.map_or([0.0; 3], |(t, l)| [t, l.median, l.sigma_ln])),
            duration_s: f.duration,
        }
    }

    /// The forecast it carries (not yet validated: see `Forecast::validate`).
    pub fn forecast(&self) -> Forecast {
        let s = |ns: i64| ns as f64 * 1e-9;
        let ln = |v: [f64; 2]| LogNormal {
            median: v[0],
            sigma_ln: v[1],
        };
        Forecast {
            issued: s(self.issued_ns),
            origin_time: s(self.origin_ns),
            s_arrival: s(self.s_arrival_ns),
            pga: ln(self.pga),
            pgv: ln(self.pgv),
            psa: self.psa.map(|p| {
                (p[0] != 0.0).then_some((
                    p[0],
                    LogNormal {
                        median: p[1],
                        sigma_ln: p[2],
                    },
                ))
            }),
            duration: self.duration_s,
        }
    }
}

/// Why a packet was refused.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum PayloadError {
    /// n is 0 or over 64.
    #[error("sample count {0} outside 1..=64")]
    SampleCount(u32),
    /// The rate is not a positive finite number.
    #[error("sample rate not positive and finite")]
    SampleRate,
    /// A sample is NaN or infinite.
    #[error("non-finite sample {0}")]
    NonFinite(u32),
    /// A train state field is NaN, infinite or a negative speed.
    #[error("train state not finite or negative speed")]
    TrainState,
}

impl PayloadError {
    /// The fault a refused packet records.
    pub fn fault(self) -> Reasons {
        match self {
            Self::SampleCount(_) | Self::SampleRate => Reasons::MALFORMED_PACKET,
            Self::NonFinite(_) => Reasons::NON_FINITE_INPUT,
            Self::TrainState => Reasons::BAD_TRAIN_STATE,
        }
    }
}

impl GroundPacket {
    /// An empty packet.
    pub fn new(station: u32, sequence: u64, t0_ns: i64, sample_rate_hz: f64) -> Self {
        Self {
            station,
            n: 0,
            sequence,
            t0_ns,
            sample_rate_hz,
            samples: [[0.0; 3]; MAX_SAMPLES],
        }
    }

    /// Checks the header and every used sample.
    pub fn validate(&self) -> Result<(), PayloadError> {
        if self.n == 0 || self.n as usize > MAX_SAMPLES {
            return Err(PayloadError::SampleCount(self.n));
        }
        if !(self.sample_rate_hz.is_finite() && self.sample_rate_hz > 0.0) {
            return Err(PayloadError::SampleRate);
        }
        for (i, s) in self.samples.iter().take(self.n as usize).enumerate() {
            if s.iter().any(|v| !v.is_finite()) {
                return Err(PayloadError::NonFinite(i as u32));
            }
        }
        Ok(())
    }

    /// Time of sample i \[s\].
    pub fn time_of(&self, i: usize) -> f64 {
        self.t0_ns as f64 * 1e-9 + i as f64 / self.sample_rate_hz
    }

    /// Duration the packet covers \[s\].
    pub fn duration(&self) -> f64 {
        f64::from(self.n) / self.sample_rate_hz
    }
}

impl TrainStatePacket {
    /// Checks every field.
    pub fn validate(&self) -> Result<(), PayloadError> {
        let ok = [self.s_head, self.speed, self.acceleration]
            .iter()
            .all(|v| v.is_finite())
            && self.speed >= 0.0;
        if ok {
            Ok(())
        } else {
            Err(PayloadError::TrainState)
        }
    }
}

impl AdvisoryPacket {
    /// The packet for an advisory decided on `form`'s indicators, with the
    /// step's worst values and the peaks.
    #[allow(clippy::too_many_arguments)]
    pub fn from_state(
        sequence: u64,
        t: f64,
        advisory: Advisory,
        form: DecisionForm,
        current: &Peaks,
        peaks: &Peaks,
        legacy: [f64; 2],
        model: u32,
    ) -> Self {
        let cur = current.all_peaks();
        Self {
            sequence,
            t_ns: (t * 1e9).round() as i64,
            level: advisory.level as u8,
            health: u8::from(advisory.health == Health::Degraded),
            reactive_level: advisory.level as u8,
            decided_on: form as u8,
            reasons: advisory.reasons.bits(),
            model,
            reserved2: 0,
            current: cur.map(|p| p.value),
            peak: peaks.all_values(),
            current_at: cur.map(|p| [p.car as u16, p.wheelset as u16]),
            legacy,
            ..Self::default()
        }
    }

    /// The level.
    pub fn level(&self) -> Level {
        Level::ALL
            .get(usize::from(self.level))
            .copied()
            .unwrap_or(Level::EmergencyBrake)
    }

    /// The reasons.
    pub fn reasons(&self) -> Reasons {
        Reasons::from_bits(self.reasons)
    }

    /// The form the level was decided on.
    pub fn decided_on(&self) -> DecisionForm {
        DecisionForm::from_code(u32::from(self.decided_on)).unwrap_or_default()
    }

    /// Model time \[s\].
    pub fn time(&self) -> f64 {
        self.t_ns as f64 * 1e-9
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A forecast survives the trip through its packet (times to the
    /// nanosecond, absent periods as absent).
    #[test]
    fn a_forecast_round_trips_through_its_packet() {
        let ln = |median: f64, sigma_ln: f64| LogNormal { median, sigma_ln };
        let mut psa = [None; MAX_FORECAST_PERIODS];
        psa[0] = Some((1.0, ln(3.0, 0.7)));
        let f = Forecast {
            issued: 12.5,
            origin_time: 4.0,
            s_arrival: 20.25,
            pga: ln(2.0, 0.6),
            pgv: ln(0.2, 0.5),
            psa,
            duration: 12.0,
        };
        assert_eq!(ForecastPacket::from_forecast(3, &f).forecast(), f);
    }

    #[test]
    fn a_packet_with_a_nan_or_a_bad_count_is_refused() {
        let mut p = GroundPacket::new(1, 0, 0, 100.0);
        assert_eq!(p.validate(), Err(PayloadError::SampleCount(0)));
        p.n = 3;
        assert_eq!(p.validate(), Ok(()));
        p.samples[2][1] = f64::NAN;
        assert_eq!(p.validate(), Err(PayloadError::NonFinite(2)));
        p.samples[2][1] = 0.0;
        p.sample_rate_hz = 0.0;
        assert_eq!(p.validate(), Err(PayloadError::SampleRate));
        p.sample_rate_hz = 100.0;
        p.n = 65;
        assert_eq!(p.validate(), Err(PayloadError::SampleCount(65)));
        assert!((GroundPacket { n: 10, ..p }.duration() - 0.1).abs() < 1e-15);
    }
}
