//! XYZ text clouds: one point per line, `x y z`, `x y z intensity`, `x y z r g b` or
//! `x y z intensity r g b` (the PTS layout), separated by whitespace, commas or semicolons.
//!
//! Lines starting with `#` or `//` are comments; a first line holding a single integer (the
//! PTS point count) is skipped. The column count of the first data line fixes the layout; every
//! other line must have the same count.

use super::text::{fields, parse_lines};
use super::{open_bytes, CloudFormat, LoadReport, ReadLimits};
use crate::cloud::{CloudError, CloudResult, PointCloud};
use nalgebra::Point3;
use std::io::Write;
use std::path::Path;

/// Reads an XYZ/PTS text file.
pub fn read_xyz(path: &Path) -> CloudResult<(PointCloud, LoadReport)> {
    read_xyz_with_limits(path, &ReadLimits::default())
}

/// [`read_xyz`] with explicit limits.
pub fn read_xyz_with_limits(
    path: &Path,
    limits: &ReadLimits,
) -> CloudResult<(PointCloud, LoadReport)> {
    let bytes = open_bytes(path)?;
    parse_xyz_with_limits(&bytes, &path.display().to_string(), limits)
}

fn is_comment(line: &str) -> bool {
    line.is_empty() || line.starts_with('#') || line.starts_with("//")
}

/// Parses XYZ text held in memory; `source_name` labels errors.
pub fn parse_xyz(body: &[u8], source_name: &str) -> CloudResult<(PointCloud, LoadReport)> {
    parse_xyz_with_limits(body, source_name, &ReadLimits::default())
}

/// [`parse_xyz`] with explicit limits.
pub fn parse_xyz_with_limits(
    body: &[u8],
    source_name: &str,
    limits: &ReadLimits,
) -> CloudResult<(PointCloud, LoadReport)> {
    // Find the first data line to fix the column layout, skipping a PTS count line.
    let text_start = std::str::from_utf8(&body[..body.len().min(4096)])
        .unwrap_or_else(|e| std::str::from_utf8(&body[..e.valid_up_to()]).unwrap_or(""));
    let mut columns = None;
    let mut skip_first = false;
    for (n, line) in text_start.lines().map(str::trim).enumerate() {
        if is_comment(line) {
            continue;
        }
        let cols = fields(line).count();
        if n == 0 && cols == 1 && line.parse::<u64>().is_ok() {
            skip_first = true;
            continue;
        }
        columns = Some(cols);
        break;
    }
    let columns = columns.ok_or_else(|| CloudError::header(source_name, "no data line found"))?;
    if !matches!(columns, 3 | 4 | 6 | 7) {
        return Err(CloudError::header(
            source_name,
            format!("{columns} columns per line; expected 3 (xyz), 4 (xyz i), 6 (xyz rgb) or 7 (xyz i rgb)"),
        ));
    }
    let body = if skip_first {
        let nl = body
            .iter()
            .position(|&b| b == b'\n')
            .map_or(body.len(), |p| p + 1);
        &body[nl..]
    } else {
        body
    };
    let records = parse_lines(body, |line| {
        if is_comment(line) {
            return Ok(None);
        }
        let mut v = [0f32; 7];
        let mut n = 0;
        for f in fields(line) {
            if n == 7 {
                n += 1;
                break;
            }
            v[n] = f
                .parse::<f32>()
                .map_err(|_| format!("`{f}` is not a number"))?;
            n += 1;
        }
        if n != columns {
            return Err(format!("{n} columns, the file's first line has {columns}"));
        }
        Ok(Some(v))
    })
    .map_err(|e| CloudError::data(source_name, e.line + usize::from(skip_first), e.message))?;
    limits.check_points(source_name, "the file's lines", records.len() as u64)?;

    let rgb_at = match columns {
        6 => Some(3),
        7 => Some(4),
        _ => None,
    };
    let mut cloud = PointCloud {
        points: records
            .iter()
            .map(|r| Point3::new(r[0], r[1], r[2]))
            .collect(),
        intensity: matches!(columns, 4 | 7).then(|| records.iter().map(|r| r[3]).collect()),
        rgb: rgb_at.map(|c| {
            records
                .iter()
                .map(|r| [to_u8(r[c]), to_u8(r[c + 1]), to_u8(r[c + 2])])
                .collect()
        }),
    };
    drop(records);
    let in_file = cloud.len();
    let dropped = cloud.drop_non_finite();
    let report = LoadReport::single(CloudFormat::Xyz, in_file, &cloud, dropped);
    Ok((cloud, report))
}

/// Colour channels in text files are 0..255 numbers; out-of-range values are clamped.
fn to_u8(v: f32) -> u8 {
    v.clamp(0.0, 255.0).round() as u8
}

/// Writes `x y z [intensity] [r g b]` lines (the layout [`read_xyz`] reads back).
pub fn write_xyz(path: &Path, cloud: &PointCloud) -> CloudResult<()> {
    cloud.validate()?;
    let file = std::fs::File::create(path).map_err(|e| CloudError::io(path, e))?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
    let io = |e| CloudError::io(path, e);
    for (i, p) in cloud.points.iter().enumerate() {
        write!(w, "{} {} {}", p.x, p.y, p.z).map_err(io)?;
        if let Some(v) = &cloud.intensity {
            write!(w, " {}", v[i]).map_err(io)?;
        }
        if let Some(c) = &cloud.rgb {
            write!(w, " {} {} {}", c[i][0], c[i][1], c[i][2]).map_err(io)?;
        }
        w.write_all(b"\n").map_err(io)?;
    }
    w.flush().map_err(io)
}
