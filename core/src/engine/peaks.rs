//! Indicator peaks (running and per step) and what the advisory machine is
//! told about them.

use super::EngineConfig;
use crate::advisory::{Assessment, Reasons};
use crate::indicators::{wheelset_indicators, WheelForces, WheelsetIndicators, WheelsetStatics};
use crate::package::{DecisionForm, LIMIT_COUNT};
use crate::standards::{StandardForms, StandardIndicators, StandardsConfig, WheelsetStandards};
use crate::triggers::GroundTriggers;

/// Peak of an indicator with where it happened.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Peak {
    /// Largest value.
    pub value: f64,
    /// Time \[s\].
    pub t: f64,
    /// Car index (0 = front).
    pub car: usize,
    /// Wheelset index within the car, or car-body output point.
    pub wheelset: usize,
}

/// What a non-finite indicator is taken as: far above every limit, so that
/// a value the model could not compute reads as an exceedance, never as
/// "no exceedance" (and stays a number in every output).
pub const SATURATED: f64 = 1e9;

impl Peak {
    /// Keeps `value` (with where and when) if it exceeds the peak so far; a
    /// NaN or infinite value is kept as [`SATURATED`]. Returns whether
    /// `value` was finite.
    pub fn offer(&mut self, value: f64, t: f64, car: usize, wheelset: usize) -> bool {
        let finite = value.is_finite();
        let value = if finite { value } else { SATURATED };
        if value > self.value {
            *self = Self {
                value,
                t,
                car,
                wheelset,
            };
        }
        finite
    }
}

/// Peaks of the standard forms (docs/indicators.md).
pub type StandardPeaks = StandardForms<Peak>;

impl StandardPeaks {
    /// The five peak values in their order.
    pub fn values(&self) -> [f64; 5] {
        self.to_array().map(|p| p.value)
    }

    /// Offers wheelset `ws` of car `car` at time t; whether every value was
    /// finite.
    fn offer(&mut self, s: &StandardIndicators, t: f64, car: usize, ws: usize) -> bool {
        self.each_mut()
            .into_iter()
            .zip(s.forms.to_array())
            .fold(true, |ok, (p, v)| p.offer(v, t, car, ws) && ok)
    }

    fn absorb(&mut self, step: &StandardPeaks) {
        for (peak, now) in self.each_mut().into_iter().zip(step.to_array()) {
            if now.value > peak.value {
                *peak = now;
            }
        }
    }
}

/// Indicator peaks since the start.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Peaks {
    /// Derailment factor.
    pub derailment: Peak,
    /// Offload factor.
    pub offload: Peak,
    /// Wheel unloading rate.
    pub unloading: Peak,
    /// Lateral axle force ratio.
    pub lateral_force_ratio: Peak,
    /// Car-body vertical acceleration (absolute) \[m/s²\].
    pub carbody_acc_z: Peak,
    /// Car-body lateral acceleration (absolute) \[m/s²\].
    pub carbody_acc_y: Peak,
    /// The standard forms.
    pub standard: StandardPeaks,
    /// Transitions into contact loss.
    pub contact_loss_events: u32,
    /// What the wheels on nonlinear contact did (zero when linked).
    pub contact: ContactPeaks,
}

/// The first wheel to leave its rail.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Derailment {
    /// Time \[s\].
    pub t: f64,
    /// Car index (0 = front).
    pub car: usize,
    /// Wheelset index within the car.
    pub wheelset: usize,
    /// 0 for the left wheel, 1 for the right.
    pub side: usize,
    /// How.
    pub mode: super::DerailmentMode,
}

/// Where and when something happened to one wheel.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelEvent {
    /// Time \[s\].
    pub t: f64,
    /// Car index (0 = front).
    pub car: usize,
    /// Wheelset index within the car.
    pub wheelset: usize,
    /// 0 for the left wheel, 1 for the right.
    pub side: usize,
}

/// What the wheels on nonlinear contact did (docs/engine.md, "nonlinear
/// contact").
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactPeaks {
    /// Largest lift of a wheel off its rail \[m\].
    pub wheel_lift: Peak,
    /// Largest rise of a loaded flange contact over the centred wheel \[m\]:
    /// how far up its flange a wheel has climbed.
    pub flange_climb: Peak,
    /// The wheels' flange height \[m\] (0 when linked).
    pub flange_height: f64,
    /// Detachments of a wheel from its rail.
    pub detachments: u32,
    /// Transitions into flange contact.
    pub flange_contacts: u32,
    /// The first detachment of a wheel from its rail.
    pub first_detachment: Option<WheelEvent>,
    /// The first derailment.
    pub derailment: Option<Derailment>,
}

