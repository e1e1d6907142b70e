//! # railquake-runtime
//!
//! The trackside runtime (DESIGN §5): iceoryx2 services for ground packets,
//! train states and advisories, the decision service owning one core engine
//! per bridge, the replay publisher and the monitor. Not built yet — it is
//! the subject of the runtime issue; until then this crate only fixes its
//! place in the workspace (it depends on the core, never on the rom).

pub mod decision;
pub mod monitor;
pub mod payload;
pub mod replay;
pub mod services;
