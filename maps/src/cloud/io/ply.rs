//! Stanford PLY: ascii, binary little and big endian, any property order, any scalar type.
//!
//! Reading maps the file and parses the vertex records in parallel, straight into the
//! structure-of-arrays cloud (no per-point allocation): a generic PLY crate builds a map per
//! vertex and is two orders of magnitude slower on bulk points. Recognised vertex properties:
//! `x y z` (required), intensity (`intensity`, `scalar_intensity`, `reflectance`, any case),
//! colour (`red green blue`, `r g b` or `diffuse_*`; `uchar` as is, wider integers scaled down,
//! floats taken as 0..1). Other properties and elements (faces, ...) are skipped; any property
//! can be fetched by name with [`read_ply_with`].

use super::text::{end_of_lines, parse_lines};
use super::{open_bytes, CloudFormat, LoadReport, ReadLimits};
use crate::cloud::{CloudError, CloudResult, PointCloud};
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use std::io::Write;
use std::path::Path;

/// How the body of a PLY file is encoded.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum PlyEncoding {
    /// One text line per record.
    Ascii,
    /// Packed binary records, little endian (the common choice; the writer's default).
    #[default]
    BinaryLittleEndian,
    /// Packed binary records, big endian.
    BinaryBigEndian,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Scalar {
    I8,
    U8,
    I16,
    U16,
    I32,
    U32,
    F32,
    F64,
}

impl Scalar {
    fn parse(s: &str) -> Option<Self> {
        Some(match s {
            "char" | "int8" => Self::I8,
            "uchar" | "uint8" => Self::U8,
            "short" | "int16" => Self::I16,
            "ushort" | "uint16" => Self::U16,
            "int" | "int32" => Self::I32,
            "uint" | "uint32" => Self::U32,
            "float" | "float32" => Self::F32,
            "double" | "float64" => Self::F64,
            _ => return None,
        })
    }

    fn size(self) -> usize {
        match self {
            Self::I8 | Self::U8 => 1,
            Self::I16 | Self::U16 => 2,
            Self::I32 | Self::U32 | Self::F32 => 4,
            Self::F64 => 8,
        }
    }
}

#[derive(Debug, Clone)]
enum PropKind {
    Scalar(Scalar),
    List { count: Scalar, item: Scalar },
}

#[derive(Debug, Clone)]
struct Property {
    name: String,
    kind: PropKind,
}

#[derive(Debug, Clone)]
struct Element {
    name: String,
    count: usize,
    props: Vec<Property>,
}

#[derive(Debug)]
struct Header {
    encoding: PlyEncoding,
    elements: Vec<Element>,
    body_offset: usize,
}

fn parse_header(bytes: &[u8], src: &str) -> CloudResult<Header> {
    if !bytes.starts_with(b"ply") {
        return Err(CloudError::header(src, "file does not start with `ply`"));
    }
    let search = &bytes[..bytes.len().min(1 << 20)];
    let end = search
        .windows(10)
        .position(|w| w == b"end_header")
        .ok_or_else(|| CloudError::header(src, "no `end_header` line in the first MiB"))?;
    let mut body_offset = end + 10;
    // The header ends with "end_header\n" (or "\r\n"); binary data follows immediately.
    if bytes.get(body_offset) == Some(&b'\r') {
        body_offset += 1;
    }
    if bytes.get(body_offset) == Some(&b'\n') {
        body_offset += 1;
    } else if body_offset < bytes.len() {
        return Err(CloudError::header(
            src,
            "`end_header` is not followed by a newline",
        ));
    }
    let text = String::from_utf8_lossy(&bytes[..end]);
    let mut encoding = None;
    let mut elements: Vec<Element> = Vec::new();
    for (n, line) in text.lines().enumerate().skip(1) {
        let words: Vec<&str> = line.split_ascii_whitespace().collect();
        let bad = |m: String| CloudError::header(src, format!("line {}: {m}", n + 1));
        match words.as_slice() {
            [] => {}
            ["comment", ..] | ["obj_info", ..] => {}
            ["format", f, _version] => {
                encoding = Some(match *f {
                    "ascii" => PlyEncoding::Ascii,
                    "binary_little_endian" => PlyEncoding::BinaryLittleEndian,
                    "binary_big_endian" => PlyEncoding::BinaryBigEndian,
                    other => return Err(bad(format!("unknown format `{other}`"))),
                })
            }
            ["element", name, count] => {
                let count = count
                    .parse::<usize>()
                    .map_err(|_| bad(format!("element count `{count}` is not a number")))?;
                elements.push(Element {
                    name: (*name).to_owned(),
                    count,
                    props: Vec::new(),
                });
            }
            ["property", "list", count, item, name] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| bad("property before any element".into()))?;
                let count =
                    Scalar::parse(count).ok_or_else(|| bad(format!("unknown type `{count}`")))?;
                let item =
                    Scalar::parse(item).ok_or_else(|| bad(format!("unknown type `{item}`")))?;
                el.props.push(Property {
                    name: (*name).to_owned(),
                    kind: PropKind::List { count, item },
                });
            }
            ["property", ty, name] => {
                let el = elements
                    .last_mut()
                    .ok_or_else(|| bad("property before any element".into()))?;
                let ty = Scalar::parse(ty).ok_or_else(|| bad(format!("unknown type `{ty}`")))?;
                el.props.push(Property {
                    name: (*name).to_owned(),
                    kind: PropKind::Scalar(ty),
                });
            }
            _ => return Err(bad(format!("cannot parse `{line}`"))),
        }
    }
    let encoding = encoding.ok_or_else(|| CloudError::header(src, "no `format` line"))?;
    Ok(Header {
        encoding,
        elements,
        body_offset,
    })
}

