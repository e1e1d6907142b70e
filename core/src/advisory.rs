//! The braking-advisory state machine (docs/engine.md).
//!
//! Each step the engine assesses the indicators as fractions of their limits.
//! The target level is `EmergencyBrake` at or above `emergency` × limit,
//! `ServiceBrake` at or above `service` ×, `Caution` at or above `caution` ×
//! (defaults 1.0, 0.75, 0.5), else `Clear`; car-body accelerations (comfort,
//! not safety) raise at most `Caution`; enabled legacy triggers raise
//! `EmergencyBrake`; a wheel lift or flange climb in progress on nonlinear
//! contact raises `EmergencyBrake`; any health fault (degraded input or
//! model) raises at least `Caution`. Escalation is immediate; de-escalation happens only after the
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

/// Why the advisory is what it is: a set of named flags. On the wire (the
/// advisory packet) it is its [`bits`](Reasons::bits); every flag below is
/// one bit, and [`Reasons::NAMED`] names each.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Reasons(u32);

impl Reasons {
    /// No reason.
    pub const NONE: Self = Self(0);
    /// Derailment factor over a threshold.
    pub const DERAILMENT: Self = Self(1 << 0);
    /// Offload factor over a threshold.
    pub const OFFLOAD: Self = Self(1 << 1);
    /// Wheel unloading over a threshold.
    pub const UNLOADING: Self = Self(1 << 2);
    /// Lateral axle force over a threshold.
    pub const LATERAL_FORCE: Self = Self(1 << 3);
    /// Car-body vertical acceleration over its limit.
    pub const CARBODY_Z: Self = Self(1 << 4);
    /// Car-body lateral acceleration over its limit.
    pub const CARBODY_Y: Self = Self(1 << 5);
    /// Legacy PGA trigger (40 gal).
    pub const LEGACY_PGA: Self = Self(1 << 6);
    /// Legacy SI trigger.
    pub const LEGACY_SI: Self = Self(1 << 7);
    /// Contact loss at a wheelset.
    pub const CONTACT_LOSS: Self = Self(1 << 8);
    /// Stream stale (no data within the deadline).
    pub const STALE_STREAM: Self = Self(1 << 9);
    /// A ground sample with a NaN or infinite time or component.
    pub const NON_FINITE_INPUT: Self = Self(1 << 10);
    /// A sequence gap or a time jump in the input.
    pub const SEQUENCE_GAP: Self = Self(1 << 11);
    /// A sample out of order or duplicated.
    pub const OUT_OF_ORDER: Self = Self(1 << 12);
    /// The coupled iteration did not converge or the state is not finite.
    pub const NUMERICAL_DIVERGENCE: Self = Self(1 << 13);
    /// Limit reached (the level is `EmergencyBrake` because of an indicator).
    pub const LIMIT_EXCEEDED: Self = Self(1 << 14);
    /// The level was raised by a look-ahead on a forecast (a predicted
    /// exceedance), not by the present response.
    pub const PREDICTED: Self = Self(1 << 15);
    /// A forecast, or the look-ahead on it, was refused: the decision is
    /// the reactive one, degraded.
    pub const FORECAST_REFUSED: Self = Self(1 << 16);
    /// A ground sample beyond the plausible acceleration (the sensor's full
    /// scale) was refused.
    pub const IMPLAUSIBLE_INPUT: Self = Self(1 << 17);
    /// The station's ingest reports its stream unhealthy: any of its health
    /// flags (a lost connection, late data, a channel missing, a gap, a
    /// corrupt record, over-range counts, a bad rate, repeated samples).
    pub const STATION_FAULT: Self = Self(1 << 18);
    /// The JNR derailment coefficient's duration rule (Q/P against 0.04/t
    /// below 0.05 s, 0.8 beyond) over its threshold.
    pub const JNR_DURATION: Self = Self(1 << 19);
    /// A train state refused: not finite, or a negative speed.
    pub const BAD_TRAIN_STATE: Self = Self(1 << 20);
    /// A brake command refused: not finite, a negative delay or target, or
    /// a deceleration not above zero.
    pub const BAD_BRAKE_COMMAND: Self = Self(1 << 21);
    /// A packet whose header the transport refused (a sample count outside
    /// 1–64, a sample rate not positive and finite).
    pub const MALFORMED_PACKET: Self = Self(1 << 22);
    /// A wheel on nonlinear contact has lifted off its rail past the alarm
    /// fraction of its flange height, or beyond the flange (derailed).
    pub const WHEEL_LIFT: Self = Self(1 << 23);
    /// A loaded flange contact has climbed past the alarm fraction of the
    /// flange height, or over the flange's top (derailed).
    pub const FLANGE_CLIMB: Self = Self(1 << 24);

    /// Set of the safety indicators.
    pub const INDICATORS: Self = Self::DERAILMENT
        .union(Self::JNR_DURATION)
        .union(Self::OFFLOAD)
        .union(Self::UNLOADING)
        .union(Self::LATERAL_FORCE)
        .union(Self::WHEEL_LIFT)
        .union(Self::FLANGE_CLIMB);
    /// Set of the health faults.
    pub const FAULTS: Self = Self::STALE_STREAM
        .union(Self::NON_FINITE_INPUT)
        .union(Self::IMPLAUSIBLE_INPUT)
        .union(Self::STATION_FAULT)
        .union(Self::SEQUENCE_GAP)
        .union(Self::OUT_OF_ORDER)
        .union(Self::NUMERICAL_DIVERGENCE)
        .union(Self::BAD_TRAIN_STATE)
        .union(Self::BAD_BRAKE_COMMAND)
        .union(Self::MALFORMED_PACKET);

