//! What the nonlinear contact reports over a run: each wheel's detachments
//! and recontacts with their durations, the first derailment, the peaks of
//! wheel lift, lateral shift and normal force, Nadal's L/V, and when the
//! JNR duration rule was first violated (docs/contact-references.md).
//!
//! - Nadal: a flange climbs when Q/P of its wheel reaches
//!   (tan δ − μ)/(1 + μ tan δ); Q is the rail's lateral force on the wheel
//!   towards the track centre (a flange's), P its vertical force.
//! - JNR: the core's judge of the rule over every sub-interval
//!   (`railquake_core::standards::jnr`), run on each wheel by the model's
//!   indicators; the report keeps the first step whose index reached 1.

use super::contact_vehicles::{ContactEvent, Derailment, EventKind, Side, StepFindings};
use crate::contact::climb::nadal_limit;
use railquake_core::contact::WheelForce;
use railquake_core::engine::Peak;

/// Events kept in the list; later ones are counted only.
pub const MAX_EVENTS: usize = 100_000;

/// A wheel's place in the report.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct WheelRecord {
    last_event: Option<usize>,
}

/// The JNR rule's verdict.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JnrVerdict {
    /// The first violation: time, car, wheelset.
    pub first_violation: Option<(f64, usize, usize)>,
}

/// The run's contact report.
#[derive(Clone, Debug, PartialEq)]
pub struct ContactReport {
    /// Detachments and recontacts, in the order they were found.
    pub events: Vec<ContactEvent>,
    /// All events, those past [`MAX_EVENTS`] included.
    pub events_total: usize,
    /// The first wheel to leave the track (the earliest, whichever car).
    pub derailment: Option<Derailment>,
    /// Largest vertical separation of a wheel from its rail \[m\].
    pub peak_wheel_lift: f64,
    /// Largest outward shift of a wheel over its rail, in contact or in the
    /// air \[m\].
    pub peak_lateral_shift: f64,
    /// Largest normal force of a wheel \[N\].
    pub peak_normal_force: f64,
    /// Largest Q/P of a wheel in contact.
    pub peak_lv: f64,
    /// Nadal's limit for the flange angle and friction.
    pub nadal_limit: f64,
    /// The JNR rule.
    pub jnr: JnrVerdict,
    wheels: Vec<Vec<WheelRecord>>,
}

impl ContactReport {
    /// An empty report for cars of `wheels_per_car` wheels each, flange
    /// angle δ \[rad\] and friction μ.
    pub fn new(wheels_per_car: &[usize], flange_angle: f64, friction: f64) -> Self {
        Self {
            events: Vec::new(),
            events_total: 0,
            derailment: None,
            peak_wheel_lift: 0.0,
            peak_lateral_shift: 0.0,
            peak_normal_force: 0.0,
            peak_lv: 0.0,
            nadal_limit: nadal_limit(flange_angle, friction),
            jnr: JnrVerdict::default(),
            wheels: wheels_per_car
                .iter()
                .map(|n| vec![WheelRecord::default(); *n])
                .collect(),
        }
    }

    fn wheel(&mut self, car: usize, wheelset: usize, side: Side) -> Option<&mut WheelRecord> {
        let k = 2 * wheelset + usize::from(side == Side::Right);
        self.wheels.get_mut(car)?.get_mut(k)
    }

    /// Takes in a committed step's findings for car `car`.
    pub fn absorb(&mut self, car: usize, f: &StepFindings) {
        self.peak_wheel_lift = self.peak_wheel_lift.max(f.peak_lift);
        self.peak_lateral_shift = self.peak_lateral_shift.max(f.peak_shift);
        self.peak_normal_force = self.peak_normal_force.max(f.peak_normal);
        for &(wheelset, side, kind, t) in &f.events {
            self.events_total += 1;
            let index = self.events.len();
            let kept = index < MAX_EVENTS;
            let last = self.wheel(car, wheelset, side).and_then(|w| {
                let last = w.last_event;
                w.last_event = kept.then_some(index);
                last
            });
            if let Some(e) = last.and_then(|i| self.events.get_mut(i)) {
                e.duration = Some(t - e.t);
            }
            if kept {
                self.events.push(ContactEvent {
                    t,
                    car,
                    wheelset,
                    side,
                    kind,
                    duration: None,
                });
            }
        }
        let earlier = |t: f64| self.derailment.is_none_or(|d| t < d.t);
        if let Some((wheelset, side, mode, t)) = f.derailment.filter(|d| earlier(d.3)) {
            self.derailment = Some(Derailment {
                t,
                car,
                wheelset,
                side,
                mode,
            });
        }
    }

    /// Q/P of each wheel of car `car` at the end of a step, for Nadal's
    /// peak (wheels in contact only).
    pub fn assess_wheels<'w>(
        &mut self,
        wheels: impl Iterator<Item = (usize, Side, &'w WheelForce)>,
    ) {
        for (_, side, w) in wheels {
            if w.vertical > 0.0 && w.normal > 0.0 {
                let q = w.flange_side_lateral(side.sign());
                self.peak_lv = self.peak_lv.max(q / w.vertical);
            }
        }
    }

    /// Takes a step's worst JNR index (with where and when it was): the
    /// first to reach 1 is the rule's first violation.
    pub fn record_jnr(&mut self, step_worst: &Peak) {
        if step_worst.value >= 1.0 && self.jnr.first_violation.is_none() {
            self.jnr.first_violation = Some((step_worst.t, step_worst.car, step_worst.wheelset));
        }
    }

    /// Whether a wheel left the track.
    pub fn derailed(&self) -> bool {
        self.derailment.is_some()
    }

    /// Detachments in the list.
    pub fn detachments(&self) -> usize {
        self.events
            .iter()
            .filter(|e| e.kind == EventKind::Detach)
            .count()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Durations chain each wheel's events: a detachment's is its time in
    /// the air, a recontact's its time on the rail until the next.
    #[test]
    fn event_durations_chain_per_wheel() {
        let mut r = ContactReport::new(&[4], 70f64.to_radians(), 0.3);
        let at = |t, kind| StepFindings {
            events: vec![(1, Side::Right, kind, t)],
            ..StepFindings::default()
        };
        r.absorb(0, &at(1.0, EventKind::Detach));
        r.absorb(0, &at(1.25, EventKind::Recontact));
        r.absorb(0, &at(2.0, EventKind::Detach));
        let d: Vec<_> = r.events.iter().map(|e| e.duration).collect();
        assert_eq!(d, [Some(0.25), Some(0.75), None]);
        assert_eq!((r.events_total, r.detachments()), (3, 2));
    }

    /// The first step whose JNR index reaches 1 is kept, later ones are
    /// not.
    #[test]
    fn the_first_jnr_violation_is_kept() {
        let mut r = ContactReport::new(&[4], 70f64.to_radians(), 0.3);
        let at = |value, t| Peak {
            value,
            t,
            car: 0,
            wheelset: 1,
        };
        r.record_jnr(&at(0.99, 1.0));
        assert_eq!(r.jnr.first_violation, None);
        r.record_jnr(&at(1.2, 2.0));
        r.record_jnr(&at(3.0, 3.0));
        assert_eq!(r.jnr.first_violation, Some((2.0, 0, 1)));
    }
}
