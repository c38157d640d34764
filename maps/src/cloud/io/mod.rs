//! Point-cloud file I/O: one entry point [`read_cloud`] dispatching on the extension, and one
//! module per format. Every reader returns a [`LoadReport`] beside the cloud: points with a NaN
//! or infinite coordinate are dropped and counted there, never silently kept or lost.

pub mod e57;
pub mod las;
mod lzf;
pub mod pcd;
pub mod ply;
mod text;
pub mod xyz;

use super::{CloudError, CloudResult, PointCloud};
use std::path::Path;

/// File formats the module reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CloudFormat {
    /// Stanford PLY, ascii or binary.
    Ply,
    /// PCL's PCD, ascii, binary or binary_compressed.
    Pcd,
    /// ASTM E57 (all scans, poses applied).
    E57,
    /// ASPRS LAS or LAZ.
    Las,
    /// Whitespace/comma separated text: `x y z [intensity] [r g b]` per line (.xyz, .txt, .pts).
    Xyz,
}

impl CloudFormat {
    /// The format a file name's extension names (case-insensitive).
    pub fn from_path(path: &Path) -> CloudResult<Self> {
        let ext = path
            .extension()
            .and_then(|e| e.to_str())
            .map(str::to_ascii_lowercase)
            .unwrap_or_default();
        match ext.as_str() {
            "ply" => Ok(Self::Ply),
            "pcd" => Ok(Self::Pcd),
            "e57" => Ok(Self::E57),
            "las" | "laz" => Ok(Self::Las),
            "xyz" | "txt" | "pts" | "asc" | "csv" => Ok(Self::Xyz),
            _ => Err(CloudError::UnsupportedFormat(path.to_owned())),
        }
    }
}

/// What a reader saw besides the points it returned.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct LoadReport {
    /// Format read.
    pub format: CloudFormat,
    /// Records present in the file (finite or not, invalid-state points excluded).
    pub points_in_file: usize,
    /// Points returned.
    pub points_loaded: usize,
    /// Points dropped because a coordinate was NaN or infinite.
    pub non_finite_dropped: usize,
    /// Points the file itself flags invalid (E57 invalid state), skipped.
    pub invalid_flagged: usize,
    /// Scans (stations) merged into the cloud; 1 for single-cloud formats.
    pub scans: usize,
    /// Offset subtracted from every coordinate to keep `f32` precision (large georeferenced
    /// coordinates); add it back to get file coordinates. Zero when none was needed.
    pub origin_shift: [f64; 3],
    /// Scanner positions in the cloud's frame when the file records them (E57 scan poses, the
    /// PCD VIEWPOINT): viewpoints for normal orientation. Empty when unknown.
    pub scan_origins: Vec<[f64; 3]>,
}

impl LoadReport {
    /// A report for a single-cloud file after NaN dropping.
    pub(crate) fn single(
        format: CloudFormat,
        points_in_file: usize,
        cloud: &PointCloud,
        dropped: usize,
    ) -> Self {
        Self {
            format,
            points_in_file,
            points_loaded: cloud.len(),
            non_finite_dropped: dropped,
            invalid_flagged: 0,
            scans: 1,
            origin_shift: [0.0; 3],
            scan_origins: Vec::new(),
        }
    }
}

/// Reads any supported point-cloud file, chosen by extension.
pub fn read_cloud(path: impl AsRef<Path>) -> CloudResult<(PointCloud, LoadReport)> {
    let path = path.as_ref();
    match CloudFormat::from_path(path)? {
        CloudFormat::Ply => ply::read_ply(path),
        CloudFormat::Xyz => xyz::read_xyz(path),
        CloudFormat::Pcd => pcd::read_pcd(path),
        CloudFormat::E57 => e57::read_e57(path),
        CloudFormat::Las => las::read_las(path),
    }
}

/// A read-only view of a whole file: memory-mapped when possible (no copy, pages shared with
/// the page cache), read into memory otherwise (pipes, special files).
pub(crate) enum FileBytes {
    Mapped(memmap2::Mmap),
    Owned(Vec<u8>),
}

impl std::ops::Deref for FileBytes {
    type Target = [u8];
    fn deref(&self) -> &[u8] {
        match self {
            FileBytes::Mapped(m) => m,
            FileBytes::Owned(v) => v,
        }
    }
}

pub(crate) fn open_bytes(path: &Path) -> CloudResult<FileBytes> {
    let file = std::fs::File::open(path).map_err(|e| CloudError::io(path, e))?;
    let meta = file.metadata().map_err(|e| CloudError::io(path, e))?;
    if meta.is_file() && meta.len() > 0 {
        // SAFETY: the map is read-only and lives only while we parse; a concurrent truncation
        // by another process is the one hazard of mmap, accepted as for every mmap reader.
        if let Ok(map) = unsafe { memmap2::Mmap::map(&file) } {
            return Ok(FileBytes::Mapped(map));
        }
    }
    std::fs::read(path)
        .map(FileBytes::Owned)
        .map_err(|e| CloudError::io(path, e))
}
