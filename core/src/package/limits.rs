//! The package's safety limits (docs/indicators.md): a value and the
//! standard it comes from for each indicator, instantaneous and standard
//! forms, and which of the two forms the advisory decides on.

use super::bytes::{f64_at, u32_at};
use super::error::PackageError;
use crate::standards::Standard;

/// How many limits a package carries.
pub const LIMIT_COUNT: usize = 11;

/// The limits' names, in the order the package stores them: the six
/// instantaneous ones (D, O, U, H/H_lim, car-body a_z, a_y), then the
/// standard forms ((Y/Q)₂ₘ, (ΣY)₂ₘ/(ΣY)_lim, the JNR index, ΔQ/Q₀ and the
/// offload factor on the 20 Hz wheel loads).
pub const LIMIT_NAMES: [&str; LIMIT_COUNT] = [
    "derailment_factor",
    "offload_factor",
    "unloading_rate",
    "lateral_axle_force_ratio",
    "carbody_acc_z",
    "carbody_acc_y",
    "derailment_2m",
    "lateral_force_ratio_2m",
    "jnr_index",
    "unloading_rate_20hz",
    "offload_factor_20hz",
];

/// Which form of the indicators the advisory decides on; the other is
/// reported beside it.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[repr(u32)]
pub enum DecisionForm {
    /// The standards' forms (filtered, averaged over 2 m, the JNR rule).
    #[default]
    Standard = 0,
    /// The instantaneous values.
    Instantaneous = 1,
}

impl DecisionForm {
    /// The form of a stored code.
    pub fn from_code(code: u32) -> Option<Self> {
        [Self::Standard, Self::Instantaneous]
            .into_iter()
            .find(|f| *f as u32 == code)
    }

    /// The indices (in [`LIMIT_NAMES`]' order) of the form's wheel–rail
    /// safety indicators: D, O, U, H/H_lim, or the five standard forms. The
    /// car-body accelerations are comfort limits, reported and never
    /// decided on as safety.
    pub fn safety_indices(self) -> &'static [usize] {
        match self {
            Self::Instantaneous => &[0, 1, 2, 3],
            Self::Standard => &[6, 7, 8, 9, 10],
        }
    }

    /// "standard" or "instantaneous".
    pub fn name(self) -> &'static str {
        match self {
            Self::Standard => "standard",
            Self::Instantaneous => "instantaneous",
        }
    }
}

/// The limits of the standard forms.
pub type StandardLimits = crate::standards::StandardForms<f64>;

/// Safety limits with their standards.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// Derailment factor D.
    pub derailment_factor: f64,
    /// Offload factor O.
    pub offload_factor: f64,
    /// Wheel unloading rate U.
    pub unloading_rate: f64,
    /// Lateral axle force ratio H / H_lim.
    pub lateral_axle_force_ratio: f64,
    /// Car-body vertical acceleration \[m/s²\].
    pub carbody_acc_z: f64,
    /// Car-body lateral acceleration \[m/s²\].
    pub carbody_acc_y: f64,
    /// The standard forms' limits.
    pub standard: StandardLimits,
    /// The form the advisory decides on.
    pub decide_on: DecisionForm,
    /// The standard each limit comes from (order of [`LIMIT_NAMES`]).
    pub sources: [Standard; LIMIT_COUNT],
}

impl Limits {
    /// The defaults (docs/indicators.md): D 0.8 and O 0.6 (GB/T 5599),
    /// U 0.6 (EN 14363's ΔQ/Q₀), H/H_lim 1 (EN 14363's (ΣY)_lim), car body
    /// 2.0 and 1.5 m/s² (comfort); (Y/Q)₂ₘ 0.8 and (ΣY)₂ₘ 1 (EN 14363), the
    /// JNR index 1, ΔQ/Q₀ 0.6 (EN 14363) and O 0.6 (GB/T 5599) filtered;
    /// the standard forms decide.
    pub const DEFAULT: Limits = Limits {
        derailment_factor: 0.8,
        offload_factor: 0.6,
        unloading_rate: 0.6,
        lateral_axle_force_ratio: 1.0,
        carbody_acc_z: 2.0,
        carbody_acc_y: 1.5,
        standard: StandardLimits {
            derailment: 0.8,
            lateral_force_ratio: 1.0,
            jnr: 1.0,
            unloading: 0.6,
            offload: 0.6,
        },
        decide_on: DecisionForm::Standard,
        sources: [
            Standard::GbT5599,
            Standard::GbT5599,
            Standard::En14363,
            Standard::En14363,
            Standard::Comfort,
            Standard::Comfort,
            Standard::En14363,
            Standard::En14363,
            Standard::JnrRtri,
            Standard::En14363,
            Standard::GbT5599,
        ],
    };

