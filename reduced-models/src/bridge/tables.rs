//! Mode shapes along the track (DESIGN §3.3) for the model package.
//!
//! At track position s on span j the track centre at rail-head level lies at
//! r(s) = e(s) n_c + h_r Z from the girder shear centre, where n_c is the
//! chord's left normal and e(s) = (P(s) − A)·n_c the eccentricity. With the
//! girder's displacement U and rotation Θ interpolated by the element's shape
//! functions at the chord coordinate ξ(s) = (P(s) − A)·t_c, that point moves
//! by D = U + Θ × r, and
//!   φ_y = D·n_s (lateral, track normal), φ_z = D·Z (vertical), φ_θ = Θ·t_s (roll).
//! First and second derivatives along s follow by the chain rule with
//! ξ' = t_s·t_c, ξ'' = κ n_s·t_c, e' = t_s·n_c, e'' = κ n_s·n_c,
//! t_s' = κ n_s, n_s' = −κ t_s (κ = 1/R). For straight track ξ = s and e, r
//! are constant.
//!
//! Station spacing: every span carries stations at its element nodes and
//! element midpoints (2·n_el + 1 stations, 1 m for the 2 m default element).
//! Inside each station interval the shape on a straight girder is one cubic,
//! so the core's cubic Hermite interpolation reproduces φ and φ' exactly; φ''
//! is linear inside an element and stored at element nodes as the mean of the
//! two one-sided values. On curves ξ(s) and e(s) are not linear in s; the
//! resulting interpolation error is measured in the tests (below 1e-6 of the
//! mode's largest value on xia-miandian).

use nalgebra::{Matrix3, Vector3};

use super::element::{interpolate, local_axes};
use super::modal::Mode;
use super::BridgeModel;

/// One table segment (a span).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TableSegment {
    /// s of the first station \[m\].
    pub s_start: f64,
    /// Station spacing \[m\].
    pub spacing: f64,
    /// Index of the first station.
    pub first_station: usize,
    /// Station count.
    pub count: usize,
}

/// The track tables of a package.
#[derive(Clone, Debug)]
pub struct TrackTables {
    /// One segment per span.
    pub segments: Vec<TableSegment>,
    /// Per station: curvature \[1/m\], cant \[m\], eccentricity \[m\].
    pub geometry: Vec<[f64; 3]>,
    /// Per station, per mode: φ_y φ_y' φ_y'' φ_z φ_z' φ_z'' φ_θ φ_θ' φ_θ''.
    pub values: Vec<[f64; 9]>,
    /// Modes per station.
    pub modes: usize,
}

impl BridgeModel {
    /// Global displacement/rotation DOFs of a member's two nodes for a mode.
    fn member_dofs(&self, member: usize, shape: &nalgebra::DVector<f64>) -> [f64; 12] {
        let mut q = [0.0; 12];
        for (k, node) in self.frame.members[member].nodes.iter().enumerate() {
            q[6 * k..6 * k + 6].copy_from_slice(&self.assembled.dofs.node_values(*node, shape.as_slice()));
        }
        q
    }

    /// Span holding s (the later one at a joint) and the chord coordinate.
    pub fn span_at(&self, s: f64) -> Option<usize> {
        let spans = &self.frame.spans;
        let last = spans.len().checked_sub(1)?;
        (s >= 0.0 && s <= spans[last].s_end).then(|| spans.iter().rposition(|c| c.s_start <= s).unwrap_or(0))
    }

    /// Eccentricity e(s) of the track centre left of the girder chord \[m\].
    pub fn eccentricity(&self, span: usize, s: f64) -> f64 {
        let c = &self.frame.spans[span];
        let n_c = Vector3::z().cross(&c.axis());
        (self.frame.alignment.position(s) - c.a).dot(&n_c)
    }

