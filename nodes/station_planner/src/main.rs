//! The station_planner node: wires topics, services and parameters to the library.
//!
//! - subscribes `/map` (the BIM map) and `/map_updated` (BIM map + obstacles), both
//!   transient local; every new map re-plans, keeping the stations already scanned;
//! - service `~/plan_stations` (bimscan_msgs/PlanStations): plan now, with a start pose,
//!   stations to keep and `key=value` parameter overrides (dotted keys, e.g.
//!   `scanner.max_incidence_deg=65`);
//! - publishes `/scan_stations` (bimscan_msgs/StationPlan, transient local),
//!   `/scan_stations/path` (nav_msgs/Path, transient local) and `~/markers`
//!   (visualization_msgs/MarkerArray).
//!
//! Parameters: `params_file` (planner YAML, "" = defaults), `start_x`, `start_y`,
//! `use_start` (false: the middle of the largest drivable region), `frame_id`.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use anyhow::Context;

use bimscan_maps::grid::ros::from_msg;
use bimscan_maps::grid::OccupancyGrid;
use bimscan_msgs::bimscan_msgs::{
    PlanStationsRequest, PlanStationsResponse, ScanStation, StationPlan,
};
use bimscan_msgs::geometry_msgs::{Point, Pose, PoseStamped, Quaternion, Vector3};
use bimscan_msgs::nav_msgs::{OccupancyGrid as GridMsg, Path};
use bimscan_msgs::std_msgs::{ColorRGBA, Header};
use bimscan_msgs::visualization_msgs::{Marker, MarkerArray};
use bimscan_runtime::{Node, Qos};
use bimscan_station_planner::{plan, KeptStation, Plan, PlanRequest, PlannerParams};

struct State {
    map: Option<OccupancyGrid>,
    updated: Option<OccupancyGrid>,
    params: PlannerParams,
    start: Option<[f64; 2]>,
    frame: String,
    /// Stations already scanned (kept across re-plans).
    scanned: Vec<KeptStation>,
    last: Option<Plan>,
}

/// Wall-clock stamp for replies made on the service thread.
fn wall_stamp() -> (i32, u32) {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    (d.as_secs() as i32, d.subsec_nanos())
}

fn yaw_quat(yaw: f64) -> Quaternion {
    Quaternion {
        x: 0.0,
        y: 0.0,
        z: (0.5 * yaw).sin(),
        w: (0.5 * yaw).cos(),
    }
}

fn pose(x: f64, y: f64, yaw: f64) -> Pose {
    Pose {
        position: Point { x, y, z: 0.0 },
        orientation: yaw_quat(yaw),
    }
}

fn to_msgs(p: &Plan, frame: &str, stamp: (i32, u32)) -> (StationPlan, Path, MarkerArray) {
    let h = Header::stamped(frame, stamp);
    let stations = p
        .stations
        .iter()
        .map(|s| ScanStation {
            id: s.id.clone(),
            pose: pose(s.x, s.y, s.yaw),
            room: s.room as i32,
            order: s.order as i32,
            scanned: s.scanned,
        })
        .collect();
    let plan_msg = StationPlan {
        header: h.clone(),
        stations,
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
    };
    let path = Path {
        header: h.clone(),
        poses: p
            .path
            .iter()
            .map(|q| PoseStamped {
                header: h.clone(),
                pose: pose(q[0], q[1], 0.0),
            })
            .collect(),
    };
    let mut markers = Vec::new();
    for s in &p.stations {
        let mut disc = Marker {
            header: h.clone(),
            ns: "stations".into(),
            id: s.order as i32,
            r#type: 3, // CYLINDER
            action: 0, // ADD
            pose: pose(s.x, s.y, s.yaw),
            scale: Vector3 {
                x: 0.5,
                y: 0.5,
                z: 0.1,
            },
            color: if s.scanned {
                ColorRGBA {
                    r: 0.5,
                    g: 0.5,
                    b: 0.5,
                    a: 0.9,
                }
            } else {
                ColorRGBA {
                    r: 0.1,
                    g: 0.2,
                    b: 0.6,
                    a: 0.9,
                }
            },
            ..Default::default()
        };
        disc.frame_locked = false;
        let mut label = disc.clone();
        label.ns = "station_ids".into();
        label.r#type = 9; // TEXT_VIEW_FACING
        label.pose.position.z = 0.6;
        label.scale = Vector3 {
            x: 0.0,
            y: 0.0,
            z: 0.35,
        };
        label.color = ColorRGBA {
            r: 1.0,
            g: 1.0,
            b: 1.0,
            a: 1.0,
        };
        label.text = format!("{} ({})", s.id, s.order + 1);
        markers.push(disc);
        markers.push(label);
    }
    (plan_msg, path, MarkerArray { markers })
}

