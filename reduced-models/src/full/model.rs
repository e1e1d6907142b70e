//! The full-order train–bridge model: the FE deck ([`super::deck`]) and the
//! vehicles ([`super::vehicles`]) coupled through the wheelsets, stepped with
//! the core's Newmark scheme, and assessed with the core's indicators and
//! advisory machine, so that reduced against full measures the modal
//! truncation alone.
//!
//! Coupling per step: block Gauss–Seidel between the bridge and the cars,
//! from the predictor d₁⁰ = K̂⁻¹(rhs − (2f_n − f_n−1)); each pass links every
//! wheelset to the trial deck motion (u = N d₁ + track input, u̇ and ü with
//! the Newmark relations and the convective terms V N' , 2V N' ḋ, V² N'',
//! V̇ N'), steps each car to its rail forces R, and solves the bridge under
//! f = Σ N_wᵀ R_w; it stops when max|Δd₁| ≤ tol · max|d₁| (the core's test,
//! with its tolerance). The wheelsets' inertia is small against the FE
//! deck's within one step, so one or two passes suffice; the passes are
//! Anderson-mixed so that decks with a large static flexibility (the
//! mode-acceleration correction) converge too.

use nalgebra::DVector;
use railquake_core::advisory::{Advisory, AdvisoryMachine, Reasons};
use railquake_core::engine::{
    assessment, unbalanced_acceleration, EngineConfig, EngineError, InputError, Peaks, StepGather,
    StepIndicators, TrainState, WheelsetMemory,
};
use railquake_core::indicators::WheelForces;
use railquake_core::input::{self, Intake};
use railquake_core::newmark::Newmark;
use railquake_core::package::{ModelPackage, TrackInput};
use railquake_core::standards::StandardsConfig;
use railquake_core::triggers::GroundTriggers;

use super::anderson::Anderson;
use super::contact_report::ContactReport;
use super::contact_vehicles::{ContactCar, ContactVehicle, ContactVehicleError, RailMotion};
use super::deck::{Deck, DeckPoint, FeDeck, StepPredictors};
use super::rail_bending::{RailBending, RailLine};
use super::vehicles::{CarState, VehicleType};
use crate::bridge::BridgeModel;
use crate::contact::spec::ContactSpec;

/// Residual differences the coupled step mixes (see [`Anderson`]).
const ANDERSON_DEPTH: usize = 8;

/// The coupled step's unknown: the deck's dynamic response, followed by its
/// quasi-static share if it has one (both are iterated and mixed, so that
/// the rates always come from a dynamic part alone).
fn deck_state<D: Deck>(deck: &D, p: &StepPredictors, f: &[f64]) -> Vec<f64> {
    let mut x = deck.respond(p, f);
    if let Some(s) = deck.quasi_static(p, f) {
        x.extend(s);
    }
    x
}

/// The whole displacement of a [`deck_state`] over `n` equations.
fn whole(x: &[f64], n: usize) -> Vec<f64> {
    match x.get(n..) {
        Some(share) if !share.is_empty() => x[..n].iter().zip(share).map(|(d, s)| d + s).collect(),
        _ => x[..n].to_vec(),
    }
}

