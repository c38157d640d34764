//! ROS messages for a plan: `/scan_stations`, `/scan_stations/path`, station markers, and
//! the `~/plan_stations` request and reply. Pure conversions (no DDS).

use bimscan_msgs::bimscan_msgs::{
    PlanStationsRequest, PlanStationsResponse, ScanStation, StationPlan,
};
use bimscan_msgs::geometry_msgs::{Point, Pose, PoseStamped, Vector3};
use bimscan_msgs::nav_msgs::Path;
use bimscan_msgs::std_msgs::{ColorRGBA, Header};
use bimscan_msgs::visualization_msgs::{Marker, MarkerArray};

use crate::{KeptStation, Plan};

/// `visualization_msgs/Marker` CYLINDER.
const CYLINDER: i32 = 3;
/// `visualization_msgs/Marker` TEXT_VIEW_FACING.
const TEXT_VIEW_FACING: i32 = 9;
/// `visualization_msgs/Marker` ADD.
const ADD: i32 = 0;

fn rgba(r: f32, g: f32, b: f32, a: f32) -> ColorRGBA {
    ColorRGBA { r, g, b, a }
}

/// `/scan_stations`: the stations in tour order with the plan's coverage.
pub fn plan_msg(p: &Plan, header: &Header) -> StationPlan {
    StationPlan {
        header: header.clone(),
        stations: p
            .stations
            .iter()
            .map(|s| ScanStation {
                id: s.id.clone(),
                pose: Pose::from_xy_yaw(s.x, s.y, s.yaw),
                room: s.room as i32,
                order: s.order as i32,
                scanned: s.scanned,
            })
            .collect(),
        wall_coverage: p.wall_coverage,
        floor_coverage: p.floor_coverage,
        uncovered: p
            .uncovered
            .iter()
            .map(|q| Point {
                x: q[0],
                y: q[1],
                z: 0.0,
            })
            .collect(),
        rooms: p.rooms.rooms.len() as u32,
    }
}

/// `/scan_stations/path`: the drive from the start through the stations.
pub fn path_msg(p: &Plan, header: &Header) -> Path {
    Path {
        header: header.clone(),
        poses: p
            .path
            .iter()
            .map(|q| PoseStamped {
                header: header.clone(),
                pose: Pose::from_xy_yaw(q[0], q[1], 0.0),
            })
            .collect(),
    }
}

/// `~/markers`: per station a disc (grey once scanned) and a label `id (tour position)`.
pub fn station_markers(p: &Plan, header: &Header) -> MarkerArray {
    let mut markers = Vec::new();
    for s in &p.stations {
        let disc = Marker {
            header: header.clone(),
            ns: "stations".into(),
            id: s.order as i32,
            r#type: CYLINDER,
            action: ADD,
            pose: Pose::from_xy_yaw(s.x, s.y, s.yaw),
            scale: Vector3 {
                x: 0.5,
                y: 0.5,
                z: 0.1,
            },
            color: if s.scanned {
                rgba(0.5, 0.5, 0.5, 0.9)
            } else {
                rgba(0.1, 0.2, 0.6, 0.9)
            },
            frame_locked: false,
            ..Default::default()
        };
        let mut label = disc.clone();
        label.ns = "station_ids".into();
        label.r#type = TEXT_VIEW_FACING;
        label.pose.position.z = 0.6;
        label.scale = Vector3 {
            x: 0.0,
            y: 0.0,
            z: 0.35,
        };
        label.color = rgba(1.0, 1.0, 1.0, 1.0);
        label.text = format!("{} ({})", s.id, s.order + 1);
        markers.push(disc);
        markers.push(label);
    }
    MarkerArray { markers }
}

/// The stations to keep for a `~/plan_stations` request: those kept so far plus the
/// stations of the last plan the request names in `keep_scanned`.
pub fn kept_stations(
    kept: &[KeptStation],
    last: Option<&Plan>,
    req: &PlanStationsRequest,
) -> Vec<KeptStation> {
    let mut out = kept.to_vec();
    for s in last.map(|p| p.stations.as_slice()).unwrap_or_default() {
        if req.keep_scanned.contains(&s.id) && !out.iter().any(|k| k.id == s.id) {
            out.push(KeptStation {
                id: s.id.clone(),
                x: s.x,
                y: s.y,
                yaw: s.yaw,
            });
        }
    }
    out
}

/// The `~/plan_stations` reply for a plan and its published messages.
pub fn plan_response(p: &Plan, plan: StationPlan, tour: Path) -> PlanStationsResponse {
    PlanStationsResponse {
        success: true,
        message: format!(
            "{} stations, wall coverage {:.2} %, {} rooms",
            p.stations.len(),
            100.0 * p.wall_coverage,
            p.rooms.rooms.len()
        ),
        plan,
        tour,
    }
}

/// The `~/plan_stations` reply for a refused or failed request.
pub fn plan_failure(message: String) -> PlanStationsResponse {
    PlanStationsResponse {
        success: false,
        message,
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{plan, PlanRequest, PlannerParams};

    #[test]
    fn messages_carry_the_plan() {
        let grid = bimscan_sim::scenes::floors::floor(8.0, 2, 1, 0.9, 0.15, 0.05);
        let req = PlanRequest {
            map: &grid,
            updated: None,
            start: None,
            door_widths_m: &[],
            scanned: &[],
        };
        let p = plan(&req, &PlannerParams::default()).unwrap();
        let h = Header::stamped("map", (1, 2));
        let m = plan_msg(&p, &h);
        assert_eq!(m.stations.len(), p.stations.len());
        for (a, s) in m.stations.iter().zip(&p.stations) {
            assert_eq!((a.id.as_str(), a.order as usize), (s.id.as_str(), s.order));
            let q = &a.pose.orientation;
            assert_eq!((q.z, q.w), ((0.5 * s.yaw).sin(), (0.5 * s.yaw).cos()));
            assert_eq!((a.pose.position.x, a.pose.position.y), (s.x, s.y));
        }
        assert_eq!(m.rooms as usize, p.rooms.rooms.len());
        assert_eq!(path_msg(&p, &h).poses.len(), p.path.len());
        let mk = station_markers(&p, &h);
        assert_eq!(mk.markers.len(), 2 * p.stations.len());
        assert!(mk.markers[1].text.starts_with(&p.stations[0].id));

        let named = PlanStationsRequest {
            keep_scanned: vec![p.stations[0].id.clone(), "nope".into()],
            ..Default::default()
        };
        let kept = kept_stations(&[], Some(&p), &named);
        assert_eq!(kept.len(), 1);
        assert_eq!(
            kept_stations(&kept, Some(&p), &named),
            kept,
            "not kept twice"
        );
        let r = plan_response(&p, m, path_msg(&p, &h));
        assert!(r.success && r.message.contains("stations"));
    }
}
