//! The files bimscan's nodes and CLI exchange, each typed once, with the readers and writers
//! every user calls. No DDS.
//!
//! * [`merge_report`]: `merge.json`, how a cloud merge placed each station
//!   ([`merge_report::MergeReport`]).
//! * [`scan_store`]: a folder of persisted station scans (PLY + [`scan_store::StationRecord`]
//!   per station, `index.json`), written durably, the index rebuilt when it is damaged.
//! * [`stations`]: `stations.json`, the planned scan stations ([`stations::StationsFile`]).
//! * [`world`]: the world file (YAML): hidden obstacles and walking people the BIM does not
//!   know ([`world::WorldSpec`]).
//! * [`scenario`]: the drive scenario file (YAML): map, world, start, route and simulator
//!   parameters ([`scenario::ScenarioFile`]).
//!
//! On-disk layouts are part of the interface: JSON keys, YAML schemas and the
//! `[x, y, z, qx, qy, qz, qw]` pose arrays stay as they are.

pub mod error;
pub mod merge_report;
pub mod scan_store;
pub mod scenario;
pub mod stations;
pub mod world;

pub use error::FormatError;