/// Applies `key=value` overrides (dotted keys) to `params`.
fn with_overrides(params: &PlannerParams, overrides: &[String]) -> Result<PlannerParams, String> {
    let mut v = serde_yaml::to_value(params).map_err(|e| e.to_string())?;
    for o in overrides {
        let (key, value) = o
            .split_once('=')
            .ok_or_else(|| format!("override {o:?} is not key=value"))?;
        let parsed: serde_yaml::Value =
            serde_yaml::from_str(value).map_err(|e| format!("{key}: {e}"))?;
        let mut cur = &mut v;
        for part in key.split('.') {
            cur = cur
                .as_mapping_mut()
                .and_then(|m| m.get_mut(part))
                .ok_or_else(|| format!("unknown planner parameter {key:?}"))?;
        }
        *cur = parsed;
    }
    let p: PlannerParams = serde_yaml::from_value(v).map_err(|e| e.to_string())?;
    p.validate().map_err(|e| e.to_string())?;
    Ok(p)
}

/// Plans with the state's maps; `Err` when there is no map yet or planning fails.
fn replan<'a>(
    st: &'a mut State,
    params: &PlannerParams,
    start: Option<[f64; 2]>,
) -> Result<&'a Plan, String> {
    let map = st.map.as_ref().ok_or("no /map received yet")?;
    // An update on another grid (a different map) is ignored rather than mixed in.
    let updated = st.updated.as_ref().filter(|u| u.geometry == map.geometry);
    let req = PlanRequest {
        map,
        updated,
        start,
        door_widths_m: &[],
        scanned: &st.scanned,
    };
    let p = plan(&req, params).map_err(|e| e.to_string())?;
    st.last = Some(p);
    st.last.as_ref().ok_or_else(|| "no plan".to_string())
}