/// Why a full model could not be built.
#[derive(Debug, thiserror::Error)]
pub enum FullError {
    /// As for the core engine.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// K̂ of the bridge is not positive definite.
    #[error("the bridge's Newmark matrix is not positive definite (column {0})")]
    Bridge(usize),
    /// A vehicle cannot run on nonlinear contact.
    #[error(transparent)]
    Contact(#[from] ContactVehicleError),
    /// The package prescribes the wheelsets' hunting, which the nonlinear
    /// contact produces itself.
    #[error("the package prescribes wheel hunting (A_h = {0} m): the nonlinear contact produces the wheelsets' hunting itself; build the package without it")]
    PrescribedHunting(f64),
}

/// The wheelsets on nonlinear contact: each type's equations, each car's
/// wheelset state, the run's report.
struct NonlinearContact {
    types: Vec<ContactVehicle>,
    cars: Vec<ContactCar>,
    report: ContactReport,
    /// The rail's line, bent between deck and wheel (on a supported track).
    rail_line: Option<RailLine>,
}

/// A wheelset's place in the step.
#[derive(Clone, Debug)]
struct Linked {
    point: DeckPoint,
    /// N b1 (value, slope) and N b0 (value) per component y, z, θ.
    b1: [[f64; 2]; 3],
    b0: [f64; 3],
}

/// The full-order model (with the FE deck; another [`Deck`] puts a modal
/// bridge into the same coupled step).
pub struct FullModel<'a, D: Deck = FeDeck> {
    bridge: &'a BridgeModel,
    pkg: ModelPackage<'a>,
    cfg: EngineConfig,
    nm: Newmark,
    deck: D,
    types: Vec<VehicleType>,
    cars: Vec<CarState>,
    f_prev: Vec<f64>,
    f_prev2: Vec<f64>,
    /// Each wheelset's contact state and standard forms, consist order.
    memory: Vec<WheelsetMemory>,
    standards: StandardsConfig,
    /// The train's head at the last step \[m\].
    s_head_last: Option<f64>,
    observe: Vec<(f64, Option<DeckPoint>)>,
    train: TrainState,
    t: f64,
    a_now: [f64; 3],
    /// The last sample, the step clock, the triggers and the faults.
    intake: Intake,
    advisory: AdvisoryMachine,
    peaks: Peaks,
    step: StepIndicators,
    contact: Option<NonlinearContact>,
}

impl<'a> FullModel<'a, FeDeck> {
    /// The full model of `bridge` with the vehicles, limits and track input
    /// of `pkg` (a package of the same bridge) for a consist, at rest at
    /// `train.t` (the arguments of the core's `Engine::new`).
    pub fn new(
        bridge: &'a BridgeModel,
        pkg: ModelPackage<'a>,
        consist: &[&str],
        cfg: EngineConfig,
        train: TrainState,
    ) -> Result<Self, FullError> {
        let deck = FeDeck::new(bridge, cfg.dt).map_err(|e| FullError::Bridge(e.column))?;
        Self::with_deck(bridge, pkg, consist, cfg, train, deck)
    }
}

/// The full model on the core's sample intake: as the engine, except that
/// it rests from its start (no rest bound before the first sample) and
/// restarts its contact sub-steps over a gap.
impl<D: Deck> input::SampleModel for FullModel<'_, D> {
    fn intake(&mut self) -> &mut Intake {
        &mut self.intake
    }

    fn step_and_bounds(&self) -> (f64, input::SampleBounds) {
        (self.cfg.dt, self.cfg.sample_bounds())
    }

    fn raise_fault(&mut self, fault: Reasons) {
        self.fault(fault);
    }

    fn first_sample(&mut self, _t: f64, a: [f64; 3]) {
        self.a_now = a;
    }

    fn step(&mut self, t1: f64, a: [f64; 3]) {
        self.substep(t1, a);
    }

    fn hold_at(&mut self, t: f64) {
        if let Some(nl) = &mut self.contact {
            nl.cars.iter_mut().for_each(ContactVehicle::restart);
        }
        self.t = t;
    }

    fn assess_only(&mut self) {
        FullModel::assess_only(self);
    }
}

