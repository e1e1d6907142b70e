//! The wheel–rail indicators as the standards define them
//! (docs/indicators.md gives each one's standard and clause), computed
//! step by step beside the instantaneous ones of [`crate::indicators`]:
//!
//! - (Y/Q)₂ₘ per wheel, EN 14363: the wheel's lateral force Y (the rail's,
//!   towards the track centre: positive against the flange) and vertical
//!   force Q, each low-passed at 20 Hz ([`lowpass`]), their ratio averaged
//!   over the last 2 m of track ([`track_mean`]); limit 0.8.
//! - (ΣY)₂ₘ per wheelset, EN 14363: the axle's lateral force ΣY = H, low-
//!   passed and averaged over 2 m, as a ratio to (ΣY)_lim = 10 kN + 2Q₀/3
//!   (Prud'homme's track-shift limit, 2Q₀ the static axle load); limit 1.
//! - The JNR/RTRI derailment coefficient with its duration rule, per wheel,
//!   on the instantaneous Q/P ([`jnr`]): an index J, violated at 1.
//! - Wheel unloading ΔQ/Q₀ = (Q₀ − min Q)/Q₀ and the offload factor
//!   |Q_l − Q_r|/(Q_l + Q_r) on the 20 Hz low-passed wheel loads (EN 14363
//!   filters Q at 20 Hz and does not average it); limits 0.6.
//!
//! Configuration ([`StandardsConfig`]) is validated once for the engine's
//! step; the per-wheelset state ([`WheelsetStandards`]) is plain data of
//! fixed size.

pub mod jnr;
pub mod lowpass;
pub mod track_mean;

use crate::indicators::{wheel_ratio, WheelForces, WheelsetStatics};
use jnr::{JnrJudge, JnrRule};
use lowpass::{Lowpass, LowpassError, LowpassState, EN14363_CUTOFF_HZ};
use track_mean::{TrackMean, TrackWindow};

/// A standard a limit comes from (stored in the package by its code).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u32)]
pub enum Standard {
    /// EN 14363:2016, running-safety assessment of railway vehicles.
    #[default]
    En14363 = 1,
    /// The JNR/RTRI derailment criteria (Japan).
    JnrRtri = 2,
    /// GB/T 5599-2019, dynamic performance of railway vehicles (China).
    GbT5599 = 3,
    /// Ride comfort: the car-body limits are comfort, not safety, limits.
    Comfort = 4,
}

impl Standard {
    /// Every standard a package may name.
    pub const ALL: [Standard; 4] = [
        Standard::En14363,
        Standard::JnrRtri,
        Standard::GbT5599,
        Standard::Comfort,
    ];

    /// The standard of a stored code, if known.
    pub fn from_code(code: u32) -> Option<Self> {
        Self::ALL.into_iter().find(|s| *s as u32 == code)
    }

    /// The standard's name in files and outputs.
    pub fn name(self) -> &'static str {
        match self {
            Standard::En14363 => "EN 14363",
            Standard::JnrRtri => "JNR/RTRI",
            Standard::GbT5599 => "GB/T 5599",
            Standard::Comfort => "comfort",
        }
    }

    /// The standard named `name` (as [`Standard::name`] writes it).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.name() == name)
    }
}

/// What the standard forms need, validated for one engine step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StandardsConfig {
    lowpass: Lowpass,
    window: TrackWindow,
    jnr: JnrRule,
}

/// Why the standard forms cannot run at a step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum StandardsError {
    /// The step is too coarse for EN 14363's 20 Hz filter.
    Lowpass(LowpassError),
    /// The step is outside the JNR rule's (0 < dt ≤ 0.05 s).
    JnrStep(f64),
}

impl core::fmt::Display for StandardsError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            Self::Lowpass(e) => write!(f, "EN 14363 filter: {e}"),
            Self::JnrStep(dt) => write!(
                f,
                "JNR duration rule: a step of {dt} s is out of range (0 < dt <= 0.05 s)"
            ),
        }
    }
}

