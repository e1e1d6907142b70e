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
    rail_mass_per_length: f64,
    lateral_bending_stiffness: f64,
    vertical_bending_stiffness: f64,
    lateral_foundation_modulus: f64,
    vertical_foundation_modulus: f64,
    lateral_damping: f64,
    vertical_damping: f64,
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

/// The rail under each wheel on its pads (the core's type: the package
/// carries it).
pub use railquake_core::package::RailSupport as TrackSupport;

/// The rail under each wheel on its pads: a lumped mass on a lateral and a
/// vertical spring and damper to the deck's rail position, derived from
/// the same rail and fastening data as the rail's bending between deck and
/// wheel (`full::rail_bending`): a rail of mass m′ per metre and bending
/// stiffness EI on fastenings of foundation modulus k (a Winkler beam) has
/// the characteristic length L = 1/β = (4EI/k)^{1/4}; under a point load P
/// it deflects by P β/(2k) (Hetényi), so its point stiffness is 2k/β, and
/// the lumped rail mass is that of the same length 2/β of rail, 2m′/β, so
/// that the lumped oscillator keeps the beam's cut-off frequency √(k/m′).
/// Lateral and vertical each take their own EI and k: for a rail of
/// `mass_per_length` m′ \[kg/m\] with (EI \[N m²\], k \[N/m²\]) laterally
/// and vertically, and the fastenings' damping at a wheel (lateral,
/// vertical) \[N s/m\].
pub fn winkler_track(
    mass_per_length: f64,
    (lateral, vertical): ((f64, f64), (f64, f64)),
    damping: (f64, f64),
) -> TrackSupport {
    let length = |(ei, k): (f64, f64)| (4.0 * ei / k).powf(0.25);
    let (ll, lv) = (length(lateral), length(vertical));
    TrackSupport {
        rail_mass: (2.0 * mass_per_length * ll, 2.0 * mass_per_length * lv),
        lateral: (2.0 * lateral.1 * ll, damping.0),
        vertical: (2.0 * vertical.1 * lv, damping.1),
        bending_lengths: (ll, lv),
    }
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
    /// Poisson's ratio ν (Kalker's coefficients depend on it).
    pub poisson: f64,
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
    /// The contact table of this contact's wheel at tape radius `radius`
    /// \[m\], at the models' row spacing and reach; what is wrong, if the
    /// wheel makes no profile or no table.
    pub fn wheel_table(&self, radius: f64) -> Result<super::table::WheelTable, String> {
        let wheel = self.wheel.with_radius(radius).map_err(|e| e.to_string())?;
        super::table::wheel_table(
            &wheel,
            &self.rail,
            (self.contact_modulus, self.poisson),
            super::table::TABLE_REACH,
            super::table::TABLE_STEP,
        )
        .map_err(|e| e.to_string())
    }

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
        let profile = |section: &'static str| {
            move |e: ProfileError| SpecError::Range {
                file: file.to_string(),
                section,
                field: e.field,
                value: e.value,
                allowed: e.allowed,
            }
        };
        check_scalars(&raw, file)?;
        let (w, m, ws, i) = (&raw.wheel, &raw.material, &raw.wheelset, &raw.integration);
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
        let track = raw
            .track
            .as_ref()
            .map(|t| track_support(t, file))
            .transpose()?;
        Ok(Self {
            wheel,
            rail,
            friction: m.friction,
            contact_modulus: m.young_modulus / (2.0 * (1.0 - m.poisson * m.poisson)),
            shear_modulus: m.young_modulus / (2.0 * (1.0 + m.poisson)),
            poisson: m.poisson,
            yaw_inertia: ws.yaw_inertia,
            yaw_stiffness: ws.yaw_stiffness,
            yaw_damping: ws.yaw_damping,
            track,
            substep: i.substep,
            min_creep_speed: i.min_creep_speed,
        })
    }
}

