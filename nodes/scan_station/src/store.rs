//! The scan store: every finished station scan persisted before it is announced.
//!
//! Layout of a store folder:
//! - `station_<id>.ply`: the station cloud in the scanner frame (binary PLY, x y z intensity);
//! - `station_<id>.json`: its [`StationRecord`] (pose, settings, counts, bounds, timing);
//! - `index.json`: the records of all finished stations, rewritten after each save.
//!
//! Files are written to a temporary name and renamed, so a crash never leaves a half cloud
//! under a final name and a re-run can tell which stations are done.

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use bimscan_maps::cloud::io::ply::{write_ply, PlyWriteOptions};
use bimscan_maps::cloud::PointCloud;
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use crate::settings::ScanSettings;
use crate::workflow::StationRequest;

/// Why the store failed.
#[derive(Debug, thiserror::Error)]
pub enum StoreError {
    /// A file could not be written or read.
    #[error("scan store {path}: {message}")]
    Io {
        /// The file.
        path: PathBuf,
        /// What happened.
        message: String,
    },
    /// A station id that cannot be a file name.
    #[error("station id {0:?} must be 1-64 characters of [A-Za-z0-9_-]")]
    BadStationId(String),
}

/// Checks that a station id can name files in the store (no path tricks).
pub fn validate_station_id(id: &str) -> Result<(), StoreError> {
    let ok = !id.is_empty()
        && id.len() <= 64
        && id
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-');
    if ok {
        Ok(())
    } else {
        Err(StoreError::BadStationId(id.to_string()))
    }
}

/// A persisted station scan: what a `bimscan_msgs/CloudRef` announces.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StationRecord {
    /// Station id.
    pub station_id: String,
    /// Absolute path of the PLY file.
    pub uri: String,
    /// Frame of the points (`scanner_<id>`).
    pub frame_id: String,
    /// Scanner pose in `map`: translation x, y, z and quaternion x, y, z, w.
    pub pose: [f64; 7],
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

impl StationRecord {
    /// The scanner pose as an isometry (scanner frame → map).
    pub fn isometry(&self) -> Isometry3<f64> {
        let [x, y, z, qx, qy, qz, qw] = self.pose;
        let q =
            nalgebra::UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(qw, qx, qy, qz));
        Isometry3::from_parts(nalgebra::Translation3::new(x, y, z), q)
    }
}

/// A folder of persisted station scans.
#[derive(Debug, Clone)]
pub struct ScanStore {
    dir: PathBuf,
}

fn io_err(path: &Path, e: impl std::fmt::Display) -> StoreError {
    StoreError::Io {
        path: path.to_path_buf(),
        message: e.to_string(),
    }
}

impl ScanStore {
    /// Opens (creating if needed) the store folder.
    pub fn open(dir: impl Into<PathBuf>) -> Result<Self, StoreError> {
        let dir = dir.into();
        std::fs::create_dir_all(&dir).map_err(|e| io_err(&dir, e))?;
        let dir = dir.canonicalize().map_err(|e| io_err(&dir, e))?;
        Ok(Self { dir })
    }

    /// The store folder.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// Persists a station cloud and its record, then updates the index.
    pub fn save(
        &self,
        request: &StationRequest,
        cloud: &PointCloud,
        started: SystemTime,
        driver: &str,
    ) -> Result<StationRecord, StoreError> {
        let id = &request.station_id;
        validate_station_id(id)?;
        let ply = self.dir.join(format!("station_{id}.ply"));
        let tmp = self.dir.join(format!(".station_{id}.ply.tmp"));
        write_ply(&tmp, cloud, &PlyWriteOptions::default()).map_err(|e| io_err(&tmp, e))?;
        std::fs::rename(&tmp, &ply).map_err(|e| io_err(&ply, e))?;
        let (bounds_min, bounds_max) = bounds(cloud);
        let p = &request.scanner_pose;
        let q = p.rotation.quaternion();
        let started_unix_s = started
            .duration_since(SystemTime::UNIX_EPOCH)
            .map_or(0.0, |d| d.as_secs_f64());
        let duration_s = SystemTime::now()
            .duration_since(started)
            .map_or(0.0, |d| d.as_secs_f64());
        let mut fields = vec!["x".to_string(), "y".into(), "z".into()];
        if cloud.intensity.is_some() {
            fields.push("intensity".into());
        }
        if cloud.rgb.is_some() {
            fields.extend(["red".into(), "green".into(), "blue".into()]);
        }
        let record = StationRecord {
            station_id: id.clone(),
            uri: ply.to_string_lossy().into_owned(),
            frame_id: format!("scanner_{id}"),
            pose: [
                p.translation.x,
                p.translation.y,
                p.translation.z,
                q.i,
                q.j,
                q.k,
                q.w,
            ],
            point_count: cloud.len() as u64,
            bounds_min,
            bounds_max,
            fields,
            settings: request.settings.clone(),
            driver: driver.to_string(),
            started_unix_s,
            duration_s,
        };
        self.write_json(&self.dir.join(format!("station_{id}.json")), &record)?;
        let mut all = self.records()?;
        all.retain(|r| r.station_id != record.station_id);
        all.push(record.clone());
        self.write_json(&self.dir.join("index.json"), &all)?;
        Ok(record)
    }

    /// Rewrites the record of an already saved station, e.g. with the pose the robot's
    /// localization reported once it is known.
    pub fn replace_record(&self, record: &StationRecord) -> Result<(), StoreError> {
        validate_station_id(&record.station_id)?;
        let mut all = self.records()?;
        let Some(slot) = all.iter_mut().find(|r| r.station_id == record.station_id) else {
            return Err(io_err(
                &self.dir,
                format!("station {} is not in the store", record.station_id),
            ));
        };
        *slot = record.clone();
        self.write_json(
            &self.dir.join(format!("station_{}.json", record.station_id)),
            record,
        )?;
        self.write_json(&self.dir.join("index.json"), &all)
    }

    /// Records of all finished stations (empty for a new store).
    pub fn records(&self) -> Result<Vec<StationRecord>, StoreError> {
        let index = self.dir.join("index.json");
        if !index.exists() {
            return Ok(Vec::new());
        }
        let text = std::fs::read_to_string(&index).map_err(|e| io_err(&index, e))?;
        serde_json::from_str(&text).map_err(|e| io_err(&index, e))
    }

    fn write_json<T: Serialize>(&self, path: &Path, value: &T) -> Result<(), StoreError> {
        let tmp = path.with_extension("json.tmp");
        let text = serde_json::to_string_pretty(value).map_err(|e| io_err(path, e))?;
        std::fs::write(&tmp, text).map_err(|e| io_err(&tmp, e))?;
        std::fs::rename(&tmp, path).map_err(|e| io_err(path, e))
    }
}

fn bounds(cloud: &PointCloud) -> ([f32; 3], [f32; 3]) {
    if cloud.is_empty() {
        return ([0.0; 3], [0.0; 3]);
    }
    let mut lo = [f32::INFINITY; 3];
    let mut hi = [f32::NEG_INFINITY; 3];
    for p in &cloud.points {
        for k in 0..3 {
            lo[k] = lo[k].min(p[k]);
            hi[k] = hi[k].max(p[k]);
        }
    }
    (lo, hi)
}