fn main() -> anyhow::Result<()> {
    let node = Node::from_args("station_planner")?;
    let params_file: String = node.param("params_file", String::new())?;
    let use_start: bool = node.param("use_start", false)?;
    let start_x: f64 = node.param("start_x", 0.0)?;
    let start_y: f64 = node.param("start_y", 0.0)?;
    let frame: String = node.param("frame_id", "map".to_string())?;
    node.finish_params()?;
    let params = if params_file.is_empty() {
        PlannerParams::default()
    } else {
        let text = std::fs::read_to_string(&params_file)
            .with_context(|| format!("reading {params_file}"))?;
        PlannerParams::from_yaml(&text).with_context(|| format!("in {params_file}"))?
    };
    let state = Arc::new(Mutex::new(State {
        map: None,
        updated: None,
        params,
        start: use_start.then_some([start_x, start_y]),
        frame,
        scanned: Vec::new(),
        last: None,
    }));
    let map_sub = node.create_subscription::<GridMsg>("/map", Qos::MAP)?;
    let upd_sub = node.create_subscription::<GridMsg>("/map_updated", Qos::MAP)?;
    let plan_pub = Arc::new(node.create_publisher::<StationPlan>("/scan_stations", Qos::LATCHED)?);
    let path_pub = Arc::new(node.create_publisher::<Path>("/scan_stations/path", Qos::LATCHED)?);
    let marker_pub = Arc::new(node.create_publisher::<MarkerArray>("~/markers", Qos::LATCHED)?);

    let publish = {
        let (plan_pub, path_pub, marker_pub) =
            (plan_pub.clone(), path_pub.clone(), marker_pub.clone());
        move |p: &Plan, frame: &str, stamp: (i32, u32)| -> (StationPlan, Path) {
            let (pm, path, markers) = to_msgs(p, frame, stamp);
            for e in [
                plan_pub.publish(pm.clone()).err(),
                path_pub.publish(path.clone()).err(),
                marker_pub.publish(markers).err(),
            ]
            .into_iter()
            .flatten()
            {
                tracing::error!("publishing the plan: {e}");
            }
            (pm, path)
        }
    };

    {
        let state = state.clone();
        let publish = publish.clone();
        node.create_service::<PlanStationsRequest, PlanStationsResponse, _>(
            "~/plan_stations",
            move |req| {
                let mut st = match state.lock() {
                    Ok(s) => s,
                    Err(p) => p.into_inner(),
                };
                let fail = |message: String| PlanStationsResponse {
                    success: false,
                    message,
                    ..Default::default()
                };
                let params = match with_overrides(&st.params, &req.parameters) {
                    Ok(p) => p,
                    Err(e) => return fail(e),
                };
                let start = if req.use_start {
                    Some([req.start.position.x, req.start.position.y])
                } else {
                    st.start
                };
                // Keep the named stations of the last plan as scanned.
                if let Some(last) = &st.last {
                    let mut kept: Vec<KeptStation> = st.scanned.clone();
                    for s in &last.stations {
                        if req.keep_scanned.contains(&s.id) && !kept.iter().any(|k| k.id == s.id) {
                            kept.push(KeptStation {
                                id: s.id.clone(),
                                x: s.x,
                                y: s.y,
                                yaw: s.yaw,
                            });
                        }
                    }
                    st.scanned = kept;
                }
                let frame = st.frame.clone();
                match replan(&mut st, &params, start) {
                    Ok(p) => {
                        let message = format!(
                            "{} stations, wall coverage {:.2} %, {} rooms",
                            p.stations.len(),
                            100.0 * p.wall_coverage,
                            p.rooms.rooms.len()
                        );
                        let (plan, tour) = publish(p, &frame, wall_stamp());
                        PlanStationsResponse {
                            success: true,
                            message,
                            plan,
                            tour,
                        }
                    }
                    Err(e) => fail(e),
                }
            },
        )?;
    }

    tracing::info!("station_planner ready: waiting for /map");
    while node.ok() {
        let mut changed = false;
        if let Some(m) = map_sub.recv_timeout(Duration::from_millis(100))? {
            match from_msg(&m) {
                Ok(g) => {
                    let mut st = state.lock().unwrap_or_else(|p| p.into_inner());
                    st.map = Some(g);
                    changed = true;
                }
                Err(e) => tracing::error!("/map rejected: {e}"),
            }
        }
        while let Some(m) = upd_sub.take()? {
            match from_msg(&m) {
                Ok(g) => {
                    let mut st = state.lock().unwrap_or_else(|p| p.into_inner());
                    st.updated = Some(g);
                    changed = true;
                }
                Err(e) => tracing::error!("/map_updated rejected: {e}"),
            }
        }
        if changed {
            let mut st = state.lock().unwrap_or_else(|p| p.into_inner());
            let (params, start, frame) = (st.params.clone(), st.start, st.frame.clone());
            match replan(&mut st, &params, start) {
                Ok(p) => {
                    tracing::info!(
                        "planned {} stations ({} kept), wall coverage {:.2} %",
                        p.stations.len(),
                        p.stations.iter().filter(|s| s.scanned).count(),
                        100.0 * p.wall_coverage
                    );
                    publish(p, &frame, node.now_stamp());
                }
                Err(e) => tracing::error!("planning failed: {e}"),
            }
        }
    }
    Ok(())
}
