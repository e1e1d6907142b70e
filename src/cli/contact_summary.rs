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
