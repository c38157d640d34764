//! sensor_msgs/PointCloud2 builder and reader for x, y, z [, intensity] [, rgb].
//!
//! The reader accepts any field order, any `point_step` (padding between and after fields),
//! row padding (`row_step > width * point_step`), either byte order and any numeric field type;
//! it rejects layouts whose sizes do not add up, naming the inconsistency.

use crate::sensor_msgs::{PointCloud2, PointField};
use crate::std_msgs::Header;

/// Why a PointCloud2 cannot be built or read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PointCloudError {
    /// A required field (x, y or z) is missing.
    #[error("PointCloud2 has no `{0}` field")]
    MissingField(&'static str),
    /// A datatype outside 1..=8.
    #[error("PointCloud2 field `{name}` has unknown datatype {datatype}")]
    BadDatatype {
        /// Field name.
        name: String,
        /// The datatype code.
        datatype: u8,
    },
    /// A field reaching past the end of the point.
    #[error("PointCloud2 field `{name}` (offset {offset}, {size} bytes) does not fit in point_step {point_step}")]
    FieldOutsidePoint {
        /// Field name.
        name: String,
        /// Its offset.
        offset: u32,
        /// Its size in bytes.
        size: u32,
        /// The point step.
        point_step: u32,
    },
    /// `row_step < width * point_step`.
    #[error(
        "PointCloud2 row_step {row_step} is smaller than width {width} x point_step {point_step}"
    )]
    RowStepTooSmall {
        /// row_step.
        row_step: u32,
        /// width.
        width: u32,
        /// point_step.
        point_step: u32,
    },
    /// `data.len() != row_step * height`.
    #[error(
        "PointCloud2 data has {len} bytes, row_step {row_step} x height {height} needs {expected}"
    )]
    DataLength {
        /// Bytes present.
        len: usize,
        /// row_step.
        row_step: u32,
        /// height.
        height: u32,
        /// row_step * height.
        expected: u64,
    },
    /// Attribute columns of different lengths given to the builder.
    #[error("{what} has {got} values for {points} points")]
    ColumnLength {
        /// Which column.
        what: &'static str,
        /// Its length.
        got: usize,
        /// Number of points.
        points: usize,
    },
    /// More points than a PointCloud2 can describe (`u32` width, `u32` row_step).
    #[error("{0} points do not fit in one PointCloud2")]
    TooManyPoints(usize),
}

/// Point attributes as columns.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct CloudColumns {
    /// Positions, metres.
    pub xyz: Vec<[f32; 3]>,
    /// Intensity per point, if present.
    pub intensity: Option<Vec<f32>>,
    /// Packed 0x00RRGGBB colour per point, if present (PCL's `rgb` float32 bit pattern).
    pub rgb: Option<Vec<u32>>,
}

fn float32_field(name: &str, offset: u32) -> PointField {
    PointField {
        name: name.to_string(),
        offset,
        datatype: PointField::FLOAT32,
        count: 1,
    }
}

/// Builds an unordered (height 1) little-endian PointCloud2 with fields x, y, z (float32)
/// and optionally intensity (float32) and rgb (float32 holding the packed colour bits).
/// `is_dense` is true when every coordinate is finite.
pub fn build(
    header: Header,
    xyz: &[[f32; 3]],
    intensity: Option<&[f32]>,
    rgb: Option<&[u32]>,
) -> Result<PointCloud2, PointCloudError> {
    let n = xyz.len();
    for (what, len) in [
        ("intensity", intensity.map(<[f32]>::len)),
        ("rgb", rgb.map(<[u32]>::len)),
    ] {
        if let Some(got) = len.filter(|&l| l != n) {
            return Err(PointCloudError::ColumnLength {
                what,
                got,
                points: n,
            });
        }
    }
    let mut fields = vec![
        float32_field("x", 0),
        float32_field("y", 4),
        float32_field("z", 8),
    ];
    let mut step = 12u32;
    if intensity.is_some() {
        fields.push(float32_field("intensity", step));
        step += 4;
    }
    if rgb.is_some() {
        fields.push(float32_field("rgb", step));
        step += 4;
    }
    let width = u32::try_from(n).map_err(|_| PointCloudError::TooManyPoints(n))?;
    let row_step = width
        .checked_mul(step)
        .ok_or(PointCloudError::TooManyPoints(n))?;
    let mut data = Vec::with_capacity(row_step as usize);
    for (i, p) in xyz.iter().enumerate() {
        for c in p {
            data.extend_from_slice(&c.to_le_bytes());
        }
        if let Some(v) = intensity {
            data.extend_from_slice(&v[i].to_le_bytes());
        }
        if let Some(v) = rgb {
            data.extend_from_slice(&v[i].to_le_bytes());
        }
    }
    Ok(PointCloud2 {
        header,
        height: 1,
        width,
        fields,
        is_bigendian: false,
        point_step: step,
        row_step,
        data,
        is_dense: xyz.iter().all(|p| p.iter().all(|c| c.is_finite())),
    })
}