/// One scalar property of a fixed-size record.
#[derive(Debug, Clone, Copy)]
struct Field {
    /// Byte offset in a binary record, or token index in an ascii line.
    at: usize,
    ty: Scalar,
}

#[inline(always)]
fn read_binary(rec: &[u8], f: Field, big: bool) -> f64 {
    macro_rules! rd {
        ($t:ty, $n:expr) => {{
            let mut b = [0u8; $n];
            b.copy_from_slice(&rec[f.at..f.at + $n]);
            (if big {
                <$t>::from_be_bytes(b)
            } else {
                <$t>::from_le_bytes(b)
            }) as f64
        }};
    }
    match f.ty {
        Scalar::I8 => rec[f.at] as i8 as f64,
        Scalar::U8 => rec[f.at] as f64,
        Scalar::I16 => rd!(i16, 2),
        Scalar::U16 => rd!(u16, 2),
        Scalar::I32 => rd!(i32, 4),
        Scalar::U32 => rd!(u32, 4),
        Scalar::F32 => rd!(f32, 4),
        Scalar::F64 => rd!(f64, 8),
    }
}

/// Maps a colour channel of any type to 0..255.
#[inline]
fn colour_u8(v: f64, ty: Scalar) -> u8 {
    let scaled = match ty {
        Scalar::U8 | Scalar::I8 => v,
        Scalar::U16 | Scalar::I16 => v / 257.0,
        Scalar::U32 | Scalar::I32 => v / 16_843_009.0,
        Scalar::F32 | Scalar::F64 => v * 255.0,
    };
    scaled.clamp(0.0, 255.0).round() as u8
}

/// The vertex properties the reader extracts.
struct VertexLayout {
    stride: usize,
    xyz: [Field; 3],
    intensity: Option<Field>,
    rgb: Option<[Field; 3]>,
    extra: Vec<Field>,
}

fn find<'a>(props: &'a [(String, Field)], names: &[&str]) -> Option<&'a Field> {
    props
        .iter()
        .find(|(n, _)| names.iter().any(|m| n.eq_ignore_ascii_case(m)))
        .map(|(_, f)| f)
}

fn vertex_layout(
    el: &Element,
    binary: bool,
    extra: &[&str],
    src: &str,
) -> CloudResult<VertexLayout> {
    let mut props = Vec::with_capacity(el.props.len());
    let mut offset = 0;
    for (i, p) in el.props.iter().enumerate() {
        match p.kind {
            PropKind::Scalar(ty) => {
                props.push((
                    p.name.clone(),
                    Field {
                        at: if binary { offset } else { i },
                        ty,
                    },
                ));
                offset += ty.size();
            }
            PropKind::List { .. } => {
                return Err(CloudError::header(
                    src,
                    format!(
                        "list property `{}` in the vertex element is not supported",
                        p.name
                    ),
                ))
            }
        }
    }
    let coord = |n: &str| {
        find(&props, &[n])
            .copied()
            .ok_or_else(|| CloudError::header(src, format!("vertex element has no `{n}` property")))
    };
    let xyz = [coord("x")?, coord("y")?, coord("z")?];
    let intensity = find(
        &props,
        &[
            "intensity",
            "scalar_intensity",
            "reflectance",
            "scalar_reflectance",
        ],
    )
    .copied();
    let channel = |names: &[&str]| find(&props, names).copied();
    let rgb = match (
        channel(&["red", "r", "diffuse_red"]),
        channel(&["green", "g", "diffuse_green"]),
        channel(&["blue", "b", "diffuse_blue"]),
    ) {
        (Some(r), Some(g), Some(b)) => Some([r, g, b]),
        _ => None,
    };
    let extra = extra
        .iter()
        .map(|n| {
            find(&props, &[n]).copied().ok_or_else(|| {
                CloudError::header(src, format!("vertex element has no `{n}` property"))
            })
        })
        .collect::<CloudResult<Vec<_>>>()?;
    Ok(VertexLayout {
        stride: offset,
        xyz,
        intensity,
        rgb,
        extra,
    })
}

