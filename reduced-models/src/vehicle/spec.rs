//! Vehicle and train descriptions read from TOML (docs/full-order-model.md).
//!
//! Vehicle frame: x forward from the vehicle's centre, y to the left, z up
//! from the top of the rail (or the road surface). Every body is rigid; its
//! active DOFs are a subset of x, y, z, roll, pitch, yaw. A body with
//! `follows = "track"` is a wheelset or a tyre contact point: its lateral,
//! vertical and roll motion (Y, Z, Θ) is prescribed by the track at its
//! contact reference point, the track centre at rail level below its centre
//! of gravity.

use serde::Deserialize;

/// One vehicle type.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct VehicleSpec {
    /// Short name (at most 31 bytes).
    pub name: String,
    /// Where the numbers come from.
    #[serde(default)]
    pub description: String,
    /// Length over couplers \[m\] (sets the spacing of cars in a train).
    pub length: f64,
    /// Wheel rolling radius r₀ \[m\]; 0 for tyres.
    #[serde(default)]
    pub wheel_radius: f64,
    /// Half the distance between the rails' contact points b \[m\].
    #[serde(default = "default_half_spacing")]
    pub contact_half_spacing: f64,
    /// Rigid bodies.
    pub bodies: Vec<BodySpec>,
    /// Spring–dampers between bodies.
    #[serde(default)]
    pub springs: Vec<SpringSpec>,
    /// Points whose absolute acceleration is reported (car-body floor).
    #[serde(default)]
    pub outputs: Vec<OutputSpec>,
}

fn default_half_spacing() -> f64 {
    0.7465
}

/// Which rigid-body DOF.
#[derive(Clone, Copy, Debug, Deserialize, PartialEq, Eq, PartialOrd, Ord, Hash)]
#[serde(rename_all = "lowercase")]
pub enum Dof {
    /// Longitudinal translation.
    X,
    /// Lateral translation.
    Y,
    /// Vertical translation.
    Z,
    /// Rotation about x.
    Roll,
    /// Rotation about y.
    Pitch,
    /// Rotation about z.
    Yaw,
}

impl Dof {
    /// Index in [u_x, u_y, u_z, θ_x, θ_y, θ_z].
    pub fn index(self) -> usize {
        self as usize
    }

    /// Lower-case name.
    pub fn name(self) -> &'static str {
        ["x", "y", "z", "roll", "pitch", "yaw"][self.index()]
    }
}

/// What moves a body.
#[derive(Clone, Copy, Debug, Default, Deserialize, PartialEq, Eq)]
#[serde(rename_all = "lowercase")]
pub enum Follows {
    /// Its own dynamics (the default).
    #[default]
    Free,
    /// The track: Y, Z, Θ prescribed at rail level.
    Track,
}

/// A rigid body.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodySpec {
    /// Name, unique within the vehicle.
    pub name: String,
    /// Mass \[kg\] (0 allowed for a contact point).
    #[serde(default)]
    pub mass: f64,
    /// Principal moments of inertia about the CG: roll, pitch, yaw \[kg·m²\].
    #[serde(default)]
    pub inertia: [f64; 3],
    /// Centre of gravity in the vehicle frame \[m\].
    pub cg: [f64; 3],
    /// Active DOFs of a free body; ignored for a track-following body.
    #[serde(default)]
    pub dofs: Vec<Dof>,
    /// Free or track-following.
    #[serde(default)]
    pub follows: Follows,
    /// Constant external force at the CG besides gravity \[N\] (the moving-force
    /// vehicle's load).
    #[serde(default)]
    pub applied_force: [f64; 3],
}

/// A spring–damper, repeated at each attachment point.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SpringSpec {
    /// Label (primary, secondary, ...).
    pub name: String,
    /// The two bodies it joins.
    pub between: [String; 2],
    /// Attachment points in the vehicle frame \[m\], one spring at each.
    pub at: Vec<[f64; 3]>,
    /// Translational stiffness in vehicle axes x, y, z \[N/m\].
    #[serde(default)]
    pub stiffness: [f64; 3],
    /// Translational damping x, y, z \[N·s/m\].
    #[serde(default)]
    pub damping: [f64; 3],
    /// Rotational stiffness roll, pitch, yaw \[N·m/rad\] (anti-roll bar).
    #[serde(default)]
    pub rotational_stiffness: [f64; 3],
    /// Rotational damping \[N·m·s/rad\].
    #[serde(default)]
    pub rotational_damping: [f64; 3],
}

/// A point of a body whose absolute lateral and vertical acceleration is reported.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Label.
    pub name: String,
    /// Body it belongs to.
    pub body: String,
    /// Position in the vehicle frame \[m\].
    pub at: [f64; 3],
}

/// A train: vehicle types and the order of its cars.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TrainSpec {
    /// Name.
    pub name: String,
    /// Free text.
    #[serde(default)]
    pub description: String,
    /// Vehicle type name → TOML file, relative to the train file.
    pub vehicles: std::collections::BTreeMap<String, String>,
    /// Cars from the front.
    pub cars: Vec<CarSpec>,
    /// The train's brakes (needed for any action but running on).
    #[serde(default)]
    pub brakes: Option<BrakesSpec>,
    /// The highest speed the train is stated for \[km/h\]: a run above it
    /// is refused ([`crate::vehicle::Train::check_speed`]).
    #[serde(default)]
    pub max_speed_kmh: Option<f64>,
}

/// `[brakes]` of a train TOML.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BrakesSpec {
    /// Service-brake deceleration \[m/s²\] (also a Caution's).
    pub service_deceleration: f64,
    /// Emergency-brake deceleration \[m/s²\].
    pub emergency_deceleration: f64,
    /// Command-to-full-deceleration dead time \[s\].
    pub build_up_delay: f64,
    /// Speed a Caution reduces to \[km/h\].
    pub caution_speed_kmh: f64,
}

/// A group of identical consecutive cars.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CarSpec {
    /// Vehicle type (a key of `vehicles`).
    pub vehicle: String,
    /// How many in a row.
    #[serde(default = "one")]
    pub count: usize,
    /// Length override \[m\].
    #[serde(default)]
    pub length: Option<f64>,
}

fn one() -> usize {
    1
}
