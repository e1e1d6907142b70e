//! The braking-advisory state machine (docs/engine.md).
//!
//! Each step the engine assesses the indicators as fractions of their limits.
//! The target level is `EmergencyBrake` at or above `emergency` × limit,
//! `ServiceBrake` at or above `service` ×, `Caution` at or above `caution` ×
//! (defaults 1.0, 0.75, 0.5), else `Clear`; car-body accelerations (comfort,
//! not safety) raise at most `Caution`; enabled legacy triggers raise
//! `EmergencyBrake`; any health fault (degraded input or model) raises at least
//! `Caution`. Escalation is immediate; de-escalation happens only after the
//! target has stayed below the current level for `hold_s` (default 10 s);
//! `EmergencyBrake` latches until [`AdvisoryMachine::reset`].

/// Advisory level, ordered by severity.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, PartialOrd, Ord)]
#[repr(u8)]
pub enum Level {
    /// No restriction.
    #[default]
    Clear = 0,
    /// Reduce speed.
    Caution = 1,
    /// Service brake.
    ServiceBrake = 2,
    /// Emergency brake (latched).
    EmergencyBrake = 3,
}

impl Level {
    /// Name used in outputs.
    pub fn name(self) -> &'static str {
        match self {
            Self::Clear => "Clear",
            Self::Caution => "Caution",
            Self::ServiceBrake => "ServiceBrake",
            Self::EmergencyBrake => "EmergencyBrake",
        }
    }

    /// All levels, lowest first.
    pub const ALL: [Level; 4] = [
        Level::Clear,
        Level::Caution,
        Level::ServiceBrake,
        Level::EmergencyBrake,
    ];
}

/// Health of the decision.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u8)]
pub enum Health {
    /// Inputs and model are fine.
    #[default]
    Ok = 0,
    /// Input or model trouble: the advisory fails safe to at least `Caution`.
    Degraded = 1,
}

/// Why the advisory is what it is: a bit set.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Reasons(pub u32);

impl Reasons {
    /// Derailment factor over a threshold.
    pub const DERAILMENT: u32 = 1 << 0;
    /// Offload factor over a threshold.
    pub const OFFLOAD: u32 = 1 << 1;
    /// Wheel unloading over a threshold.
    pub const UNLOADING: u32 = 1 << 2;
    /// Lateral axle force over a threshold.
    pub const LATERAL_FORCE: u32 = 1 << 3;
    /// Car-body vertical acceleration over its limit.
    pub const CARBODY_Z: u32 = 1 << 4;
    /// Car-body lateral acceleration over its limit.
    pub const CARBODY_Y: u32 = 1 << 5;
    /// Legacy PGA trigger (40 gal).
    pub const LEGACY_PGA: u32 = 1 << 6;
    /// Legacy SI trigger.
    pub const LEGACY_SI: u32 = 1 << 7;
    /// Contact loss at a wheelset.
    pub const CONTACT_LOSS: u32 = 1 << 8;
    /// Stream stale (no data within the deadline).
    pub const STALE_STREAM: u32 = 1 << 9;
    /// A non-finite input sample.
    pub const NON_FINITE_INPUT: u32 = 1 << 10;
    /// A sequence gap or a time jump in the input.
    pub const SEQUENCE_GAP: u32 = 1 << 11;
    /// A sample out of order or duplicated.
    pub const OUT_OF_ORDER: u32 = 1 << 12;
    /// The coupled iteration did not converge or the state is not finite.
    pub const NUMERICAL_DIVERGENCE: u32 = 1 << 13;
    /// Limit reached (the level is `EmergencyBrake` because of an indicator).
    pub const LIMIT_EXCEEDED: u32 = 1 << 14;
    /// The level was raised by a look-ahead on a forecast (a predicted
    /// exceedance), not by the present response.
    pub const PREDICTED: u32 = 1 << 15;
    /// A forecast, or the look-ahead on it, was refused: the decision is
    /// the reactive one, degraded.
    pub const FORECAST_REFUSED: u32 = 1 << 16;
    /// A ground sample beyond the plausible acceleration (the sensor's full
    /// scale) was refused.
    pub const IMPLAUSIBLE_INPUT: u32 = 1 << 17;
    /// The station's ingest reports its stream unhealthy: any of its health
    /// flags (a lost connection, late data, a channel missing, a gap, a
    /// corrupt record, over-range counts, a bad rate, repeated samples).
    pub const STATION_FAULT: u32 = 1 << 18;
    /// The JNR derailment coefficient's duration rule (Q/P against 0.04/t
    /// below 0.05 s, 0.8 beyond) over its threshold.
    pub const JNR_DURATION: u32 = 1 << 19;

