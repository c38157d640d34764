//! LAS and LAZ through the `las` crate (LAZ via its `laz` feature): positions (scaled and
//! offset by the header), intensity (u16, scaled to 0..1), colour (u16 per channel, scaled to
//! 0..255). Georeferenced coordinates are shifted by a round offset so `f32` keeps
//! millimetres; the shift is in the report.

use super::{capped_capacity, guard_library, open_bytes, CloudFormat, LoadReport, ReadLimits};
use crate::cloud::{CloudError, CloudResult, PointCloud};
use nalgebra::Point3;
use std::path::Path;

/// Smallest point record of each LAS point data format 0..=10.
const POINT_RECORD_MIN: [u16; 11] = [20, 28, 26, 34, 57, 63, 30, 36, 38, 59, 67];

/// What the raw header says, checked against the file's real size.
struct RawFacts {
    points: u64,
    /// Bytes of point data (uncompressed size for LAS, compressed for LAZ).
    point_bytes: u64,
    record_length: u64,
    compressed: bool,
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(b.get(at..at + 2)?.try_into().ok()?))
}
fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(b.get(at..at + 4)?.try_into().ok()?))
}
fn u64_at(b: &[u8], at: usize) -> Option<u64> {
    Some(u64::from_le_bytes(b.get(at..at + 8)?.try_into().ok()?))
}

/// Checks the public header block's sizes, offsets and counts against the file before the
/// `las` crate sees it (the crate reserves and reads what the header says): every error names
/// the header field.
fn check_raw_header(b: &[u8], src: &str) -> CloudResult<RawFacts> {
    let bad = |m: String| CloudError::header(src, m);
    let short = || {
        bad(format!(
            "file of {} bytes is shorter than a LAS header",
            b.len()
        ))
    };
    if !b.starts_with(b"LASF") {
        return Err(bad("file does not start with `LASF`".into()));
    }
    let len = b.len() as u64;
    let minor = *b.get(25).ok_or_else(short)?;
    let header_size = u16_at(b, 94).ok_or_else(short)? as u64;
    let need = match minor {
        0..=2 => 227,
        3 => 235,
        _ => 375,
    };
    if header_size < need || header_size > len {
        return Err(bad(format!(
            "header_size {header_size} is not within {need}..={len} (LAS 1.{minor}, file of {len} bytes)"
        )));
    }
    let offset = u32_at(b, 96).ok_or_else(short)? as u64;
    if offset < header_size || offset > len {
        return Err(bad(format!(
            "offset_to_point_data {offset} is not within {header_size}..={len}"
        )));
    }
    let vlrs = u32_at(b, 100).ok_or_else(short)?;
    let mut at = header_size;
    for i in 0..vlrs {
        let length = usize::try_from(at + 20)
            .ok()
            .and_then(|a| u16_at(b, a))
            .filter(|_| at + 54 <= offset)
            .ok_or_else(|| {
                bad(format!(
                    "number_of_variable_length_records {vlrs}: record {i} at byte {at} runs past offset_to_point_data {offset}"
                ))
            })?;
        at += 54 + length as u64;
        if at > offset {
            return Err(bad(format!(
                "variable length record {i}: record_length_after_header {length} runs past offset_to_point_data {offset}"
            )));
        }
    }
    let format_byte = b[104];
    let compressed = format_byte & 0x80 != 0;
    let format = (format_byte & 0x3f) as usize;
    let record_length = u16_at(b, 105).ok_or_else(short)?;
    let min = POINT_RECORD_MIN.get(format).ok_or_else(|| {
        bad(format!(
            "point_data_format_id {format} is not a LAS format (0..=10)"
        ))
    })?;
    if record_length < *min {
        return Err(bad(format!(
            "point_data_record_length {record_length} is below the {min} bytes of point format {format}"
        )));
    }
    let legacy = u32_at(b, 107).ok_or_else(short)? as u64;
    let mut points = legacy;
    let mut data_end = len;
    if minor >= 4 {
        let large = u64_at(b, 247).ok_or_else(short)?;
        // Readers differ on which count wins when both are set: check the larger.
        points = points.max(large);
        let evlr_start = u64_at(b, 235).ok_or_else(short)?;
        let evlrs = u32_at(b, 243).ok_or_else(short)?;
        if evlrs > 0 {
            if evlr_start < offset || evlr_start > len {
                return Err(bad(format!(
                    "start_of_first_extended_variable_length_record {evlr_start} is not within {offset}..={len}"
                )));
            }
            data_end = evlr_start;
            let mut at = evlr_start;
            for i in 0..evlrs {
                let length = usize::try_from(at + 20)
                    .ok()
                    .and_then(|a| u64_at(b, a))
                    .filter(|_| at + 60 <= len)
                    .ok_or_else(|| {
                        bad(format!(
                            "number_of_extended_variable_length_records {evlrs}: record {i} at byte {at} runs past the end ({len} bytes)"
                        ))
                    })?;
                at = at
                    .checked_add(60)
                    .and_then(|a| a.checked_add(length))
                    .filter(|&a| a <= len)
                    .ok_or_else(|| {
                        bad(format!(
                            "extended variable length record {i}: record_length_after_header {length} runs past the end ({len} bytes)"
                        ))
                    })?;
            }
        }
    }
    let point_bytes = data_end.saturating_sub(offset);
    if compressed {
        check_laz_chunk_table(b, offset, points, src)?;
    }
    if !compressed {
        let need = points.checked_mul(record_length as u64);
        if need.is_none_or(|n| n > point_bytes) {
            return Err(bad(format!(
                "number_of_point_records {points} x point_data_record_length {record_length} needs more than the {point_bytes} bytes of point data the file holds"
            )));
        }
    }
    Ok(RawFacts {
        points,
        point_bytes,
        record_length: record_length as u64,
        compressed,
    })
}

