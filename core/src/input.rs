//! What every model that steps on ground samples does the same way (the
//! reduced engine and the full-order model share it): classify a sample
//! (finite, plausible, in order, after a gap or not) against the bounds it
//! is read with, the fault each refusal records and how long it holds, and
//! the fixed-step clock with the ground acceleration interpolated linearly
//! between samples.

use crate::advisory::Reasons;
use crate::triggers::GroundTriggers;

/// A ground sample, train state or brake command a model refused; its
/// state is unchanged except for the fault it records ([`Self::fault`]:
/// the advisory degrades).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputError {
    /// A sample with a NaN or infinite time or component.
    NonFinite,
    /// Time not after the previous sample's.
    OutOfOrder,
    /// Same time as the previous sample.
    Duplicate,
    /// A gap longer than the configured maximum: the state is held over the
    /// gap (its ground motion is unknown), the clock resumes at the new
    /// sample, and the advisory degrades.
    TimeJump,
    /// A train state that is not finite or has a negative speed.
    BadTrainState,
    /// A brake command that is not finite, has a negative delay or target,
    /// or a deceleration not above zero.
    BadBrakeCommand,
    /// A component beyond the plausible ground acceleration.
    Implausible,
}

impl InputError {
    /// The fault the refusal records.
    pub const fn fault(self) -> Reasons {
        match self {
            Self::NonFinite => Reasons::NON_FINITE_INPUT,
            Self::OutOfOrder | Self::Duplicate => Reasons::OUT_OF_ORDER,
            Self::TimeJump => Reasons::SEQUENCE_GAP,
            Self::BadTrainState => Reasons::BAD_TRAIN_STATE,
            Self::BadBrakeCommand => Reasons::BAD_BRAKE_COMMAND,
            Self::Implausible => Reasons::IMPLAUSIBLE_INPUT,
        }
    }
}

impl core::fmt::Display for InputError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let s = match self {
            Self::NonFinite => "sample not finite",
            Self::Implausible => "sample beyond the plausible ground acceleration",
            Self::OutOfOrder => "sample out of order",
            Self::Duplicate => "duplicate sample",
            Self::TimeJump => "time jump in the input",
            Self::BadTrainState => "train state not valid",
            Self::BadBrakeCommand => "brake command not valid",
        };
        f.write_str(s)
    }
}

#[cfg(feature = "std")]
impl std::error::Error for InputError {}

/// What a sample is checked against (the model's configuration gives them).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleBounds {
    /// Largest plausible ground acceleration component \[m/s²\].
    pub max_ground_acceleration: f64,
    /// A gap between samples longer than this is a time jump \[s\].
    pub max_sample_gap: f64,
}

/// What a new ground sample is, given the last one accepted.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SampleKind {
    /// The first sample: the model is at rest until it.
    First,
    /// A sample after `from`: step from it to the new one.
    After {
        /// The previous sample (t, a).
        from: (f64, [f64; 3]),
    },
    /// A sample after a gap longer than the bounds accept: the ground
    /// motion of the gap is unknown; the state is held and the clock moves
    /// to the new sample (and the sample is refused as a time jump).
    AfterGap,
}

/// Classifies sample (t, a) after `last`. Checks, in order: finite, within
/// the plausible acceleration, not a duplicate, not out of order; a refusal
/// records [`InputError::fault`].
pub fn classify(
    t: f64,
    a: [f64; 3],
    last: Option<(f64, [f64; 3])>,
    bounds: &SampleBounds,
) -> Result<SampleKind, InputError> {
    if !t.is_finite() || a.iter().any(|v| !v.is_finite()) {
        return Err(InputError::NonFinite);
    }
    if a.iter().any(|v| v.abs() > bounds.max_ground_acceleration) {
        return Err(InputError::Implausible);
    }
    match last {
        None => Ok(SampleKind::First),
        Some((tp, _)) if t == tp => Err(InputError::Duplicate),
        Some((tp, _)) if t < tp => Err(InputError::OutOfOrder),
        Some((tp, _)) if t - tp > bounds.max_sample_gap => Ok(SampleKind::AfterGap),
        Some(from) => Ok(SampleKind::After { from }),
    }
}

/// Fault bits and until when they hold \[s\] (model time).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct FaultHold {
    bits: Reasons,
    until: f64,
}

