//! PCL's PCD format, v0.5-0.7: `DATA ascii`, `binary` and `binary_compressed` (LZF, fields
//! stored one after another), any field order and type. Recognised fields: `x y z`
//! (required), `intensity`, and colour as `rgb`/`rgba` (packed 0x00RRGGBB, stored as F or U).
//! Organised clouds (HEIGHT > 1) keep their NaN padding out: it is dropped and counted.

use super::lzf;
use super::text::{end_of_lines, parse_lines};
use super::{open_bytes, CloudFormat, LoadReport, ReadLimits};
use crate::cloud::{CloudError, CloudResult, PointCloud};
use nalgebra::Point3;
use rayon::prelude::*;
use std::io::Write;
use std::path::Path;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum DataKind {
    Ascii,
    Binary,
    BinaryCompressed,
}

#[derive(Debug, Clone)]
struct Field {
    name: String,
    size: usize,
    kind: u8,
    count: usize,
}

struct Header {
    fields: Vec<Field>,
    points: usize,
    data: DataKind,
    body_offset: usize,
    viewpoint: [f64; 3],
}

/// Fields the reader takes a value from: each needs COUNT >= 1.
const USED_FIELDS: [&str; 6] = ["x", "y", "z", "intensity", "rgb", "rgba"];

fn parse_header(bytes: &[u8], src: &str) -> CloudResult<Header> {
    let mut fields: Vec<String> = Vec::new();
    let (mut sizes, mut types, mut counts) = (Vec::new(), Vec::new(), Vec::new());
    let (mut width, mut height, mut points, mut data) = (None, None, None, None);
    let mut viewpoint = [0.0; 3];
    let mut offset = 0;
    let mut line_no = 0;
    while data.is_none() {
        let rest = &bytes[offset..];
        let nl = rest
            .iter()
            .position(|&b| b == b'\n')
            .ok_or_else(|| CloudError::header(src, "header ends before a DATA line"))?;
        let line = String::from_utf8_lossy(&rest[..nl]);
        offset += nl + 1;
        line_no += 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let mut words = line.split_ascii_whitespace();
        let key = words.next().unwrap_or_default().to_ascii_uppercase();
        let values: Vec<&str> = words.collect();
        let bad = |m: String| CloudError::header(src, format!("line {line_no}: {m}"));
        let num = |v: &str| {
            v.parse::<usize>()
                .map_err(|_| bad(format!("`{v}` is not a count in `{line}`")))
        };
        match key.as_str() {
            "VERSION" => {}
            "FIELDS" | "COLUMNS" => fields = values.iter().map(|s| s.to_string()).collect(),
            "SIZE" => sizes = values.iter().map(|v| num(v)).collect::<CloudResult<_>>()?,
            "TYPE" => {
                types = values
                    .iter()
                    .map(|v| v.as_bytes().first().copied().unwrap_or(b'?'))
                    .collect()
            }
            "COUNT" => counts = values.iter().map(|v| num(v)).collect::<CloudResult<_>>()?,
            "WIDTH" => width = Some(num(values.first().copied().unwrap_or(""))?),
            "HEIGHT" => height = Some(num(values.first().copied().unwrap_or(""))?),
            "POINTS" => points = Some(num(values.first().copied().unwrap_or(""))?),
            "VIEWPOINT" => {
                for (v, s) in viewpoint.iter_mut().zip(&values) {
                    *v = s
                        .parse::<f64>()
                        .ok()
                        .filter(|v| v.is_finite())
                        .ok_or_else(|| bad(format!("bad VIEWPOINT value `{s}`")))?;
                }
            }
            "DATA" => {
                data = Some(
                    match values.first().map(|s| s.to_ascii_lowercase()).as_deref() {
                        Some("ascii") => DataKind::Ascii,
                        Some("binary") => DataKind::Binary,
                        Some("binary_compressed") => DataKind::BinaryCompressed,
                        other => return Err(bad(format!("unknown DATA kind {other:?}"))),
                    },
                )
            }
            _ => return Err(bad(format!("unknown header line `{line}`"))),
        }
    }
    if fields.is_empty() {
        return Err(CloudError::header(src, "no FIELDS line"));
    }
    if counts.is_empty() {
        counts = vec![1; fields.len()];
    }
    if sizes.len() != fields.len() || types.len() != fields.len() || counts.len() != fields.len() {
        return Err(CloudError::header(
            src,
            format!(
                "FIELDS has {} entries but SIZE {}, TYPE {}, COUNT {}",
                fields.len(),
                sizes.len(),
                types.len(),
                counts.len()
            ),
        ));
    }
    let points = match (points, width, height) {
        (Some(p), _, _) => p,
        (None, Some(w), h) => w.checked_mul(h.unwrap_or(1)).ok_or_else(|| {
            CloudError::header(
                src,
                format!(
                    "WIDTH {w} x HEIGHT {} overflows the point count",
                    h.unwrap_or(1)
                ),
            )
        })?,
        _ => return Err(CloudError::header(src, "neither POINTS nor WIDTH given")),
    };
    let fields = fields
        .into_iter()
        .zip(sizes)
        .zip(types)
        .zip(counts)
        .map(|(((name, size), kind), count)| {
            let ok = match kind {
                b'F' => size == 4 || size == 8,
                b'I' | b'U' => matches!(size, 1 | 2 | 4 | 8),
                _ => false,
            };
            if !ok {
                return Err(CloudError::header(
                    src,
                    format!(
                        "field `{name}`: TYPE {} with SIZE {size} is not valid",
                        kind as char
                    ),
                ));
            }
            if count == 0 && USED_FIELDS.iter().any(|u| name.eq_ignore_ascii_case(u)) {
                return Err(CloudError::header(
                    src,
                    format!("field `{name}`: COUNT 0 (the reader needs its value)"),
                ));
            }
            Ok(Field {
                name,
                size,
                kind,
                count,
            })
        })
        .collect::<CloudResult<Vec<_>>>()?;
    Ok(Header {
        fields,
        points,
        data: data.unwrap_or(DataKind::Ascii),
        body_offset: offset,
        viewpoint,
    })
}