/// The wheel's, material's, wheelset's and integration's numbers in
/// their ranges.
fn check_scalars(raw: &SpecToml, file: &str) -> Result<(), SpecError> {
    let (w, m, ws, i) = (&raw.wheel, &raw.material, &raw.wheelset, &raw.integration);
    check_fields(
        file,
        &[
            Field {
                section: "wheel",
                name: "flange_angle_deg",
                value: w.flange_angle_deg,
                ok: w.flange_angle_deg > 0.0 && w.flange_angle_deg < 90.0,
                allowed: "0° to 90°, exclusive",
            },
            Field::new(
                "material",
                "friction",
                m.friction,
                (0.0..=1.0).contains(&m.friction),
                "0 to 1",
            ),
            Field::new(
                "material",
                "young_modulus",
                m.young_modulus,
                m.young_modulus > 0.0,
                "> 0 Pa",
            ),
            Field::new(
                "material",
                "poisson",
                m.poisson,
                (0.0..0.5).contains(&m.poisson),
                "0 to 0.5",
            ),
            Field::new(
                "wheelset",
                "yaw_inertia",
                ws.yaw_inertia,
                ws.yaw_inertia > 0.0,
                "> 0 kg m2",
            ),
            Field::new(
                "wheelset",
                "yaw_stiffness",
                ws.yaw_stiffness,
                ws.yaw_stiffness >= 0.0,
                ">= 0 N m/rad",
            ),
            Field::new(
                "wheelset",
                "yaw_damping",
                ws.yaw_damping,
                ws.yaw_damping >= 0.0,
                ">= 0 N m s/rad",
            ),
            Field::new(
                "integration",
                "substep",
                i.substep,
                i.substep > 0.0 && i.substep <= 1e-3,
                "0 to 1e-3 s",
            ),
            Field::new(
                "integration",
                "min_creep_speed",
                i.min_creep_speed,
                i.min_creep_speed > 0.0,
                "> 0 m/s",
            ),
        ],
    )
}

/// A field of the file, its value and whether it lies in its range.
struct Field {
    section: &'static str,
    name: &'static str,
    value: f64,
    ok: bool,
    allowed: &'static str,
}

impl Field {
    fn new(
        section: &'static str,
        name: &'static str,
        value: f64,
        ok: bool,
        allowed: &'static str,
    ) -> Self {
        Self {
            section,
            name,
            value,
            ok,
            allowed,
        }
    }
}

/// The first field out of its range (or not finite), named.
fn check_fields(file: &str, fields: &[Field]) -> Result<(), SpecError> {
    match fields.iter().find(|f| !(f.ok && f.value.is_finite())) {
        None => Ok(()),
        Some(f) => Err(SpecError::Range {
            file: file.to_string(),
            section: f.section,
            field: f.name,
            value: f.value,
            allowed: f.allowed,
        }),
    }
}

