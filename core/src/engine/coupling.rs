//! One coupled pass over the train: the wheelsets' motion linked to the
//! deck for trial bridge coordinates, the cars' rail forces, and those
//! forces on the bridge (docs/engine.md, "linked wheel–rail kinematics").
//!
//! A wheelset's shape columns are the first n modal coordinates of a global
//! basis, or, in a local basis, the reduced coordinates its segment's column
//! list names: vectors are gathered into those columns before the products
//! and forces scattered back through them.

use super::model::{BridgeBasis, EngineModel};
use super::state::WheelsetStep;
use super::vehicle::CarState;
use super::wheelset::{self, TablePosition};
use super::{MAX_CARS, MAX_WHEELSETS};
use crate::bounded::{head, head_mut, nth};
use crate::package::format::capacity::{MAX_LOCAL_COLUMNS, MAX_MODES};
use crate::package::format::LOCAL_PADDING;
use crate::package::TrackInput;

/// Scratch for one gathered vector (the wider of the two bases' rows).
pub(super) const COLUMNS: usize = MAX_MODES;
/// Scratch for one gathered vector.
pub(super) type Columns = [f64; COLUMNS];
const _: () = assert!(MAX_LOCAL_COLUMNS <= MAX_MODES);

/// The coordinates behind segment `segment`'s shape columns, or `None` for
/// a global basis (whose columns are the modes themselves).
fn column_list<'a>(model: &EngineModel<'a>, segment: usize) -> Option<&'a [u8]> {
    match &model.bridge {
        BridgeBasis::Modal(_) => None,
        BridgeBasis::Local(l) => l.view.segment_columns(segment),
    }
}

/// Trial bridge coordinates of a coupled pass: `base`, plus `delta` when
/// given (the local step's x_n + Δx, never formed as a whole).
#[derive(Clone, Copy)]
pub(super) struct Trial<'v> {
    pub(super) base: &'v [f64],
    pub(super) delta: Option<&'v [f64]>,
}

impl<'v> Trial<'v> {
    /// Coordinates `v` as they are.
    pub(super) fn of(v: &'v [f64]) -> Self {
        Self {
            base: v,
            delta: None,
        }
    }

    fn at(&self, c: usize) -> f64 {
        nth(self.base, c)
            // No delta: the base alone.
            + self.delta.map_or(0.0, |d| nth(d, c))
    }
}

/// The local basis's kernel table of `at`'s segment (`None` for a global
/// basis, whose wheelsets read the Shapes section's rows).
fn kernel_of<'a>(model: &EngineModel<'a>, at: &TablePosition) -> Option<&'a [u8]> {
    match &model.bridge {
        BridgeBasis::Modal(_) => None,
        BridgeBasis::Local(l) => l.view.segment_kernel(at.segment),
    }
}

/// `v` as the shape columns of `at`'s segment see it: its first n entries
/// for a global basis, gathered into `buf` for a local one.
pub(super) fn gather<'v>(
    model: &EngineModel<'_>,
    at: &TablePosition,
    v: Trial<'v>,
    buf: &'v mut Columns,
) -> &'v [f64] {
    if v.delta.is_none() && column_list(model, at.segment).is_none() {
        return head(v.base, model.bridge.coordinates());
    }
    gather_with(model, at, buf, |c| v.at(c))
}

/// f += Φ_wᵀ r for a wheelset force r (y, z, θ) at `at`.
pub(super) fn scatter(model: &EngineModel<'_>, at: &TablePosition, r: [f64; 3], f: &mut [f64]) {
    match column_list(model, at.segment) {
        None => {
            let n = model.bridge.coordinates();
            wheelset::scatter(&model.wheel_shapes, at, r, head_mut(f, n));
        }
        Some(cols) => {
            let list = cols.as_chunks::<4>().0;
            let mut local = [0.0; MAX_LOCAL_COLUMNS];
            let w = list.len().min(MAX_LOCAL_COLUMNS);
            let f_cols = head_mut(&mut local, w);
            match kernel_of(model, at) {
                Some(kernel) => wheelset::kernel_scatter(kernel, at, r, f_cols),
                None => wheelset::scatter(&model.wheel_shapes, at, r, f_cols),
            }
            for (c, v) in list.iter().zip(local) {
                let c = u32::from_le_bytes(*c);
                if let Some(slot) = f.get_mut(c as usize) {
                    *slot += v;
                }
            }
        }
    }
}