/// Size in bytes of the binary records of an element that precedes the vertices.
fn skip_binary_element(el: &Element, body: &[u8], big: bool, src: &str) -> CloudResult<usize> {
    let fixed: Option<usize> = el
        .props
        .iter()
        .map(|p| match p.kind {
            PropKind::Scalar(t) => Some(t.size()),
            PropKind::List { .. } => None,
        })
        .sum();
    if let Some(size) = fixed {
        return size.checked_mul(el.count).ok_or_else(|| {
            CloudError::header(
                src,
                format!(
                    "element `{}`: {} records of {size} bytes overflow",
                    el.name, el.count
                ),
            )
        });
    }
    let mut at = 0usize;
    let past_end = |record: usize| {
        CloudError::data(
            src,
            record,
            format!("element `{}` runs past the end of the file", el.name),
        )
    };
    for record in 0..el.count {
        for p in &el.props {
            let size = match p.kind {
                PropKind::Scalar(t) => t.size(),
                PropKind::List { count, item } => {
                    if at + count.size() > body.len() {
                        return Err(past_end(record));
                    }
                    let n = read_binary(&body[at..], Field { at: 0, ty: count }, big);
                    if !(n >= 0.0 && n.fract() == 0.0) {
                        return Err(CloudError::data(
                            src,
                            record,
                            format!("element `{}`: list `{}` has length {n}", el.name, p.name),
                        ));
                    }
                    // A length beyond the body is caught below; the cast saturates.
                    (n as usize)
                        .checked_mul(item.size())
                        .and_then(|b| b.checked_add(count.size()))
                        .ok_or_else(|| past_end(record))?
                }
            };
            at = at
                .checked_add(size)
                .filter(|&a| a <= body.len())
                .ok_or_else(|| past_end(record))?;
        }
    }
    Ok(at)
}

/// Reads a PLY file's vertices.
pub fn read_ply(path: &Path) -> CloudResult<(PointCloud, LoadReport)> {
    let (cloud, report, _) = read_ply_with(path, &[])?;
    Ok((cloud, report))
}

/// [`read_ply_with`] with explicit limits.
pub fn read_ply_with_limits(
    path: &Path,
    extra: &[&str],
    limits: &ReadLimits,
) -> CloudResult<(PointCloud, LoadReport, Vec<Vec<f64>>)> {
    let bytes = open_bytes(path)?;
    parse_ply_with_limits(&bytes, &path.display().to_string(), extra, limits)
}

/// Reads a PLY file's vertices plus the scalar vertex properties named in `extra` (for
/// example `["segment"]`), returned as one `f64` column per name, aligned with the points
/// (non-finite points are dropped from the extra columns too).
pub fn read_ply_with(
    path: &Path,
    extra: &[&str],
) -> CloudResult<(PointCloud, LoadReport, Vec<Vec<f64>>)> {
    read_ply_with_limits(path, extra, &ReadLimits::default())
}

/// Parses a PLY file held in memory; `src` labels errors.
pub fn parse_ply(
    bytes: &[u8],
    src: &str,
    extra: &[&str],
) -> CloudResult<(PointCloud, LoadReport, Vec<Vec<f64>>)> {
    parse_ply_with_limits(bytes, src, extra, &ReadLimits::default())
}