impl ContactPeaks {
    /// Keeps `step`'s larger values, adds its counts, keeps the first
    /// derailment.
    pub fn absorb(&mut self, step: &ContactPeaks) {
        for (peak, now) in [
            (&mut self.wheel_lift, step.wheel_lift),
            (&mut self.flange_climb, step.flange_climb),
        ] {
            if now.value > peak.value {
                *peak = now;
            }
        }
        self.flange_height = self.flange_height.max(step.flange_height);
        self.detachments += step.detachments;
        self.flange_contacts += step.flange_contacts;
        if self.derailment.is_none() {
            self.derailment = step.derailment;
        }
        let earlier = |e: WheelEvent| self.first_detachment.is_none_or(|f| e.t < f.t);
        if let Some(e) = step.first_detachment.filter(|e| earlier(*e)) {
            self.first_detachment = Some(e);
        }
    }

    /// The derailment reasons at alarm fraction `alarm` of the flange
    /// height: a lift or a loaded flange's climb past it is in progress;
    /// a derailment is its mode's reason.
    pub fn derailing(&self, alarm: f64) -> Reasons {
        let mut r = Reasons::NONE;
        let limit = alarm * self.flange_height;
        if self.flange_height > 0.0 && self.wheel_lift.value >= limit {
            r |= Reasons::WHEEL_LIFT;
        }
        if self.flange_height > 0.0 && self.flange_climb.value >= limit {
            r |= Reasons::FLANGE_CLIMB;
        }
        match self.derailment.map(|d| d.mode) {
            Some(super::DerailmentMode::WheelLift) => r |= Reasons::WHEEL_LIFT,
            Some(super::DerailmentMode::FlangeClimb) => r |= Reasons::FLANGE_CLIMB,
            None => {}
        }
        r
    }
}

impl Peaks {
    /// The six peak values in the order D, O, U, H/H_lim, car-body a_z, a_y
    /// (that of `Limits::values`).
    pub fn values(&self) -> [f64; 6] {
        [
            self.derailment.value,
            self.offload.value,
            self.unloading.value,
            self.lateral_force_ratio.value,
            self.carbody_acc_z.value,
            self.carbody_acc_y.value,
        ]
    }

    /// Every peak, the six instantaneous then the five standard forms (the
    /// order of `LIMIT_NAMES` and `Limits::all_values`).
    pub fn all_peaks(&self) -> [Peak; LIMIT_COUNT] {
        let [g, h, i, j, k] = self.standard.to_array();
        [
            self.derailment,
            self.offload,
            self.unloading,
            self.lateral_force_ratio,
            self.carbody_acc_z,
            self.carbody_acc_y,
            g,
            h,
            i,
            j,
            k,
        ]
    }

    /// Their values.
    pub fn all_values(&self) -> [f64; LIMIT_COUNT] {
        self.all_peaks().map(|p| p.value)
    }

    /// Offers wheelset `ws` of car `car` at time t.
    /// Returns whether every indicator was finite.
    pub fn offer_wheelset(
        &mut self,
        wi: &WheelsetIndicators,
        t: f64,
        car: usize,
        ws: usize,
    ) -> bool {
        let d = self.derailment.offer(wi.derailment, t, car, ws);
        let o = self.offload.offer(wi.offload, t, car, ws);
        let u = self.unloading.offer(wi.unloading, t, car, ws);
        let h = self
            .lateral_force_ratio
            .offer(wi.lateral_force_ratio, t, car, ws);
        d && o && u && h
    }

    /// Offers the absolute car-body accelerations (lateral `ay`, vertical
    /// `az`, m/s²) at output point `point` of car `car`.
    /// Returns whether both were finite.
    pub fn offer_carbody(&mut self, ay: f64, az: f64, t: f64, car: usize, point: usize) -> bool {
        let y = self.carbody_acc_y.offer(ay.abs(), t, car, point);
        let z = self.carbody_acc_z.offer(az.abs(), t, car, point);
        y && z
    }

    /// Running peaks: keeps each of `step`'s values that exceeds its peak so
    /// far and counts its contact-loss events.
    pub fn absorb(&mut self, step: &Peaks) {
        for (peak, now) in [
            (&mut self.derailment, step.derailment),
            (&mut self.offload, step.offload),
            (&mut self.unloading, step.unloading),
            (&mut self.lateral_force_ratio, step.lateral_force_ratio),
            (&mut self.carbody_acc_z, step.carbody_acc_z),
            (&mut self.carbody_acc_y, step.carbody_acc_y),
        ] {
            if now.value > peak.value {
                *peak = now;
            }
        }
        self.standard.absorb(&step.standard);
        self.contact_loss_events += step.contact_loss_events;
        self.contact.absorb(&step.contact);
    }
}

