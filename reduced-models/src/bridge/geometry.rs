//! Plan geometry of the track: a straight line or a circular arc of constant
//! curvature κ = 1/R (positive to the left), starting at the origin heading
//! along global +X, with z = 0 at the girder shear centre.

use nalgebra::Vector3;

/// Track centreline in plan.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Alignment {
    /// Curvature κ = 1/R \[1/m\]; 0 for straight track.
    pub curvature: f64,
}

impl Alignment {
    /// Heading ψ(s) = κ s \[rad\] from global X.
    pub fn heading(&self, s: f64) -> f64 {
        self.curvature * s
    }

    /// Plan position of the track centre at arc length s.
    pub fn position(&self, s: f64) -> Vector3<f64> {
        let k = self.curvature;
        if k == 0.0 {
            return Vector3::new(s, 0.0, 0.0);
        }
        let psi = k * s;
        Vector3::new(psi.sin() / k, (1.0 - psi.cos()) / k, 0.0)
    }

    /// Unit tangent t(s).
    pub fn tangent(&self, s: f64) -> Vector3<f64> {
        let psi = self.heading(s);
        Vector3::new(psi.cos(), psi.sin(), 0.0)
    }

    /// Unit normal to the left n(s) = Z × t.
    pub fn normal(&self, s: f64) -> Vector3<f64> {
        let psi = self.heading(s);
        Vector3::new(-psi.sin(), psi.cos(), 0.0)
    }

    /// Sagitta of an arc of length `len`: the distance between the arc's
    /// midpoint and its chord, R(1 − cos(len / 2R)), signed like R.
    pub fn sagitta(&self, len: f64) -> f64 {
        let k = self.curvature;
        if k == 0.0 {
            0.0
        } else {
            (1.0 - (0.5 * len * k).cos()) / k
        }
    }
}

#[cfg(test)]
mod tests {
    use super::Alignment;

    /// Position differentiates to the tangent, and the tangent to κ n.
    #[test]
    fn derivatives_follow_the_frenet_relations() {
        let a = Alignment {
            curvature: 1.0 / 450.0,
        };
        let (s, h) = (57.0, 1e-4);
        let dp = (a.position(s + h) - a.position(s - h)) / (2.0 * h);
        assert!((dp - a.tangent(s)).norm() < 1e-9);
        let dt = (a.tangent(s + h) - a.tangent(s - h)) / (2.0 * h);
        assert!((dt - a.normal(s) * a.curvature).norm() < 1e-10);
    }

    /// The sagitta is the distance from the chord to the arc's midpoint.
    #[test]
    fn sagitta_is_the_chord_to_arc_distance() {
        let a = Alignment {
            curvature: -1.0 / 300.0,
        };
        let len = 40.0;
        let (p0, p1, pm) = (a.position(0.0), a.position(len), a.position(0.5 * len));
        let mid = (p0 + p1) * 0.5;
        let along_normal = (pm - mid).dot(&a.normal(0.5 * len));
        assert!(
            (along_normal + a.sagitta(len)).abs() < 1e-10,
            "{along_normal} {}",
            a.sagitta(len)
        );
    }
}
