//! Which wheel–rail contact the full-order model runs (`--contact`); the
//! contact's part of the summaries is `railquake_eval::contact_summary`'s.

pub use railquake_eval::contact_summary::{add_fields, contact_file, contact_spec};

/// The wheel–rail contact of the full-order model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum ContactMode {
    /// The wheelsets follow the rails (they cannot lift or derail).
    Linked,
    /// Free wheelsets on Hertz normal contact and saturated creep.
    Nonlinear,
}

/// `package` with the contact section of the contact file `file` (the
/// bundled one by default) for the vehicles' wheel radii.
pub fn with_contact_section(
    package: &[u8],
    wheel_radii: &[f64],
    file: Option<&std::path::Path>,
) -> anyhow::Result<Vec<u8>> {
    use anyhow::Context;
    let spec = contact_spec(file)?;
    railquake_rom::contact::section::with_contact_section(package, &spec, wheel_radii)
        .with_context(|| format!("the contact of {}", contact_file(file)))
}