/// The step's Newmark predictors b1 = a1 x + ẋ, b0 = a0 x + a2 ẋ + ẍ.
#[derive(Clone, Copy)]
pub(super) enum Predictors<'s> {
    /// Given for every coordinate.
    Arrays { b1: &'s [f64], b0: &'s [f64] },
    /// Formed from the state at t_n where a wheelset reads them.
    Newmark {
        x: &'s [f64],
        xd: &'s [f64],
        xdd: &'s [f64],
    },
}

/// Values of coordinate function `value` behind `at`'s shape columns, into
/// `buf` (the first n coordinates for a global basis).
fn gather_with<'v>(
    model: &EngineModel<'_>,
    at: &TablePosition,
    buf: &'v mut Columns,
    value: impl Fn(usize) -> f64,
) -> &'v [f64] {
    match column_list(model, at.segment) {
        None => {
            let n = model.bridge.coordinates().min(buf.len());
            for (c, slot) in buf.iter_mut().enumerate().take(n) {
                *slot = value(c);
            }
            head(buf.as_slice(), n)
        }
        Some(cols) => {
            let list = cols.as_chunks::<4>().0;
            for (slot, c) in buf.iter_mut().zip(list) {
                let c = u32::from_le_bytes(*c);
                *slot = if c == LOCAL_PADDING {
                    0.0
                } else {
                    value(c as usize)
                };
            }
            head(buf.as_slice(), list.len())
        }
    }
}

impl<'s> Predictors<'s> {
    /// b1 and b0 behind `at`'s shape columns.
    fn gather<'v>(
        &self,
        model: &EngineModel<'_>,
        at: &TablePosition,
        buf1: &'v mut Columns,
        buf0: &'v mut Columns,
    ) -> (&'v [f64], &'v [f64])
    where
        's: 'v,
    {
        let nm = model.nm;
        match *self {
            Self::Arrays { b1, b0 } => (
                gather(model, at, Trial::of(b1), buf1),
                gather(model, at, Trial::of(b0), buf0),
            ),
            Self::Newmark { x, xd, xdd } => (
                gather_with(model, at, buf1, |c| nm.b1(nth(x, c), nth(xd, c))),
                gather_with(model, at, buf0, |c| {
                    nm.b0(nth(x, c), nth(xd, c), nth(xdd, c))
                }),
            ),
        }
    }
}

/// The train's side of a coupled pass.
pub(super) struct Pass<'m, 's, 'a> {
    pub(super) model: &'m EngineModel<'a>,
    pub(super) cars: &'s mut [CarState; MAX_CARS],
    pub(super) ws: &'s mut [WheelsetStep; MAX_WHEELSETS],
    /// The step's predictors b1, b0.
    pub(super) predictors: Predictors<'s>,
    pub(super) speed: f64,
    pub(super) accel: f64,
}