impl<'a, D: Deck> FullModel<'a, D> {
    /// [`FullModel::new`] with another deck (built for the same bridge and
    /// `cfg.dt`).
    pub fn with_deck(
        bridge: &'a BridgeModel,
        pkg: ModelPackage<'a>,
        consist: &[&str],
        cfg: EngineConfig,
        train: TrainState,
        deck: D,
    ) -> Result<Self, FullError> {
        cfg.validate()?;
        if consist.is_empty() {
            return Err(EngineError::EmptyConsist.into());
        }
        let mut types: Vec<VehicleType> = Vec::new();
        let mut cars = Vec::new();
        let mut front = 0.0;
        for (car, name) in consist.iter().enumerate() {
            let ty = match types.iter().position(|t| t.name == *name) {
                Some(i) => i,
                None => {
                    let view = pkg
                        .vehicle_by_name(name)
                        .ok_or(EngineError::UnknownVehicle { car })?;
                    types.push(
                        VehicleType::new(&view, cfg.dt)
                            .ok_or(EngineError::VehicleMatrix { car })?,
                    );
                    types.len() - 1
                }
            };
            cars.push(types[ty].car(ty, front));
            front += types[ty].length;
        }
        let wheelsets = cars.iter().map(|c| types[c.ty].nt).sum();
        let observe = (0..pkg.observe_count())
            .filter_map(|i| pkg.observe_point(i))
            .map(|(_, s)| (s, FeDeck::point(bridge, s)))
            .collect();
        let n = deck.dofs();
        let dt = cfg.dt;
        Ok(Self {
            bridge,
            pkg,
            cfg,
            nm: Newmark::new(dt),
            deck,
            types,
            cars,
            f_prev: vec![0.0; n],
            f_prev2: vec![0.0; n],
            memory: vec![WheelsetMemory::default(); wheelsets],
            standards: StandardsConfig::new(dt).map_err(|_| EngineError::Config {
                field: "dt",
                value: dt,
                allowed: "a step the standard indicators can run at",
            })?,
            s_head_last: None,
            observe,
            train,
            t: train.t,
            a_now: [0.0; 3],
            intake: Intake::new(train.t),
            advisory: AdvisoryMachine::new(cfg.advisory),
            peaks: Peaks::default(),
            step: StepIndicators::default(),
            contact: None,
        })
    }

    /// The model with its wheelsets free on nonlinear wheel–rail contact
    /// described by `spec` (docs/contact-references.md), instead of linked
    /// to the rails; at rest, as built.
    pub fn with_nonlinear_contact(mut self, spec: &ContactSpec) -> Result<Self, FullError> {
        let hunting = self.pkg.hunting_amplitude();
        if hunting > 0.0 {
            return Err(FullError::PrescribedHunting(hunting));
        }
        let types = self
            .types
            .iter()
            .map(|t| ContactVehicle::new(t, spec))
            .collect::<Result<Vec<_>, _>>()?;
        let cars = self.cars.iter().map(|c| types[c.ty].car()).collect();
        let wheels: Vec<usize> = self.cars.iter().map(|c| 2 * self.types[c.ty].nt).collect();
        self.contact = Some(NonlinearContact {
            types,
            cars,
            report: ContactReport::new(&wheels, spec.wheel.flange_angle, spec.friction),
            rail_line: spec.track.map(|t| {
                let bridge = self.bridge;
                RailLine::new(
                    RailBending::from(t),
                    (0.0, bridge.spec.length()),
                    bridge.assembled.dofs.count,
                    |s| FeDeck::point(bridge, s),
                )
            }),
        });
        Ok(self)
    }

    /// Feeds a ground sample (track axes, m/s²) at time t and advances to it
    /// in steps of dt, the ground acceleration interpolated linearly between
    /// samples: the core's intake (`railquake_core::input`), so both models
    /// refuse, fault, jump gaps and hold faults alike. A refused sample
    /// leaves the state as it was and degrades the advisory.
    pub fn push_ground(&mut self, t: f64, a: [f64; 3]) -> Result<Advisory, InputError> {
        input::take_sample(self, t, a)?;
        Ok(self.advisory())
    }

    /// The deck's rail line under a wheelset at s: the FE shape functions
    /// there, or on a supported track their blend by the rail's bending
    /// (`None` off the bridge).
    fn rail_point(&self, s: f64) -> Option<DeckPoint> {
        match self.contact.as_ref().and_then(|c| c.rail_line.as_ref()) {
            Some(line) => line.at(s),
            None => FeDeck::point(self.bridge, s),
        }
    }

    /// Records a fault: it holds for the configuration's fault hold.
    fn fault(&mut self, bits: Reasons) {
        self.intake.faults.raise(bits, self.t, self.cfg.fault_hold);
    }

