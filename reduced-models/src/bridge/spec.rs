//! The bridge description read from TOML (docs/full-order-model.md). Every quantity is SI.
//! `validate` checks the description before any matrix is built, so a bad
//! file is reported by field name rather than as a singular matrix.

use serde::Deserialize;

/// A whole bridge.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BridgeSpec {
    /// Short name, stored in the model package (at most 31 bytes).
    pub name: String,
    /// Free text: where the numbers come from.
    #[serde(default)]
    pub description: String,
    /// Girder section, the same for every span.
    pub girder: GirderSpec,
    /// Span lengths along the track \[m\], in the direction of travel.
    pub spans: Vec<f64>,
    /// Spans per girder unit, in order (a unit of several spans is a continuous
    /// girder). Default: every span its own simply supported girder.
    #[serde(default)]
    pub continuous_units: Option<Vec<usize>>,
    /// Piers under the interior supports; without them the interior supports
    /// are rigid (like the abutments at both ends).
    #[serde(default)]
    pub piers: Option<PierSpec>,
    /// Plan geometry of the track.
    #[serde(default)]
    pub alignment: AlignmentSpec,
    /// Rayleigh damping.
    pub damping: DampingSpec,
    /// Element sizes.
    #[serde(default)]
    pub mesh: MeshSpec,
    /// Named points on the deck whose response is reported.
    #[serde(default)]
    pub observe: Vec<ObserveSpec>,
    /// The operator's safety limits and the form that decides
    /// (`bridge::limits`; default: docs/indicators.md's).
    #[serde(default)]
    pub limits: super::limits::LimitsSpec,
}

/// Girder section and mass.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct GirderSpec {
    /// E \[Pa\].
    pub youngs_modulus: f64,
    /// ν (G = E / (2(1 + ν))).
    #[serde(default = "default_poisson")]
    pub poisson_ratio: f64,
    /// A \[m²\].
    pub area: f64,
    /// Second moment for vertical bending \[m⁴\].
    pub i_vertical: f64,
    /// Second moment for lateral bending \[m⁴\].
    pub i_lateral: f64,
    /// Torsion constant J \[m⁴\].
    pub torsion_constant: f64,
    /// Structural mass per length \[kg/m\].
    pub mass_per_length: f64,
    /// Added mass per length: ballast, track, parapets \[kg/m\].
    #[serde(default)]
    pub added_mass_per_length: f64,
    /// Torsional mass moment per length \[kg·m²/m\]; default: the structural
    /// mass spread over the section's polar radius of gyration,
    /// m (I_vertical + I_lateral) / A.
    #[serde(default)]
    pub torsional_mass_per_length: Option<f64>,
    /// Height of the shear centre above the bearing seats \[m\]; the bearings
    /// act there through rigid offsets.
    #[serde(default)]
    pub bearing_depth: f64,
}

fn default_poisson() -> f64 {
    0.2
}

/// Pier columns (one per interior support) with their caps.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PierSpec {
    /// Column heights from the fixed base to the underside of the cap \[m\],
    /// one per interior support.
    pub heights: Vec<f64>,
    /// E \[Pa\].
    pub youngs_modulus: f64,
    /// ν.
    #[serde(default = "default_poisson")]
    pub poisson_ratio: f64,
    /// Column area \[m²\].
    pub area: f64,
    /// Column second moment, both axes \[m⁴\].
    pub inertia: f64,
    /// Column torsion constant \[m⁴\]; default 2 × inertia (a solid round or
    /// square section).
    #[serde(default)]
    pub torsion_constant: Option<f64>,
    /// Density \[kg/m³\].
    pub density: f64,
    /// The cap between the column top and the bearing seats.
    pub cap: CapSpec,
}

/// A pier cap: a short, stocky member from the column top to the bearings.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CapSpec {
    /// Height \[m\].
    pub height: f64,
    /// Area \[m²\].
    pub area: f64,
    /// Second moment, both axes \[m⁴\].
    pub inertia: f64,
}

