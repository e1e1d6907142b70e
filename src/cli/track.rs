//! Track input options shared by `build`, `simulate` and `verify`: a random
//! irregularity profile synthesised from a spectrum, and wheel hunting.

use anyhow::bail;
use railquake_rom::irregularity::{synthesize, Synthesis, TrackSpectrum};
use railquake_rom::package::{Hunting, TrackIrregularity};
use railquake_rom::vehicle::VehicleModel;

/// The options.
#[derive(Clone, Debug, Default, clap::Args)]
pub struct TrackArgs {
    /// Track irregularity spectrum: german-low, german-high, iso-a … iso-h
    /// (road classes, vertical only). None: smooth track.
    #[arg(long)]
    pub irregularity: Option<String>,
    /// Seed of the irregularity's random phases.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Track sampled this far before and after the bridge \[m\].
    #[arg(long, default_value_t = 300.0)]
    pub approach: f64,
    /// Wheel hunting: A_h = 3.5 mm, L_h = 10 m (docs/engine.md), conicity from
    /// L_h = 2π√(b r₀/λ) with the first vehicle type's b and r₀.
    #[arg(long)]
    pub hunting: bool,
}

impl TrackArgs {
    /// The package section for a bridge of `bridge_length` metres, or None for
    /// smooth track without hunting.
    pub fn section(
        &self,
        bridge_length: f64,
        vehicles: &[VehicleModel],
    ) -> anyhow::Result<Option<TrackIrregularity>> {
        if self.irregularity.is_none() && !self.hunting {
            return Ok(None);
        }
        anyhow::ensure!(
            self.approach.is_finite() && self.approach >= 0.0,
            "--approach must be a non-negative number of metres"
        );
        let mut section = match &self.irregularity {
            Some(name) => {
                let Some(spectrum) = TrackSpectrum::parse(name) else {
                    bail!("unknown --irregularity {name:?}: use german-low, german-high or iso-a … iso-h")
                };
                synthesize(
                    spectrum,
                    &Synthesis::for_bridge(bridge_length, self.approach, self.seed),
                )
            }
            // Hunting alone: a flat profile (the section needs samples).
            None => TrackIrregularity {
                s_start: -self.approach,
                spacing: 1.0,
                samples: vec![[0.0; 3]; (bridge_length + 2.0 * self.approach) as usize + 4],
                hunting: None,
            },
        };
        if self.hunting {
            let Some(v) = vehicles.first() else {
                bail!("--hunting needs a vehicle type")
            };
            let (b, r0) = (v.spec.contact_half_spacing, v.spec.wheel_radius);
            let wavelength = 10.0;
            let k = 2.0 * std::f64::consts::PI / wavelength;
            section.hunting = Some(Hunting {
                amplitude: 3.5e-3,
                wavelength,
                phase: 0.0,
                conicity: b * r0 * k * k,
            });
        }
        Ok(Some(section))
    }

    /// A short label for reports ("smooth", "german-low seed 1 + hunting").
    pub fn label(&self) -> String {
        let mut s = match &self.irregularity {
            Some(name) => format!("{name} seed {}", self.seed),
            None => "smooth".to_string(),
        };
        if self.hunting {
            s.push_str(" + hunting");
        }
        s
    }
}