/// Reads one value of a little-endian field element.
#[inline(always)]
fn value(b: &[u8], kind: u8, size: usize) -> f64 {
    let mut a = [0u8; 8];
    a[..size].copy_from_slice(&b[..size]);
    match (kind, size) {
        (b'F', 4) => f32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
        (b'F', _) => f64::from_le_bytes(a),
        (b'U', 1) => a[0] as f64,
        (b'U', 2) => u16::from_le_bytes([a[0], a[1]]) as f64,
        (b'U', 4) => u32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
        (b'U', _) => u64::from_le_bytes(a) as f64,
        (_, 1) => a[0] as i8 as f64,
        (_, 2) => i16::from_le_bytes([a[0], a[1]]) as f64,
        (_, 4) => i32::from_le_bytes([a[0], a[1], a[2], a[3]]) as f64,
        _ => i64::from_le_bytes(a) as f64,
    }
}

/// Packed PCL colour: the 32 bits of the field (float or uint) hold 0x00RRGGBB.
#[inline]
fn packed_rgb(b: &[u8]) -> [u8; 3] {
    [b[2], b[1], b[0]]
}

/// Where a field's first element lives: byte offset within a record (binary) or the start
/// of the field's block (compressed, column-major), and its token index (ascii).
#[derive(Debug, Clone, Copy)]
struct Slot {
    field: usize,
    kind: u8,
    size: usize,
    token: usize,
    record_offset: usize,
}

/// Reads a PCD file.
pub fn read_pcd(path: &Path) -> CloudResult<(PointCloud, LoadReport)> {
    read_pcd_with_limits(path, &ReadLimits::default())
}

