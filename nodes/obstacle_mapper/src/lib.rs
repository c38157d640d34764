//! The obstacle_mapper node's algorithm, usable without DDS.
//!
//! Seed 001 §II.C: drive the planned route once, compare the lidar with the BIM map, add
//! what is not a wall, and keep only scans taken while the robot was well localized, judged
//! by the share of returns that fall on the dilated walls ("wall-hit ratio").
//!
//! - [`mapper`]: the gate and the log-odds obstacle layer ([`ObstacleMapper`]).
//! - [`blobs`]: obstacle blobs with footprints.
//! - [`pipeline`]: scans + TF in arrival order → gate verdicts (node and offline tool); each
//!   scan is placed at its stamp through the one TF buffer, [`bimscan_core::tf::TfBuffer`].
//! - [`offline`]: the pipeline over a recorded bag (`bimscan obstacles`).

pub mod blobs;
pub mod layer;
pub mod mapper;
pub mod offline;
pub mod params;
pub mod pipeline;
pub mod raster;
pub mod ros;

pub use blobs::Blob;
pub use layer::EvidenceParams;
pub use mapper::{GateBand, GateResult, GateStats, MapperParams, ObstacleMapper, Scan};
pub use pipeline::{gate_csv, Outcome, OwnedScan, ScanPipeline};

/// What the mapper rejects.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MapperError {
    /// A parameter is out of range.
    #[error("parameter {name}: {reason}")]
    BadParam {
        /// Parameter name.
        name: String,
        /// What is wrong.
        reason: String,
    },
    /// The map cannot be used.
    #[error("unusable map: {0}")]
    BadMap(String),
    /// A scan's metadata makes no sense.
    #[error("bad scan: {0}")]
    BadScan(String),
    /// The laser pose at the scan stamp is unknown.
    #[error("no laser pose for the scan: {0}")]
    Tf(#[from] bimscan_core::tf::TfError),
}
