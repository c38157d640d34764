//! ROS message conversions of the node, kept out of `main.rs` so they are tested without DDS.

use bimscan_maps::grid::ros::to_msg;
use bimscan_maps::grid::GridGeometry;
use bimscan_msgs::builtin_interfaces::Time;
use bimscan_msgs::geometry_msgs::{Point, Pose, Vector3};
use bimscan_msgs::nav_msgs::OccupancyGrid as GridMsg;
use bimscan_msgs::sensor_msgs::LaserScan;
use bimscan_msgs::std_msgs::{
    ColorRGBA, Float64MultiArray, Header, MultiArrayDimension, MultiArrayLayout,
};
use bimscan_msgs::std_srvs::TriggerResponse;
use bimscan_msgs::tf2_msgs::TFMessage;
use bimscan_msgs::visualization_msgs::{Marker, MarkerArray};
use nalgebra::Isometry3;

use crate::blobs::Blob;
use crate::mapper::{GateStats, ObstacleMapper};
use crate::pipeline::{Outcome, OwnedScan};

/// One transform of a `tf2_msgs/TFMessage`: parent and child frame (without a leading `/`),
/// stamp (s) and the child-to-parent pose.
pub type FrameTransform = (String, String, f64, Isometry3<f64>);

/// The transforms of a `/tf` or `/tf_static` message, in order; a rotation that is not a
/// quaternion is an error naming the frames.
pub fn transforms_from_msg(msg: TFMessage) -> Vec<Result<FrameTransform, String>> {
    msg.transforms
        .into_iter()
        .map(|t| {
            let iso = t.transform.to_isometry().ok_or_else(|| {
                format!(
                    "TF {} -> {}: rotation is not a quaternion",
                    t.header.frame_id, t.child_frame_id
                )
            })?;
            Ok((
                t.header.frame_id.trim_start_matches('/').to_string(),
                t.child_frame_id.trim_start_matches('/').to_string(),
                t.header.stamp.to_secs_f64(),
                iso,
            ))
        })
        .collect()
}

/// `/map_updated` and `/obstacles` for the mapper's current state, in frame `frame`.
pub fn map_updated_msgs(
    mapper: &ObstacleMapper,
    frame: &str,
    stamp: Time,
) -> (GridMsg, MarkerArray) {
    let (grid, blobs) = mapper.map_updated();
    let header = Header {
        stamp: stamp.clone(),
        frame_id: frame.to_string(),
    };
    let markers = markers(&blobs, &grid.geometry, frame, stamp);
    (to_msg(&grid, header), markers)
}

/// The `~/reset` reply: the counters before the reset, or `None` when there was no layer.
pub fn reset_response(before: Option<GateStats>) -> TriggerResponse {
    match before {
        Some(s) => TriggerResponse {
            success: true,
            message: format!(
                "obstacle layer reset after {} scans ({} accepted)",
                s.scans, s.accepted
            ),
        },
        None => TriggerResponse {
            success: false,
            message: "no /map received yet: nothing to reset".into(),
        },
    }
}

/// The columns of a `~/gate` message (`std_msgs/Float64MultiArray`, one scan per message).
pub const GATE_LAYOUT: &str = "stamp,ratio,valid,on_wall,accepted";

/// A received `sensor_msgs/LaserScan` as the pipeline takes it.
pub fn scan_from_msg(s: LaserScan) -> OwnedScan {
    OwnedScan {
        stamp: s.header.stamp.to_secs_f64(),
        frame_id: s.header.frame_id,
        angle_min: s.angle_min,
        angle_increment: s.angle_increment,
        range_min: s.range_min,
        range_max: s.range_max,
        ranges: s.ranges,
    }
}

/// One scan's verdict for `~/gate`: `[stamp, ratio, valid, on_wall, accepted]`; a scan TF
/// could not place has ratio NaN and accepted 0.
pub fn gate_msg(o: &Outcome) -> Float64MultiArray {
    let data = match o {
        Outcome::Gated(g) => vec![
            g.stamp,
            g.ratio,
            g.valid as f64,
            g.on_wall as f64,
            f64::from(u8::from(g.accepted)),
        ],
        Outcome::Skipped { stamp, .. } => vec![*stamp, f64::NAN, 0.0, 0.0, 0.0],
    };
    Float64MultiArray {
        layout: MultiArrayLayout {
            dim: vec![MultiArrayDimension {
                label: GATE_LAYOUT.into(),
                size: 5,
                stride: 5,
            }],
            data_offset: 0,
        },
        data,
    }
}