#[derive(Debug, Clone, Copy)]
struct Access {
    offset: usize,
    datatype: u8,
}

fn datatype_size(d: u8) -> Option<u32> {
    match d {
        PointField::INT8 | PointField::UINT8 => Some(1),
        PointField::INT16 | PointField::UINT16 => Some(2),
        PointField::INT32 | PointField::UINT32 | PointField::FLOAT32 => Some(4),
        PointField::FLOAT64 => Some(8),
        _ => None,
    }
}

/// A validated view of a PointCloud2's points.
#[derive(Debug, Clone)]
pub struct PointCloud2Reader<'a> {
    msg: &'a PointCloud2,
    x: Access,
    y: Access,
    z: Access,
    intensity: Option<Access>,
    rgb: Option<Access>,
}

impl<'a> PointCloud2Reader<'a> {
    /// Validates the layout (fields inside the point, row_step, data length).
    pub fn new(msg: &'a PointCloud2) -> Result<Self, PointCloudError> {
        let find = |name: &str| -> Result<Option<Access>, PointCloudError> {
            let Some(f) = msg.fields.iter().find(|f| f.name == name) else {
                return Ok(None);
            };
            let size = datatype_size(f.datatype).ok_or_else(|| PointCloudError::BadDatatype {
                name: f.name.clone(),
                datatype: f.datatype,
            })?;
            let total = size * f.count.max(1);
            if u64::from(f.offset) + u64::from(total) > u64::from(msg.point_step) {
                return Err(PointCloudError::FieldOutsidePoint {
                    name: f.name.clone(),
                    offset: f.offset,
                    size: total,
                    point_step: msg.point_step,
                });
            }
            Ok(Some(Access {
                offset: f.offset as usize,
                datatype: f.datatype,
            }))
        };
        let x = find("x")?.ok_or(PointCloudError::MissingField("x"))?;
        let y = find("y")?.ok_or(PointCloudError::MissingField("y"))?;
        let z = find("z")?.ok_or(PointCloudError::MissingField("z"))?;
        let intensity = find("intensity")?;
        let rgb = match find("rgb")? {
            Some(a) => Some(a),
            None => find("rgba")?,
        };
        let min_row = u64::from(msg.width) * u64::from(msg.point_step);
        if u64::from(msg.row_step) < min_row {
            return Err(PointCloudError::RowStepTooSmall {
                row_step: msg.row_step,
                width: msg.width,
                point_step: msg.point_step,
            });
        }
        let expected = u64::from(msg.row_step) * u64::from(msg.height);
        if msg.data.len() as u64 != expected {
            return Err(PointCloudError::DataLength {
                len: msg.data.len(),
                row_step: msg.row_step,
                height: msg.height,
                expected,
            });
        }
        Ok(Self {
            msg,
            x,
            y,
            z,
            intensity,
            rgb,
        })
    }

