//! Mode shapes along the track (docs/engine.md) for the model package.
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
//! Stations: one table segment per girder element, with a station at each
//! end of the element. Inside an element the FE shape is one polynomial (cubic
//! bending, linear torsion), so the core's cubic Hermite step on (φ, φ')
//! reproduces φ and φ' of the full model exactly, and the linear step on φ''
//! reproduces its curvature, on both sides of every element node, where the
//! FE slope of the torsion and the curvature jump. Station spacing is thus
//! the element length (2 m by default; 1 m for yang-yau-beam). On curves
//! ξ(s) and e(s) are not linear in s; the resulting interpolation error is
//! measured in the tests (package.rs).

use nalgebra::{Matrix3, Vector3};

use super::element::{interpolate, local_axes};
use super::modal::Mode;
use super::BridgeModel;

/// One table segment (a girder element).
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
    /// One segment per girder element.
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
            q[6 * k..6 * k + 6]
                .copy_from_slice(&self.assembled.dofs.node_values(*node, shape.as_slice()));
        }
        q
    }

    /// Span holding s (the later one at a joint) and the chord coordinate.
    pub fn span_at(&self, s: f64) -> Option<usize> {
        let spans = &self.frame.spans;
        let last = spans.len().checked_sub(1)?;
        (s >= 0.0 && s <= spans[last].s_end)
            .then(|| spans.iter().rposition(|c| c.s_start <= s).unwrap_or(0))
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
        let member = self.frame.spans[span].members[element];
        self.track_values(span, member, s, &self.member_dofs(member, &mode.shape))
    }

    /// The linear map from the 12 global DOFs of girder element `element` of
    /// `span` (node a's six, then node b's) to the nine track values at s (the
    /// FE shape functions with the rigid offset to the rail; what the full
    /// model links each wheelset with). Returns the member index and the nine
    /// rows.
    pub fn element_kinematics(
        &self,
        span: usize,
        element: usize,
        s: f64,
    ) -> (usize, [[f64; 12]; 9]) {
        let member = self.frame.spans[span].members[element];
        let mut rows = [[0.0; 12]; 9];
        for k in 0..12 {
            let mut unit = [0.0; 12];
            unit[k] = 1.0;
            for (row, v) in rows
                .iter_mut()
                .zip(self.track_values(span, member, s, &unit))
            {
                row[k] = v;
            }
        }
        (member, rows)
    }

    /// The nine track values at s for girder member `member` of `span` with
    /// global end DOFs `g` (linear in g).
    pub(crate) fn track_values(
        &self,
        span: usize,
        member: usize,
        s: f64,
        g: &[f64; 12],
    ) -> [f64; 9] {
        let chord = &self.frame.spans[span];
        let [na, nb] = self.frame.members[member].nodes;
        let (pa, pb) = (self.frame.nodes[na].position, self.frame.nodes[nb].position);
        let axes: Matrix3<f64> = local_axes(pa, pb);
        let l = (pb - pa).norm();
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

    /// Girder element of `span` under s (the last one past its end).
    pub fn element_at(&self, span: usize, s: f64) -> usize {
        let chord = &self.frame.spans[span];
        let n_el = chord.members.len();
        let xi = (self.frame.alignment.position(s) - chord.a).dot(&chord.axis());
        ((xi / chord.length() * n_el as f64).max(0.0) as usize).min(n_el - 1)
    }

    /// Shape values at s on `span`, from the element under s.
    pub fn shape_at(&self, mode: &Mode, span: usize, s: f64) -> [f64; 9] {
        self.shape_on_element(mode, span, self.element_at(span, s), s)
    }

    /// Track position s on `span` whose projection on the chord lies at chord
    /// coordinate ξ (Newton on ξ(s) = (P(s) − A)·t_c, ξ' = t_s·t_c; exact in one
    /// step on straight track).
    fn s_at_chord(&self, span: usize, xi: f64) -> f64 {
        let chord = &self.frame.spans[span];
        let al = &self.frame.alignment;
        let t_c = chord.axis();
        let mut s = chord.s_start + xi / chord.length() * (chord.s_end - chord.s_start);
        for _ in 0..8 {
            let f = (al.position(s) - chord.a).dot(&t_c) - xi;
            s -= f / al.tangent(s).dot(&t_c);
        }
        s.clamp(chord.s_start, chord.s_end)
    }

    /// Tables for the given modes.
    pub fn track_tables(&self, modes: &[Mode]) -> TrackTables {
        self.track_tables_with(modes.len(), |span, element, s| {
            modes
                .iter()
                .map(|mode| self.shape_on_element(mode, span, element, s))
                .collect()
        })
    }

    /// Tables of `width` shapes per station, one segment per girder element
    /// with a station at each end; `values(span, element, s)` gives the
    /// `width` shapes at s evaluated on that element.
    pub fn track_tables_with(
        &self,
        width: usize,
        values: impl Fn(usize, usize, f64) -> Vec<[f64; 9]>,
    ) -> TrackTables {
        let cant = if self.frame.alignment.curvature == 0.0 {
            0.0
        } else {
            self.spec.alignment.cant
        };
        let mut tables = TrackTables {
            segments: Vec::new(),
            geometry: Vec::new(),
            values: Vec::new(),
            modes: width,
        };
        for (j, chord) in self.frame.spans.iter().enumerate() {
            let n_el = chord.members.len();
            let le = chord.length() / n_el as f64;
            for e in 0..n_el {
                let s0 = if e == 0 {
                    chord.s_start
                } else {
                    self.s_at_chord(j, le * e as f64)
                };
                let s1 = if e + 1 == n_el {
                    chord.s_end
                } else {
                    self.s_at_chord(j, le * (e + 1) as f64)
                };
                tables.segments.push(TableSegment {
                    s_start: s0,
                    spacing: s1 - s0,
                    first_station: tables.geometry.len(),
                    count: 2,
                });
                for s in [s0, s1] {
                    tables.geometry.push([
                        self.frame.alignment.curvature,
                        cant,
                        self.eccentricity(j, s),
                    ]);
                    let v = values(j, e, s);
                    debug_assert_eq!(v.len(), width);
                    tables.values.extend(v);
                }
            }
        }
        tables
    }
}