    /// Set of the safety indicators.
    pub const INDICATORS: u32 = Self::DERAILMENT
        | Self::JNR_DURATION
        | Self::OFFLOAD
        | Self::UNLOADING
        | Self::LATERAL_FORCE;
    /// Set of the health faults.
    pub const FAULTS: u32 = Self::STALE_STREAM
        | Self::NON_FINITE_INPUT
        | Self::IMPLAUSIBLE_INPUT
        | Self::STATION_FAULT
        | Self::SEQUENCE_GAP
        | Self::OUT_OF_ORDER
        | Self::NUMERICAL_DIVERGENCE;

    /// Whether any of `bits` is set.
    pub fn any(self, bits: u32) -> bool {
        self.0 & bits != 0
    }
}

/// Thresholds and timing of the state machine.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AdvisoryConfig {
    /// Fraction of a limit that raises `Caution`.
    pub caution: f64,
    /// Fraction that raises `ServiceBrake`.
    pub service: f64,
    /// Fraction that raises `EmergencyBrake`.
    pub emergency: f64,
    /// Time below the current level's threshold before stepping down \[s\].
    pub hold_s: f64,
    /// Legacy PGA/SI triggers raise `EmergencyBrake` too.
    pub legacy_triggers_enabled: bool,
}

impl Default for AdvisoryConfig {
    fn default() -> Self {
        Self {
            caution: 0.5,
            service: 0.75,
            emergency: 1.0,
            hold_s: 10.0,
            legacy_triggers_enabled: false,
        }
    }
}

impl AdvisoryConfig {
    /// 0 < caution < service ≤ emergency, all finite; hold ≥ 0.
    pub fn is_valid(&self) -> bool {
        let f = [self.caution, self.service, self.emergency, self.hold_s];
        f.iter().all(|v| v.is_finite())
            && self.caution > 0.0
            && self.caution < self.service
            && self.service <= self.emergency
            && self.hold_s >= 0.0
    }
}

/// What the engine found in one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Assessment {
    /// Largest of the deciding indicators as a fraction of its limit.
    pub worst_ratio: f64,
    /// Which indicator gives `worst_ratio` (a `Reasons` bit).
    pub worst_indicator: u32,
    /// Car-body accelerations over their limits (`Reasons` bits).
    pub carbody: u32,
    /// Legacy triggers that have fired (`Reasons` bits).
    pub legacy: u32,
    /// Health faults active now (`Reasons` bits).
    pub faults: u32,
    /// Contact loss somewhere.
    pub contact_loss: bool,
}

/// The advisory after one step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Advisory {
    /// Level.
    pub level: Level,
    /// Health.
    pub health: Health,
    /// Reasons.
    pub reasons: Reasons,
}

/// The state machine.
#[derive(Clone, Copy, Debug, Default)]
pub struct AdvisoryMachine {
    config: AdvisoryConfig,
    current: Advisory,
    below_since: Option<f64>,
}

impl AdvisoryMachine {
    /// A machine at `Clear`. The config must be valid.
    pub fn new(config: AdvisoryConfig) -> Self {
        Self {
            config,
            current: Advisory::default(),
            below_since: None,
        }
    }

    /// The level an assessment asks for, and the reasons.
    fn target(&self, a: &Assessment) -> (Level, u32) {
        let c = &self.config;
        let mut level = if a.worst_ratio >= c.emergency {
            Level::EmergencyBrake
        } else if a.worst_ratio >= c.service {
            Level::ServiceBrake
        } else if a.worst_ratio >= c.caution {
            Level::Caution
        } else {
            Level::Clear
        };
        let mut reasons = if level > Level::Clear {
            a.worst_indicator
        } else {
            0
        };
        if level == Level::EmergencyBrake {
            reasons |= Reasons::LIMIT_EXCEEDED;
        }
        if a.carbody != 0 {
            level = level.max(Level::Caution);
            reasons |= a.carbody;
        }
        reasons |= a.legacy;
        if a.legacy != 0 && c.legacy_triggers_enabled {
            level = Level::EmergencyBrake;
        }
        if a.faults != 0 {
            level = level.max(Level::Caution);
            reasons |= a.faults;
        }
        if a.contact_loss {
            reasons |= Reasons::CONTACT_LOSS;
        }
        (level, reasons)
    }

