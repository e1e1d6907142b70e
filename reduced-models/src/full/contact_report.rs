//! What the nonlinear contact reports over a run: each wheel's detachments
//! and recontacts with their durations, the first derailment, the peaks of
//! wheel lift, lateral shift and normal force, and Nadal's L/V with the JNR
//! duration rule beside it (docs/contact-references.md).
//!
//! - Nadal: a flange climbs when Q/P of its wheel reaches
//!   (tan δ − μ)/(1 + μ tan δ); Q is the rail's lateral force on the wheel
//!   towards the track centre (a flange's), P its vertical force.
//! - JNR: an episode of Q/P above 0.8 violates the rule once the level
//!   sustained throughout it, q_min, and its duration t give q_min·t ≥ 0.04 s
//!   (Q/P may not exceed 0.04/t for episodes shorter than 0.05 s, nor 0.8
//!   beyond).

use super::contact_vehicles::{ContactEvent, Derailment, EventKind, Side, StepFindings};
use super::wheel_rail::WheelForce;
use crate::contact::climb::nadal_limit;

/// Events kept in the list; later ones are counted only.
pub const MAX_EVENTS: usize = 100_000;
/// JNR: the Q/P level an episode starts above.
const JNR_LEVEL: f64 = 0.8;
/// JNR: the largest Q/P · duration an episode may reach \[s\].
const JNR_IMPULSE: f64 = 0.04;

/// A JNR episode of one wheel.
#[derive(Clone, Copy, Debug, PartialEq)]
struct Episode {
    start: f64,
    q_min: f64,
}

/// A wheel's place in the report.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
struct WheelRecord {
    last_event: Option<usize>,
    episode: Option<Episode>,
}

/// The JNR rule's verdict.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct JnrVerdict {
    /// The first violation: time, car, wheelset, side.
    pub first_violation: Option<(f64, usize, usize, Side)>,
    /// The longest episode of Q/P above 0.8 \[s\].
    pub longest_episode: f64,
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

    /// Q/P of each wheel of car `car` at the end of a step at time t.
    pub fn assess_wheels<'w>(
        &mut self,
        t: f64,
        car: usize,
        wheels: impl Iterator<Item = (usize, Side, &'w WheelForce)>,
    ) {
        for (wheelset, side, w) in wheels {
            let sigma = if side == Side::Left { 1.0 } else { -1.0 };
            let q = -sigma * w.lateral;
            let ratio = (w.vertical > 0.0 && w.normal > 0.0).then(|| q / w.vertical);
            if let Some(r) = ratio {
                self.peak_lv = self.peak_lv.max(r);
            }
            let Some(record) = self.wheel(car, wheelset, side) else {
                continue;
            };
            let episode = match (ratio, record.episode) {
                (Some(r), Some(e)) if r > JNR_LEVEL => Some(Episode {
                    q_min: e.q_min.min(r),
                    ..e
                }),
                (Some(r), None) if r > JNR_LEVEL => Some(Episode { start: t, q_min: r }),
                _ => None,
            };
            record.episode = episode;
            if let Some(e) = episode {
                let duration = t - e.start;
                self.jnr.longest_episode = self.jnr.longest_episode.max(duration);
                if e.q_min * duration >= JNR_IMPULSE && self.jnr.first_violation.is_none() {
                    self.jnr.first_violation = Some((t, car, wheelset, side));
                }
            }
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

    fn wheel(lateral: f64, vertical: f64) -> WheelForce {
        WheelForce {
            lateral,
            vertical,
            normal: vertical,
            ..WheelForce::default()
        }
    }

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

    /// JNR: Q/P of 1.0 violates after 40 ms, not before; an episode of
    /// 0.9 then 2.0 counts its lowest level (0.9, so 44.4 ms).
    #[test]
    fn the_jnr_rule_weighs_level_by_duration() {
        for (levels, violated_at) in [
            (vec![1.0; 60], Some(0.040)),
            (vec![0.9, 2.0, 2.0, 2.0], None),
        ] {
            let mut r = ContactReport::new(&[2], 70f64.to_radians(), 0.3);
            for (k, q) in levels.iter().enumerate() {
                let t = k as f64 * 1e-3;
                let w = [wheel(-q * 50e3, 50e3)];
                r.assess_wheels(t, 0, w.iter().map(|w| (0, Side::Left, w)));
            }
            let first = r.jnr.first_violation.map(|v| v.0);
            match violated_at {
                Some(t) => assert!((first.unwrap() - t).abs() < 1.5e-3, "{first:?}"),
                None => assert_eq!(first, None),
            }
        }
    }
}