/// `/obstacles`: a DELETEALL, then per blob its footprint as a closed LINE_STRIP (ns
/// `obstacle_footprints`, id = blob index) and its cells as a CUBE_LIST (ns `obstacle_cells`).
pub fn markers(blobs: &[Blob], g: &GridGeometry, frame: &str, stamp: Time) -> MarkerArray {
    let cell_m = g.resolution;
    let header = Header {
        stamp,
        frame_id: frame.to_string(),
    };
    let identity = Pose {
        orientation: bimscan_msgs::geometry_msgs::Quaternion {
            x: 0.0,
            y: 0.0,
            z: 0.0,
            w: 1.0,
        },
        ..Default::default()
    };
    let mut out = vec![Marker {
        header: header.clone(),
        action: Marker::DELETEALL,
        pose: identity.clone(),
        ..Default::default()
    }];
    let p = |x: f64, y: f64, z: f64| Point { x, y, z };
    for (k, b) in blobs.iter().enumerate() {
        let mut outline: Vec<Point> = b.footprint.iter().map(|q| p(q[0], q[1], 0.02)).collect();
        if let Some(first) = outline.first().cloned() {
            outline.push(first);
        }
        out.push(Marker {
            header: header.clone(),
            ns: "obstacle_footprints".into(),
            id: k as i32,
            r#type: Marker::LINE_STRIP,
            action: Marker::ADD,
            pose: identity.clone(),
            scale: Vector3 {
                x: 0.03,
                y: 0.0,
                z: 0.0,
            },
            color: ColorRGBA {
                r: 1.0,
                g: 0.5,
                b: 0.0,
                a: 1.0,
            },
            points: outline,
            ..Default::default()
        });
        out.push(Marker {
            header: header.clone(),
            ns: "obstacle_cells".into(),
            id: k as i32,
            r#type: Marker::CUBE_LIST,
            action: Marker::ADD,
            pose: identity.clone(),
            scale: Vector3 {
                x: cell_m,
                y: cell_m,
                z: 0.05,
            },
            color: ColorRGBA {
                r: 0.9,
                g: 0.2,
                b: 0.1,
                a: 0.8,
            },
            points: b
                .cells
                .iter()
                .chain(&b.filled)
                .map(|&i| {
                    let c = g.cell_center(i % g.width, i / g.width);
                    p(c[0], c[1], 0.025)
                })
                .collect(),
            ..Default::default()
        });
    }
    MarkerArray { markers: out }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mapper::GateResult;

    #[test]
    fn gate_and_marker_messages() {
        let g = gate_msg(&Outcome::Gated(GateResult {
            stamp: 12.5,
            ratio: 0.8,
            valid: 900,
            on_wall: 720,
            constraint: 150.0,
            direction_ratio: 0.7,
            accepted: true,
        }));
        assert_eq!(g.data, vec![12.5, 0.8, 900.0, 720.0, 1.0]);
        assert_eq!(g.layout.dim[0].label, GATE_LAYOUT);
        let s = gate_msg(&Outcome::Skipped {
            stamp: 3.0,
            reason: "no TF".into(),
        });
        assert!(s.data[1].is_nan() && s.data[4] == 0.0);

        let geom = GridGeometry {
            width: 10,
            height: 10,
            resolution: 0.1,
            origin: [0.0, 0.0],
        };
        let mut occ = vec![false; 100];
        for i in [11, 12, 21, 22] {
            occ[i] = true;
        }
        let blobs = crate::blobs::extract(&geom, &occ, 1);
        let m = markers(&blobs, &geom, "map", Time::default());
        assert_eq!(m.markers.len(), 3);
        assert_eq!(m.markers[0].action, Marker::DELETEALL);
        let outline = &m.markers[1].points;
        assert_eq!(outline.len(), 5, "closed square");
        assert_eq!(
            outline.first().map(|p| (p.x, p.y)),
            outline.last().map(|p| (p.x, p.y))
        );
        assert_eq!(m.markers[2].points.len(), 4);
        assert!((m.markers[2].points[0].x - 0.15).abs() < 1e-9);

        assert!(!reset_response(None).success);
        let r = reset_response(Some(GateStats {
            scans: 7,
            accepted: 5,
            ..Default::default()
        }));
        assert!(
            r.success && r.message.contains("7 scans (5 accepted)"),
            "{}",
            r.message
        );
    }

    #[test]
    fn tf_messages_become_transforms() {
        use bimscan_msgs::geometry_msgs::{Quaternion, Transform, TransformStamped};
        let t = |child: &str, rotation: Quaternion| TransformStamped {
            header: Header {
                stamp: Time {
                    sec: 2,
                    nanosec: 500_000_000,
                },
                frame_id: "/odom".into(),
            },
            child_frame_id: child.into(),
            transform: Transform {
                rotation,
                ..Default::default()
            },
        };
        let msg = TFMessage {
            transforms: vec![
                t("base_link", Quaternion::from_yaw(0.5)),
                t(
                    "bad",
                    Quaternion {
                        x: 0.0,
                        y: 0.0,
                        z: 0.0,
                        w: 0.0,
                    },
                ),
            ],
        };
        let got = transforms_from_msg(msg);
        let (parent, child, stamp, iso) = got[0].clone().unwrap();
        assert_eq!(
            (parent.as_str(), child.as_str(), stamp),
            ("odom", "base_link", 2.5)
        );
        assert!((iso.rotation.euler_angles().2 - 0.5).abs() < 1e-12);
        assert!(got[1].as_ref().unwrap_err().contains("bad"));
    }
}
