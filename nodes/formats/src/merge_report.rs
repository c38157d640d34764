//! `merge.json`, the report of a cloud merge (written by `bimscan merge` and the cloud_merger
//! node next to `site.ply`): the cloud, its frame and point count, the time taken, and how
//! each station was placed.

use std::path::Path;

use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use crate::error::{read_text, FormatError};

/// How one station was placed.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StationAlignment {
    /// Station id.
    pub id: String,
    /// Final pose in `map` (scanner frame → map); on disk `[x, y, z, qx, qy, qz, qw]`.
    #[serde(with = "bimscan_core::pose::xyz_qxyzw")]
    pub pose: Isometry3<f64>,
    /// Translation of the correction from the prior (metres).
    pub correction_m: f64,
    /// Rotation of the correction from the prior (degrees).
    pub correction_deg: f64,
    /// Share of registration points with a correspondence.
    pub overlap: f64,
    /// RMS point-to-plane distance after alignment (millimetres).
    pub rms_mm: f64,
    /// True when the correction was applied, false when the prior was kept.
    pub accepted: bool,
    /// Why the prior was kept, when it was.
    pub note: Option<String>,
}

/// The file's top level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MergeReport {
    /// Path of the merged cloud (`site.ply`).
    pub cloud: String,
    /// Frame of the merged cloud (`map`).
    pub frame: String,
    /// Points in the merged cloud.
    pub points: usize,
    /// Seconds from reading the first station to the written files.
    pub seconds: f64,
    /// Per station, in input order.
    pub stations: Vec<StationAlignment>,
}

impl MergeReport {
    /// Reads a `merge.json`.
    pub fn read(path: &Path) -> Result<Self, FormatError> {
        serde_json::from_str(&read_text(path)?).map_err(|e| FormatError::parse(path, e))
    }

    /// Writes the report (pretty JSON, keys sorted at every level as the file has always
    /// had them).
    pub fn write(&self, path: &Path) -> Result<(), FormatError> {
        // Through a `Value`, whose maps are sorted: the key order does not follow the fields.
        let json = serde_json::to_value(self)
            .and_then(|v| serde_json::to_string_pretty(&v))
            .map_err(|e| FormatError::parse(path, e))?;
        std::fs::write(path, json).map_err(|e| FormatError::io(path, e))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    #[test]
    fn reports_read_back_with_their_pose_arrays() {
        let pose = Isometry3::new(Vector3::new(1.0, 2.0, 1.3), Vector3::z() * 0.4);
        let report = MergeReport {
            frame: "map".into(),
            cloud: "/tmp/site.ply".into(),
            points: 12,
            seconds: 1.5,
            stations: vec![StationAlignment {
                id: "s01".into(),
                pose,
                correction_m: 0.01,
                correction_deg: 0.2,
                overlap: 0.9,
                rms_mm: 1.1,
                accepted: false,
                note: Some("kept the prior".into()),
            }],
        };
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("merge.json");
        report.write(&p).unwrap();
        let v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&p).unwrap()).unwrap();
        let q = pose.rotation.quaternion();
        let on_disk: Vec<f64> = serde_json::from_value(v["stations"][0]["pose"].clone()).unwrap();
        let expected = [1.0, 2.0, 1.3, q.i, q.j, q.k, q.w];
        assert_eq!(on_disk.len(), 7);
        for (a, b) in on_disk.iter().zip(expected) {
            assert!((a - b).abs() < 1e-15, "{on_disk:?} vs {expected:?}");
        }
        let text = std::fs::read_to_string(&p).unwrap();
        let at = |key: &str| text.find(&format!("\"{key}\"")).unwrap();
        let top = ["cloud", "frame", "points", "seconds", "stations"];
        assert!(top.windows(2).all(|w| at(w[0]) < at(w[1])), "{text}");
        assert!(at("accepted") < at("id") && at("id") < at("pose"), "{text}");
        let back = MergeReport::read(&p).unwrap();
        assert_eq!(back.stations[0].note, report.stations[0].note);
        assert!(back.stations[0].pose.rotation.angle_to(&pose.rotation) < 1e-12);
    }
}