impl StandardsConfig {
    /// The standards at engine step `dt` \[s\].
    pub fn new(dt: f64) -> Result<Self, StandardsError> {
        Ok(Self {
            lowpass: Lowpass::new(EN14363_CUTOFF_HZ, dt).map_err(StandardsError::Lowpass)?,
            window: TrackWindow::en14363(),
            jnr: JnrRule::new(dt).ok_or(StandardsError::JnrStep(dt))?,
        })
    }
}

/// One value of kind `T` for each of the five standard forms, in the
/// order (Y/Q)₂ₘ, (ΣY)₂ₘ / (ΣY)_lim, the JNR index, ΔQ/Q₀ and O on the
/// 20 Hz wheel loads (that of the last five limit names): a wheelset's
/// indicators, their peaks and their limits are each one of these.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StandardForms<T> {
    /// (Y/Q)₂ₘ (EN 14363): of a wheel, the larger of the two.
    pub derailment: T,
    /// |(ΣY)₂ₘ| / (ΣY)_lim (EN 14363).
    pub lateral_force_ratio: T,
    /// The JNR index (1: the duration rule's limit): of a wheel, the
    /// larger of the two.
    pub jnr: T,
    /// ΔQ/Q₀ on the 20 Hz wheel loads.
    pub unloading: T,
    /// The offload factor on the 20 Hz wheel loads.
    pub offload: T,
}

impl<T: Copy> StandardForms<T> {
    /// The same value for every form.
    pub const fn splat(v: T) -> Self {
        Self {
            derailment: v,
            lateral_force_ratio: v,
            jnr: v,
            unloading: v,
            offload: v,
        }
    }

    /// The five values in their order.
    pub fn to_array(&self) -> [T; 5] {
        [
            self.derailment,
            self.lateral_force_ratio,
            self.jnr,
            self.unloading,
            self.offload,
        ]
    }

    /// The five values in their order, to change in place.
    pub fn each_mut(&mut self) -> [&mut T; 5] {
        [
            &mut self.derailment,
            &mut self.lateral_force_ratio,
            &mut self.jnr,
            &mut self.unloading,
            &mut self.offload,
        ]
    }
}

/// The standard indicators of one wheelset at a step.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StandardIndicators {
    /// The five forms' values.
    pub forms: StandardForms<f64>,
    /// The train ran no distance this step: the 2 m means are those of the
    /// window where it stopped.
    pub window_held: bool,
}

/// One wheelset's running state of the standard forms.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelsetStandards {
    lateral: [LowpassState; 2],
    vertical: [LowpassState; 2],
    ratio_mean: [TrackMean; 2],
    axle_mean: TrackMean,
    jnr: [JnrJudge; 2],
}