impl FaultHold {
    /// Records `bits` at time `now`; they hold for `hold` seconds.
    pub fn raise(&mut self, bits: Reasons, now: f64, hold: f64) {
        // Bits whose hold has passed are gone, even if no one asked since.
        self.active(now);
        self.bits |= bits;
        self.until = now + hold;
    }

    /// The bits in force at `now` (cleared once the hold has passed).
    pub fn active(&mut self, now: f64) -> Reasons {
        if now > self.until {
            self.bits = Reasons::NONE;
        }
        self.bits
    }
}

/// The fixed-step clock: step k ends at `t_start + k·dt` exactly (no drift
/// from repeated additions).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepClock {
    /// Time of step 0 \[s\].
    pub t_start: f64,
    /// Steps taken.
    pub steps: u64,
}

impl StepClock {
    /// The clock of a model at rest at `t0`.
    pub fn new(t0: f64) -> Self {
        Self {
            t_start: t0,
            steps: 0,
        }
    }

    /// The next step towards sample `to` from sample `from`: its end time
    /// t₁ and the ground acceleration there, linear between the samples
    /// (the later one's when they share a time); `None` once the next step
    /// would end after `to` (a relative tolerance of 1e-9 dt absorbs
    /// rounding).
    pub fn next_step(
        &self,
        dt: f64,
        from: (f64, [f64; 3]),
        to: (f64, [f64; 3]),
    ) -> Option<(f64, [f64; 3])> {
        let t1 = self.t_start + (self.steps + 1) as f64 * dt;
        if t1 > to.0 + 1e-9 * dt {
            return None;
        }
        let span = to.0 - from.0;
        let w = if span > 0.0 {
            ((t1 - from.0) / span).clamp(0.0, 1.0)
        } else {
            1.0
        };
        let mut a = from.1;
        for (p, q) in a.iter_mut().zip(to.1) {
            *p += (q - *p) * w;
        }
        Some((t1, a))
    }

    /// Moves the clock over a gap: the steps taken so far end at `t`.
    pub fn resume_at(&mut self, t: f64, dt: f64) {
        self.t_start = t - self.steps as f64 * dt;
    }
}

/// The sample side of a model: the last sample accepted, the step clock,
/// the legacy triggers fed by the samples, and the faults in force.
#[derive(Clone, Debug)]
pub struct Intake {
    /// The last sample accepted (t, a).
    pub last_sample: Option<(f64, [f64; 3])>,
    /// The step clock.
    pub clock: StepClock,
    /// The online PGA and SI triggers.
    pub triggers: GroundTriggers,
    /// The faults raised and until when they hold.
    pub faults: FaultHold,
}

impl Intake {
    /// No sample yet, the clock at `t0`.
    pub fn new(t0: f64) -> Self {
        Self {
            last_sample: None,
            clock: StepClock::new(t0),
            triggers: GroundTriggers::default(),
            faults: FaultHold::default(),
        }
    }
}

/// What [`take_sample`] asks of a model that steps on ground samples.
pub trait SampleModel {
    /// Its intake.
    fn intake(&mut self) -> &mut Intake;
    /// Its step \[s\] and what its samples are checked against.
    fn step_and_bounds(&self) -> (f64, SampleBounds);
    /// Records a fault (it holds for the model's fault hold from now).
    fn raise_fault(&mut self, fault: Reasons);
    /// The first sample (t, a) arrives: the model rests until it.
    fn first_sample(&mut self, t: f64, a: [f64; 3]);
    /// One step of the clock, ending at `t1` with ground acceleration `a`
    /// (the model counts it on its clock).
    fn step(&mut self, t1: f64, a: [f64; 3]);
    /// The clock has moved over a gap to `t`: the state is held there.
    fn hold_at(&mut self, t: f64);
    /// Re-evaluates the advisory without stepping (after a refusal).
    fn assess_only(&mut self);
}

