//! The package's contact section (layout in `railquake_core::package::format`):
//! a contact file's constants, the rail on its pads, and one contact table
//! per wheel radius of the package's vehicles, so that the core's engine
//! can step free wheelsets on the same contact as the full-order model.

use railquake_core::package::format::{
    CONTACT_CONSTANTS, CONTACT_HAS_RAIL_SHAPES, CONTACT_HAS_TRACK,
};
use railquake_core::package::ModelPackage;

use super::rail_shapes::rail_level_shapes;
use super::spec::ContactSpec;
use crate::full::rail_bending::RailBending;

/// Why a contact section could not be built.
#[derive(Debug, thiserror::Error)]
pub enum SectionError {
    /// No vehicle type has wheels (all are moving forces or tyres).
    #[error("no vehicle type has wheels (wheel_radius > 0): nonlinear contact needs wheelsets")]
    NoWheels,
    /// The wheel of this radius does not make a profile or a table.
    #[error("the wheel of radius {radius} m: {message}")]
    Wheel {
        /// Tape-circle radius \[m\].
        radius: f64,
        /// What is wrong.
        message: String,
    },
    /// The package the section joins.
    #[error(transparent)]
    Package(#[from] crate::package::WriteError),
}

/// `package` with the contact section of `spec` for `wheel_radii` (in
/// place of any it held); on pads and a global basis the section ends with
/// the package's shapes at the rail's level ([`rail_level_shapes`]).
pub fn with_contact_section(
    package: &[u8],
    spec: &ContactSpec,
    wheel_radii: &[f64],
) -> Result<Vec<u8>, SectionError> {
    let mut section = contact_section(spec, wheel_radii)?;
    let pkg = ModelPackage::parse(package).map_err(|e| {
        SectionError::Package(crate::package::WriteError::NotAPackage(e.to_string()))
    })?;
    if let (Some(track), None) = (spec.track, pkg.local()) {
        let block = rail_level_shapes(&pkg, RailBending::from(track));
        let flags = CONTACT_HAS_TRACK | CONTACT_HAS_RAIL_SHAPES;
        section[4..8].copy_from_slice(&flags.to_le_bytes());
        section.extend_from_slice(&(block.len() as u32).to_le_bytes());
        section.extend_from_slice(&0u32.to_le_bytes());
        section.extend_from_slice(&block);
    }
    Ok(crate::package::with_section(
        package,
        railquake_core::package::format::SectionId::Contact,
        section,
    )?)
}

/// The section for `spec` and the vehicles' wheel radii \[m\] (radii of 0,
/// the moving forces and tyres, take no table; equal radii share one).
pub fn contact_section(spec: &ContactSpec, wheel_radii: &[f64]) -> Result<Vec<u8>, SectionError> {
    let mut radii: Vec<f64> = wheel_radii.iter().copied().filter(|r| *r > 0.0).collect();
    radii.sort_by(f64::total_cmp);
    radii.dedup();
    if radii.is_empty() {
        return Err(SectionError::NoWheels);
    }
    let mut out = Vec::new();
    out.extend_from_slice(&(radii.len() as u32).to_le_bytes());
    let flags = if spec.track.is_some() {
        CONTACT_HAS_TRACK
    } else {
        0
    };
    out.extend_from_slice(&flags.to_le_bytes());
    let t = spec.track;
    let track = |f: fn(&super::spec::TrackSupport) -> f64| t.as_ref().map_or(0.0, f);
    let constants: [f64; CONTACT_CONSTANTS] = [
        spec.shear_modulus,
        spec.friction,
        spec.min_creep_speed,
        spec.yaw_inertia,
        spec.yaw_stiffness,
        spec.yaw_damping,
        spec.substep,
        track(|t| t.rail_mass.0),
        track(|t| t.rail_mass.1),
        track(|t| t.lateral.0),
        track(|t| t.lateral.1),
        track(|t| t.vertical.0),
        track(|t| t.vertical.1),
        track(|t| t.bending_lengths.0),
        track(|t| t.bending_lengths.1),
    ];
    for v in constants {
        out.extend_from_slice(&v.to_le_bytes());
    }
    for radius in radii {
        let table = spec
            .wheel_table(radius)
            .map_err(|message| SectionError::Wheel { radius, message })?;
        let blob = table.as_bytes();
        out.extend_from_slice(&(blob.len() as u32).to_le_bytes());
        out.extend_from_slice(&0u32.to_le_bytes());
        out.extend_from_slice(blob);
    }
    Ok(out)
}
