//! # railquake-eval
//!
//! The offline evaluation (docs/architecture.md): what the CLI's
//! `simulate`, `verify` and `campaign` run, as a library the tests call.
//! - [`campaign`]: a campaign's cases, their ground motion, one case's run;
//! - [`campaign_summary`]: a campaign's fragility, lead times and
//!   disagreements with the legacy triggers, from its rows;
//! - [`decision_table`]: decision tables fitted on a campaign's truths, and
//!   their record-wise cross-validation;
//! - [`contact_summary`]: the contact file a case runs on, and the
//!   contact's part of a summary;
//! - [`record`]: a record file read into ground motion on track axes;
//! - [`scenario`]: one case — a train crossing a bridge during a record —
//!   on either model through the same loop, and its summary;
//! - [`plan`]: a campaign's cluster jobs (Slurm, Kubernetes);
//! - [`pool`]: the threads a matrix's cases run on;
//! - [`predict`]: the predictive advisory against the reactive one and the
//!   legacy triggers, per lead and σ;
//! - [`published`]: what the service publishes, in closed loop: each
//!   decider's braking applied in the engine, its own braked truth.
//! - [`rows`]: a campaign's case rows and their CSV;
//! - [`fragility`]: lognormal fragility curves fitted by maximum likelihood;
//! - [`shard`]: a campaign split into shards and merged back;
//! - [`tolerance`]: what the reduced model is verified against the full
//!   model with;
//! - [`verify`]: a verification's matrix, its cases and their comparison;
//! - [`verify_contact`]: the linear reduced model against nonlinear contact.
//!
//! Argument parsing, printing and plots stay in the CLI.

pub mod campaign;
pub mod campaign_summary;
pub mod contact_summary;
pub mod decision_table;
pub mod fragility;
pub mod plan;
pub mod pool;
pub mod predict;
pub mod published;
pub mod record;
pub mod rows;
pub mod scenario;
pub mod shard;
pub mod tolerance;
pub mod verify;
pub mod verify_contact;