    /// Re-evaluates the advisory without stepping (after a refused input).
    fn assess_only(&mut self) {
        let mut a = assessment(&self.step.worst, &self.cfg, &self.intake.triggers);
        a.contact_loss = self.memory.iter().any(|m| m.contact_lost);
        a.faults = self.intake.faults.active(self.t);
        self.advisory.update(self.t, &a);
    }

    /// One Newmark step to t1 with ground acceleration `g` at t1.
    fn substep(&mut self, t1: f64, g: [f64; 3]) {
        self.a_now = g;
        let Newmark { a0, a1, .. } = self.nm;
        let (s_head, speed, accel) = self.train.at(t1);
        let p = self.deck.predictors(g);
        // Where each wheelset is, the rail's own motion there, each car's ã.
        let mut linked: Vec<Vec<Option<Linked>>> = Vec::with_capacity(self.cars.len());
        let mut track: Vec<Vec<TrackInput>> = Vec::with_capacity(self.cars.len());
        let mut car_acc = Vec::with_capacity(self.cars.len());
        let has_track = self.pkg.has_track_input();
        for car in &self.cars {
            let ty = &self.types[car.ty];
            let mut l = Vec::with_capacity(ty.nt);
            let mut tr = Vec::with_capacity(ty.nt);
            for off in &ty.offsets {
                let s = s_head - car.front - off;
                l.push(self.rail_point(s).map(|point| {
                    let (v1, v0) = (point.values(&p.b1), point.values(&p.b0));
                    Linked {
                        b1: [[v1[0], v1[1]], [v1[3], v1[4]], [v1[6], v1[7]]],
                        b0: [v0[0], v0[3], v0[6]],
                        point,
                    }
                }));
                tr.push(if has_track {
                    self.pkg.track_input(s, ty.b)
                } else {
                    TrackInput::default()
                });
            }
            let centre = s_head - car.front - 0.5 * ty.length;
            let a_u = if self.bridge.frame.alignment.curvature != 0.0 {
                unbalanced_acceleration(&self.pkg, centre, speed)
            } else {
                0.0
            };
            car_acc.push([g[0], g[1] + a_u, g[2]]);
            linked.push(l);
            track.push(tr);
        }
        let any_linked = linked.iter().flatten().any(Option::is_some);
        // Predictor: the response to the extrapolated load 2f_n − f_n−1.
        let extrapolated: Vec<f64> = self
            .f_prev
            .iter()
            .zip(&self.f_prev2)
            .map(|(f1, f2)| 2.0 * f1 - f2)
            .collect();
        // u takes the whole displacement, u̇ and ü only its dynamic part.
        let n = self.deck.dofs();
        let mut x = deck_state(&self.deck, &p, &extrapolated);
        let mut force = vec![0.0; self.deck.dofs()];
        let mut iterations = 0;
        let mut converged = false;
        let mut mixing = Anderson::new(ANDERSON_DEPTH);
        while iterations < self.cfg.max_coupling_iterations {
            iterations += 1;
            let (dynamic, d1) = (&x[..n], whole(&x, n));
            force.iter_mut().for_each(|f| *f = 0.0);
            for (c, car) in self.cars.iter_mut().enumerate() {
                let ty = &self.types[car.ty];
                let mut u = [0, 1, 2].map(|_| DVector::zeros(3 * ty.nt));
                for j in 0..ty.nt {
                    let tr = track[c][j];
                    for (comp, [v, d1s, d2s]) in [tr.y, tr.z, tr.theta].into_iter().enumerate() {
                        u[0][3 * j + comp] = v;
                        u[1][3 * j + comp] = speed * d1s;
                        u[2][3 * j + comp] = speed * speed * d2s + accel * d1s;
                    }
                    if let Some(w) = &linked[c][j] {
                        let (all, vals) = (w.point.values(&d1), w.point.values(dynamic));
                        for comp in 0..3 {
                            let [p0, p1, p2] =
                                [vals[3 * comp], vals[3 * comp + 1], vals[3 * comp + 2]];
                            let [b1v, b1s] = w.b1[comp];
                            u[0][3 * j + comp] += all[3 * comp];
                            u[1][3 * j + comp] += a1 * p0 - b1v + speed * p1;
                            u[2][3 * j + comp] += a0 * p0 - w.b0[comp]
                                + 2.0 * speed * (a1 * p1 - b1s)
                                + speed * speed * p2
                                + accel * p1;
                        }
                    }
                }
                let load = match &mut self.contact {
                    None => {
                        ty.step(car, &u, car_acc[c]);
                        &car.r
                    }
                    Some(nl) => {
                        let rails: Vec<RailMotion> = (0..ty.nt)
                            .map(|j| {
                                let at = |k: usize| core::array::from_fn(|m| u[k][3 * j + m]);
                                [at(0), at(1)]
                            })
                            .collect();
                        let ccar = &mut nl.cars[c];
                        nl.types[car.ty].step(
                            ccar,
                            car,
                            (&rails, car_acc[c], car_acc[c][1] - g[1]),
                            speed,
                            (self.t, t1 - self.t),
                        );
                        &ccar.mean_deck_load
                    }
                };
                for (j, w) in linked[c].iter().enumerate() {
                    if let Some(w) = w {
                        let r = [load[3 * j], load[3 * j + 1], load[3 * j + 2]];
                        w.point.scatter(r, &mut force);
                    }
                }
            }
            if !any_linked {
                converged = true;
                break;
            }
            let next = deck_state(&self.deck, &p, &force);
            let (mut max_dd, mut max_d) = (0.0f64, 0.0f64);
            for (a, b) in x.iter().zip(&next) {
                max_dd = max_dd.max((b - a).abs());
                max_d = max_d.max(b.abs());
            }
            if max_dd <= self.cfg.coupling_tolerance * max_d || max_dd == 0.0 {
                x = next;
                converged = true;
                break;
            }
            x = mixing.next(&x, &next);
        }
        let d1 = whole(&x, n);
        let finite = d1.iter().all(|v| v.is_finite());
        if !converged || !finite {
            self.fault(Reasons::NUMERICAL_DIVERGENCE);
        }
        if finite {
            self.deck.commit(&p, &force, &d1);
            self.cars.iter_mut().for_each(VehicleType::commit);
            if let Some(nl) = &mut self.contact {
                for (c, car) in nl.cars.iter_mut().enumerate() {
                    ContactVehicle::commit(car);
                    nl.report.absorb(c, &car.findings);
                }
            }
        } else {
            self.deck.reset();
            for car in &mut self.cars {
                *car = self.types[car.ty].car(car.ty, car.front);
            }
            if let Some(nl) = &mut self.contact {
                for (ccar, car) in nl.cars.iter_mut().zip(&self.cars) {
                    *ccar = nl.types[car.ty].car();
                }
            }
            force.iter_mut().for_each(|f| *f = 0.0);
        }
        std::mem::swap(&mut self.f_prev2, &mut self.f_prev);
        self.f_prev = force;
        self.t = t1;
        self.intake.clock.steps += 1;
        self.evaluate_indicators(t1, s_head, iterations);
    }