    /// Every flag with its name, in bit order.
    pub const NAMED: [(Self, &'static str); 25] = [
        (Self::DERAILMENT, "derailment factor"),
        (Self::OFFLOAD, "offload factor"),
        (Self::UNLOADING, "wheel unloading"),
        (Self::LATERAL_FORCE, "lateral axle force"),
        (Self::CARBODY_Z, "car-body vertical acceleration"),
        (Self::CARBODY_Y, "car-body lateral acceleration"),
        (Self::LEGACY_PGA, "legacy PGA trigger"),
        (Self::LEGACY_SI, "legacy SI trigger"),
        (Self::CONTACT_LOSS, "contact loss"),
        (Self::STALE_STREAM, "stale stream"),
        (Self::NON_FINITE_INPUT, "non-finite input"),
        (Self::SEQUENCE_GAP, "sequence gap"),
        (Self::OUT_OF_ORDER, "out of order"),
        (Self::NUMERICAL_DIVERGENCE, "numerical divergence"),
        (Self::LIMIT_EXCEEDED, "limit exceeded"),
        (Self::PREDICTED, "predicted (decision table or look-ahead)"),
        (Self::FORECAST_REFUSED, "forecast refused"),
        (Self::IMPLAUSIBLE_INPUT, "implausible input"),
        (Self::STATION_FAULT, "station fault"),
        (Self::JNR_DURATION, "JNR duration rule"),
        (Self::BAD_TRAIN_STATE, "bad train state"),
        (Self::BAD_BRAKE_COMMAND, "bad brake command"),
        (Self::MALFORMED_PACKET, "malformed packet"),
        (Self::WHEEL_LIFT, "wheel lift"),
        (Self::FLANGE_CLIMB, "flange climb"),
    ];

    /// The set carried as `bits` (an advisory packet's word; bits no flag
    /// names are kept, so that a newer sender's are not lost).
    pub const fn from_bits(bits: u32) -> Self {
        Self(bits)
    }

    /// The set as a word.
    pub const fn bits(self) -> u32 {
        self.0
    }

    /// The flags of both.
    pub const fn union(self, other: Self) -> Self {
        Self(self.0 | other.0)
    }

    /// Whether any flag of `other` is set.
    pub const fn any(self, other: Self) -> bool {
        self.0 & other.0 != 0
    }

    /// Whether no flag is set.
    pub const fn is_empty(self) -> bool {
        self.0 == 0
    }

    /// The flags of `self` that are also in `other`.
    pub const fn intersection(self, other: Self) -> Self {
        Self(self.0 & other.0)
    }
}

impl core::ops::BitOr for Reasons {
    type Output = Self;
    fn bitor(self, other: Self) -> Self {
        self.union(other)
    }
}

impl core::ops::BitOrAssign for Reasons {
    fn bitor_assign(&mut self, other: Self) {
        *self = self.union(other);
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
    /// Which indicator gives `worst_ratio` (its flag).
    pub worst_indicator: Reasons,
    /// Car-body accelerations over their limits.
    pub carbody: Reasons,
    /// Legacy triggers that have fired.
    pub legacy: Reasons,
    /// Health faults active now.
    pub faults: Reasons,
    /// Contact loss somewhere.
    pub contact_loss: bool,
    /// A wheel lift or flange climb in progress, or a derailment, on
    /// nonlinear contact ([`Reasons::WHEEL_LIFT`], [`Reasons::FLANGE_CLIMB`]).
    pub derailing: Reasons,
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
    fn target(&self, a: &Assessment) -> (Level, Reasons) {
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
            Reasons::NONE
        };
        if level == Level::EmergencyBrake {
            reasons |= Reasons::LIMIT_EXCEEDED;
        }
        if !a.carbody.is_empty() {
            level = level.max(Level::Caution);
            reasons |= a.carbody;
        }
        reasons |= a.legacy;
        if !a.legacy.is_empty() && c.legacy_triggers_enabled {
            level = Level::EmergencyBrake;
        }
        if !a.faults.is_empty() {
            level = level.max(Level::Caution);
            reasons |= a.faults;
        }
        if a.contact_loss {
            reasons |= Reasons::CONTACT_LOSS;
        }
        if !a.derailing.is_empty() {
            level = Level::EmergencyBrake;
            reasons |= a.derailing;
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
            health: if !a.faults.is_empty() {
                Health::Degraded
            } else {
                Health::Ok
            },
            reasons,
        };
        if next.level != self.current.level || next.health != self.current.health {
            log::info!(
                "t = {t:.3} s: advisory {} -> {}, {:?} (reasons {:#x})",
                self.current.level.name(),
                level.name(),
                next.health,
                reasons.bits()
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

    /// A wheel lift or a flange climb in progress is EmergencyBrake, named,
    /// whatever the indicators' ratios, and it latches.
    #[test]
    fn a_derailment_in_progress_is_an_emergency_brake() {
        let mut m = AdvisoryMachine::new(AdvisoryConfig::default());
        let climbing = Assessment {
            derailing: Reasons::FLANGE_CLIMB,
            ..ratio(0.1)
        };
        let a = m.update(0.0, &climbing);
        assert_eq!(a.level, Level::EmergencyBrake);
        assert!(
            a.reasons.any(Reasons::FLANGE_CLIMB),
            "{:#x}",
            a.reasons.bits()
        );
        assert_eq!(m.update(100.0, &ratio(0.0)).level, Level::EmergencyBrake);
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
