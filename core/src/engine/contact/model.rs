//! A vehicle type's constants on nonlinear contact, validated and laid out
//! once when the engine is built: its wheelsets' own blocks of M_ww, C_ww
//! and K_ww (each wheelset a body of its own: blocks between wheelsets are
//! refused), the suspension rows K_vwᵀ and C_vwᵀ that carry the car's motion
//! to each wheelset, the static wheel loads and interferences, and the
//! contact table and law of its wheel.

use crate::contact::{ContactLaw, ContactTable};
use crate::package::format::capacity::MAX_TRACK_BODIES;
use crate::package::format::VehicleBlock;
use crate::package::{ContactModel, RailSupport, VehicleView};

use super::super::MAX_FREE_DOFS as MAX_N;

/// The speed at which a static interference balances the spin creep's
/// vertical part \[m/s\] (it does not depend on the speed above the
/// smallest creep speed): the full-order model's choice.
const STATIC_SPEED: f64 = 50.0;

/// A 3 × 3 block over a wheelset's (Y, Z, Θ).
pub(in crate::engine) type Block = [[f64; 3]; 3];

/// Why a vehicle type cannot run on nonlinear contact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ContactTypeError {
    /// It has no wheels (a moving force or tyre: wheel radius 0), or the
    /// package holds no table of its wheel radius.
    NoWheel,
    /// A block of M_ww, C_ww or K_ww couples two wheelsets.
    CoupledWheelsets,
    /// A wheelset's mass block is not positive definite.
    MasslessWheelset,
}

impl ContactTypeError {
    /// What it means, for messages.
    pub fn describe(self) -> &'static str {
        match self {
            Self::NoWheel => "has no wheel the package's contact tables serve (wheel radius 0, or another radius)",
            Self::CoupledWheelsets => "couples its wheelsets directly (M_ww, C_ww or K_ww between wheelsets)",
            Self::MasslessWheelset => "has a wheelset whose mass block is not positive definite",
        }
    }
}

/// One vehicle type on nonlinear contact.
#[derive(Clone, Copy, Debug)]
pub(in crate::engine) struct ContactType<'a> {
    pub(in crate::engine) table: ContactTable<&'a [u8]>,
    pub(in crate::engine) law: ContactLaw,
    pub(in crate::engine) nf: usize,
    pub(in crate::engine) nt: usize,
    /// Each wheelset's M_ww, C_ww, K_ww blocks.
    pub(in crate::engine) mass: [Block; MAX_TRACK_BODIES],
    pub(in crate::engine) damping: [Block; MAX_TRACK_BODIES],
    pub(in crate::engine) stiffness: [Block; MAX_TRACK_BODIES],
    /// Each wheelset's rows of K_vwᵀ and C_vwᵀ over the free DOFs: the
    /// suspension's force on it is −(K_vwᵀ x + C_vwᵀ ẋ).
    pub(in crate::engine) kvw_t: [[[f64; MAX_N]; 3]; MAX_TRACK_BODIES],
    pub(in crate::engine) cvw_t: [[[f64; MAX_N]; 3]; MAX_TRACK_BODIES],
    /// Static rail reactions W (H, N, M_θ) per wheelset \[N, N, N m\].
    pub(in crate::engine) statics: [[f64; 3]; MAX_TRACK_BODIES],
    /// Static vertical load P₀ of each wheel, left then right \[N\].
    pub(in crate::engine) wheel_loads: [f64; 2 * MAX_TRACK_BODIES],
    /// Static interference Δ₀ of each wheel \[m\].
    pub(in crate::engine) static_interference: [f64; 2 * MAX_TRACK_BODIES],
    /// Yaw inertia, stiffness and damping of a wheelset.
    pub(in crate::engine) yaw: (f64, f64, f64),
    /// The rail on its pads (`None`: the rail follows the deck).
    pub(in crate::engine) rail: Option<RailSupport>,
    /// Largest contact sub-step \[s\].
    pub(in crate::engine) substep: f64,
}