    /// Indicators of every wheelset and car body at t (the train's head at
    /// `s_head`), peaks, advisory (the core's rules): a linked wheelset's
    /// wheel forces from its rail reaction, a free one's from its contacts.
    fn evaluate_indicators(&mut self, t: f64, s_head: f64, iterations: u32) {
        let ds = self
            .s_head_last
            .map_or(0.0, |last| (s_head - last).max(0.0));
        self.s_head_last = Some(s_head);
        let mut gather = StepGather::new(&mut self.memory, &self.standards, ds);
        for (c, car) in self.cars.iter().enumerate() {
            let ty = &self.types[car.ty];
            let free = self.contact.as_ref().and_then(|nl| nl.cars.get(c));
            for j in 0..ty.nt {
                let statics = &ty.statics_w[j];
                let forces = match free {
                    Some(ccar) => ContactVehicle::indicator_forces(ccar, j),
                    None => {
                        let r = [car.r[3 * j], car.r[3 * j + 1], car.r[3 * j + 2]];
                        WheelForces::linked(r, statics)
                    }
                };
                gather.wheelset(&forces, statics, t, c, j);
            }
            if ty.nf > 0 {
                let rows = &ty.carbody_rows * &car.acc;
                for point in 0..rows.len() / 2 {
                    let ay = rows[2 * point] + self.a_now[1];
                    let az = rows[2 * point + 1] + self.a_now[2];
                    gather.carbody(ay, az, t, c, point);
                }
            }
        }
        let step = gather.finish();
        if let Some(nl) = &mut self.contact {
            for car in &nl.cars {
                nl.report.assess_wheels(ContactVehicle::wheel_forces(car));
            }
            nl.report.record_jnr(&step.worst.standard.jnr);
        }
        if !step.finite {
            self.fault(Reasons::NUMERICAL_DIVERGENCE);
        }
        self.step = step.absorb(t, iterations, &mut self.peaks);
        let a = step.assess(
            &self.cfg,
            &self.intake.triggers,
            self.intake.faults.active(t),
        );
        self.advisory.update(t, &a);
    }