impl WheelsetStandards {
    /// Takes the step's forces `f`, over the distance `ds` the train ran in
    /// it \[m\] (0 at rest: the 2 m windows hold). Forces that are not
    /// finite leave the filters, windows and queues as they were (they would
    /// poison the filters' memory for good) and give NaN for every
    /// indicator, which the peaks keep as saturated and report as a fault.
    pub fn push(
        &mut self,
        cfg: &StandardsConfig,
        statics: &WheelsetStatics,
        f: &WheelForces,
        ds: f64,
    ) -> StandardIndicators {
        if !f.lateral.iter().chain(&f.vertical).all(|v| v.is_finite()) {
            return StandardIndicators {
                forms: StandardForms::splat(f64::NAN),
                window_held: false,
            };
        }
        let lp = &cfg.lowpass;
        let mut out = StandardIndicators::default();
        let mut filtered = [[0.0; 2]; 2];
        for w in 0..2 {
            let (Some(yl), Some(ql), Some(y), Some(q)) = (
                self.lateral.get_mut(w),
                self.vertical.get_mut(w),
                f.lateral.get(w),
                f.vertical.get(w),
            ) else {
                continue;
            };
            let (yf, qf) = (lp.run(yl, *y), lp.run(ql, *q));
            if let Some(slot) = filtered.get_mut(w) {
                *slot = [yf, qf];
            }
            if let Some(mean) = self.ratio_mean.get_mut(w) {
                out.forms.derailment =
                    out.forms
                        .derailment
                        .max(mean.push(&cfg.window, wheel_ratio(yf, qf), ds));
                out.window_held |= mean.held();
            }
            if let Some(judge) = self.jnr.get_mut(w) {
                out.forms.jnr = out.forms.jnr.max(judge.push(&cfg.jnr, wheel_ratio(*y, *q)));
            }
        }
        let [[yl, ql], [yr, qr]] = filtered;
        // ΣY = Y_r − Y_l in the flange-side convention (each wheel's Y points
        // to the track centre), and the filter is linear, its steady start
        // included: the filtered ΣY is the difference of the filtered Y's.
        let sum_y = self.axle_mean.push(&cfg.window, yr - yl, ds);
        out.window_held |= self.axle_mean.held();
        out.forms.lateral_force_ratio = sum_y.abs() * statics.inv_h_lim();
        out.forms.unloading = statics.unloading([ql, qr]);
        out.forms.offload = statics.offload([ql, qr]);
        out
    }
}

#[cfg(test)]
mod tests {
    #![allow(clippy::unwrap_used)]
    use super::*;

    fn statics() -> WheelsetStatics {
        WheelsetStatics::new(140e3, 0.7465)
    }

    /// Steady forces (a linked wheelset under a constant H): every standard
    /// form is its instantaneous value, from the first step (the filters
    /// and windows start steady): (Y/Q)₂ₘ = H/Q_flange, (ΣY)₂ₘ = H/H_lim,
    /// J = (H/Q)/0.8 once 50 ms have passed, U and O of the loads.
    #[test]
    fn steady_forces_give_the_instantaneous_values() {
        let cfg = StandardsConfig::new(1e-3).unwrap();
        let st = statics();
        let r = [20e3, 140e3, 2.0 * 0.7465 * 10e3];
        let f = WheelForces::linked(r, &st);
        let mut w = WheelsetStandards::default();
        let mut last = StandardIndicators::default();
        for _ in 0..100 {
            last = w.push(&cfg, &st, &f, 0.0833);
        }
        let [ql, qr] = f.vertical;
        let close = |a: f64, b: f64| (a / b - 1.0).abs() < 1e-9;
        assert!(close(last.forms.derailment, 20e3 / qr), "{last:?}");
        assert!(
            close(last.forms.lateral_force_ratio, 20e3 * st.inv_h_lim()),
            "{last:?}"
        );
        assert!(
            (last.forms.jnr / (20e3 / qr / 0.8) - 1.0).abs() < 1e-6,
            "{last:?}"
        );
        assert!(close(last.forms.unloading, st.unloading([ql, qr])));
        assert!(close(last.forms.offload, st.offload([ql, qr])));
    }

    /// A non-finite force gives NaN indicators (saturated and faulted by
    /// the peaks) and leaves the memory as it was: the next finite step
    /// reads as if it had not happened.
    #[test]
    fn a_non_finite_force_does_not_poison_the_memory() {
        let cfg = StandardsConfig::new(1e-3).unwrap();
        let st = statics();
        let f = WheelForces::linked([10e3, 140e3, 0.0], &st);
        let (mut clean, mut hit) = (WheelsetStandards::default(), WheelsetStandards::default());
        for _ in 0..10 {
            clean.push(&cfg, &st, &f, 0.05);
            hit.push(&cfg, &st, &f, 0.05);
        }
        let bad = WheelForces {
            lateral: [f64::NAN, 0.0],
            ..f
        };
        let out = hit.push(&cfg, &st, &bad, 0.05);
        assert!(out.forms.derailment.is_nan() && out.forms.jnr.is_nan());
        assert_eq!(hit, clean);
    }
}