impl Pass<'_, '_, '_> {
    /// Rail forces of car c with its wheelsets linked to the deck at trial
    /// coordinates `x` (`None`: on rigid track, moving only with the rail's
    /// own irregularities and hunting).
    pub(super) fn car_forces(&mut self, c: usize, x: Option<Trial<'_>>) {
        self.rail_motion(c, x);
        if let (Some((_, ty)), Some(car)) = (self.model.car(c), self.cars.get_mut(c)) {
            ty.rail_forces(car);
        }
    }

    /// The rails' motion under car c's wheelsets at t_n+1 into its u, u̇,
    /// ü, for trial coordinates `x` (`None`: rigid track): u = Φx + track,
    /// u̇ and ü by the convective derivatives with Newmark's q̇ = a1 q − b1,
    /// q̈ = a0 q − b0. A linked wheelset moves so; a free one rides on it.
    pub(super) fn rail_motion(&mut self, c: usize, x: Option<Trial<'_>>) {
        let model = self.model;
        let Some((layout, ty)) = model.car(c) else {
            return;
        };
        let Some(car) = self.cars.get_mut(c) else {
            return;
        };
        let (a0, a1) = (model.nm.a0, model.nm.a1);
        let (speed, accel) = (self.speed, self.accel);
        // Gather buffers, once per car (zeroing them is not free).
        let (mut buf, mut buf1, mut buf0) = ([0.0; COLUMNS], [0.0; COLUMNS], [0.0; COLUMNS]);
        for j in 0..ty.nt {
            let Some(step) = self.ws.get_mut(layout.first_ws + j) else {
                continue;
            };
            // The rail's own motion: irregularities and hunting (d/dt = V d/ds).
            let track = if model.track_input {
                model.pkg.track_input(step.s, ty.b)
            } else {
                TrackInput::default()
            };
            for (comp, [v, d1, d2]) in [track.y, track.z, track.theta].into_iter().enumerate() {
                let k = 3 * j + comp;
                if let (Some(u), Some(ud), Some(udd)) =
                    (car.u.get_mut(k), car.ud.get_mut(k), car.udd.get_mut(k))
                {
                    *u = v;
                    *ud = speed * d1;
                    *udd = speed * speed * d2 + accel * d1;
                }
            }
            let (Some(at), Some(x)) = (step.at, x) else {
                continue;
            };
            let qs = gather(model, &at, x, &mut buf);
            let kernel = kernel_of(model, &at);
            let (p, constants) = match (step.constants, kernel) {
                (Some(k), None) => (wheelset::products(&model.wheel_shapes, &at, qs), k),
                (Some(k), Some(kernel)) => {
                    let [s] = wheelset::kernel_sums(kernel, [qs]);
                    (wheelset::kernel_products(&at, &s), k)
                }
                (None, kernel) => {
                    let (b1, b0) = self.predictors.gather(model, &at, &mut buf1, &mut buf0);
                    let (p, k) = match kernel {
                        None => {
                            wheelset::products_with_constants(&model.wheel_shapes, &at, qs, b1, b0)
                        }
                        Some(kernel) => {
                            let [s, s1, s0] = wheelset::kernel_sums(kernel, [qs, b1, b0]);
                            (
                                wheelset::kernel_products(&at, &s),
                                wheelset::kernel_constants(&at, &s1, &s0),
                            )
                        }
                    };
                    step.constants = Some(k);
                    (p, k)
                }
            };
            for (comp, ((&[p0, p1, p2], &[b1v, b1s]), &b0v)) in p
                .iter()
                .zip(constants.b1.iter())
                .zip(constants.b0.iter())
                .enumerate()
            {
                let k = 3 * j + comp;
                if let (Some(u), Some(ud), Some(udd)) =
                    (car.u.get_mut(k), car.ud.get_mut(k), car.udd.get_mut(k))
                {
                    *u += p0;
                    *ud += a1 * p0 - b1v + speed * p1;
                    *udd += a0 * p0 - b0v
                        + 2.0 * speed * (a1 * p1 - b1s)
                        + (speed * speed * p2 + accel * p1);
                }
            }
        }
    }

    /// Adds car c's wheelset forces on the bridge, Σ_w Φ_wᵀ R_w, to `force`.
    pub(super) fn scatter_car(&self, c: usize, force: &mut [f64]) {
        let Some((layout, ty)) = self.model.car(c) else {
            return;
        };
        let Some(car) = self.cars.get(c) else {
            return;
        };
        for j in 0..ty.nt {
            let Some(Some(at)) = self.ws.get(layout.first_ws + j).map(|w| w.at) else {
                continue;
            };
            let r = [
                nth(&car.r, 3 * j),
                nth(&car.r, 3 * j + 1),
                nth(&car.r, 3 * j + 2),
            ];
            scatter(self.model, &at, r, force);
        }
    }

    /// Rail forces of every car on the bridge at trial coordinates `x`, and
    /// their sum on the bridge into `force` (zeroed first, first `n` entries).
    pub(super) fn linked_forces(&mut self, x: Trial<'_>, force: &mut [f64]) {
        let n = self.model.bridge.coordinates();
        force.iter_mut().take(n).for_each(|f| *f = 0.0);
        for c in 0..self.model.n_cars() {
            if self.cars.get(c).is_some_and(|car| car.on_bridge) {
                self.car_forces(c, Some(x));
                self.scatter_car(c, force);
            }
        }
    }

    /// Cars off the bridge move only with the track's own input.
    pub(super) fn rigid_track_forces(&mut self) {
        if !self.model.track_input {
            return;
        }
        for c in 0..self.model.n_cars() {
            if self.cars.get(c).is_some_and(|car| !car.on_bridge) {
                self.car_forces(c, None);
            }
        }
    }
}
