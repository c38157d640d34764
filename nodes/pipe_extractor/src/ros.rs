//! Conversions from the pipeline's geometry to ROS messages: `bimscan_msgs/PipeNetwork` for
//! `/pipes` and a `visualization_msgs/MarkerArray` (cylinders and elbow spheres) for RViz and
//! Foxglove. Pure functions, so the node binary stays a thin shell.

use crate::model::PipeNetwork;
use crate::run::StageTiming;
use bimscan_msgs::bimscan_msgs::{
    PipeElbow, PipeNetwork as PipeNetworkMsg, PipeSegment, StageTiming as StageTimingMsg,
};
use bimscan_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3 as Vec3Msg};
use bimscan_msgs::std_msgs::{ColorRGBA, Header};
use bimscan_msgs::visualization_msgs::{Marker, MarkerArray};
use nalgebra::{Point3, UnitQuaternion, Vector3};

fn point(p: [f64; 3]) -> Point {
    Point {
        x: p[0],
        y: p[1],
        z: p[2],
    }
}

/// The `PipeNetwork` message of a network (`header.stamp` from the caller).
pub fn network_msg(net: &PipeNetwork, stamp: (i32, u32)) -> PipeNetworkMsg {
    let header = Header {
        stamp: bimscan_msgs::builtin_interfaces::Time {
            sec: stamp.0,
            nanosec: stamp.1,
        },
        frame_id: net.frame.clone(),
    };
    PipeNetworkMsg {
        header,
        pipes: net
            .pipes
            .iter()
            .map(|p| PipeSegment {
                id: p.id.to_string(),
                start: point(p.start),
                end: point(p.end),
                radius: p.radius,
                nominal: p.nominal.clone().unwrap_or_default(),
                inliers: p.inliers as u64,
                rms_mm: p.rms_mm,
                bim_type: p.bim_type.clone().unwrap_or_default(),
            })
            .collect(),
        elbows: net
            .elbows
            .iter()
            .map(|e| PipeElbow {
                id: e.id.to_string(),
                pipe_ids: e.pipes.iter().map(|i| i.to_string()).collect(),
                corner: point(e.corner),
                angle_deg: e.angle_deg,
                radius: e.radius,
                bend_radius: e.bend_radius.unwrap_or(0.0),
            })
            .collect(),
    }
}

/// Stage timings as messages.
pub fn timings_msg(t: &[StageTiming]) -> Vec<StageTimingMsg> {
    t.iter()
        .map(|s| StageTimingMsg {
            stage: s.stage.clone(),
            seconds: s.seconds,
        })
        .collect()
}

/// Markers: one CYLINDER per pipe (RViz cylinders are along local z), one SPHERE per elbow,
/// preceded by a DELETEALL so stale markers of an earlier request disappear.
pub fn markers(net: &PipeNetwork, stamp: (i32, u32)) -> MarkerArray {
    let header = Header {
        stamp: bimscan_msgs::builtin_interfaces::Time {
            sec: stamp.0,
            nanosec: stamp.1,
        },
        frame_id: net.frame.clone(),
    };
    let mut markers = vec![Marker {
        header: header.clone(),
        ns: "pipes".into(),
        action: Marker::DELETEALL,
        ..Default::default()
    }];
    for p in &net.pipes {
        let (s, e) = (Point3::from(p.start), Point3::from(p.end));
        let d = e - s;
        let q = UnitQuaternion::rotation_between(&Vector3::z(), &d).unwrap_or_else(|| {
            UnitQuaternion::from_axis_angle(&Vector3::x_axis(), std::f64::consts::PI)
        });
        let c = nalgebra::center(&s, &e);
        markers.push(Marker {
            header: header.clone(),
            ns: "pipes".into(),
            id: p.id as i32,
            r#type: Marker::CYLINDER,
            action: Marker::ADD,
            pose: Pose {
                position: point(c.coords.into()),
                orientation: Quaternion {
                    x: q.i,
                    y: q.j,
                    z: q.k,
                    w: q.w,
                },
            },
            scale: Vec3Msg {
                x: 2.0 * p.radius,
                y: 2.0 * p.radius,
                z: d.norm(),
            },
            color: ColorRGBA {
                r: 0.1,
                g: 0.5,
                b: 0.9,
                a: 0.9,
            },
            ..Default::default()
        });
    }
    for e in &net.elbows {
        markers.push(Marker {
            header: header.clone(),
            ns: "elbows".into(),
            id: e.id as i32,
            r#type: Marker::SPHERE,
            action: Marker::ADD,
            pose: Pose {
                position: point(e.corner),
                orientation: Quaternion {
                    x: 0.0,
                    y: 0.0,
                    z: 0.0,
                    w: 1.0,
                },
            },
            scale: Vec3Msg {
                x: 2.6 * e.radius,
                y: 2.6 * e.radius,
                z: 2.6 * e.radius,
            },
            color: ColorRGBA {
                r: 1.0,
                g: 0.8,
                b: 0.0,
                a: 0.9,
            },
            ..Default::default()
        });
    }
    MarkerArray { markers }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{Elbow, Pipe};

    #[test]
    fn cylinder_marker_spans_the_pipe() {
        let net = PipeNetwork {
            frame: "map".into(),
            pipes: vec![Pipe {
                id: 3,
                start: [0.0, 0.0, 1.0],
                end: [2.0, 0.0, 1.0],
                radius: 0.05,
                nominal: Some("DN80".into()),
                inliers: 10,
                rms_mm: 1.0,
                bim_type: Some("Pipe".into()),
            }],
            elbows: vec![Elbow {
                id: 0,
                pipes: [3, 4],
                corner: [2.0, 0.0, 1.0],
                angle_deg: 90.0,
                radius: 0.05,
                bend_radius: None,
            }],
        };
        let m = markers(&net, (1, 2));
        assert_eq!(m.markers.len(), 3);
        let c = &m.markers[1];
        assert_eq!(c.r#type, Marker::CYLINDER);
        assert!((c.scale.z - 2.0).abs() < 1e-12 && (c.pose.position.x - 1.0).abs() < 1e-12);
        // The marker's local z maps onto the pipe direction (x).
        let q = c
            .pose
            .orientation
            .to_unit()
            .expect("the marker's orientation is a rotation");
        assert!((q * Vector3::z() - Vector3::x()).norm() < 1e-9);
        let msg = network_msg(&net, (1, 2));
        assert_eq!(msg.pipes[0].nominal, "DN80");
        assert_eq!(msg.elbows[0].pipe_ids, vec!["3", "4"]);
        assert_eq!(msg.elbows[0].bend_radius, 0.0);
    }
}
