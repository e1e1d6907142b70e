//! The nonlinear contact's parameters as data: a TOML file of the wheel and
//! rail profiles, the friction and elastic moduli of the contact, the
//! wheelsets' yaw restraint (the package's vehicles carry no wheelset yaw)
//! and the sub-step of the contact's integration
//! (`reduced-models/models/contact/default.toml`, docs/contact-references.md).
//!
//! Every value is validated here, before any simulation: an error names the
//! file, the section and the parameter.

use serde::Deserialize;

use super::profile::{ProfileError, RailProfile, WheelProfile};

/// Why a contact file was refused.
#[derive(Debug, thiserror::Error)]
pub enum SpecError {
    /// Not TOML, or a field of the wrong type or unknown.
    #[error("{file}: {message}")]
    Toml {
        /// The file.
        file: String,
        /// The parser's message.
        message: String,
    },
    /// A parameter out of its range.
    #[error("{file}: [{section}] {field} = {value} is out of range ({allowed})")]
    Range {
        /// The file.
        file: String,
        /// Its section.
        section: &'static str,
        /// The parameter.
        field: &'static str,
        /// Its value.
        value: f64,
        /// The range allowed.
        allowed: &'static str,
    },
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WheelToml {
    conicity: f64,
    flange_offset: f64,
    flange_angle_deg: f64,
    flange_height: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RailToml {
    crown_radius: f64,
    corner_radius: f64,
    corner_start: f64,
    field_half_width: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct MaterialToml {
    friction: f64,
    young_modulus: f64,
    poisson: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct WheelsetToml {
    yaw_inertia: f64,
    yaw_stiffness: f64,
    yaw_damping: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct IntegrationToml {
    substep: f64,
    min_creep_speed: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct TrackToml {
    rail_mass: f64,
    lateral_stiffness: f64,
    lateral_damping: f64,
    vertical_stiffness: f64,
    vertical_damping: f64,
    lateral_bending_length: f64,
    vertical_bending_length: f64,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct SpecToml {
    wheel: WheelToml,
    rail: RailToml,
    material: MaterialToml,
    wheelset: WheelsetToml,
    track: Option<TrackToml>,
    integration: IntegrationToml,
}

/// The rail under each wheel on its pads: a lumped mass on a lateral and a
/// vertical spring and damper to the deck's rail position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TrackSupport {
    /// Rail mass taking part under one wheel \[kg\].
    pub rail_mass: f64,
    /// Lateral stiffness \[N/m\] and damping \[N s/m\].
    pub lateral: (f64, f64),
    /// Vertical stiffness \[N/m\] and damping \[N s/m\].
    pub vertical: (f64, f64),
    /// The rail's characteristic lengths 1/β, lateral and vertical \[m\]
    /// (`full::rail_bending`).
    pub bending_lengths: (f64, f64),
}

/// The wheel's profile without its radius (each vehicle brings its own).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct WheelShape {
    /// Tread conicity λ.
    pub conicity: f64,
    /// Tape circle to flange root \[m\].
    pub flange_offset: f64,
    /// Flank angle δ \[rad\].
    pub flange_angle: f64,
    /// Flange height \[m\].
    pub flange_height: f64,
}

impl WheelShape {
    /// The profile of a wheel of radius r₀ \[m\].
    pub fn with_radius(&self, radius: f64) -> Result<WheelProfile, ProfileError> {
        WheelProfile::new(
            radius,
            self.conicity,
            self.flange_offset,
            self.flange_angle,
            self.flange_height,
        )
    }
}

/// A validated contact description.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContactSpec {
    /// The wheels' profile (their radius from each vehicle).
    pub wheel: WheelShape,
    /// The rails' head.
    pub rail: RailProfile,
    /// Friction coefficient μ ∈ \[0, 1\].
    pub friction: f64,
    /// Contact modulus E* = E / (2(1 − ν²)) of two like bodies \[Pa\].
    pub contact_modulus: f64,
    /// Shear modulus G = E / (2(1 + ν)) \[Pa\].
    pub shear_modulus: f64,
    /// Wheelset yaw inertia I_z \[kg m²\].
    pub yaw_inertia: f64,
    /// Yaw stiffness of the primary suspension, 2 k_x d² \[N m/rad\].
    pub yaw_stiffness: f64,
    /// Yaw damping \[N m s/rad\].
    pub yaw_damping: f64,
    /// The rails on their pads; `None`: the rails follow the deck rigidly.
    pub track: Option<TrackSupport>,
    /// Largest sub-step of the contact's integration \[s\].
    pub substep: f64,
    /// Speed below which the creepages are formed at this speed \[m/s\]
    /// (Kalker's creepages divide by V).
    pub min_creep_speed: f64,
}

impl ContactSpec {
    /// The bundled description (`models/contact/default.toml`).
    pub fn bundled() -> Self {
        let text = include_str!("../../models/contact/default.toml");
        match Self::from_toml(text, "models/contact/default.toml") {
            Ok(spec) => spec,
            Err(e) => unreachable!("the bundled contact file is tested: {e}"),
        }
    }

    /// Reads and validates a contact file's text; `file` names it in errors.
    pub fn from_toml(text: &str, file: &str) -> Result<Self, SpecError> {
        let raw: SpecToml = toml::from_str(text).map_err(|e| SpecError::Toml {
            file: file.to_string(),
            message: e.to_string(),
        })?;
        let range = |section, field, value: f64, ok: bool, allowed| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(SpecError::Range {
                    file: file.to_string(),
                    section,
                    field,
                    value,
                    allowed,
                })
            }
        };
        let profile = |section: &'static str| {
            move |e: ProfileError| SpecError::Range {
                file: file.to_string(),
                section,
                field: e.field,
                value: e.value,
                allowed: e.allowed,
            }
        };
        let w = &raw.wheel;
        range(
            "wheel",
            "flange_angle_deg",
            w.flange_angle_deg,
            w.flange_angle_deg > 0.0 && w.flange_angle_deg < 90.0,
            "0° to 90°, exclusive",
        )?;
        let wheel = WheelShape {
            conicity: w.conicity,
            flange_offset: w.flange_offset,
            flange_angle: w.flange_angle_deg.to_radians(),
            flange_height: w.flange_height,
        };
        wheel.with_radius(0.45).map_err(profile("wheel"))?;
        let r = &raw.rail;
        let rail = RailProfile::new(
            r.crown_radius,
            r.corner_radius,
            r.corner_start,
            r.field_half_width,
        )
        .map_err(profile("rail"))?;
        let m = &raw.material;
        range(
            "material",
            "friction",
            m.friction,
            (0.0..=1.0).contains(&m.friction),
            "0 to 1",
        )?;
        range(
            "material",
            "young_modulus",
            m.young_modulus,
            m.young_modulus > 0.0,
            "> 0 Pa",
        )?;
        range(
            "material",
            "poisson",
            m.poisson,
            (0.0..0.5).contains(&m.poisson),
            "0 to 0.5",
        )?;
        let ws = &raw.wheelset;
        range(
            "wheelset",
            "yaw_inertia",
            ws.yaw_inertia,
            ws.yaw_inertia > 0.0,
            "> 0 kg m2",
        )?;
        range(
            "wheelset",
            "yaw_stiffness",
            ws.yaw_stiffness,
            ws.yaw_stiffness >= 0.0,
            ">= 0 N m/rad",
        )?;
        range(
            "wheelset",
            "yaw_damping",
            ws.yaw_damping,
            ws.yaw_damping >= 0.0,
            ">= 0 N m s/rad",
        )?;
        let track = match &raw.track {
            None => None,
            Some(t) => {
                range(
                    "track",
                    "rail_mass",
                    t.rail_mass,
                    t.rail_mass > 0.0,
                    "> 0 kg",
                )?;
                for (field, value) in [
                    ("lateral_stiffness", t.lateral_stiffness),
                    ("vertical_stiffness", t.vertical_stiffness),
                ] {
                    range("track", field, value, value > 0.0, "> 0 N/m")?;
                }
                for (field, value) in [
                    ("lateral_bending_length", t.lateral_bending_length),
                    ("vertical_bending_length", t.vertical_bending_length),
                ] {
                    range(
                        "track",
                        field,
                        value,
                        value > 0.0 && value < 10.0,
                        "0 to 10 m",
                    )?;
                }
                for (field, value) in [
                    ("lateral_damping", t.lateral_damping),
                    ("vertical_damping", t.vertical_damping),
                ] {
                    range("track", field, value, value >= 0.0, ">= 0 N s/m")?;
                }
                Some(TrackSupport {
                    rail_mass: t.rail_mass,
                    lateral: (t.lateral_stiffness, t.lateral_damping),
                    vertical: (t.vertical_stiffness, t.vertical_damping),
                    bending_lengths: (t.lateral_bending_length, t.vertical_bending_length),
                })
            }
        };
        let i = &raw.integration;
        range(
            "integration",
            "substep",
            i.substep,
            i.substep > 0.0 && i.substep <= 1e-3,
            "0 to 1e-3 s",
        )?;
        range(
            "integration",
            "min_creep_speed",
            i.min_creep_speed,
            i.min_creep_speed > 0.0,
            "> 0 m/s",
        )?;
        Ok(Self {
            wheel,
            rail,
            friction: m.friction,
            contact_modulus: m.young_modulus / (2.0 * (1.0 - m.poisson * m.poisson)),
            shear_modulus: m.young_modulus / (2.0 * (1.0 + m.poisson)),
            yaw_inertia: ws.yaw_inertia,
            yaw_stiffness: ws.yaw_stiffness,
            yaw_damping: ws.yaw_damping,
            track,
            substep: i.substep,
            min_creep_speed: i.min_creep_speed,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const BUNDLED: &str = include_str!("../../models/contact/default.toml");

    #[test]
    fn the_bundled_file_reads() {
        let spec = ContactSpec::bundled();
        assert_eq!(spec.friction, 0.3);
        assert!((spec.wheel.flange_angle.to_degrees() - 70.0).abs() < 1e-12);
        assert!(spec.track.is_some());
    }

    /// Each bad value is named with its file, section and field.
    #[test]
    fn bad_values_are_named() {
        let cases = [
            (
                "flange_angle_deg = 70.0",
                "flange_angle_deg = 90.0",
                "[wheel] flange_angle_deg = 90",
            ),
            (
                "flange_angle_deg = 70.0",
                "flange_angle_deg = 0.0",
                "[wheel] flange_angle_deg = 0",
            ),
            (
                "friction = 0.3",
                "friction = 1.2",
                "[material] friction = 1.2",
            ),
            (
                "friction = 0.3",
                "friction = -0.1",
                "[material] friction = -0.1",
            ),
            (
                "corner_radius = 0.013",
                "corner_radius = 0.5",
                "[rail] corner_radius = 0.5",
            ),
            (
                "substep = 1e-4",
                "substep = 0.01",
                "[integration] substep = 0.01",
            ),
        ];
        for (from, to, said) in cases {
            assert!(BUNDLED.contains(from), "{from}");
            let e = ContactSpec::from_toml(&BUNDLED.replace(from, to), "x.toml").unwrap_err();
            let text = e.to_string();
            assert!(
                text.starts_with("x.toml: ") && text.contains(said),
                "{text}"
            );
        }
        let e = ContactSpec::from_toml("[wheel]\nconicity = 0.05\n", "y.toml").unwrap_err();
        assert!(e.to_string().starts_with("y.toml: "), "{e}");
    }
}