/// The indicators of the last step, worst over the train.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepIndicators {
    /// Time \[s\].
    pub t: f64,
    /// Worst wheelset values at this step (same meaning as [`Peaks`]).
    pub worst: Peaks,
    /// Coupling iterations of the step.
    pub iterations: u32,
    /// The train ran no distance in the step: the standard forms' 2 m
    /// windows kept the means of where it stopped.
    pub window_held: bool,
}

/// The reason bit of each indicator, in the order of `LIMIT_NAMES` (the
/// standard forms share the bits of the quantities they measure; the JNR
/// index has its own).
pub const REASON_OF_INDICATOR: [Reasons; LIMIT_COUNT] = [
    Reasons::DERAILMENT,
    Reasons::OFFLOAD,
    Reasons::UNLOADING,
    Reasons::LATERAL_FORCE,
    Reasons::CARBODY_Z,
    Reasons::CARBODY_Y,
    Reasons::DERAILMENT,
    Reasons::LATERAL_FORCE,
    Reasons::JNR_DURATION,
    Reasons::UNLOADING,
    Reasons::OFFLOAD,
];

/// The indicator (index in `LIMIT_NAMES`' order) a reason bit stands for
/// when `form` decides: one of its safety indicators, or a car body's.
pub fn indicator_of(reasons: Reasons, form: DecisionForm) -> Option<usize> {
    form.safety_indices()
        .iter()
        .chain(&[4, 5])
        .copied()
        .find(|&i| REASON_OF_INDICATOR.get(i).is_some_and(|b| reasons.any(*b)))
}

/// What the advisory machine is told about a step's worst indicators `w`:
/// the largest indicator-to-limit ratio of the form the limits decide on
/// (docs/indicators.md) and which indicator it is, car-body comfort
/// exceedances, and the legacy PGA / SI triggers. Faults and the current
/// contact state are the caller's to fill in.
pub fn assessment(w: &Peaks, cfg: &EngineConfig, triggers: &GroundTriggers) -> Assessment {
    let l = &cfg.limits;
    let (values, limits) = (w.all_values(), l.all_values());
    let (worst_ratio, worst_indicator) = l
        .safety_indices()
        .iter()
        .filter_map(|&i| {
            let (v, lim, bit) = (values.get(i)?, limits.get(i)?, REASON_OF_INDICATOR.get(i)?);
            Some((v / lim, *bit))
        })
        .fold(
            (0.0, Reasons::NONE),
            |acc, r| if r.0 > acc.0 { r } else { acc },
        );
    let mut carbody = Reasons::NONE;
    if w.carbody_acc_z.value > l.carbody_acc_z {
        carbody |= Reasons::CARBODY_Z;
    }
    if w.carbody_acc_y.value > l.carbody_acc_y {
        carbody |= Reasons::CARBODY_Y;
    }
    let mut legacy = Reasons::NONE;
    if triggers.pga() >= cfg.pga_trigger {
        legacy |= Reasons::LEGACY_PGA;
    }
    if triggers.si_cmps() >= cfg.si_trigger {
        legacy |= Reasons::LEGACY_SI;
    }
    Assessment {
        worst_ratio,
        worst_indicator,
        carbody,
        legacy,
        faults: Reasons::NONE,
        contact_loss: w.contact_loss_events > 0,
        derailing: w.contact.derailing(cfg.contact_alarm),
    }
}

/// What a wheelset carries from one step to the next for its indicators:
/// its contact state and the standard forms' filters, windows and JNR
/// queues.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelsetMemory {
    /// A wheel had lost contact at the last step.
    pub contact_lost: bool,
    /// The standard forms' running state.
    pub standards: WheelsetStandards,
}

/// The worst indicators of one step, gathered wheelset by wheelset (in
/// consist order) and car body by car body — the same in every model: the
/// instantaneous and standard indicators from each wheelset's wheel forces,
/// the absolute car-body accelerations, the contact-loss transitions
/// against the previous step, and whether every value was a finite number.
#[derive(Debug)]
pub struct StepGather<'c> {
    worst: Peaks,
    finite: bool,
    memory: &'c mut [WheelsetMemory],
    standards: &'c StandardsConfig,
    /// Distance the train ran in the step \[m\].
    ds: f64,
    next: usize,
    new_losses: u32,
    window_held: bool,
}

