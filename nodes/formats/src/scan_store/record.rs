//! One persisted station scan: `station_<id>.json` and an entry of `index.json`.

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use super::settings::ScanSettings;

/// A persisted station scan: what a `bimscan_msgs/CloudRef` announces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StationRecord {
    /// Station id.
    pub station_id: String,
    /// Absolute path of the PLY file.
    pub uri: String,
    /// Frame of the points (`scanner_<id>`).
    pub frame_id: String,
    /// Scanner pose in `map` (scanner frame → map); on disk `[x, y, z, qx, qy, qz, qw]`.
    #[serde(with = "bimscan_core::pose::xyz_qxyzw")]
    pub pose: Isometry3<f64>,
    /// Number of points in the file.
    pub point_count: u64,
    /// Bounds of the points in their own frame.
    pub bounds_min: [f32; 3],
    /// Bounds of the points in their own frame.
    pub bounds_max: [f32; 3],
    /// Per-point fields in the file.
    pub fields: Vec<String>,
    /// Settings the scan was taken with.
    pub settings: ScanSettings,
    /// Driver that took it.
    pub driver: String,
    /// Start time, seconds since the Unix epoch.
    pub started_unix_s: f64,
    /// Wall time from trigger to persisted file.
    pub duration_s: f64,
}
