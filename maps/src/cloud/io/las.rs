//! LAS and LAZ through the `las` crate (LAZ via its `laz` feature): positions (scaled and
//! offset by the header), intensity (u16, scaled to 0..1), colour (u16 per channel, scaled to
//! 0..255). Georeferenced coordinates are shifted by a round offset so `f32` keeps
//! millimetres; the shift is in the report.

use super::{CloudFormat, LoadReport};
use crate::cloud::{CloudError, CloudResult, PointCloud};
use nalgebra::Point3;
use std::path::Path;

/// Reads a LAS or LAZ file.
pub fn read_las(path: &Path) -> CloudResult<(PointCloud, LoadReport)> {
    let src = path.display().to_string();
    let err = |e: las::Error| CloudError::Format {
        source_name: src.clone(),
        message: e.to_string(),
    };
    let mut reader = las::Reader::from_path(path).map_err(err)?;
    let header = reader.header().clone();
    let n = header.number_of_points() as usize;
    let format = header.point_format();
    let has_colour = format.has_color;
    let b = header.bounds();
    let centre = [
        (b.min.x + b.max.x) / 2.0,
        (b.min.y + b.max.y) / 2.0,
        (b.min.z + b.max.z) / 2.0,
    ];
    let shift = if centre.iter().any(|c| c.abs() > 10_000.0) {
        centre.map(|v| (v / 1000.0).round() * 1000.0)
    } else {
        [0.0; 3]
    };
    let mut cloud = PointCloud {
        points: Vec::with_capacity(n),
        intensity: Some(Vec::with_capacity(n)),
        rgb: has_colour.then(|| Vec::with_capacity(n)),
    };
    let (mut records, mut non_finite) = (0usize, 0usize);
    let mut batch = Vec::with_capacity(1 << 16);
    loop {
        batch.clear();
        let got = reader.read_points_into(1 << 16, &mut batch).map_err(err)?;
        if got == 0 {
            break;
        }
        for p in &batch {
            records += 1;
            if !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()) {
                non_finite += 1;
                continue;
            }
            cloud.points.push(Point3::new(
                (p.x - shift[0]) as f32,
                (p.y - shift[1]) as f32,
                (p.z - shift[2]) as f32,
            ));
            if let Some(v) = &mut cloud.intensity {
                v.push(p.intensity as f32 / 65535.0);
            }
            if let Some(v) = &mut cloud.rgb {
                let c = p.color.unwrap_or_default();
                v.push([c.red, c.green, c.blue].map(|x| (x >> 8) as u8));
            }
        }
    }
    if records < n {
        return Err(CloudError::ShortData {
            source_name: src,
            expected: n,
            found: records,
        });
    }
    let mut report = LoadReport::single(CloudFormat::Las, records, &cloud, non_finite);
    report.origin_shift = shift;
    Ok((cloud, report))
}