    /// The six instantaneous limits in the order D, O, U, H/H_lim, car-body
    /// a_z, a_y.
    pub fn values(&self) -> [f64; 6] {
        [
            self.derailment_factor,
            self.offload_factor,
            self.unloading_rate,
            self.lateral_axle_force_ratio,
            self.carbody_acc_z,
            self.carbody_acc_y,
        ]
    }

    /// The five standard-form limits in the order (Y/Q)₂ₘ, (ΣY)₂ₘ, JNR,
    /// ΔQ/Q₀ and O filtered.
    pub fn standard_values(&self) -> [f64; 5] {
        self.standard.to_array()
    }

    /// Every limit in the order of [`LIMIT_NAMES`].
    pub fn all_values(&self) -> [f64; LIMIT_COUNT] {
        let [a, b, c, d, e, f] = self.values();
        let [g, h, i, j, k] = self.standard_values();
        [a, b, c, d, e, f, g, h, i, j, k]
    }

    /// The safety indicators of the form that decides
    /// ([`DecisionForm::safety_indices`]).
    pub fn safety_indices(&self) -> &'static [usize] {
        self.decide_on.safety_indices()
    }

    /// Whether `peaks` (every indicator, in [`LIMIT_NAMES`]' order) reach
    /// a safety limit of the deciding form: a dangerous outcome.
    pub fn exceeded_by(&self, peaks: &[f64; LIMIT_COUNT]) -> bool {
        let limits = self.all_values();
        self.safety_indices()
            .iter()
            .any(|&i| peaks.get(i).zip(limits.get(i)).is_some_and(|(p, l)| p >= l))
    }

    /// Limits from values in the order of [`LIMIT_NAMES`].
    pub fn from_values(
        v: [f64; LIMIT_COUNT],
        sources: [Standard; LIMIT_COUNT],
        decide_on: DecisionForm,
    ) -> Self {
        let [a, b, c, d, e, f, g, h, i, j, k] = v;
        Self {
            derailment_factor: a,
            offload_factor: b,
            unloading_rate: c,
            lateral_axle_force_ratio: d,
            carbody_acc_z: e,
            carbody_acc_y: f,
            standard: StandardLimits {
                derailment: g,
                lateral_force_ratio: h,
                jnr: i,
                unloading: j,
                offload: k,
            },
            decide_on,
            sources,
        }
    }
}

/// Layout: decision form u32 | limit count u32 | per limit: value f64 |
/// standard code u32 | reserved u32.
pub const LIMITS_HEADER_LEN: usize = 8;
/// Bytes per stored limit.
pub const LIMIT_RECORD_LEN: usize = 16;
/// The section's length.
pub const LIMITS_LEN: usize = LIMITS_HEADER_LEN + LIMIT_COUNT * LIMIT_RECORD_LEN;

/// Reads and validates the section at `start`: a known decision form, the
/// expected count, and each limit positive, finite and from a known
/// standard.
pub(super) fn read(bytes: &[u8], start: usize) -> Result<Limits, PackageError> {
    let bounds = PackageError::SectionBounds(super::format::SectionId::Limits);
    let form = u32_at(bytes, start).ok_or(bounds)?;
    let decide_on = DecisionForm::from_code(form).ok_or(PackageError::BadDecisionForm(form))?;
    let count = u32_at(bytes, start + 4).ok_or(bounds)? as usize;
    if count != LIMIT_COUNT {
        return Err(PackageError::Inconsistent(super::format::SectionId::Limits));
    }
    let mut values = [0.0; LIMIT_COUNT];
    let mut sources = [Standard::default(); LIMIT_COUNT];
    for (index, (v, s)) in values.iter_mut().zip(sources.iter_mut()).enumerate() {
        let at = start + LIMITS_HEADER_LEN + index * LIMIT_RECORD_LEN;
        *v = f64_at(bytes, at).ok_or(bounds)?;
        if !(v.is_finite() && *v > 0.0) {
            return Err(PackageError::BadLimit { index });
        }
        let code = u32_at(bytes, at + 8).ok_or(bounds)?;
        *s = Standard::from_code(code).ok_or(PackageError::UnknownStandard { index, code })?;
    }
    Ok(Limits::from_values(values, sources, decide_on))
}

/// The section's bytes for `limits` (the writer's half of the layout).
pub fn section_bytes(limits: &Limits) -> [u8; LIMITS_LEN] {
    let mut out = [0u8; LIMITS_LEN];
    let mut put = |at: usize, b: &[u8]| {
        if let Some(slot) = out.get_mut(at..at + b.len()) {
            slot.copy_from_slice(b);
        }
    };
    put(0, &(limits.decide_on as u32).to_le_bytes());
    put(4, &(LIMIT_COUNT as u32).to_le_bytes());
    for (i, (v, s)) in limits.all_values().iter().zip(limits.sources).enumerate() {
        let at = LIMITS_HEADER_LEN + i * LIMIT_RECORD_LEN;
        put(at, &v.to_le_bytes());
        put(at + 8, &(s as u32).to_le_bytes());
    }
    out
}