    /// The nine shape values of `mode` at track position `s` on `span`,
    /// evaluated with the shape functions of girder element `element` of that
    /// span (extrapolated if s lies just outside it).
    pub fn shape_on_element(&self, mode: &Mode, span: usize, element: usize, s: f64) -> [f64; 9] {
        let chord = &self.frame.spans[span];
        let member = chord.members[element];
        let [na, nb] = self.frame.members[member].nodes;
        let (pa, pb) = (self.frame.nodes[na].position, self.frame.nodes[nb].position);
        let axes: Matrix3<f64> = local_axes(pa, pb);
        let l = (pb - pa).norm();
        let g = self.member_dofs(member, &mode.shape);
        let mut q = [0.0; 12];
        for b in 0..4 {
            let local = axes * Vector3::new(g[3 * b], g[3 * b + 1], g[3 * b + 2]);
            q[3 * b..3 * b + 3].copy_from_slice(local.as_slice());
        }
        let al = &self.frame.alignment;
        let kappa = al.curvature;
        let (t_c, n_c) = (chord.axis(), Vector3::z().cross(&chord.axis()));
        let (t_s, n_s) = (al.tangent(s), al.normal(s));
        let rel = al.position(s) - pa;
        let xi_local = rel.dot(&t_c);
        let d = interpolate(&q, l, xi_local / l);
        // Back to global axes: v_global = axesᵀ v_local.
        let to_global = |v: [f64; 3]| axes.transpose() * Vector3::from(v);
        let u = [0, 1, 2].map(|k| to_global([d[k][0], d[k][1], d[k][2]]));
        let th = [0, 1, 2].map(|k| to_global([d[k][3], d[k][4], d[k][5]]));
        let (dxi, ddxi) = (t_s.dot(&t_c), kappa * n_s.dot(&t_c));
        let chain = |f: [Vector3<f64>; 3]| [f[0], f[1] * dxi, f[2] * dxi * dxi + f[1] * ddxi];
        let (u, th) = (chain(u), chain(th));
        let e = (al.position(s) - chord.a).dot(&n_c);
        let (de, dde) = (t_s.dot(&n_c), kappa * n_s.dot(&n_c));
        let h = self.frame.rail_height;
        let r = [n_c * e + Vector3::z() * h, n_c * de, n_c * dde];
        let dd = [
            u[0] + th[0].cross(&r[0]),
            u[1] + th[1].cross(&r[0]) + th[0].cross(&r[1]),
            u[2] + th[2].cross(&r[0]) + th[1].cross(&r[1]) * 2.0 + th[0].cross(&r[2]),
        ];
        let z = Vector3::z();
        [
            dd[0].dot(&n_s),
            dd[1].dot(&n_s) - kappa * dd[0].dot(&t_s),
            dd[2].dot(&n_s) - 2.0 * kappa * dd[1].dot(&t_s) - kappa * kappa * dd[0].dot(&n_s),
            dd[0].dot(&z),
            dd[1].dot(&z),
            dd[2].dot(&z),
            th[0].dot(&t_s),
            th[1].dot(&t_s) + kappa * th[0].dot(&n_s),
            th[2].dot(&t_s) + 2.0 * kappa * th[1].dot(&n_s) - kappa * kappa * th[0].dot(&t_s),
        ]
    }

    /// Element of `span` under s and, if s sits on an interior element node,
    /// the element on the other side.
    fn elements_at(&self, span: usize, s: f64) -> (usize, Option<usize>) {
        let chord = &self.frame.spans[span];
        let n_el = chord.members.len();
        let xi = (self.frame.alignment.position(s) - chord.a).dot(&chord.axis());
        let x = xi / chord.length() * n_el as f64;
        let k = x.round();
        if (x - k).abs() < 1e-9 && k >= 1.0 && (k as usize) < n_el {
            (k as usize - 1, Some(k as usize))
        } else {
            ((x.max(0.0) as usize).min(n_el - 1), None)
        }
    }

    /// Shape values at s on `span`, averaging the two sides at element nodes.
    pub fn shape_at(&self, mode: &Mode, span: usize, s: f64) -> [f64; 9] {
        match self.elements_at(span, s) {
            (e, None) => self.shape_on_element(mode, span, e, s),
            (left, Some(right)) => {
                let a = self.shape_on_element(mode, span, left, s);
                let b = self.shape_on_element(mode, span, right, s);
                std::array::from_fn(|i| 0.5 * (a[i] + b[i]))
            }
        }
    }

    /// Tables for the given modes.
    pub fn track_tables(&self, modes: &[Mode]) -> TrackTables {
        let cant = if self.frame.alignment.curvature == 0.0 {
            0.0
        } else {
            self.spec.alignment.cant
        };
        let mut tables = TrackTables {
            segments: Vec::new(),
            geometry: Vec::new(),
            values: Vec::new(),
            modes: modes.len(),
        };
        for (j, chord) in self.frame.spans.iter().enumerate() {
            let count = 2 * chord.members.len() + 1;
            let spacing = (chord.s_end - chord.s_start) / (count - 1) as f64;
            tables.segments.push(TableSegment {
                s_start: chord.s_start,
                spacing,
                first_station: tables.geometry.len(),
                count,
            });
            for i in 0..count {
                let s = if i + 1 == count { chord.s_end } else { chord.s_start + spacing * i as f64 };
                tables.geometry.push([self.frame.alignment.curvature, cant, self.eccentricity(j, s)]);
                for mode in modes {
                    tables.values.push(self.shape_at(mode, j, s));
                }
            }
        }
        tables
    }
}