/// [`parse_ply`] with explicit limits.
pub fn parse_ply_with_limits(
    bytes: &[u8],
    src: &str,
    extra: &[&str],
    limits: &ReadLimits,
) -> CloudResult<(PointCloud, LoadReport, Vec<Vec<f64>>)> {
    let header = parse_header(bytes, src)?;
    let vertex_at = header
        .elements
        .iter()
        .position(|e| e.name == "vertex")
        .ok_or_else(|| CloudError::header(src, "no `vertex` element"))?;
    let binary = header.encoding != PlyEncoding::Ascii;
    let big = header.encoding == PlyEncoding::BinaryBigEndian;
    let vertex = &header.elements[vertex_at];
    let layout = vertex_layout(vertex, binary, extra, src)?;
    let count = vertex.count;
    limits.check_points(src, "element vertex", count as u64)?;
    let mut body = &bytes[header.body_offset..];
    for el in &header.elements[..vertex_at] {
        let skip = if binary {
            skip_binary_element(el, body, big, src)?
        } else {
            end_of_lines(body, el.count).map_err(|found| CloudError::ShortData {
                source_name: src.to_owned(),
                expected: count,
                found: found.saturating_sub(el.count),
            })?
        };
        body = body.get(skip..).ok_or_else(|| CloudError::ShortData {
            source_name: src.to_owned(),
            expected: count,
            found: 0,
        })?;
    }
    let (mut cloud, mut columns) = if binary {
        decode_binary(body, count, &layout, big, src)?
    } else {
        decode_ascii(body, count, &layout, vertex.props.len(), src)?
    };
    let in_file = cloud.len();
    let finite = |p: &Point3<f32>| p.x.is_finite() && p.y.is_finite() && p.z.is_finite();
    let mut dropped = 0;
    if !cloud.points.par_iter().all(finite) {
        let keep: Vec<bool> = cloud.points.par_iter().map(finite).collect();
        for col in &mut columns {
            let mut k = keep.iter();
            col.retain(|_| *k.next().unwrap_or(&false));
        }
        dropped = cloud.retain_mask(&keep)?;
    }
    let report = LoadReport::single(CloudFormat::Ply, in_file, &cloud, dropped);
    Ok((cloud, report, columns))
}

fn decode_binary(
    body: &[u8],
    count: usize,
    layout: &VertexLayout,
    big: bool,
    src: &str,
) -> CloudResult<(PointCloud, Vec<Vec<f64>>)> {
    let stride = layout.stride;
    if stride == 0 {
        return Err(CloudError::header(src, "vertex element has no properties"));
    }
    let need = count
        .checked_mul(stride)
        .ok_or_else(|| CloudError::header(src, "vertex count overflows"))?;
    if body.len() < need {
        return Err(CloudError::ShortData {
            source_name: src.to_owned(),
            expected: count,
            found: body.len() / stride,
        });
    }
    let records = &body[..need];
    let [fx, fy, fz] = layout.xyz;
    let points: Vec<Point3<f32>> = records
        .par_chunks_exact(stride)
        .map(|r| {
            Point3::new(
                read_binary(r, fx, big) as f32,
                read_binary(r, fy, big) as f32,
                read_binary(r, fz, big) as f32,
            )
        })
        .collect();
    let intensity = layout.intensity.map(|f| {
        records
            .par_chunks_exact(stride)
            .map(|r| read_binary(r, f, big) as f32)
            .collect()
    });
    let rgb = layout.rgb.map(|c| {
        records
            .par_chunks_exact(stride)
            .map(|r| {
                [
                    colour_u8(read_binary(r, c[0], big), c[0].ty),
                    colour_u8(read_binary(r, c[1], big), c[1].ty),
                    colour_u8(read_binary(r, c[2], big), c[2].ty),
                ]
            })
            .collect()
    });
    let columns = layout
        .extra
        .iter()
        .map(|&f| {
            records
                .par_chunks_exact(stride)
                .map(|r| read_binary(r, f, big))
                .collect()
        })
        .collect();
    Ok((
        PointCloud {
            points,
            intensity,
            rgb,
        },
        columns,
    ))
}

/// Values kept per ascii line (xyz, intensity, rgb and up to 3 extras): a fixed array, so
/// parsing allocates nothing per point.
const MAX_ASCII_SLOTS: usize = 10;

