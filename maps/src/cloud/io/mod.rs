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

/// Default of [`ReadLimits::max_points`]: 500 M points (about 10 GB as a cloud with
/// intensity and colour), five times the largest cloud the pipelines were measured on.
pub const DEFAULT_MAX_POINTS: usize = 500_000_000;

/// What a reader accepts from an untrusted file beyond what its size bounds. Memory reserved
/// from header fields is always capped by what the file's real size can hold; these limits
/// stop files whose data expands (compressed bodies, zero-bit E57 fields) before they exhaust
/// memory.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ReadLimits {
    /// Most point records a file may announce or hold (before NaN dropping).
    pub max_points: usize,
}

impl Default for ReadLimits {
    fn default() -> Self {
        Self {
            max_points: DEFAULT_MAX_POINTS,
        }
    }
}

impl ReadLimits {
    /// Fails when `points` (announced by `field`) exceeds [`Self::max_points`].
    pub(crate) fn check_points(&self, src: &str, field: &str, points: u64) -> CloudResult<()> {
        if points > self.max_points as u64 {
            return Err(CloudError::header(
                src,
                format!(
                    "{field} announces {points} points, more than the limit of {} (ReadLimits::max_points)",
                    self.max_points
                ),
            ));
        }
        Ok(())
    }
}

/// Reads any supported point-cloud file, chosen by extension.
pub fn read_cloud(path: impl AsRef<Path>) -> CloudResult<(PointCloud, LoadReport)> {
    read_cloud_with_limits(path, &ReadLimits::default())
}

/// [`read_cloud`] with explicit limits.
pub fn read_cloud_with_limits(
    path: impl AsRef<Path>,
    limits: &ReadLimits,
) -> CloudResult<(PointCloud, LoadReport)> {
    let path = path.as_ref();
    match CloudFormat::from_path(path)? {
        CloudFormat::Ply => {
            ply::read_ply_with_limits(path, &[], limits).map(|(cloud, report, _)| (cloud, report))
        }
        CloudFormat::Xyz => xyz::read_xyz_with_limits(path, limits),
        CloudFormat::Pcd => pcd::read_pcd_with_limits(path, limits),
        CloudFormat::E57 => e57::read_e57_with_limits(path, limits),
        CloudFormat::Las => las::read_las_with_limits(path, limits),
    }
}

/// Runs a third-party format library on untrusted input, turning a panic inside it into an
/// error naming the file: malformed input must never take the process down.
pub(crate) fn guard_library<T>(
    src: &str,
    library: &str,
    f: impl FnOnce() -> CloudResult<T>,
) -> CloudResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|_| {
        Err(CloudError::Format {
            source_name: src.to_owned(),
            message: format!("the {library} library failed on malformed input"),
        })
    })
}

/// Capacity to reserve for `announced` items of at least `min_bytes` each from a source of
/// `available` bytes: never more than the bytes can hold, so a lying header cannot make a
/// reader allocate memory the file does not back.
pub(crate) fn capped_capacity(announced: u64, available: u64, min_bytes: u64) -> usize {
    let fits = available / min_bytes.max(1);
    usize::try_from(announced.min(fits)).unwrap_or(usize::MAX)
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

/// Limits the fuzz entry points use: small enough that a hostile header is refused long
/// before memory runs short, large enough for every seed.
#[doc(hidden)]
pub const FUZZ_LIMITS: ReadLimits = ReadLimits {
    max_points: 1 << 22,
};

/// Everything a reader does with untrusted bytes of `format`, for the fuzz targets and the
/// regression tests: parse (through a temporary file for the formats whose library reads
/// files), ignore the result. Must never panic.
#[doc(hidden)]
pub fn fuzz_cloud(format: CloudFormat, bytes: &[u8]) {
    let src = "fuzz";
    let _ = match format {
        CloudFormat::Ply => {
            ply::parse_ply_with_limits(bytes, src, &["nx"], &FUZZ_LIMITS).map(|(c, r, _)| (c, r))
        }
        CloudFormat::Pcd => pcd::parse_pcd_with_limits(bytes, src, &FUZZ_LIMITS),
        CloudFormat::Xyz => xyz::parse_xyz_with_limits(bytes, src, &FUZZ_LIMITS),
        CloudFormat::E57 | CloudFormat::Las => {
            let ext = if format == CloudFormat::E57 {
                "e57"
            } else {
                "las"
            };
            let path = std::env::temp_dir().join(format!(
                "bimscan-maps-fuzz-{}-{:?}.{ext}",
                std::process::id(),
                std::thread::current().id()
            ));
            if std::fs::write(&path, bytes).is_err() {
                return;
            }
            let r = read_cloud_with_limits(&path, &FUZZ_LIMITS);
            let _ = std::fs::remove_file(&path);
            r
        }
    };
}

/// The LZF decoder on untrusted bytes: the first 4 bytes (little endian) are the announced
/// size, the rest the compressed data. Whatever decodes must re-encode and decode back.
#[doc(hidden)]
pub fn fuzz_lzf(bytes: &[u8]) {
    let Some((head, data)) = bytes.split_first_chunk::<4>() else {
        return;
    };
    let expected = u32::from_le_bytes(*head) as usize;
    if let Ok(out) = lzf::decompress(data, expected) {
        let again = lzf::compress(&out);
        assert_eq!(
            lzf::decompress(&again, out.len()).as_deref(),
            Ok(&out[..]),
            "LZF round trip"
        );
    }
}

#[cfg(test)]
pub(crate) fn lzf_compress_for_tests(raw: &[u8]) -> Vec<u8> {
    lzf::compress(raw)
}