    /// Deck response at track position s: vertical displacement at the track
    /// centre \[m\], lateral at the rail head \[m\], absolute vertical
    /// acceleration \[m/s²\] (the core's `deck_response`). `None` off the bridge.
    pub fn deck_response(&self, s: f64) -> Option<[f64; 3]> {
        let cached = self.observe.iter().find(|(so, _)| *so == s);
        let fresh;
        let point = match cached {
            Some((_, p)) => p.as_ref()?,
            None => {
                fresh = FeDeck::point(self.bridge, s)?;
                &fresh
            }
        };
        let (d, acc) = (
            point.values(self.deck.displacement()),
            point.values(self.deck.acceleration()),
        );
        Some([d[3], d[0], acc[3] + self.a_now[2]])
    }

    /// Displacement of a frame node across the track \[m\], +y of the local
    /// track axes (to the left, the inside of the models' left-hand curves).
    pub fn node_lateral(&self, node: usize) -> f64 {
        let dofs = &self.bridge.assembled.dofs;
        let psi = self.bridge.frame.nodes[node].heading;
        let d = self.deck.displacement();
        let (ux, uy) = (dofs.value(node, 0, d), dofs.value(node, 1, d));
        -psi.sin() * ux + psi.cos() * uy
    }

    /// Number of equation DOFs of the bridge.
    pub fn bridge_dofs(&self) -> usize {
        self.deck.dofs()
    }

    /// Car i's state (x, ẋ, ẍ) and rail forces.
    pub fn car(&self, i: usize) -> Option<&CarState> {
        self.cars.get(i)
    }

    /// Current advisory.
    pub fn advisory(&self) -> Advisory {
        self.advisory.current()
    }

    /// Indicator peaks since the start.
    pub fn peaks(&self) -> &Peaks {
        &self.peaks
    }

    /// The last step's worst indicators.
    pub fn last_step(&self) -> &StepIndicators {
        &self.step
    }

    /// Online PGA and SI.
    pub fn triggers(&self) -> &GroundTriggers {
        &self.intake.triggers
    }

    /// The train's state.
    pub fn train_state(&self) -> TrainState {
        self.train
    }

    /// Time of the state \[s\].
    pub fn time(&self) -> f64 {
        self.t
    }

    /// Steps taken.
    pub fn steps(&self) -> u64 {
        self.intake.clock.steps
    }

    /// The nonlinear contact's report (`None` with linked wheelsets).
    pub fn contact_report(&self) -> Option<&ContactReport> {
        self.contact.as_ref().map(|nl| &nl.report)
    }

    /// The nonlinear contact's wheelset state of car i: \[x, q, ψ\] and
    /// their rates (`None` with linked wheelsets).
    pub fn contact_car(&self, i: usize) -> Option<&ContactCar> {
        self.contact.as_ref()?.cars.get(i)
    }

    /// The package the vehicles and track input come from.
    pub fn package(&self) -> &ModelPackage<'a> {
        &self.pkg
    }
}