/// Feeds ground sample (t, a) to `m`: classified, then stepped to on the
/// clock from the previous sample with the ground linear between them. A
/// refusal records its fault and leaves the state as it was; after a time
/// jump the state is held and the clock moves to the new sample.
pub fn take_sample(m: &mut impl SampleModel, t: f64, a: [f64; 3]) -> Result<(), InputError> {
    let (dt, bounds) = m.step_and_bounds();
    let from = match classify(t, a, m.intake().last_sample, &bounds) {
        Err(error) => {
            m.raise_fault(error.fault());
            m.assess_only();
            return Err(error);
        }
        Ok(SampleKind::First) => {
            m.first_sample(t, a);
            (t, a)
        }
        Ok(SampleKind::AfterGap) => {
            // The ground motion of the gap is unknown: do not invent it (nor
            // spend the time integrating a long gap). The fault holds from
            // the new clock (from the old one, a jump longer than the hold
            // would clear it at once).
            m.intake().clock.resume_at(t, dt);
            m.hold_at(t);
            m.raise_fault(InputError::TimeJump.fault());
            let intake = m.intake();
            intake.last_sample = Some((t, a));
            intake.triggers.resume(t, [a[0], a[1]]);
            m.assess_only();
            return Err(InputError::TimeJump);
        }
        Ok(SampleKind::After { from }) => from,
    };
    m.intake().triggers.push(t, [a[0], a[1]]);
    while let Some((t1, g)) = m.intake().clock.next_step(dt, from, (t, a)) {
        m.step(t1, g);
    }
    m.intake().last_sample = Some((t, a));
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const BOUNDS: SampleBounds = SampleBounds {
        max_ground_acceleration: 4.0 * crate::G,
        max_sample_gap: 0.5,
    };

    /// Each kind of sample, and each refusal with its fault.
    #[test]
    fn samples_are_classified_with_their_faults() {
        let c = BOUNDS;
        let last = Some((1.0, [0.0; 3]));
        assert_eq!(classify(0.0, [0.0; 3], None, &c), Ok(SampleKind::First));
        assert_eq!(
            classify(1.01, [0.1; 3], last, &c),
            Ok(SampleKind::After {
                from: (1.0, [0.0; 3])
            })
        );
        assert_eq!(classify(2.0, [0.0; 3], last, &c), Ok(SampleKind::AfterGap));
        let refused = |t: f64, a: [f64; 3]| classify(t, a, last, &c).map_err(|e| (e, e.fault()));
        assert_eq!(
            refused(1.0, [0.0; 3]),
            Err((InputError::Duplicate, Reasons::OUT_OF_ORDER))
        );
        assert_eq!(
            refused(0.5, [0.0; 3]),
            Err((InputError::OutOfOrder, Reasons::OUT_OF_ORDER))
        );
        assert_eq!(
            refused(1.01, [f64::NAN, 0.0, 0.0]),
            Err((InputError::NonFinite, Reasons::NON_FINITE_INPUT))
        );
        assert_eq!(
            refused(1.01, [0.0, 50.0, 0.0]),
            Err((InputError::Implausible, Reasons::IMPLAUSIBLE_INPUT))
        );
    }

    /// Steps end on the grid t₀ + k·dt and the ground is linear between the
    /// samples; a fault holds for its hold from when it was raised.
    #[test]
    fn the_clock_steps_on_its_grid_and_faults_expire() {
        let mut clock = StepClock::new(0.0);
        let (from, to) = ((0.0, [0.0, 1.0, 0.0]), (0.01, [1.0, 0.0, 0.0]));
        let mut ends = 0;
        while let Some((t1, a)) = clock.next_step(1e-3, from, to) {
            clock.steps += 1;
            ends += 1;
            assert_eq!(t1, clock.steps as f64 * 1e-3);
            assert!((a[0] - t1 / 0.01).abs() < 1e-12 && (a[0] + a[1] - 1.0).abs() < 1e-12);
        }
        assert_eq!(ends, 10);
        clock.resume_at(5.0, 1e-3);
        assert!((clock.t_start + clock.steps as f64 * 1e-3 - 5.0).abs() < 1e-12);
        let mut f = FaultHold::default();
        f.raise(Reasons::SEQUENCE_GAP, 5.0, 2.0);
        assert_eq!(f.active(6.9), Reasons::SEQUENCE_GAP);
        assert_eq!(f.active(7.1), Reasons::NONE);
        // Regression: a fault raised after an older one's hold had passed
        // brought the older one back (its bits were kept until asked for).
        f.raise(Reasons::NON_FINITE_INPUT, 10.0, 2.0);
        f.raise(Reasons::BAD_TRAIN_STATE, 3600.0, 2.0);
        assert_eq!(f.active(3600.5), Reasons::BAD_TRAIN_STATE);
    }
}
