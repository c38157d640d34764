//! The scan store: every finished station scan persisted before it is announced.
//!
//! Layout of a store folder:
//! - `station_<id>.ply`: the station cloud in the scanner frame (binary PLY, x y z intensity);
//! - `station_<id>.json`: its [`StationRecord`] (pose, settings, counts, bounds, timing);
//! - `index.json`: the records of all finished stations, rewritten after each save.
//!
//! Every file is written durably (temporary name, flushed, renamed, folder flushed), so a
//! crash never leaves a half cloud or record under a final name and a re-run can tell which
//! stations are done. The station records are the truth: an index that is missing, empty or
//! corrupt (a crash of an older writer, a full disk) is rebuilt from them.

mod durable;
mod record;
mod settings;

use std::path::{Path, PathBuf};
use std::time::SystemTime;

use bimscan_maps::cloud::io::ply::{write_ply, PlyWriteOptions};
use bimscan_maps::cloud::PointCloud;
use nalgebra::Isometry3;
use serde::Serialize;

pub use record::StationRecord;
pub use settings::{ScanSettings, SettingsError, FULL_RESOLUTION_STEPS, RESOLUTION_DIVISORS};

/// The index file of a store folder.
pub const INDEX_FILE: &str = "index.json";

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

    fn record_path(&self, id: &str) -> PathBuf {
        self.dir.join(format!("station_{id}.json"))
    }

    fn index_path(&self) -> PathBuf {
        self.dir.join(INDEX_FILE)
    }

    /// Persists a station cloud (taken from `scanner_pose` with `settings` by `driver`,
    /// triggered at `started`) and its record, then updates the index.
    pub fn save(
        &self,
        station_id: &str,
        scanner_pose: &Isometry3<f64>,
        settings: &ScanSettings,
        cloud: &PointCloud,
        started: SystemTime,
        driver: &str,
    ) -> Result<StationRecord, StoreError> {
        validate_station_id(station_id)?;
        let ply = self.dir.join(format!("station_{station_id}.ply"));
        let tmp = durable::temp_path(&ply);
        write_ply(&tmp, cloud, &PlyWriteOptions::default()).map_err(|e| io_err(&tmp, e))?;
        durable::commit(&tmp, &ply).map_err(|e| io_err(&ply, e))?;
        let (bounds_min, bounds_max) = bounds(cloud);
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
            station_id: station_id.to_string(),
            uri: ply.to_string_lossy().into_owned(),
            frame_id: format!("scanner_{station_id}"),
            pose: *scanner_pose,
            point_count: cloud.len() as u64,
            bounds_min,
            bounds_max,
            fields,
            settings: settings.clone(),
            driver: driver.to_string(),
            started_unix_s,
            duration_s,
        };
        self.write_json(&self.record_path(station_id), &record)?;
        let mut all = self.records()?;
        all.retain(|r| r.station_id != record.station_id);
        all.push(record.clone());
        self.write_json(&self.index_path(), &all)?;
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
        self.write_json(&self.record_path(&record.station_id), record)?;
        self.write_json(&self.index_path(), &all)
    }

    /// Records of all finished stations, in the order they were saved (empty for a new
    /// store). An index that is missing, empty or unreadable is rebuilt in memory from the
    /// station records ([`ScanStore::rebuild_index`] also writes it back).
    pub fn records(&self) -> Result<Vec<StationRecord>, StoreError> {
        let index = self.index_path();
        match std::fs::read_to_string(&index) {
            Ok(text) => match serde_json::from_str::<Vec<StationRecord>>(&text) {
                Ok(all) if !all.is_empty() || !self.has_station_records()? => Ok(all),
                _ => self.station_records(),
            },
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => self.station_records(),
            Err(e) => Err(io_err(&index, e)),
        }
    }

    /// Rebuilds `index.json` from the `station_<id>.json` records and returns them (ordered
    /// by start time, then id).
    pub fn rebuild_index(&self) -> Result<Vec<StationRecord>, StoreError> {
        let all = self.station_records()?;
        self.write_json(&self.index_path(), &all)?;
        Ok(all)
    }

    /// Names of the station record files in the folder.
    fn station_record_files(&self) -> Result<Vec<PathBuf>, StoreError> {
        let entries = std::fs::read_dir(&self.dir).map_err(|e| io_err(&self.dir, e))?;
        let mut files = Vec::new();
        for entry in entries {
            let path = entry.map_err(|e| io_err(&self.dir, e))?.path();
            let name = path.file_name().map(|n| n.to_string_lossy().into_owned());
            if name.is_some_and(|n| n.starts_with("station_") && n.ends_with(".json")) {
                files.push(path);
            }
        }
        Ok(files)
    }

    fn has_station_records(&self) -> Result<bool, StoreError> {
        Ok(!self.station_record_files()?.is_empty())
    }

    /// Every station record in the folder, ordered by start time, then id.
    fn station_records(&self) -> Result<Vec<StationRecord>, StoreError> {
        let mut all = Vec::new();
        for path in self.station_record_files()? {
            let text = std::fs::read_to_string(&path).map_err(|e| io_err(&path, e))?;
            let record: StationRecord =
                serde_json::from_str(&text).map_err(|e| io_err(&path, e))?;
            all.push(record);
        }
        all.sort_by(|a, b| {
            a.started_unix_s
                .total_cmp(&b.started_unix_s)
                .then_with(|| a.station_id.cmp(&b.station_id))
        });
        Ok(all)
    }

    fn write_json<T: Serialize>(&self, path: &Path, value: &T) -> Result<(), StoreError> {
        let text = serde_json::to_string_pretty(value).map_err(|e| io_err(path, e))?;
        durable::write_file(path, text.as_bytes()).map_err(|e| io_err(path, e))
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

#[cfg(test)]
mod tests;
