//! Wheel–rail safety indicators (README, "The core engine") from the rail reaction on one
//! wheelset, R = (H, N, M_θ) in its [y, z, θ] DOFs at rail level, with contact
//! half-spacing b:
//!
//! - wheel loads P_l = N/2 + M_θ/(2b), P_r = N/2 − M_θ/(2b);
//! - derailment factor D = |H| / P_f, with P_f the load of the wheel whose
//!   flange takes H (H > 0 pushes the wheelset to +y, i.e. left, so the right
//!   wheel's flange bears it: P_f = P_r; H < 0: P_f = P_l);
//! - offload factor O = |P_l − P_r| / (P_l + P_r);
//! - wheel unloading rate U = (P₀ − min(P_l, P_r)) / P₀, P₀ the static wheel
//!   load;
//! - lateral axle force ratio |H| / H_lim, H_lim = 10 kN + P_axle/3
//!   (Prud'homme, P_axle the static axle load in N).
//!
//! Contact loss (P_f ≤ 0, or a wheel at or below zero load for O): flagged, and
//! D and O saturate at [`SATURATED`] and 1 — never a division by a
//! non-positive load, never NaN.

/// Value D, O and U take when the load that divides is gone.
pub const SATURATED: f64 = 10.0;

/// Indicators of one wheelset at one instant.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelsetIndicators {
    /// Derailment factor D.
    pub derailment: f64,
    /// Offload factor O.
    pub offload: f64,
    /// Wheel unloading rate U.
    pub unloading: f64,
    /// |H| / H_lim.
    pub lateral_force_ratio: f64,
    /// Left and right wheel loads \[N\].
    pub wheel_loads: [f64; 2],
    /// The flange that takes H bears a non-positive load, or a wheel lifted.
    pub contact_loss: bool,
    /// H > 0: the right wheel's flange bears H.
    pub flange_right: bool,
}

/// The static quantities of one wheelset the indicators divide by, computed
/// once: 1/(2b), P₀ = P_axle/2, 1/P₀ and 1/H_lim.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelsetStatics {
    inv_2b: f64,
    p0: f64,
    inv_p0: f64,
    inv_h_lim: f64,
}

impl WheelsetStatics {
    /// From the static vertical axle load `static_axle` (N) and the contact
    /// half-spacing `b` (m, > 0).
    pub fn new(static_axle: f64, b: f64) -> Self {
        let p0 = 0.5 * static_axle;
        Self {
            inv_2b: 1.0 / (2.0 * b),
            p0,
            inv_p0: if p0 > 0.0 { 1.0 / p0 } else { 0.0 },
            inv_h_lim: 1.0 / (10e3 + static_axle / 3.0),
        }
    }
}

/// Computes the indicators from R = [H, N, M_θ] and the wheelset's statics.
pub fn wheelset_indicators(r: [f64; 3], statics: &WheelsetStatics) -> WheelsetIndicators {
    let [h, n, m] = r;
    let half_moment = m * statics.inv_2b;
    let (pl, pr) = (0.5 * n + half_moment, 0.5 * n - half_moment);
    let flange_right = h > 0.0;
    let pf = if flange_right { pr } else { pl };
    let lifted = pl <= 0.0 || pr <= 0.0;
    let contact_loss = pf <= 0.0 || lifted;
    let derailment = if pf > 0.0 {
        (h.abs() / pf).min(SATURATED)
    } else {
        SATURATED
    };
    let offload = if lifted {
        1.0
    } else {
        (pl - pr).abs() / (pl + pr)
    };
    let unloading = ((statics.p0 - pl.min(pr)) * statics.inv_p0).clamp(-SATURATED, SATURATED);
    WheelsetIndicators {
        derailment,
        offload,
        unloading,
        lateral_force_ratio: h.abs() * statics.inv_h_lim,
        wheel_loads: [pl, pr],
        contact_loss,
        flange_right,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn static_load_gives_zero_indicators() {
        let w = wheelset_indicators([0.0, 140e3, 0.0], &WheelsetStatics::new(140e3, 0.7465));
        assert_eq!((w.derailment, w.offload, w.unloading), (0.0, 0.0, 0.0));
        assert!(!w.contact_loss);
    }

    #[test]
    fn hand_values() {
        // H = 30 kN to the left, roll moment unloading the right wheel by 20 kN.
        let b = 0.75;
        let w = wheelset_indicators(
            [30e3, 140e3, 2.0 * b * 20e3],
            &WheelsetStatics::new(140e3, b),
        );
        assert_eq!(w.wheel_loads, [90e3, 50e3]);
        assert!((w.derailment - 30e3 / 50e3).abs() < 1e-15);
        assert!((w.offload - 40e3 / 140e3).abs() < 1e-15);
        assert!((w.unloading - 20e3 / 70e3).abs() < 1e-15);
        assert!((w.lateral_force_ratio - 30e3 / (10e3 + 140e3 / 3.0)).abs() < 1e-15);
    }

    #[test]
    fn contact_loss_saturates_without_nan() {
        for r in [
            [5e3, 0.0, 0.0],
            [5e3, -1e3, 0.0],
            [-5e3, 100e3, 200e3],
            [0.0, 0.0, 0.0],
        ] {
            let w = wheelset_indicators(r, &WheelsetStatics::new(140e3, 0.7465));
            assert!(w.contact_loss, "{r:?}");
            assert!(w.derailment.is_finite() && w.offload.is_finite() && w.unloading.is_finite());
            assert!(w.derailment <= SATURATED && w.offload <= 1.0);
        }
    }
}