/// Plan geometry: a straight line or a circular curve of radius R, with the
/// girders as straight chords between supports.
#[derive(Clone, Debug, Default, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AlignmentSpec {
    /// Curve radius \[m\]: positive for a curve to the left, negative to the
    /// right, absent for straight track.
    #[serde(default)]
    pub radius: Option<f64>,
    /// Cant: height of the outer rail above the inner \[m\].
    #[serde(default)]
    pub cant: f64,
    /// Rail head above the girder shear centre \[m\].
    #[serde(default)]
    pub rail_height: f64,
    /// Extra offset of the track centre to the left of the girder centreline
    /// \[m\], on top of the chord geometry.
    #[serde(default)]
    pub eccentricity: f64,
}

/// Rayleigh damping C = αM + βK fitted to ζ₁ at f₁ and ζ₂ at f₂.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DampingSpec {
    /// f₁ \[Hz\].
    pub f1_hz: f64,
    /// ζ₁.
    pub zeta1: f64,
    /// f₂ \[Hz\].
    pub f2_hz: f64,
    /// ζ₂.
    pub zeta2: f64,
}

impl DampingSpec {
    /// (α, β) from ζ = α/(2ω) + βω/2 at the two points.
    pub fn rayleigh(&self) -> (f64, f64) {
        let (w1, w2) = (
            2.0 * std::f64::consts::PI * self.f1_hz,
            2.0 * std::f64::consts::PI * self.f2_hz,
        );
        let beta = 2.0 * (self.zeta2 * w2 - self.zeta1 * w1) / (w2 * w2 - w1 * w1);
        let alpha = 2.0 * self.zeta1 * w1 - beta * w1 * w1;
        (alpha, beta)
    }
}

/// Element sizes.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MeshSpec {
    /// Largest girder element \[m\]; every span gets an even number of equal
    /// elements no longer than this.
    #[serde(default = "default_girder_element")]
    pub girder_element_length: f64,
    /// Largest pier-column element \[m\].
    #[serde(default = "default_pier_element")]
    pub pier_element_length: f64,
}

fn default_girder_element() -> f64 {
    2.0
}

fn default_pier_element() -> f64 {
    2.5
}

impl Default for MeshSpec {
    fn default() -> Self {
        Self {
            girder_element_length: default_girder_element(),
            pier_element_length: default_pier_element(),
        }
    }
}

/// A named deck point at track position s.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ObserveSpec {
    /// Name (at most 31 bytes).
    pub name: String,
    /// Arc length from the start of the bridge \[m\].
    pub s: f64,
}

/// A bridge description that cannot be built, with the field at fault.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("bridge description: {field}: {reason}")]
pub struct SpecError {
    /// Field path.
    pub field: String,
    /// What is wrong.
    pub reason: String,
}

fn positive(field: &str, v: f64) -> Result<(), SpecError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SpecError {
            field: field.into(),
            reason: format!("must be a positive number, got {v}"),
        })
    }
}

fn non_negative(field: &str, v: f64) -> Result<(), SpecError> {
    if v.is_finite() && v >= 0.0 {
        Ok(())
    } else {
        Err(SpecError {
            field: field.into(),
            reason: format!("must be zero or positive, got {v}"),
        })
    }
}

fn fail(field: &str, reason: String) -> SpecError {
    SpecError {
        field: field.into(),
        reason,
    }
}

impl BridgeSpec {
    /// Parses and validates a TOML description.
    pub fn from_toml(text: &str) -> Result<Self, SpecError> {
        let spec: BridgeSpec = toml::from_str(text).map_err(|e| fail("(toml)", e.to_string()))?;
        spec.validate()?;
        Ok(spec)
    }

    /// Girder units as ranges of span indices.
    pub fn units(&self) -> Vec<std::ops::Range<usize>> {
        let sizes = self
            .continuous_units
            .clone()
            .unwrap_or_else(|| vec![1; self.spans.len()]);
        let mut start = 0;
        sizes
            .into_iter()
            .map(|n| {
                let r = start..start + n;
                start += n;
                r
            })
            .collect()
    }

    /// Total track length on the bridge \[m\].
    pub fn length(&self) -> f64 {
        self.spans.iter().sum()
    }