    /// Updates the advisory at time `t` \[s\].
    pub fn update(&mut self, t: f64, a: &Assessment) -> Advisory {
        let (target, reasons) = self.target(a);
        let cur = self.current.level;
        let level = if target >= cur {
            self.below_since = None;
            target
        } else if cur == Level::EmergencyBrake {
            cur
        } else {
            let since = *self.below_since.get_or_insert(t);
            if t - since >= self.config.hold_s {
                self.below_since = None;
                target
            } else {
                cur
            }
        };
        let next = Advisory {
            level,
            health: if a.faults != 0 {
                Health::Degraded
            } else {
                Health::Ok
            },
            reasons: Reasons(reasons),
        };
        if next.level != self.current.level || next.health != self.current.health {
            log::info!(
                "t = {t:.3} s: advisory {} -> {}, {:?} (reasons {:#x})",
                self.current.level.name(),
                level.name(),
                next.health,
                reasons
            );
        }
        self.current = next;
        self.current
    }

    /// Releases a latched `EmergencyBrake` (an explicit operator reset).
    pub fn reset(&mut self) {
        log::info!("advisory reset from {}", self.current.level.name());
        self.current.level = Level::Clear;
        self.below_since = None;
    }

    /// The current advisory.
    pub fn current(&self) -> Advisory {
        self.current
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ratio(r: f64) -> Assessment {
        Assessment {
            worst_ratio: r,
            worst_indicator: Reasons::DERAILMENT,
            ..Assessment::default()
        }
    }

    #[test]
    fn escalates_at_once_and_steps_down_after_the_hold() {
        let mut m = AdvisoryMachine::new(AdvisoryConfig::default());
        assert_eq!(m.update(0.0, &ratio(0.2)).level, Level::Clear);
        assert_eq!(m.update(1.0, &ratio(0.8)).level, Level::ServiceBrake);
        assert_eq!(m.update(2.0, &ratio(0.1)).level, Level::ServiceBrake);
        assert_eq!(m.update(11.9, &ratio(0.1)).level, Level::ServiceBrake);
        assert_eq!(m.update(12.0, &ratio(0.1)).level, Level::Clear);
    }

    #[test]
    fn a_rise_during_the_hold_restarts_it() {
        let mut m = AdvisoryMachine::new(AdvisoryConfig::default());
        m.update(0.0, &ratio(0.6));
        m.update(1.0, &ratio(0.1));
        m.update(5.0, &ratio(0.55));
        assert_eq!(m.update(12.0, &ratio(0.1)).level, Level::Caution);
        assert_eq!(m.update(22.0, &ratio(0.1)).level, Level::Clear);
    }

    #[test]
    fn emergency_latches_until_reset() {
        let mut m = AdvisoryMachine::new(AdvisoryConfig::default());
        let a = m.update(0.0, &ratio(1.2));
        assert_eq!(a.level, Level::EmergencyBrake);
        assert!(a.reasons.any(Reasons::LIMIT_EXCEEDED) && a.reasons.any(Reasons::DERAILMENT));
        assert_eq!(m.update(100.0, &ratio(0.0)).level, Level::EmergencyBrake);
        m.reset();
        assert_eq!(m.update(101.0, &ratio(0.0)).level, Level::Clear);
    }

    #[test]
    fn faults_fail_safe_to_caution_and_legacy_triggers_only_when_enabled() {
        let mut m = AdvisoryMachine::new(AdvisoryConfig::default());
        let fault = Assessment {
            faults: Reasons::NON_FINITE_INPUT,
            ..ratio(0.0)
        };
        let a = m.update(0.0, &fault);
        assert_eq!((a.level, a.health), (Level::Caution, Health::Degraded));
        let legacy = Assessment {
            legacy: Reasons::LEGACY_PGA,
            ..ratio(0.0)
        };
        let mut off = AdvisoryMachine::new(AdvisoryConfig::default());
        let a = off.update(0.0, &legacy);
        assert_eq!(a.level, Level::Clear);
        assert!(a.reasons.any(Reasons::LEGACY_PGA));
        let mut on = AdvisoryMachine::new(AdvisoryConfig {
            legacy_triggers_enabled: true,
            ..AdvisoryConfig::default()
        });
        assert_eq!(on.update(0.0, &legacy).level, Level::EmergencyBrake);
    }
}
