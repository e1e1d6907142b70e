//! The validated, immutable part of an engine: everything `Engine::new`
//! precomputes from the package, the consist and the configuration. The
//! state that steps (and that a fail-safe reset or a look-ahead fork copies)
//! lives in `state.rs`.

use super::contact::ContactType;
use super::vehicle::{CarLayout, TypeData};
use super::{EngineConfig, EngineError, MAX_CARS, MAX_FREE_DOFS, MAX_TYPES};
use crate::newmark::Newmark;
use crate::package::format::capacity::{MAX_MODES, MAX_TRACK_BODIES};
use crate::package::{LocalField, LocalView, ModelPackage, PackageError};
use crate::standards::StandardsConfig;

/// The bridge's reduced basis as the step uses it (held by value: the
/// engine allocates nothing, and the modal constants are 5 KB).
#[derive(Clone, Debug)]
#[allow(clippy::large_enum_variant)]
pub(super) enum BridgeBasis<'a> {
    /// The lowest modes of the whole bridge: a diagonal system.
    Modal(ModalBridge),
    /// The span-local basis: a banded system with a stored factor.
    Local(LocalBridge<'a>),
}

/// Constants of the global modal basis.
#[derive(Clone, Debug)]
pub(super) struct ModalBridge {
    /// Modes in use.
    pub(super) n: usize,
    /// 2ζω per mode \[1/s\].
    pub(super) c_modal: [f64; MAX_MODES],
    /// Participation Γ (x, y, z) per mode \[kg^½\].
    pub(super) gamma: [[f64; 3]; MAX_MODES],
    /// Newmark diagonal a0 + a1 2ζω + ω² per mode.
    pub(super) diag: [f64; MAX_MODES],
}

/// Constants of the span-local basis (its matrices stay in the package).
#[derive(Clone, Copy, Debug)]
pub(super) struct LocalBridge<'a> {
    /// The package's local section.
    pub(super) view: LocalView<'a>,
    /// Γ̂, typed once: each coordinate's three ground-load factors
    /// (x, y, z), little-endian f64s.
    pub(super) gamma: &'a [[[u8; 8]; 3]],
    /// Reduced coordinates: modes first, then interface DOFs.
    pub(super) n: usize,
    /// Component modes.
    pub(super) modes: usize,
    /// σ = a0 + a1 α: the mass's weight in S.
    pub(super) sigma: f64,
    /// 1 + a1 β: the stiffness's weight in S.
    pub(super) stiff: f64,
}

impl BridgeBasis<'_> {
    /// Reduced coordinates in use.
    pub(super) fn coordinates(&self) -> usize {
        match self {
            Self::Modal(m) => m.n,
            Self::Local(l) => l.n,
        }
    }
}

/// The validated model of an engine.
#[derive(Clone)]
pub(super) struct EngineModel<'a> {
    pub(super) pkg: ModelPackage<'a>,
    /// The package whose shapes the wheelsets ride on and load: on
    /// nonlinear contact with pads, at the rail's level
    /// ([`ModelPackage::at_rail_level`]); else `pkg` itself.
    pub(super) wheel_shapes: ModelPackage<'a>,
    pub(super) cfg: EngineConfig,
    pub(super) nm: Newmark,
    pub(super) bridge: BridgeBasis<'a>,
    /// The consist's distinct vehicle types, condensed once each.
    pub(super) types: heapless::Vec<TypeData<'a>, MAX_TYPES>,
    /// On nonlinear contact, each type's contact constants (in the order
    /// of `types`); empty on linked wheelsets.
    pub(super) contact_types: heapless::Vec<ContactType<'a>, MAX_TYPES>,
    /// The cars front to back, each naming its type in `types`.
    pub(super) cars: heapless::Vec<CarLayout, MAX_CARS>,
    /// Some station has curvature or cant (else a_u = 0 everywhere).
    pub(super) curved: bool,
    /// The package carries track irregularities or hunting.
    pub(super) track_input: bool,
    /// The standard forms of the indicators at the engine's step.
    pub(super) standards: StandardsConfig,
}

impl<'a> EngineModel<'a> {
    /// Validates the configuration against the package and condenses the
    /// consist's vehicle types.
    pub(super) fn new(
        pkg: ModelPackage<'a>,
        consist: &[&str],
        cfg: EngineConfig,
    ) -> Result<Self, EngineError> {
        cfg.validate()?;
        if consist.is_empty() {
            return Err(EngineError::EmptyConsist);
        }
        if consist.len() > MAX_CARS {
            return Err(EngineError::ConsistTooLarge);
        }
        let nm = Newmark::new(cfg.dt);
        // `validate` bounded dt to the standards' range.
        let standards = StandardsConfig::new(cfg.dt).map_err(|_| EngineError::Config {
            field: "dt",
            value: cfg.dt,
            allowed: "a step the standard indicators can run at",
        })?;
        let bridge = match pkg.local() {
            Some(view) => {
                if view.dt() != cfg.dt {
                    let ns = |dt: f64| libm::round(dt * 1e9) as u64;
                    return Err(EngineError::TimeStepMismatch {
                        package_ns: ns(view.dt()),
                        requested_ns: ns(cfg.dt),
                    });
                }
                let c = view.counts();
                BridgeBasis::Local(LocalBridge {
                    view,
                    gamma: view.gamma().as_chunks::<8>().0.as_chunks::<3>().0,
                    n: c.coordinates(),
                    modes: c.modes,
                    sigma: nm.a0 + nm.a1 * view.alpha(),
                    stiff: 1.0 + nm.a1 * view.beta(),
                })
            }
            None => BridgeBasis::Modal(Self::modal(&pkg, &nm)?),
        };
        let mut model = Self {
            pkg,
            wheel_shapes: pkg,
            cfg,
            nm,
            bridge,
            types: heapless::Vec::new(),
            contact_types: heapless::Vec::new(),
            cars: heapless::Vec::new(),
            track_input: pkg.has_track_input(),
            curved: (0..pkg.station_count())
                .filter_map(|i| pkg.station_geometry(i))
                .any(|[kappa, cant, _]| kappa != 0.0 || cant != 0.0),
            standards,
        };
        model.add_consist(consist)?;
        if model.on_contact() {
            model.wheel_shapes = pkg.at_rail_level();
        }
        Ok(model)
    }

