//! Known-answer messages the interop and multi-process tests compare field by field.
//!
//! `tests/interop/py/reference.py` builds the same values for the Cyclone DDS peer; every
//! float is exactly representable in float32 so both sides agree bit for bit.

use bimscan_msgs::builtin_interfaces::Time;
use bimscan_msgs::geometry_msgs::{Point, Pose, Quaternion, Transform, TransformStamped, Vector3};
use bimscan_msgs::nav_msgs::{MapMetaData, OccupancyGrid};
use bimscan_msgs::sensor_msgs::{LaserScan, PointCloud2, PointField};
use bimscan_msgs::std_msgs::Header;

fn header(sec: i32, nanosec: u32, frame: &str) -> Header {
    Header {
        stamp: Time { sec, nanosec },
        frame_id: frame.into(),
    }
}

/// 200 x 100 map: unknown every 7th cell, occupied the next, free otherwise (checksum 282842).
pub fn map() -> OccupancyGrid {
    let (w, h) = (200u32, 100u32);
    let data = (0..w * h)
        .map(|i| match i % 7 {
            0 => -1,
            1 => 100,
            _ => 0,
        })
        .collect();
    OccupancyGrid {
        header: header(1_700_000_000, 42, "map"),
        info: MapMetaData {
            map_load_time: Time {
                sec: 1_700_000_000,
                nanosec: 7,
            },
            resolution: 0.05,
            width: w,
            height: h,
            origin: Pose {
                position: Point {
                    x: -5.0,
                    y: -2.5,
                    z: 0.0,
                },
                orientation: Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                    w: 1.0,
                },
            },
        },
        data,
    }
}

/// A Hokuyo UST-10LX-like scan (1081 beams over 270 deg), number `seq` of a stream.
pub fn scan(seq: u32) -> LaserScan {
    let n = 1081usize;
    LaserScan {
        header: header(1_700_000_100 + seq as i32, 0, "laser"),
        angle_min: -2.25,
        angle_max: 2.25,
        angle_increment: 4.5 / 1080.0,
        time_increment: 1.0 / 65536.0,
        scan_time: 0.025,
        range_min: 0.0625,
        range_max: 10.0,
        ranges: (0..n)
            .map(|i| 0.5 + ((i + seq as usize) % 100) as f32 / 8.0)
            .collect(),
        intensities: (0..n).map(|i| (i % 256) as f32).collect(),
    }
}

/// A PointCloud2 tile of `n` points with x, y, z, intensity (float32, 16 B per point).
pub fn cloud_tile(n: u32) -> PointCloud2 {
    let field = |name: &str, offset: u32| PointField {
        name: name.into(),
        offset,
        datatype: PointField::FLOAT32,
        count: 1,
    };
    let mut data = Vec::with_capacity(n as usize * 16);
    for i in 0..n {
        let p = [
            (i % 100) as f32 * 0.125,
            ((i / 100) % 100) as f32 * 0.125,
            (i / 10_000) as f32 * 0.125,
            (i % 4096) as f32,
        ];
        for v in p {
            data.extend_from_slice(&v.to_le_bytes());
        }
    }
    PointCloud2 {
        header: header(1_700_000_200, 500, "map"),
        height: 1,
        width: n,
        fields: vec![
            field("x", 0),
            field("y", 4),
            field("z", 8),
            field("intensity", 12),
        ],
        is_bigendian: false,
        point_step: 16,
        row_step: 16 * n,
        data,
        is_dense: true,
    }
}

fn transform(parent: &str, child: &str, t: [f64; 3], q: [f64; 4]) -> TransformStamped {
    TransformStamped {
        header: header(1_700_000_000, 0, parent),
        child_frame_id: child.into(),
        transform: Transform {
            translation: Vector3 {
                x: t[0],
                y: t[1],
                z: t[2],
            },
            rotation: Quaternion {
                x: q[0],
                y: q[1],
                z: q[2],
                w: q[3],
            },
        },
    }
}

/// Static transforms of the demo robot: laser and scanner mount on base_link.
pub fn static_transforms() -> Vec<TransformStamped> {
    let s = std::f64::consts::FRAC_1_SQRT_2;
    vec![
        transform(
            "base_link",
            "laser",
            [0.25, 0.0, 0.25],
            [0.0, 0.0, 0.0, 1.0],
        ),
        transform(
            "base_link",
            "scanner_mount",
            [0.0, 0.0, 0.875],
            [0.0, 0.0, s, s],
        ),
    ]
}
