//! # railquake-runtime
//!
//! The trackside runtime (docs/services.md), over iceoryx2 shared memory; it
//! depends on the core, never on the rom.
//! - [`payload`]: the `#[repr(C)]` packets (ground, train state, advisory)
//!   and their validation;
//! - [`services`]: service names and the paired publish–subscribe + event
//!   ports;
//! - [`config`]: the decision service's configuration, read and checked,
//!   and its bridges wired onto their packages;
//! - [`decision`]: the decision service (one engine per bridge, one WaitSet
//!   with deadlines, fault handling);
//! - [`decision_table_file`]: a decision table's file read into the core's
//!   validated table;
//! - [`service_thread`]: the decision service on a thread of its own;
//! - [`replay`]: the replay publisher with fault injection;
//! - [`ingest`]: a station's streamed records merged, freed of their offset,
//!   rotated to track axes and cut into ground packets, with its health;
//! - [`forecast_form`]: the project's forecast form (TOML or JSON);
//! - [`line`]: a railway line's file (segments, stations, trains), read
//!   and checked;
//! - [`live`]: the service observed while it runs: the operators' page,
//!   Prometheus metrics and `/healthz`;
//! - [`lookahead`]: the look-ahead ensembles behind predictive advisories;
//! - [`predictive`]: a bridge's forecast, its background look-ahead and how
//!   the outlook joins the reactive advisory;
//! - [`seedlink`]: a station's SeedLink connection on its own thread;
//! - [`seedlink_front`]: the SeedLink protocol as the field's clients
//!   speak it, in front of the `seedlink-rs-server` crate's server;
//! - [`seedlink_source`]: a SeedLink server that streams a record as a
//!   station would (tests, demos, latency);
//! - [`seismic`]: miniSEED records and station metadata (StationXML or
//!   TOML), for the stream and for files;
//! - [`stations`]: the stations feeding a bridge, the one in use and its
//!   standbys;
//! - [`monitor`]: the advisory subscriber and its timeline.

pub mod config;
pub mod decision;
pub mod decision_table_file;
pub mod forecast;
pub mod forecast_form;
pub mod ingest;
pub mod line;
pub mod live;
pub mod lookahead;
pub mod monitor;
pub mod payload;
pub mod placement;
pub mod predictive;
pub mod replay;
pub mod seedlink;
pub mod seedlink_front;
pub mod seedlink_source;
pub mod seismic;
pub mod service_thread;
pub mod services;
pub mod shutdown;
pub mod stations;