    /// Checks every field.
    pub fn validate(&self) -> Result<(), SpecError> {
        if self.name.is_empty() || self.name.len() > 31 {
            return Err(fail("name", "must be 1 to 31 bytes".into()));
        }
        self.limits.resolve()?;
        let g = &self.girder;
        positive("girder.youngs_modulus", g.youngs_modulus)?;
        positive("girder.area", g.area)?;
        positive("girder.i_vertical", g.i_vertical)?;
        positive("girder.i_lateral", g.i_lateral)?;
        positive("girder.torsion_constant", g.torsion_constant)?;
        positive("girder.mass_per_length", g.mass_per_length)?;
        non_negative("girder.added_mass_per_length", g.added_mass_per_length)?;
        non_negative("girder.bearing_depth", g.bearing_depth)?;
        if let Some(t) = g.torsional_mass_per_length {
            positive("girder.torsional_mass_per_length", t)?;
        }
        if !(0.0..0.5).contains(&g.poisson_ratio) {
            return Err(fail("girder.poisson_ratio", "must lie in [0, 0.5)".into()));
        }
        if self.spans.is_empty() {
            return Err(fail("spans", "at least one span".into()));
        }
        for (i, s) in self.spans.iter().enumerate() {
            positive(&format!("spans[{i}]"), *s)?;
        }
        if let Some(units) = &self.continuous_units {
            if units.contains(&0) || units.iter().sum::<usize>() != self.spans.len() {
                return Err(fail(
                    "continuous_units",
                    format!(
                        "must be positive counts adding up to the {} spans",
                        self.spans.len()
                    ),
                ));
            }
        }
        if let Some(p) = &self.piers {
            if p.heights.len() + 1 != self.spans.len() {
                return Err(fail(
                    "piers.heights",
                    format!(
                        "{} spans need {} piers, got {}",
                        self.spans.len(),
                        self.spans.len() - 1,
                        p.heights.len()
                    ),
                ));
            }
            for (i, h) in p.heights.iter().enumerate() {
                positive(&format!("piers.heights[{i}]"), *h)?;
            }
            positive("piers.youngs_modulus", p.youngs_modulus)?;
            positive("piers.area", p.area)?;
            positive("piers.inertia", p.inertia)?;
            positive("piers.density", p.density)?;
            positive("piers.cap.height", p.cap.height)?;
            positive("piers.cap.area", p.cap.area)?;
            positive("piers.cap.inertia", p.cap.inertia)?;
        }
        if let Some(r) = self.alignment.radius {
            if !r.is_finite() || r.abs() < 2.0 * self.spans.iter().copied().fold(0.0, f64::max) {
                return Err(fail(
                    "alignment.radius",
                    "must be finite and at least twice the longest span".into(),
                ));
            }
        }
        non_negative("alignment.rail_height", self.alignment.rail_height)?;
        let d = &self.damping;
        positive("damping.f1_hz", d.f1_hz)?;
        positive("damping.f2_hz", d.f2_hz)?;
        if d.f1_hz == d.f2_hz {
            return Err(fail("damping", "f1_hz and f2_hz must differ".into()));
        }
        for (f, z) in [("damping.zeta1", d.zeta1), ("damping.zeta2", d.zeta2)] {
            if !(0.0..1.0).contains(&z) {
                return Err(fail(f, "must lie in [0, 1)".into()));
            }
        }
        positive(
            "mesh.girder_element_length",
            self.mesh.girder_element_length,
        )?;
        positive("mesh.pier_element_length", self.mesh.pier_element_length)?;
        for (i, o) in self.observe.iter().enumerate() {
            if o.name.is_empty() || o.name.len() > 31 {
                return Err(fail(
                    &format!("observe[{i}].name"),
                    "must be 1 to 31 bytes".into(),
                ));
            }
            if !(0.0..=self.length()).contains(&o.s) {
                return Err(fail(
                    &format!("observe[{i}].s"),
                    format!("must lie on the bridge [0, {}]", self.length()),
                ));
            }
        }
        Ok(())
    }
}