fn decode_ascii(
    body: &[u8],
    count: usize,
    layout: &VertexLayout,
    props: usize,
    src: &str,
) -> CloudResult<(PointCloud, Vec<Vec<f64>>)> {
    let end = end_of_lines(body, count).map_err(|found| CloudError::ShortData {
        source_name: src.to_owned(),
        expected: count,
        found,
    })?;
    let wanted: Vec<usize> = {
        let mut w = vec![layout.xyz[0].at, layout.xyz[1].at, layout.xyz[2].at];
        w.extend(layout.intensity.map(|f| f.at));
        if let Some(c) = layout.rgb {
            w.extend(c.iter().map(|f| f.at));
        }
        w.extend(layout.extra.iter().map(|f| f.at));
        w
    };
    // Token slot of each wanted property in the per-line value array.
    let mut slot_of = vec![usize::MAX; props];
    for (s, &t) in wanted.iter().enumerate() {
        if slot_of[t] == usize::MAX {
            slot_of[t] = s;
        }
    }
    let slots = wanted.len();
    if slots > MAX_ASCII_SLOTS {
        return Err(CloudError::param(
            "extra",
            format!(
                "at most {} extra properties in ascii PLY",
                MAX_ASCII_SLOTS - 7
            ),
        ));
    }
    let rows = parse_lines(&body[..end], |line| {
        if line.is_empty() {
            return Ok(None);
        }
        let mut values = [0f64; MAX_ASCII_SLOTS];
        let mut n = 0;
        for tok in line.split_ascii_whitespace() {
            if n < props && slot_of[n] != usize::MAX {
                values[slot_of[n]] = tok
                    .parse::<f64>()
                    .map_err(|_| format!("`{tok}` is not a number"))?;
            }
            n += 1;
        }
        if n != props {
            return Err(format!(
                "{n} values, the header declares {props} vertex properties"
            ));
        }
        Ok(Some(values))
    })
    .map_err(|e| CloudError::data(src, e.line, e.message))?;
    if rows.len() != count {
        return Err(CloudError::ShortData {
            source_name: src.to_owned(),
            expected: count,
            found: rows.len(),
        });
    }
    let slot = |t: usize| slot_of[t];
    let (sx, sy, sz) = (
        slot(layout.xyz[0].at),
        slot(layout.xyz[1].at),
        slot(layout.xyz[2].at),
    );
    let points = rows
        .par_iter()
        .map(|v| Point3::new(v[sx] as f32, v[sy] as f32, v[sz] as f32))
        .collect();
    let intensity = layout
        .intensity
        .map(|f| rows.par_iter().map(|v| v[slot(f.at)] as f32).collect());
    let rgb = layout.rgb.map(|c| {
        rows.par_iter()
            .map(|v| {
                [
                    colour_u8(v[slot(c[0].at)], c[0].ty),
                    colour_u8(v[slot(c[1].at)], c[1].ty),
                    colour_u8(v[slot(c[2].at)], c[2].ty),
                ]
            })
            .collect()
    });
    let columns = layout
        .extra
        .iter()
        .map(|f| rows.par_iter().map(|v| v[slot(f.at)]).collect())
        .collect();
    Ok((
        PointCloud {
            points,
            intensity,
            rgb,
        },
        columns,
    ))
}

/// Optional per-point data the writer adds after the cloud's own attributes.
#[derive(Debug, Clone, Copy, Default)]
pub struct PlyWriteOptions<'a> {
    /// Body encoding.
    pub encoding: PlyEncoding,
    /// `nx ny nz` float properties.
    pub normals: Option<&'a [Vector3<f32>]>,
    /// `curvature` float property.
    pub curvature: Option<&'a [f32]>,
    /// `segment` int property (segment id per point, -1 for unsegmented, by convention).
    pub segment: Option<&'a [i32]>,
}

/// Writes a cloud as PLY: `x y z` float, then `intensity` float, `red green blue` uchar,
/// `nx ny nz` float, `curvature` float and `segment` int when present.
pub fn write_ply(path: &Path, cloud: &PointCloud, options: &PlyWriteOptions) -> CloudResult<()> {
    let file = std::fs::File::create(path).map_err(|e| CloudError::io(path, e))?;
    let mut w = std::io::BufWriter::with_capacity(1 << 20, file);
    write_ply_to(&mut w, cloud, options).map_err(|e| match e {
        WriteError::Io(e) => CloudError::io(path, e),
        WriteError::Cloud(e) => e,
    })?;
    w.flush().map_err(|e| CloudError::io(path, e))
}

enum WriteError {
    Io(std::io::Error),
    Cloud(CloudError),
}

impl From<std::io::Error> for WriteError {
    fn from(e: std::io::Error) -> Self {
        Self::Io(e)
    }
}

fn check_len<T>(name: &'static str, v: Option<&[T]>, points: usize) -> CloudResult<()> {
    match v {
        Some(v) if v.len() != points => Err(CloudError::AttributeLength {
            name,
            found: v.len(),
            points,
        }),
        _ => Ok(()),
    }
}