    /// Number of points (width x height).
    pub fn len(&self) -> usize {
        self.msg.width as usize * self.msg.height as usize
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Whether an intensity field is present.
    pub fn has_intensity(&self) -> bool {
        self.intensity.is_some()
    }

    /// Whether an rgb/rgba field is present.
    pub fn has_rgb(&self) -> bool {
        self.rgb.is_some()
    }

    fn base(&self, i: usize) -> usize {
        let w = self.msg.width as usize;
        (i / w) * self.msg.row_step as usize + (i % w) * self.msg.point_step as usize
    }

    fn raw<const N: usize>(&self, at: usize) -> [u8; N] {
        let mut b = [0u8; N];
        b.copy_from_slice(&self.msg.data[at..at + N]);
        if self.msg.is_bigendian {
            b.reverse();
        }
        b
    }

    fn value(&self, base: usize, a: Access) -> f64 {
        let at = base + a.offset;
        match a.datatype {
            PointField::INT8 => f64::from(self.msg.data[at] as i8),
            PointField::UINT8 => f64::from(self.msg.data[at]),
            PointField::INT16 => f64::from(i16::from_le_bytes(self.raw(at))),
            PointField::UINT16 => f64::from(u16::from_le_bytes(self.raw(at))),
            PointField::INT32 => f64::from(i32::from_le_bytes(self.raw(at))),
            PointField::UINT32 => f64::from(u32::from_le_bytes(self.raw(at))),
            PointField::FLOAT32 => f64::from(f32::from_le_bytes(self.raw(at))),
            _ => f64::from_le_bytes(self.raw(at)),
        }
    }

    /// Position of point `i` (panics if `i >= len()`, like slice indexing).
    pub fn xyz(&self, i: usize) -> [f32; 3] {
        assert!(
            i < self.len(),
            "point index {i} out of range {}",
            self.len()
        );
        let b = self.base(i);
        [
            self.value(b, self.x) as f32,
            self.value(b, self.y) as f32,
            self.value(b, self.z) as f32,
        ]
    }

    /// Intensity of point `i`, if the cloud has one.
    pub fn intensity(&self, i: usize) -> Option<f32> {
        assert!(
            i < self.len(),
            "point index {i} out of range {}",
            self.len()
        );
        self.intensity.map(|a| self.value(self.base(i), a) as f32)
    }

    /// Packed 0x00RRGGBB colour of point `i`, if the cloud has one. A float32 `rgb` field is
    /// read as its bit pattern (PCL convention).
    pub fn rgb(&self, i: usize) -> Option<u32> {
        assert!(
            i < self.len(),
            "point index {i} out of range {}",
            self.len()
        );
        self.rgb.map(|a| {
            let at = self.base(i) + a.offset;
            match a.datatype {
                PointField::FLOAT32 | PointField::UINT32 | PointField::INT32 => {
                    u32::from_le_bytes(self.raw(at))
                }
                _ => self.value(self.base(i), a) as u32,
            }
        })
    }

    /// All points as columns.
    pub fn to_columns(&self) -> CloudColumns {
        let n = self.len();
        CloudColumns {
            xyz: (0..n).map(|i| self.xyz(i)).collect(),
            intensity: self
                .has_intensity()
                .then(|| (0..n).filter_map(|i| self.intensity(i)).collect()),
            rgb: self
                .has_rgb()
                .then(|| (0..n).filter_map(|i| self.rgb(i)).collect()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> (Vec<[f32; 3]>, Vec<f32>, Vec<u32>) {
        let xyz: Vec<[f32; 3]> = (0..7)
            .map(|i| [i as f32, -(i as f32) * 0.5, 1.25])
            .collect();
        let inten: Vec<f32> = (0..7).map(|i| i as f32 * 10.0).collect();
        let rgb: Vec<u32> = (0..7).map(|i| 0x00_10_20_30 + i).collect();
        (xyz, inten, rgb)
    }

    #[test]
    fn build_then_read_round_trips() {
        let (xyz, inten, rgb) = sample();
        let msg = build(Header::default(), &xyz, Some(&inten), Some(&rgb)).unwrap();
        assert_eq!(
            (msg.point_step, msg.row_step, msg.data.len()),
            (20, 140, 140)
        );
        let r = PointCloud2Reader::new(&msg).unwrap();
        assert_eq!(
            r.to_columns(),
            CloudColumns {
                xyz,
                intensity: Some(inten),
                rgb: Some(rgb)
            }
        );
    }

    /// A hand-laid cloud: fields in the order rgb, z, pad, x(float64), y, intensity(u16),
    /// big-endian, 2 rows with row padding.
    #[test]
    fn reads_any_field_order_padding_and_byte_order() {
        let fields = vec![
            PointField {
                name: "rgb".into(),
                offset: 0,
                datatype: PointField::UINT32,
                count: 1,
            },
            PointField {
                name: "z".into(),
                offset: 4,
                datatype: PointField::FLOAT32,
                count: 1,
            },
            PointField {
                name: "x".into(),
                offset: 12,
                datatype: PointField::FLOAT64,
                count: 1,
            },
            PointField {
                name: "y".into(),
                offset: 20,
                datatype: PointField::FLOAT32,
                count: 1,
            },
            PointField {
                name: "intensity".into(),
                offset: 24,
                datatype: PointField::UINT16,
                count: 1,
            },
        ];
        let (point_step, width, height, row_step) = (28u32, 2u32, 2u32, 60u32);
        let mut data = vec![0u8; (row_step * height) as usize];
        for i in 0..4usize {
            let b = (i / 2) * row_step as usize + (i % 2) * point_step as usize;
            data[b..b + 4].copy_from_slice(&(0xABCDEF_u32 + i as u32).to_be_bytes());
            data[b + 4..b + 8].copy_from_slice(&(i as f32 + 0.5).to_be_bytes());
            data[b + 12..b + 20].copy_from_slice(&(i as f64 * 2.0).to_be_bytes());
            data[b + 20..b + 24].copy_from_slice(&(-(i as f32)).to_be_bytes());
            data[b + 24..b + 26].copy_from_slice(&(1000 + i as u16).to_be_bytes());
        }
        let msg = PointCloud2 {
            height,
            width,
            fields,
            is_bigendian: true,
            point_step,
            row_step,
            data,
            ..Default::default()
        };
        let r = PointCloud2Reader::new(&msg).unwrap();
        assert_eq!(r.len(), 4);
        for i in 0..4 {
            assert_eq!(r.xyz(i), [i as f32 * 2.0, -(i as f32), i as f32 + 0.5]);
            assert_eq!(r.intensity(i), Some(1000.0 + i as f32));
            assert_eq!(r.rgb(i), Some(0xABCDEF + i as u32));
        }
    }

    #[test]
    fn inconsistent_layouts_are_rejected_with_the_reason() {
        let (xyz, _, _) = sample();
        let good = build(Header::default(), &xyz, None, None).unwrap();
        let mut m = good.clone();
        m.row_step -= 1;
        assert!(matches!(
            PointCloud2Reader::new(&m),
            Err(PointCloudError::RowStepTooSmall { .. })
        ));
        let mut m = good.clone();
        m.data.pop();
        assert!(matches!(
            PointCloud2Reader::new(&m),
            Err(PointCloudError::DataLength { len: 83, .. })
        ));
        let mut m = good.clone();
        m.height = 2;
        assert!(matches!(
            PointCloud2Reader::new(&m),
            Err(PointCloudError::DataLength { .. })
        ));
        let mut m = good.clone();
        m.fields[2].offset = 10;
        assert!(matches!(
            PointCloud2Reader::new(&m),
            Err(PointCloudError::FieldOutsidePoint { .. })
        ));
        let mut m = good.clone();
        m.fields.remove(1);
        assert_eq!(
            PointCloud2Reader::new(&m).unwrap_err(),
            PointCloudError::MissingField("y")
        );
        let mut m = good;
        m.fields[0].datatype = 9;
        assert!(matches!(
            PointCloud2Reader::new(&m),
            Err(PointCloudError::BadDatatype { datatype: 9, .. })
        ));
        assert!(matches!(
            build(Header::default(), &xyz, Some(&[1.0]), None),
            Err(PointCloudError::ColumnLength {
                what: "intensity",
                ..
            })
        ));
    }
}