/// The `[track]` table's Winkler support, checked: positive masses,
/// stiffnesses and moduli, non-negative damping, and characteristic
/// lengths (4EI/k)^(1/4) the bending kernel's grid and reach are sized for
/// (rails, not beams of metres: full::rail_bending).
fn track_support(t: &TrackToml, file: &str) -> Result<TrackSupport, SpecError> {
    let positive =
        |name, value: f64, allowed| Field::new("track", name, value, value > 0.0, allowed);
    let damping = |name, value: f64| Field::new("track", name, value, value >= 0.0, ">= 0 N s/m");
    check_fields(
        file,
        &[
            positive("rail_mass_per_length", t.rail_mass_per_length, "> 0 kg/m"),
            positive(
                "lateral_bending_stiffness",
                t.lateral_bending_stiffness,
                "> 0 N m2",
            ),
            positive(
                "vertical_bending_stiffness",
                t.vertical_bending_stiffness,
                "> 0 N m2",
            ),
            positive(
                "lateral_foundation_modulus",
                t.lateral_foundation_modulus,
                "> 0 N/m2",
            ),
            positive(
                "vertical_foundation_modulus",
                t.vertical_foundation_modulus,
                "> 0 N/m2",
            ),
            damping("lateral_damping", t.lateral_damping),
            damping("vertical_damping", t.vertical_damping),
        ],
    )?;
    let support = winkler_track(
        t.rail_mass_per_length,
        (
            (t.lateral_bending_stiffness, t.lateral_foundation_modulus),
            (t.vertical_bending_stiffness, t.vertical_foundation_modulus),
        ),
        (t.lateral_damping, t.vertical_damping),
    );
    let length = |name, value: f64| {
        Field::new(
            "track",
            name,
            value,
            value > 0.05 && value < 10.0,
            "a characteristic length (4EI/k)^(1/4) of 0.05 to 10 m",
        )
    };
    check_fields(
        file,
        &[
            length(
                "lateral_bending_stiffness and lateral_foundation_modulus",
                support.bending_lengths.0,
            ),
            length(
                "vertical_bending_stiffness and vertical_foundation_modulus",
                support.bending_lengths.1,
            ),
        ],
    )?;
    Ok(support)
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

    /// The lumped track is its Winkler beam's: the bundled 60E1 rail on its
    /// fastenings gives the characteristic lengths 0.845 m and 0.682 m,
    /// point stiffnesses 2k/β of 8.45e7 and 2.73e7 N/m and rail masses
    /// 2m′/β of 102 and 82 kg. The point stiffness is checked against an
    /// independent solution: the beam EI w'''' + k w = P δ(x) by central
    /// differences (spacing 1 cm over ±8 m, where the deflection has
    /// decayed by e^{−12}): its deflection under the load is P β/(2k) to
    /// the differences' O((βh)²) ≈ 2e-4.
    #[test]
    fn the_lumped_track_is_its_winkler_beam() {
        let t = ContactSpec::bundled().track.unwrap();
        let close = |a: f64, b: f64, tol: f64| (a / b - 1.0).abs() < tol;
        assert!(
            close(t.bending_lengths.1, 0.845, 1e-3) && close(t.bending_lengths.0, 0.682, 1e-3),
            "{t:?}"
        );
        assert!(
            close(t.vertical.0, 8.45e7, 2e-3) && close(t.lateral.0, 2.73e7, 2e-3),
            "{t:?}"
        );
        assert!(
            close(t.rail_mass.1, 101.8, 2e-3) && close(t.rail_mass.0, 82.1, 2e-3),
            "{t:?}"
        );
        for (ei, k, stiffness) in [(6.38e6, 5e7, t.vertical.0), (1.08e6, 2e7, t.lateral.0)] {
            let (h, half) = (0.01f64, 800usize);
            let n = 2 * half + 1;
            // Pentadiagonal EI δ⁴/h⁴ + k, the load P/h at the centre node
            // (free ends far away: the rows stop at the edges).
            let mut a = nalgebra::DMatrix::<f64>::zeros(n, n);
            let c = ei / h.powi(4);
            for i in 0..n {
                for (d, w) in [(-2i64, 1.0), (-1, -4.0), (0, 6.0), (1, -4.0), (2, 1.0)] {
                    let j = i as i64 + d;
                    if (0..n as i64).contains(&j) {
                        a[(i, j as usize)] += c * w;
                    }
                }
                a[(i, i)] += k;
            }
            let mut f = nalgebra::DVector::<f64>::zeros(n);
            f[half] = 1.0 / h;
            let w = a.lu().solve(&f).unwrap();
            assert!(
                close(1.0 / w[half], stiffness, 1e-3),
                "{} against {stiffness}",
                1.0 / w[half]
            );
        }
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
            (
                "rail_mass_per_length = 60.21",
                "rail_mass_per_length = 0.0",
                "[track] rail_mass_per_length = 0",
            ),
            (
                "lateral_foundation_modulus = 2.0e7",
                "lateral_foundation_modulus = 2.0e17",
                "[track] lateral_bending_stiffness and lateral_foundation_modulus",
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