fn write_ply_to(
    w: &mut impl Write,
    cloud: &PointCloud,
    o: &PlyWriteOptions,
) -> Result<(), WriteError> {
    let n = cloud.len();
    cloud.validate().map_err(WriteError::Cloud)?;
    check_len("normals", o.normals, n).map_err(WriteError::Cloud)?;
    check_len("curvature", o.curvature, n).map_err(WriteError::Cloud)?;
    check_len("segment", o.segment, n).map_err(WriteError::Cloud)?;
    let format = match o.encoding {
        PlyEncoding::Ascii => "ascii",
        PlyEncoding::BinaryLittleEndian => "binary_little_endian",
        PlyEncoding::BinaryBigEndian => "binary_big_endian",
    };
    let mut head =
        format!("ply\nformat {format} 1.0\ncomment written by bimscan\nelement vertex {n}\n");
    head += "property float x\nproperty float y\nproperty float z\n";
    if cloud.intensity.is_some() {
        head += "property float intensity\n";
    }
    if cloud.rgb.is_some() {
        head += "property uchar red\nproperty uchar green\nproperty uchar blue\n";
    }
    if o.normals.is_some() {
        head += "property float nx\nproperty float ny\nproperty float nz\n";
    }
    if o.curvature.is_some() {
        head += "property float curvature\n";
    }
    if o.segment.is_some() {
        head += "property int segment\n";
    }
    head += "end_header\n";
    w.write_all(head.as_bytes())?;

    // Encode in parallel, in bounded batches so the whole file never sits in memory twice.
    const CHUNK: usize = 1 << 15;
    const BATCH: usize = CHUNK * 64;
    let encode = |range: std::ops::Range<usize>| -> Vec<u8> {
        let mut buf = Vec::with_capacity(range.len() * 40);
        for i in range {
            encode_record(&mut buf, cloud, o, i);
        }
        buf
    };
    let mut start = 0;
    while start < n {
        let end = (start + BATCH).min(n);
        let parts: Vec<Vec<u8>> = (start..end)
            .step_by(CHUNK)
            .collect::<Vec<_>>()
            .into_par_iter()
            .map(|s| encode(s..(s + CHUNK).min(end)))
            .collect();
        for p in parts {
            w.write_all(&p)?;
        }
        start = end;
    }
    Ok(())
}

fn encode_record(buf: &mut Vec<u8>, c: &PointCloud, o: &PlyWriteOptions, i: usize) {
    use std::fmt::Write as _;
    let p = &c.points[i];
    match o.encoding {
        PlyEncoding::Ascii => {
            let mut s = String::with_capacity(64);
            // Writing to a String cannot fail.
            let _ = write!(s, "{} {} {}", p.x, p.y, p.z);
            if let Some(v) = &c.intensity {
                let _ = write!(s, " {}", v[i]);
            }
            if let Some(v) = &c.rgb {
                let _ = write!(s, " {} {} {}", v[i][0], v[i][1], v[i][2]);
            }
            if let Some(v) = o.normals {
                let _ = write!(s, " {} {} {}", v[i].x, v[i].y, v[i].z);
            }
            if let Some(v) = o.curvature {
                let _ = write!(s, " {}", v[i]);
            }
            if let Some(v) = o.segment {
                let _ = write!(s, " {}", v[i]);
            }
            s.push('\n');
            buf.extend_from_slice(s.as_bytes());
        }
        PlyEncoding::BinaryLittleEndian | PlyEncoding::BinaryBigEndian => {
            let big = o.encoding == PlyEncoding::BinaryBigEndian;
            let f = |buf: &mut Vec<u8>, v: f32| {
                buf.extend_from_slice(&if big {
                    v.to_be_bytes()
                } else {
                    v.to_le_bytes()
                })
            };
            f(buf, p.x);
            f(buf, p.y);
            f(buf, p.z);
            if let Some(v) = &c.intensity {
                f(buf, v[i]);
            }
            if let Some(v) = &c.rgb {
                buf.extend_from_slice(&v[i]);
            }
            if let Some(v) = o.normals {
                f(buf, v[i].x);
                f(buf, v[i].y);
                f(buf, v[i].z);
            }
            if let Some(v) = o.curvature {
                f(buf, v[i]);
            }
            if let Some(v) = o.segment {
                buf.extend_from_slice(&if big {
                    v[i].to_be_bytes()
                } else {
                    v[i].to_le_bytes()
                });
            }
        }
    }
}
