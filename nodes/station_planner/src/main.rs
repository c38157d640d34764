//! The station_planner node: wires topics, services and parameters to the library.
//!
//! - subscribes `/map` (the BIM map) and `/map_updated` (BIM map + obstacles), both
//!   transient local; every new map re-plans, keeping the stations already scanned;
//! - service `~/plan_stations` (bimscan_msgs/PlanStations): plan now, with a start pose,
//!   stations to keep and parameter assignments `name:=value` (or `name=value`; dotted
//!   names for nested ones, e.g. `scanner.max_incidence_deg:=65`);
//! - publishes `/scan_stations` (bimscan_msgs/StationPlan, transient local),
//!   `/scan_stations/path` (nav_msgs/Path, transient local) and `~/markers`
//!   (visualization_msgs/MarkerArray).
//!
//! Parameters: `params_file` (planner YAML, "" = defaults), `start_x`, `start_y`,
//! `use_start` (false: the middle of the largest drivable region), `frame_id`.

use std::sync::{Arc, Mutex};
use std::time::Duration;

use bimscan_maps::grid::ros::from_msg;
use bimscan_maps::grid::OccupancyGrid;
use bimscan_msgs::bimscan_msgs::{PlanStationsRequest, PlanStationsResponse, StationPlan};
use bimscan_msgs::nav_msgs::{OccupancyGrid as GridMsg, Path};
use bimscan_msgs::std_msgs::Header;
use bimscan_msgs::visualization_msgs::MarkerArray;
use bimscan_runtime::{Node, Qos};
use bimscan_station_planner::params::NodeParams;
use bimscan_station_planner::ros::{
    kept_stations, path_msg, plan_failure, plan_msg, plan_response, station_markers,
};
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
    let p: NodeParams = node.params()?;
    let state = Arc::new(Mutex::new(State {
        map: None,
        updated: None,
        params: p.planner()?,
        start: p.start(),
        frame: p.frame_id,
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
            let h = Header::stamped(frame, stamp);
            let (pm, path) = (plan_msg(p, &h), path_msg(p, &h));
            for e in [
                plan_pub.publish(pm.clone()).err(),
                path_pub.publish(path.clone()).err(),
                marker_pub.publish(station_markers(p, &h)).err(),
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
                let params = match st.params.with_overrides(&req.parameters) {
                    Ok(p) => p,
                    Err(e) => return plan_failure(e.to_string()),
                };
                let start = if req.use_start {
                    Some([req.start.position.x, req.start.position.y])
                } else {
                    st.start
                };
                if st.last.is_some() {
                    st.scanned = kept_stations(&st.scanned, st.last.as_ref(), &req);
                }
                let frame = st.frame.clone();
                match replan(&mut st, &params, start) {
                    Ok(p) => {
                        let (plan, tour) = publish(p, &frame, wall_stamp());
                        plan_response(p, plan, tour)
                    }
                    Err(e) => plan_failure(e),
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