/// What a step's gathering gives.
#[derive(Clone, Copy, Debug)]
pub struct Gathered {
    /// The step's worst values (contact-loss events counted).
    pub worst: Peaks,
    /// Every value was finite (else the model is at fault: the value is
    /// saturated).
    pub finite: bool,
    /// Some wheelset has lost contact at this step.
    pub contact_loss: bool,
    /// The standard forms' windows held (the train ran no distance).
    pub window_held: bool,
}

impl Gathered {
    /// Absorbs the step into `peaks` and returns its indicators at `t`.
    pub fn absorb(&self, t: f64, iterations: u32, peaks: &mut Peaks) -> StepIndicators {
        peaks.absorb(&self.worst);
        StepIndicators {
            t,
            worst: self.worst,
            iterations,
            window_held: self.window_held,
        }
    }

    /// The advisory machine's input from this step: its worst values
    /// against `cfg`'s limits, the ground triggers, the step's contact loss
    /// and the model's active `faults` (the step's own numerical fault
    /// raised first).
    pub fn assess(
        &self,
        cfg: &EngineConfig,
        triggers: &GroundTriggers,
        faults: Reasons,
    ) -> Assessment {
        let mut a = assessment(&self.worst, cfg, triggers);
        a.contact_loss = self.contact_loss;
        a.faults = faults;
        a
    }
}

impl<'c> StepGather<'c> {
    /// Starts a step in which the train ran `ds` metres; `memory` holds
    /// each wheelset's memory of the previous steps, in consist order, and
    /// is updated in place.
    pub fn new(memory: &'c mut [WheelsetMemory], standards: &'c StandardsConfig, ds: f64) -> Self {
        Self {
            worst: Peaks::default(),
            finite: true,
            memory,
            standards,
            ds,
            next: 0,
            new_losses: 0,
            window_held: false,
        }
    }

    /// The next wheelset (wheelset `ws` of car `car`): its wheel forces
    /// against its statics.
    pub fn wheelset(
        &mut self,
        forces: &WheelForces,
        statics: &WheelsetStatics,
        t: f64,
        car: usize,
        ws: usize,
    ) {
        let wi = wheelset_indicators(forces, statics);
        self.finite &= self.worst.offer_wheelset(&wi, t, car, ws);
        if let Some(m) = self.memory.get_mut(self.next) {
            if wi.contact_loss && !m.contact_lost {
                self.new_losses += 1;
            }
            m.contact_lost = wi.contact_loss;
            let si = m.standards.push(self.standards, statics, forces, self.ds);
            self.window_held |= si.window_held;
            self.finite &= self.worst.standard.offer(&si, t, car, ws);
        }
        self.next += 1;
    }

    /// What a car's wheels on nonlinear contact did in the step.
    pub fn contact(&mut self, step: &ContactPeaks) {
        self.worst.contact.absorb(step);
        self.finite &= step.wheel_lift.value.is_finite() && step.flange_climb.value.is_finite();
    }

    /// Car-body output point `point` of car `car`: its absolute lateral and
    /// vertical accelerations \[m/s²\].
    pub fn carbody(&mut self, ay: f64, az: f64, t: f64, car: usize, point: usize) {
        self.finite &= self.worst.offer_carbody(ay, az, t, car, point);
    }

    /// The step's result.
    pub fn finish(self) -> Gathered {
        let mut worst = self.worst;
        worst.contact_loss_events = self.new_losses;
        let used = self
            .memory
            .get(..self.next.min(self.memory.len()))
            .unwrap_or(&[]);
        Gathered {
            worst,
            finite: self.finite,
            contact_loss: used.iter().any(|m| m.contact_lost),
            window_held: self.window_held,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::engine::DerailmentMode;

    /// The contact's peaks name a derailment in progress at the alarm
    /// fraction of the flange height, and a derailment by its mode.
    #[test]
    fn contact_peaks_name_a_derailment_in_progress() {
        let mut c = ContactPeaks {
            flange_height: 0.028,
            ..ContactPeaks::default()
        };
        assert_eq!(c.derailing(0.25), Reasons::NONE);
        c.wheel_lift.value = 0.25 * 0.028;
        assert_eq!(c.derailing(0.25), Reasons::WHEEL_LIFT);
        c.wheel_lift.value = 0.0;
        c.flange_climb.value = 0.2 * 0.028;
        assert_eq!(c.derailing(0.25), Reasons::NONE);
        c.derailment = Some(Derailment {
            t: 1.0,
            car: 0,
            wheelset: 0,
            side: 1,
            mode: DerailmentMode::FlangeClimb,
        });
        assert_eq!(c.derailing(0.25), Reasons::FLANGE_CLIMB);
    }
}