    /// Whether the wheelsets run on nonlinear contact.
    pub(super) fn on_contact(&self) -> bool {
        !self.contact_types.is_empty()
    }

    /// The package's contact section, if the engine runs on it.
    fn contact_model(&self) -> Result<Option<crate::package::ContactModel<'a>>, EngineError> {
        let contact = match self.cfg.wheel_rail {
            super::WheelRail::Linked => None,
            super::WheelRail::Package => self.pkg.contact(),
        };
        if contact.is_some() && matches!(self.bridge, BridgeBasis::Local(_)) {
            return Err(EngineError::ContactNeedsGlobalBasis);
        }
        Ok(contact)
    }

    fn modal(pkg: &ModelPackage<'_>, nm: &Newmark) -> Result<ModalBridge, EngineError> {
        let n = pkg.mode_count().min(MAX_MODES);
        let mut b = ModalBridge {
            n,
            c_modal: [0.0; MAX_MODES],
            gamma: [[0.0; 3]; MAX_MODES],
            diag: [0.0; MAX_MODES],
        };
        let slots = b
            .c_modal
            .iter_mut()
            .zip(b.gamma.iter_mut())
            .zip(b.diag.iter_mut());
        for (m, ((cm, g), d)) in slots.enumerate().take(n) {
            let info = pkg.mode(m).ok_or(EngineError::Config {
                field: "mode",
                value: m as f64,
                allowed: "a mode the package holds",
            })?;
            let (w, c) = (info.omega, 2.0 * info.zeta * info.omega);
            *cm = c;
            *g = info.participation;
            *d = nm.effective(w * w, c, 1.0);
        }
        Ok(b)
    }

    fn add_consist(&mut self, consist: &[&str]) -> Result<(), EngineError> {
        let contact = self.contact_model()?;
        let mut front = 0.0;
        let mut first_ws = 0;
        for (car, name) in consist.iter().enumerate() {
            let view = self
                .pkg
                .vehicle_by_name(name)
                .ok_or(EngineError::UnknownVehicle { car })?;
            let existing = self.types.iter().position(|t| t.view.name() == *name);
            let ty = match existing {
                Some(i) => i,
                None => {
                    if view.layout().nf > MAX_FREE_DOFS || view.layout().nt > MAX_TRACK_BODIES {
                        return Err(EngineError::ConsistTooLarge);
                    }
                    let data =
                        TypeData::new(view, &self.nm).ok_or(EngineError::VehicleMatrix { car })?;
                    self.types
                        .push(data)
                        .map_err(|_| EngineError::ConsistTooLarge)?;
                    if let Some(contact) = &contact {
                        let on_contact = ContactType::new(&view, contact)
                            .map_err(|reason| EngineError::ContactVehicle { car, reason })?;
                        self.contact_types
                            .push(on_contact)
                            .map_err(|_| EngineError::ConsistTooLarge)?;
                    }
                    self.types.len() - 1
                }
            };
            self.cars
                .push(CarLayout {
                    ty,
                    first_ws,
                    front,
                    length: view.length(),
                })
                .map_err(|_| EngineError::ConsistTooLarge)?;
            front += view.length();
            first_ws += view.layout().nt;
        }
        Ok(())
    }

    /// Number of cars in the consist.
    pub(super) fn n_cars(&self) -> usize {
        self.cars.len()
    }

    /// Car `c`'s layout and type.
    pub(super) fn car(&self, c: usize) -> Option<(&CarLayout, &TypeData<'a>)> {
        let layout = self.cars.get(c)?;
        let ty = self.types.get(layout.ty)?;
        Some((layout, ty))
    }

    /// Car `c`'s type on contact (`None` on linked wheelsets).
    pub(super) fn contact_type(&self, c: usize) -> Option<&ContactType<'a>> {
        self.contact_types.get(self.cars.get(c)?.ty)
    }
}

/// The error for a local section whose stored factor does not solve its
/// stored matrices (checked once when an engine is built).
pub(super) fn factor_mismatch() -> EngineError {
    EngineError::Package(PackageError::Local {
        field: LocalField::Factor,
        index: 0,
    })
}
