//! E57 through the `e57` crate: every scan of the file, each with its pose applied (so the
//! result is in the file's common frame), cartesian or spherical coordinates (FARO exports),
//! scaled integers, intensity (normalised to 0..1 by the file's limits) and colour. Invalid
//! points (the file's invalid-state flags, direction-only returns) are skipped and counted.

use super::{capped_capacity, guard_library, CloudFormat, LoadReport, ReadLimits};
use crate::cloud::{CloudError, CloudResult, PointCloud};
use nalgebra::Point3;
use std::path::Path;

/// Coordinates beyond this (m) are shifted so `f32` keeps millimetres.
const SHIFT_BEYOND: f64 = 10_000.0;

/// Reads all scans of an E57 file into one cloud.
pub fn read_e57(path: &Path) -> CloudResult<(PointCloud, LoadReport)> {
    read_e57_with_limits(path, &ReadLimits::default())
}

/// [`read_e57`] with explicit limits.
pub fn read_e57_with_limits(
    path: &Path,
    limits: &ReadLimits,
) -> CloudResult<(PointCloud, LoadReport)> {
    let src = path.display().to_string();
    guard_library(&src, "e57", || read_checked(path, &src, limits))
}

fn read_checked(
    path: &Path,
    src: &str,
    limits: &ReadLimits,
) -> CloudResult<(PointCloud, LoadReport)> {
    let file_len = std::fs::metadata(path)
        .map_err(|e| CloudError::io(path, e))?
        .len();
    let src = src.to_owned();
    let err = |e: e57::Error| CloudError::Format {
        source_name: src.clone(),
        message: e.to_string(),
    };
    let mut reader = e57::E57Reader::from_file(path).map_err(err)?;
    let scans = reader.pointclouds();
    if scans.is_empty() {
        return Err(CloudError::Format {
            source_name: src,
            message: "file holds no point cloud (Data3D is empty)".into(),
        });
    }
    let total = scans
        .iter()
        .map(|s| s.records)
        .fold(0u64, u64::saturating_add);
    limits.check_points(&src, "the scans' recordCount", total)?;
    let any_intensity = scans.iter().any(|s| s.has_intensity());
    let any_colour = scans.iter().any(|s| s.has_color());
    // recordCount comes from the XML: reserve no more than the file's bytes could hold (a
    // record takes at least one byte unless its fields are constant).
    let reserve = capped_capacity(total, file_len, 1);
    let mut cloud = PointCloud {
        points: Vec::with_capacity(reserve),
        intensity: any_intensity.then(|| Vec::with_capacity(reserve)),
        rgb: any_colour.then(|| Vec::with_capacity(reserve)),
    };
    let mut shift: Option<[f64; 3]> = None;
    let (mut invalid, mut non_finite, mut records) = (0usize, 0usize, 0usize);
    let mut origins = Vec::with_capacity(scans.len());
    for scan in &scans {
        let t = scan.transform.clone().unwrap_or_default();
        origins.push([t.translation.x, t.translation.y, t.translation.z]);
        let mut points = reader.pointcloud_simple(scan).map_err(err)?;
        points.spherical_to_cartesian(true);
        points.apply_pose(true);
        points.intensity_to_color(false);
        points.normalize_intensity(true);
        points.normalize_color(true);
        for p in points {
            let p = p.map_err(err)?;
            records += 1;
            if records as u64 > total {
                return Err(CloudError::data(
                    &src,
                    records,
                    format!("more records than the scans' recordCount ({total})"),
                ));
            }
            let e57::CartesianCoordinate::Valid { x, y, z } = p.cartesian else {
                invalid += 1;
                continue;
            };
            if !(x.is_finite() && y.is_finite() && z.is_finite()) {
                non_finite += 1;
                continue;
            }
            let s = *shift.get_or_insert_with(|| {
                if x.abs().max(y.abs()).max(z.abs()) > SHIFT_BEYOND {
                    [x, y, z].map(|v| (v / 1000.0).round() * 1000.0)
                } else {
                    [0.0; 3]
                }
            });
            cloud.points.push(Point3::new(
                (x - s[0]) as f32,
                (y - s[1]) as f32,
                (z - s[2]) as f32,
            ));
            if let Some(v) = &mut cloud.intensity {
                v.push(p.intensity.unwrap_or(0.0));
            }
            if let Some(v) = &mut cloud.rgb {
                let c = p.color.map_or([0, 0, 0], |c| {
                    [c.red, c.green, c.blue].map(|x| (x.clamp(0.0, 1.0) * 255.0).round() as u8)
                });
                v.push(c);
            }
        }
    }
    let s = shift.unwrap_or([0.0; 3]);
    for o in &mut origins {
        *o = [o[0] - s[0], o[1] - s[1], o[2] - s[2]];
    }
    let report = LoadReport {
        format: CloudFormat::E57,
        points_in_file: records - invalid,
        points_loaded: cloud.len(),
        non_finite_dropped: non_finite,
        invalid_flagged: invalid,
        scans: scans.len(),
        origin_shift: shift.unwrap_or([0.0; 3]),
        scan_origins: origins,
    };
    Ok((cloud, report))
}

/// Rewrites the CRC-32C (Castagnoli, stored big endian) at the end of every 1024-byte page,
/// so a fuzzer's mutations reach the parser instead of stopping at the page check.
#[doc(hidden)]
pub fn fix_page_crcs(bytes: &mut [u8]) {
    const PAGE: usize = 1024;
    for page in bytes.chunks_exact_mut(PAGE) {
        let crc = crc32c(&page[..PAGE - 4]);
        page[PAGE - 4..].copy_from_slice(&crc.to_be_bytes());
    }
}

fn crc32c(data: &[u8]) -> u32 {
    !data.iter().fold(!0u32, |mut crc, &b| {
        crc ^= b as u32;
        for _ in 0..8 {
            crc = (crc >> 1) ^ (0x82F6_3B78 & 0u32.wrapping_sub(crc & 1));
        }
        crc
    })
}

/// The logical (CRC-free) bytes of a paged E57 file and back: `edit` gets the XML section
/// and returns its replacement (padded or squeezed to the same length by the caller).
#[doc(hidden)]
pub fn edit_xml(bytes: &[u8], edit: impl FnOnce(&str) -> String) -> Option<Vec<u8>> {
    const PAGE: usize = 1024;
    const DATA: usize = PAGE - 4;
    let u64_at = |at: usize| -> Option<u64> {
        Some(u64::from_le_bytes(bytes.get(at..at + 8)?.try_into().ok()?))
    };
    let (offset, length) = (u64_at(24)? as usize, u64_at(32)? as usize);
    let logical = |physical: usize| physical / PAGE * DATA + physical % PAGE;
    let physical = |logical: usize| logical / DATA * PAGE + logical % DATA;
    let start = logical(offset);
    let mut flat: Vec<u8> = bytes
        .chunks(PAGE)
        .flat_map(|p| &p[..p.len().min(DATA)])
        .copied()
        .collect();
    let xml = std::str::from_utf8(flat.get(start..start + length)?).ok()?;
    let mut new = edit(xml).into_bytes();
    new.resize(length, b' ');
    flat[start..start + length].copy_from_slice(&new);
    let mut out = bytes.to_vec();
    for (i, &b) in flat.iter().enumerate() {
        out[physical(i)] = b;
    }
    fix_page_crcs(&mut out);
    Some(out)
}
