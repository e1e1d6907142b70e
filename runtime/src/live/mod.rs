//! The service observed while it runs (docs/operations.md): the
//! operators' page, `/metrics` for Prometheus and `/healthz`.
//! - [`telemetry`]: what the decision service shares (atomics, a heartbeat,
//!   a bounded feed of its advisories), never waiting for an observer;
//! - [`board`]: the page's per-bridge state, traces and history;
//! - [`metrics`]: the Prometheus text exposition;
//! - [`page`]: the page's embedded assets;
//! - [`http`]: the server that serves them.

pub mod board;
pub mod http;
pub mod metrics;
pub mod page;
pub mod telemetry;