impl<'a> ContactType<'a> {
    /// A type of `nf` free DOFs and `nt` wheelsets on `table` and `law`,
    /// with the wheelsets' yaw (inertia, stiffness, damping), rail support
    /// and sub-step, its blocks, suspension rows and statics still zero.
    pub(in crate::engine) fn unfilled(
        (table, law): (ContactTable<&'a [u8]>, ContactLaw),
        (nf, nt): (usize, usize),
        (yaw, rail, substep): ((f64, f64, f64), Option<RailSupport>, f64),
    ) -> Self {
        Self {
            table,
            law,
            nf,
            nt,
            mass: [[[0.0; 3]; 3]; MAX_TRACK_BODIES],
            damping: [[[0.0; 3]; 3]; MAX_TRACK_BODIES],
            stiffness: [[[0.0; 3]; 3]; MAX_TRACK_BODIES],
            kvw_t: [[[0.0; MAX_N]; 3]; MAX_TRACK_BODIES],
            cvw_t: [[[0.0; MAX_N]; 3]; MAX_TRACK_BODIES],
            statics: [[0.0; 3]; MAX_TRACK_BODIES],
            wheel_loads: [0.0; 2 * MAX_TRACK_BODIES],
            static_interference: [0.0; 2 * MAX_TRACK_BODIES],
            yaw,
            rail,
            substep,
        }
    }

    /// The contact constants of `view` on `contact`.
    pub(in crate::engine) fn new(
        view: &VehicleView<'a>,
        contact: &ContactModel<'a>,
    ) -> Result<Self, ContactTypeError> {
        let radius = view.wheel_radius();
        let table = if radius > 0.0 {
            contact.table_for(radius)
        } else {
            None
        }
        .ok_or(ContactTypeError::NoWheel)?;
        let l = view.layout();
        let (nf, nt) = (l.nf.min(MAX_N), l.nt.min(MAX_TRACK_BODIES));
        let b = view.contact_half_spacing();
        let constants = contact.constants();
        let law = ContactLaw {
            shear: constants.shear,
            friction: constants.friction,
            r0: table.header().centre_radius,
            b,
            min_speed: constants.min_creep_speed,
        };
        let at = |block, r, c| view.entry(block, r, c).unwrap_or(0.0);
        // Blocks between wheelsets must be empty.
        for block in [VehicleBlock::Mww, VehicleBlock::Cww, VehicleBlock::Kww] {
            for r in 0..3 * nt {
                for c in 0..3 * nt {
                    if r / 3 != c / 3 && at(block, r, c) != 0.0 {
                        return Err(ContactTypeError::CoupledWheelsets);
                    }
                }
            }
        }
        let block_of = |block, j: usize| -> Block {
            core::array::from_fn(|r| core::array::from_fn(|c| at(block, 3 * j + r, 3 * j + c)))
        };
        let yaw = (
            constants.yaw_inertia,
            constants.yaw_stiffness,
            constants.yaw_damping,
        );
        let mut out = Self::unfilled(
            (table, law),
            (nf, nt),
            (yaw, contact.track(), constants.substep),
        );
        let slots = out
            .mass
            .iter_mut()
            .zip(out.damping.iter_mut())
            .zip(out.stiffness.iter_mut())
            .zip(out.kvw_t.iter_mut().zip(out.cvw_t.iter_mut()))
            .zip(out.statics.iter_mut());
        for (j, ((((m, c), k), (kt, ct)), w)) in slots.enumerate().take(nt) {
            *m = block_of(VehicleBlock::Mww, j);
            if crate::linalg::Cholesky::<3>::leading(m, 3).is_err() {
                return Err(ContactTypeError::MasslessWheelset);
            }
            *c = block_of(VehicleBlock::Cww, j);
            *k = block_of(VehicleBlock::Kww, j);
            for (comp, (krow, crow)) in kt.iter_mut().zip(ct.iter_mut()).enumerate() {
                for (i, (kv, cv)) in krow.iter_mut().zip(crow.iter_mut()).enumerate().take(nf) {
                    *kv = at(VehicleBlock::Kvw, i, 3 * j + comp);
                    *cv = at(VehicleBlock::Cvw, i, 3 * j + comp);
                }
            }
            *w = core::array::from_fn(|comp| at(VehicleBlock::StaticLoads, j, comp));
        }
        for j in 0..nt {
            let [_, n, moment] = out.statics.get(j).copied().unwrap_or([0.0; 3]);
            let half = moment / (2.0 * b);
            for (k, p0) in [0.5 * n + half, 0.5 * n - half].into_iter().enumerate() {
                let i = 2 * j + k;
                if let (Some(load), Some(delta)) = (
                    out.wheel_loads.get_mut(i),
                    out.static_interference.get_mut(i),
                ) {
                    *load = p0;
                    *delta = law.static_interference(&table, p0, STATIC_SPEED);
                }
            }
        }
        Ok(out)
    }
}
