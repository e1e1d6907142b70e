//! The core's contact law (`railquake_core::contact::law`) on a table built
//! from the bundled profiles, against closed forms: the static load, the
//! mirror symmetry of the two wheels and Kalker's linear creep.

use railquake_core::contact::{ContactLaw, WheelMotion};
use railquake_rom::contact::profile::{RailProfile, WheelProfile};
use railquake_rom::contact::table::{wheel_table, WheelTable};

const E_STAR: f64 = 2.1e11 / (2.0 * (1.0 - 0.09));

fn setup() -> (WheelTable, ContactLaw) {
    let wheel = WheelProfile::new(0.43, 0.05, 0.045, 70f64.to_radians(), 0.028).unwrap();
    let table = wheel_table(&wheel, &RailProfile::sixty_kg(), (E_STAR, 0.3), 0.03, 1e-4).unwrap();
    let law = ContactLaw {
        shear: 2.1e11 / 2.6,
        friction: 0.3,
        r0: table.header().centre_radius,
        b: 0.7465,
        min_speed: 1.0,
    };
    (table, law)
}

/// At its static interference a centred wheel rolling without slip
/// carries its load: vertical p0, no longitudinal force, and a lateral
/// force that the other wheel's mirrors (the normal's N sin γ inwards
/// and the conicity's spin creep).
#[test]
fn the_static_interference_carries_the_static_load() {
    let (table, law) = setup();
    let p0 = 70e3;
    let d0 = law.static_interference(&table, p0, 50.0);
    let mut lateral = 0.0;
    for side in [1.0, -1.0] {
        let f = law.wheel_force(
            &table,
            &WheelMotion {
                side,
                speed: 50.0,
                static_interference: d0,
                ..WheelMotion::default()
            },
        );
        assert!((f.vertical / p0 - 1.0).abs() < 1e-12, "{f:?}");
        assert!(f.longitudinal.abs() < 1e-9 * p0, "{f:?}");
        lateral += f.lateral;
    }
    assert!(lateral.abs() < 1e-9 * p0, "{lateral}");
}

/// Mirror symmetry: the right wheel in the mirrored motion (y, ψ and
/// their rates negated) feels the left wheel's forces mirrored in y
/// (lateral negated, vertical and longitudinal the same, so that the
/// yaw moment −σ b F_x flips), spin included.
#[test]
fn the_two_wheels_are_mirror_images() {
    let (table, law) = setup();
    let d0 = law.static_interference(&table, 70e3, 40.0);
    for (y, yd, w, wd, psi, psid) in [
        (0.004, 0.02, -1e-5, 1e-3, 2e-3, 0.01),
        (0.012, -0.05, 2e-5, -2e-3, -1e-3, 0.02),
    ] {
        let left = WheelMotion {
            side: 1.0,
            y: [y, yd],
            w: [w, wd],
            yaw: [psi, psid],
            speed: 40.0,
            static_interference: d0,
        };
        let right = WheelMotion {
            side: -1.0,
            y: [-y, -yd],
            yaw: [-psi, -psid],
            ..left
        };
        let (l, r) = (
            law.wheel_force(&table, &left),
            law.wheel_force(&table, &right),
        );
        let tol = 1e-9 * l.normal.max(1.0);
        assert!((l.lateral + r.lateral).abs() < tol, "{l:?} {r:?}");
        assert!((l.vertical - r.vertical).abs() < tol, "{l:?} {r:?}");
        assert!((l.longitudinal - r.longitudinal).abs() < tol, "{l:?} {r:?}");
    }
}

/// A small lateral creepage ξ on the tread adds Kalker's linear lateral
/// force −f₂₂ ξ cos γ, times the slope of Shen–Hedrick–Elkins at the
/// rolling wheel's own creep (the conicity's spin, β = |F|/μN):
/// 1 − 2β/3 + β²/9.
#[test]
fn small_lateral_creep_follows_kalker() {
    let (table, law) = setup();
    let p0 = 70e3;
    let d0 = law.static_interference(&table, p0, 50.0);
    let base = WheelMotion {
        side: 1.0,
        speed: 50.0,
        static_interference: d0,
        ..WheelMotion::default()
    };
    let xi = 1e-6;
    let moved = |sign: f64| WheelMotion {
        y: [0.0, sign * xi * 50.0 / table.centre().angle.cos()],
        ..base
    };
    // Central differences: the saturation's curvature cancels.
    let (f0, f1, fm) = (
        law.wheel_force(&table, &base),
        law.wheel_force(&table, &moved(1.0)),
        law.wheel_force(&table, &moved(-1.0)),
    );
    let c = table.centre();
    let n = f0.normal;
    let f22 = law.shear * c.area_unit * n.cbrt().powi(2) * c.kalker[1];
    let (sin, cos) = c.angle.sin_cos();
    let f23 = law.shear * (c.area_unit * n.cbrt().powi(2)).powf(1.5) * c.kalker[2];
    let beta = (f23 * sin / law.r0) / (law.friction * n);
    let slope = 1.0 - 2.0 * beta / 3.0 + beta * beta / 9.0;
    let expected = -f22 * xi * cos * slope;
    let got = 0.5 * (f1.lateral - fm.lateral);
    assert!(
        (got / expected - 1.0).abs() < 1e-6,
        "{got} against {expected}"
    );
}
