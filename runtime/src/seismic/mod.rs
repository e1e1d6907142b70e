//! Seismological formats, for the stream and for files alike
//! (docs/ground-motion-input.md):
//! - [`station`]: a station's metadata (TOML or FDSN StationXML): each
//!   channel's sensitivity, units, orientation and location;
//! - [`station_xml`]: StationXML as networks publish it (several
//!   locations, epochs and instruments), the accelerometer chosen by the
//!   data's streams and time;
//! - [`miniseed`]: miniSEED records decoded and merged by a station's
//!   metadata into three-component ground acceleration.
//!
//! The ingest reads a SeedLink stream's records with them; the CLI reads
//! miniSEED files with them.

pub mod miniseed;
pub mod station;
pub mod station_xml;
