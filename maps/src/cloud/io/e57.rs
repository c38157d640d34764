//! E57 through the `e57` crate: every scan of the file, each with its pose applied (so the
//! result is in the file's common frame), cartesian or spherical coordinates (FARO exports),
//! scaled integers, intensity (normalised to 0..1 by the file's limits) and colour. Invalid
//! points (the file's invalid-state flags, direction-only returns) are skipped and counted.

use super::{CloudFormat, LoadReport};
use crate::cloud::{CloudError, CloudResult, PointCloud};
use nalgebra::Point3;
use std::path::Path;

/// Coordinates beyond this (m) are shifted so `f32` keeps millimetres.
const SHIFT_BEYOND: f64 = 10_000.0;

/// Reads all scans of an E57 file into one cloud.
pub fn read_e57(path: &Path) -> CloudResult<(PointCloud, LoadReport)> {
    let src = path.display().to_string();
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
    let total: u64 = scans.iter().map(|s| s.records).sum();
    let any_intensity = scans.iter().any(|s| s.has_intensity());
    let any_colour = scans.iter().any(|s| s.has_color());
    let mut cloud = PointCloud {
        points: Vec::with_capacity(total as usize),
        intensity: any_intensity.then(|| Vec::with_capacity(total as usize)),
        rgb: any_colour.then(|| Vec::with_capacity(total as usize)),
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
