//! `--basis local|global`, `--modes N`, `--cutoff HZ`: which reduced basis
//! of the bridge a command builds (docs/local-basis.md).

use railquake_rom::bridge::substructure::LocalOptions;
use railquake_rom::package::Basis;

/// The reduced basis of a bridge.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum BasisKind {
    /// Component modes of each girder and pier plus their interface
    /// (Craig–Bampton): a wheelset touches only its span's shapes.
    Local,
    /// The lowest modes of the whole bridge.
    Global,
}

/// How the reduced model's bridge basis is built.
#[derive(Clone, Debug, clap::Args)]
pub struct BasisArgs {
    /// Reduced basis of the bridge (global by default: on the ten-span
    /// reference it runs a whole record, mostly off the bridge, 1.5× faster;
    /// local is 1.5× faster per step with the train on the bridge and the
    /// one that scales to long viaducts, see docs/local-basis.md).
    #[arg(long, value_enum, default_value_t = BasisKind::Global)]
    pub basis: BasisKind,
    /// Bridge modes kept by a global basis.
    #[arg(long, default_value_t = 60)]
    pub modes: usize,
    /// Frequency up to which a local basis keeps each girder's and pier's
    /// fixed-interface modes \[Hz\].
    #[arg(long, default_value_t = LocalOptions::default().cutoff_hz)]
    pub cutoff: f64,
}

impl BasisArgs {
    /// The basis to build, after checking the numbers.
    pub fn basis(&self) -> anyhow::Result<Basis> {
        match self.basis {
            BasisKind::Global => {
                anyhow::ensure!(
                    self.modes > 0,
                    "--modes must be at least 1 for a global basis (got {})",
                    self.modes
                );
                Ok(Basis::Global { modes: self.modes })
            }
            BasisKind::Local => {
                anyhow::ensure!(
                    self.cutoff.is_finite() && self.cutoff > 0.0,
                    "--cutoff must be a positive frequency in Hz (got {})",
                    self.cutoff
                );
                Ok(Basis::Local(LocalOptions {
                    cutoff_hz: self.cutoff,
                }))
            }
        }
    }

    /// A short description for progress messages.
    pub fn label(&self) -> String {
        match self.basis {
            BasisKind::Global => format!("global basis, {} modes", self.modes),
            BasisKind::Local => format!("local basis, component modes to {} Hz", self.cutoff),
        }
    }
}

/// Adds the basis of a package to a JSON object: `"basis"`, `"modes"`
/// (global modes, or the local basis's component modes) and
/// `"coordinates"` (plus the local basis's interface DOFs and shapes per
/// segment).
pub fn add_fields(object: &mut serde_json::Value, pkg: &railquake_core::package::ModelPackage<'_>) {
    if let (Some(o), serde_json::Value::Object(fields)) = (object.as_object_mut(), fields(pkg)) {
        o.extend(fields);
    }
}

fn fields(pkg: &railquake_core::package::ModelPackage<'_>) -> serde_json::Value {
    match pkg.local() {
        Some(l) => serde_json::json!({
            "basis": "local",
            "modes": l.counts().modes,
            "coordinates": l.counts().coordinates(),
            "interface_dofs": l.counts().interface,
            "shapes_per_segment": l.counts().width,
        }),
        None => serde_json::json!({
            "basis": "global",
            "modes": pkg.mode_count(),
            "coordinates": pkg.mode_count(),
        }),
    }
}