/// [`read_pcd`] with explicit limits.
pub fn read_pcd_with_limits(
    path: &Path,
    limits: &ReadLimits,
) -> CloudResult<(PointCloud, LoadReport)> {
    let bytes = open_bytes(path)?;
    parse_pcd_with_limits(&bytes, &path.display().to_string(), limits)
}

/// Parses a PCD file held in memory; `src` labels errors.
pub fn parse_pcd(bytes: &[u8], src: &str) -> CloudResult<(PointCloud, LoadReport)> {
    parse_pcd_with_limits(bytes, src, &ReadLimits::default())
}

/// [`parse_pcd`] with explicit limits.
pub fn parse_pcd_with_limits(
    bytes: &[u8],
    src: &str,
    limits: &ReadLimits,
) -> CloudResult<(PointCloud, LoadReport)> {
    let h = parse_header(bytes, src)?;
    limits.check_points(src, "POINTS (or WIDTH x HEIGHT)", h.points as u64)?;
    let mut slots = Vec::new();
    let (mut token, mut offset) = (0usize, 0usize);
    for (i, f) in h.fields.iter().enumerate() {
        slots.push(Slot {
            field: i,
            kind: f.kind,
            size: f.size,
            token,
            record_offset: offset,
        });
        let overflow = || {
            CloudError::header(
                src,
                format!(
                    "field `{}`: SIZE {} x COUNT {} overflows the record size",
                    f.name, f.size, f.count
                ),
            )
        };
        token = token.checked_add(f.count).ok_or_else(overflow)?;
        offset = f
            .size
            .checked_mul(f.count)
            .and_then(|b| offset.checked_add(b))
            .ok_or_else(overflow)?;
    }
    let (tokens, stride) = (token, offset);
    let find = |names: &[&str]| {
        slots.iter().copied().find(|s| {
            names
                .iter()
                .any(|n| h.fields[s.field].name.eq_ignore_ascii_case(n))
        })
    };
    let coord =
        |n: &str| find(&[n]).ok_or_else(|| CloudError::header(src, format!("no `{n}` field")));
    let xyz = [coord("x")?, coord("y")?, coord("z")?];
    let intensity = find(&["intensity"]);
    let rgb = find(&["rgb", "rgba"]);
    if let Some(c) = rgb {
        if c.size != 4 {
            return Err(CloudError::header(
                src,
                "colour field `rgb`/`rgba` must have SIZE 4",
            ));
        }
    }
    let n = h.points;
    let body = &bytes[h.body_offset..];
    let mut cloud = match h.data {
        DataKind::Binary => {
            let need = n
                .checked_mul(stride)
                .ok_or_else(|| CloudError::header(src, "POINTS overflows"))?;
            if body.len() < need {
                return Err(CloudError::ShortData {
                    source_name: src.into(),
                    expected: n,
                    found: body.len() / stride.max(1),
                });
            }
            let recs = &body[..need];
            let at = |r: &[u8], s: Slot| value(&r[s.record_offset..], s.kind, s.size);
            PointCloud {
                points: recs
                    .par_chunks_exact(stride)
                    .map(|r| {
                        Point3::new(
                            at(r, xyz[0]) as f32,
                            at(r, xyz[1]) as f32,
                            at(r, xyz[2]) as f32,
                        )
                    })
                    .collect(),
                intensity: intensity.map(|s| {
                    recs.par_chunks_exact(stride)
                        .map(|r| at(r, s) as f32)
                        .collect()
                }),
                rgb: rgb.map(|s| {
                    recs.par_chunks_exact(stride)
                        .map(|r| packed_rgb(&r[s.record_offset..]))
                        .collect()
                }),
            }
        }
        DataKind::BinaryCompressed => {
            let word = |i: usize| -> CloudResult<usize> {
                body.get(i * 4..i * 4 + 4)
                    .map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]) as usize)
                    .ok_or_else(|| CloudError::ShortData {
                        source_name: src.into(),
                        expected: n,
                        found: 0,
                    })
            };
            let (compressed, raw) = (word(0)?, word(1)?);
            let data = body.get(8..8usize.saturating_add(compressed)).ok_or_else(|| CloudError::data(src, 0, format!("compressed block of {compressed} bytes runs past the end of the file ({} bytes left)", body.len().saturating_sub(8))))?;
            if n.checked_mul(stride) != Some(raw) {
                return Err(CloudError::data(
                    src,
                    0,
                    format!("uncompressed size {raw} does not match {n} points x {stride} bytes"),
                ));
            }
            let un = lzf::decompress(data, raw)
                .map_err(|m| CloudError::data(src, 0, format!("LZF: {m}")))?;
            // Column-major: field i's block starts at n * (sum of earlier field sizes x counts).
            let col = |s: Slot| n * s.record_offset;
            let get = |s: Slot, i: usize| {
                value(
                    &un[col(s) + i * s.size * h.fields[s.field].count..],
                    s.kind,
                    s.size,
                )
            };
            PointCloud {
                points: (0..n)
                    .into_par_iter()
                    .map(|i| {
                        Point3::new(
                            get(xyz[0], i) as f32,
                            get(xyz[1], i) as f32,
                            get(xyz[2], i) as f32,
                        )
                    })
                    .collect(),
                intensity: intensity
                    .map(|s| (0..n).into_par_iter().map(|i| get(s, i) as f32).collect()),
                rgb: rgb.map(|s| {
                    (0..n)
                        .into_par_iter()
                        .map(|i| packed_rgb(&un[col(s) + i * 4 * h.fields[s.field].count..]))
                        .collect()
                }),
            }
        }
        DataKind::Ascii => {
            let end = end_of_lines(body, n).map_err(|found| CloudError::ShortData {
                source_name: src.into(),
                expected: n,
                found,
            })?;
            let wanted = [Some(xyz[0]), Some(xyz[1]), Some(xyz[2]), intensity, rgb];
            let rows = parse_lines(&body[..end], |line| {
                if line.is_empty() {
                    return Ok(None);
                }
                let mut v = [0f64; 5];
                let mut colour = [0u8; 3];
                let mut count = 0;
                for (t, tok) in line.split_ascii_whitespace().enumerate() {
                    count += 1;
                    for (k, w) in wanted.iter().enumerate() {
                        if let Some(s) = w {
                            if s.token == t {
                                if k == 4 {
                                    // Packed colour written as a float or an integer.
                                    let bits = if s.kind == b'F' {
                                        tok.parse::<f32>()
                                            .map(f32::to_bits)
                                            .map_err(|_| format!("`{tok}` is not a colour"))?
                                    } else {
                                        tok.parse::<u32>()
                                            .map_err(|_| format!("`{tok}` is not a colour"))?
                                    };
                                    colour = packed_rgb(&bits.to_le_bytes());
                                } else {
                                    v[k] = tok
                                        .parse::<f64>()
                                        .map_err(|_| format!("`{tok}` is not a number"))?;
                                }
                            }
                        }
                    }
                }
                if count != tokens {
                    return Err(format!("{count} values, the header declares {tokens}"));
                }
                Ok(Some((v, colour)))
            })
            .map_err(|e| CloudError::data(src, e.line, e.message))?;
            if rows.len() != n {
                return Err(CloudError::ShortData {
                    source_name: src.into(),
                    expected: n,
                    found: rows.len(),
                });
            }
            PointCloud {
                points: rows
                    .par_iter()
                    .map(|(v, _)| Point3::new(v[0] as f32, v[1] as f32, v[2] as f32))
                    .collect(),
                intensity: intensity.map(|_| rows.par_iter().map(|(v, _)| v[3] as f32).collect()),
                rgb: rgb.map(|_| rows.par_iter().map(|(_, c)| *c).collect()),
            }
        }
    };
    let in_file = cloud.len();
    let dropped = cloud.drop_non_finite();
    let mut report = LoadReport::single(CloudFormat::Pcd, in_file, &cloud, dropped);
    report.scan_origins = vec![h.viewpoint];
    Ok((cloud, report))
}