/// The LAZ chunk table's entry count, which the `laz` crate reserves before decoding: at most
/// one chunk per point and per byte of the file. Locating the table follows the crate (the
/// offset at the start of the point data, else the file's last 8 bytes).
fn check_laz_chunk_table(b: &[u8], data_start: u64, points: u64, src: &str) -> CloudResult<()> {
    let i64_at = |at: u64| {
        let at = usize::try_from(at).ok()?;
        Some(i64::from_le_bytes(
            b.get(at..at.checked_add(8)?)?.try_into().ok()?,
        ))
    };
    let after = |v: Option<i64>| v.filter(|&v| v > data_start as i64);
    let table =
        after(i64_at(data_start)).or_else(|| after(i64_at((b.len() as u64).saturating_sub(8))));
    let Some(table) = table else {
        return Ok(()); // no table: the crate reports it
    };
    let Some(chunks) = usize::try_from(table as u64)
        .ok()
        .and_then(|t| u32_at(b, t.checked_add(4)?))
    else {
        return Ok(()); // a table past the end: the crate's read fails without reserving
    };
    let most = points.min(b.len() as u64);
    if chunks as u64 > most {
        return Err(CloudError::header(
            src,
            format!(
                "LAZ chunk table at byte {table} announces {chunks} chunks, more than the {most} the file's points and bytes allow"
            ),
        ));
    }
    Ok(())
}

/// Reads a LAS or LAZ file.
pub fn read_las(path: &Path) -> CloudResult<(PointCloud, LoadReport)> {
    read_las_with_limits(path, &ReadLimits::default())
}

/// [`read_las`] with explicit limits.
pub fn read_las_with_limits(
    path: &Path,
    limits: &ReadLimits,
) -> CloudResult<(PointCloud, LoadReport)> {
    let src = path.display().to_string();
    let facts = check_raw_header(&open_bytes(path)?, &src)?;
    limits.check_points(&src, "number_of_point_records", facts.points)?;
    guard_library(&src, "las", || read_checked(path, &src, &facts, limits))
}

fn read_checked(
    path: &Path,
    src: &str,
    facts: &RawFacts,
    limits: &ReadLimits,
) -> CloudResult<(PointCloud, LoadReport)> {
    let err = |e: las::Error| CloudError::Format {
        source_name: src.to_owned(),
        message: e.to_string(),
    };
    let mut reader = las::Reader::from_path(path).map_err(err)?;
    let header = reader.header().clone();
    let n = usize::try_from(header.number_of_points()).unwrap_or(usize::MAX);
    limits.check_points(src, "number_of_point_records", header.number_of_points())?;
    // LAZ stores a point in a few bytes at best; reserve no more than the bytes could hold.
    let min_bytes = if facts.compressed {
        1
    } else {
        facts.record_length
    };
    let reserve = capped_capacity(header.number_of_points(), facts.point_bytes, min_bytes);
    let format = header.point_format();
    let has_colour = format.has_color;
    let b = header.bounds();
    let centre = [
        (b.min.x + b.max.x) / 2.0,
        (b.min.y + b.max.y) / 2.0,
        (b.min.z + b.max.z) / 2.0,
    ];
    // Bounds come from the header: a NaN or infinite one gives no shift, not NaN points.
    let shift = if centre.iter().all(|c| c.is_finite()) && centre.iter().any(|c| c.abs() > 10_000.0)
    {
        centre.map(|v| (v / 1000.0).round() * 1000.0)
    } else {
        [0.0; 3]
    };
    let mut cloud = PointCloud {
        points: Vec::with_capacity(reserve),
        intensity: Some(Vec::with_capacity(reserve)),
        rgb: has_colour.then(|| Vec::with_capacity(reserve)),
    };
    let (mut records, mut non_finite) = (0usize, 0usize);
    let mut batch = Vec::with_capacity(1 << 16);
    loop {
        batch.clear();
        let got = reader.read_points_into(1 << 16, &mut batch).map_err(err)?;
        if got == 0 {
            break;
        }
        if records + batch.len() > n {
            return Err(CloudError::data(
                src,
                n,
                format!("more point records than the {n} the header announces"),
            ));
        }
        for p in &batch {
            records += 1;
            let q = Point3::new(
                (p.x - shift[0]) as f32,
                (p.y - shift[1]) as f32,
                (p.z - shift[2]) as f32,
            );
            if !(q.x.is_finite() && q.y.is_finite() && q.z.is_finite()) {
                non_finite += 1;
                continue;
            }
            cloud.points.push(q);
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
            source_name: src.to_owned(),
            expected: n,
            found: records,
        });
    }
    let mut report = LoadReport::single(CloudFormat::Las, records, &cloud, non_finite);
    report.origin_shift = shift;
    Ok((cloud, report))
}