/// PCD body encodings the writer produces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PcdEncoding {
    /// Text.
    Ascii,
    /// Packed little-endian records.
    #[default]
    Binary,
    /// LZF-compressed, column-major (PCL's `binary_compressed`).
    BinaryCompressed,
}

/// Writes `x y z [intensity] [rgb]` as PCD v0.7 (what PCL's `pcl::io::loadPCDFile` reads).
pub fn write_pcd(path: &Path, cloud: &PointCloud, encoding: PcdEncoding) -> CloudResult<()> {
    cloud.validate()?;
    let n = cloud.len();
    let (mut names, mut types) = (vec!["x", "y", "z"], vec!["F", "F", "F"]);
    if cloud.intensity.is_some() {
        names.push("intensity");
        types.push("F");
    }
    if cloud.rgb.is_some() {
        names.push("rgb");
        types.push("U");
    }
    let k = names.len();
    let data = match encoding {
        PcdEncoding::Ascii => "ascii",
        PcdEncoding::Binary => "binary",
        PcdEncoding::BinaryCompressed => "binary_compressed",
    };
    let head = format!(
        "# .PCD v0.7 - Point Cloud Data file format\nVERSION 0.7\nFIELDS {}\nSIZE {}\nTYPE {}\nCOUNT {}\nWIDTH {n}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS {n}\nDATA {data}\n",
        names.join(" "),
        vec!["4"; k].join(" "),
        types.join(" "),
        vec!["1"; k].join(" "),
    );
    let columns = |i: usize| -> [u32; 5] {
        let p = cloud.points[i];
        let mut c = [p.x.to_bits(), p.y.to_bits(), p.z.to_bits(), 0, 0];
        let mut j = 3;
        if let Some(v) = &cloud.intensity {
            c[j] = v[i].to_bits();
            j += 1;
        }
        if let Some(v) = &cloud.rgb {
            c[j] = u32::from_le_bytes([v[i][2], v[i][1], v[i][0], 0]);
        }
        c
    };
    let file = std::fs::File::create(path).map_err(|e| CloudError::io(path, e))?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
    let io = |e| CloudError::io(path, e);
    w.write_all(head.as_bytes()).map_err(io)?;
    match encoding {
        PcdEncoding::Ascii => {
            for i in 0..n {
                let c = columns(i);
                let mut line = String::with_capacity(48);
                for (j, &bits) in c[..k].iter().enumerate() {
                    if j > 0 {
                        line.push(' ');
                    }
                    if types[j] == "U" {
                        line += &bits.to_string();
                    } else {
                        line += &f32::from_bits(bits).to_string();
                    }
                }
                line.push('\n');
                w.write_all(line.as_bytes()).map_err(io)?;
            }
        }
        PcdEncoding::Binary => {
            for i in 0..n {
                for bits in &columns(i)[..k] {
                    w.write_all(&bits.to_le_bytes()).map_err(io)?;
                }
            }
        }
        PcdEncoding::BinaryCompressed => {
            let mut raw = Vec::with_capacity(n * k * 4);
            for j in 0..k {
                for i in 0..n {
                    raw.extend_from_slice(&columns(i)[j].to_le_bytes());
                }
            }
            let packed = lzf::compress(&raw);
            w.write_all(&(packed.len() as u32).to_le_bytes())
                .map_err(io)?;
            w.write_all(&(raw.len() as u32).to_le_bytes()).map_err(io)?;
            w.write_all(&packed).map_err(io)?;
        }
    }
    w.flush().map_err(io)
}
