//! The map_builder node: wires topics, services and parameters to the library.
//!
//! - reads the IFC model (`model` parameter) and maps one storey (`storey`: name or index
//!   in elevation order; empty = the lowest storey that has walls);
//! - publishes `/map` (nav_msgs/OccupancyGrid), `/bim/walls` (bimscan_msgs/BimWallArray),
//!   `/bim/doors` (bimscan_msgs/BimDoorArray) and `~/markers` (visualization_msgs/MarkerArray),
//!   all reliable + transient local, depth 1, so late joiners get them;
//! - service `~/build_map` (bimscan_msgs/BuildMap) rebuilds for another model, storey or
//!   parameters and republishes; service `/map_server/map` (nav_msgs/GetMap) answers like
//!   Nav2's map_server so Nav2 tools can fetch the map.
//!
//! Parameters: `model` (required), `storey` (""), `resolution` (0.05 m), `band_min` (0.2 m),
//! `band_max` (1.8 m), `doors` ("open" | "closed"), `frame_id` ("map"),
//! `get_map_service` ("/map_server/map").

use std::path::PathBuf;
use std::sync::{Arc, Mutex};

use bimscan_map_builder::params::NodeParams;
use bimscan_map_builder::ros::{
    build_map_failure, build_map_response, doors_msg, grid_msg, requested_build, wall_markers,
    walls_msg,
};
use bimscan_map_builder::{map_one_storey, MapParams, StoreyMap};
use bimscan_msgs::bimscan_msgs::{BimDoorArray, BimWallArray, BuildMapRequest, BuildMapResponse};
use bimscan_msgs::nav_msgs::{GetMapRequest, GetMapResponse, OccupancyGrid as GridMsg};
use bimscan_msgs::std_msgs::Header;
use bimscan_msgs::visualization_msgs::MarkerArray;
use bimscan_runtime::{Node, Publisher, Qos, MAX_SERVICE_REPLY_BYTES};

/// What the node serves: the last successful build.
struct Current {
    model_path: PathBuf,
    storey: String,
    params: MapParams,
    map: StoreyMap,
    grid: GridMsg,
}

/// Whether `grid` fits in a service reply (see [`MAX_SERVICE_REPLY_BYTES`]): one byte per
/// cell plus a few hundred for the header, info and the request id.
fn fits_reply(grid: &GridMsg) -> bool {
    grid.data.len() + 512 <= MAX_SERVICE_REPLY_BYTES
}

/// The four latched publishers.
struct Outputs {
    map: Publisher<GridMsg>,
    walls: Publisher<BimWallArray>,
    doors: Publisher<BimDoorArray>,
    markers: Publisher<MarkerArray>,
}

fn publish(out: &Outputs, cur: &Current, frame: &str, stamp: (i32, u32)) {
    let header = Header::stamped(frame, stamp);
    for e in [
        out.map.publish(cur.grid.clone()).err(),
        out.walls
            .publish(walls_msg(&cur.map.bim, header.clone()))
            .err(),
        out.doors
            .publish(doors_msg(&cur.map.bim, header.clone()))
            .err(),
        out.markers
            .publish(wall_markers(&cur.map.bim, header))
            .err(),
    ]
    .into_iter()
    .flatten()
    {
        tracing::error!("publishing the map: {e}");
    }
}

fn make_current(
    model_path: PathBuf,
    storey: String,
    params: MapParams,
    frame: &str,
    stamp: (i32, u32),
) -> anyhow::Result<Current> {
    let t = std::time::Instant::now();
    let (map, warnings) = map_one_storey(&model_path, &storey, &params)?;
    for w in &warnings {
        tracing::warn!("{}: {w}", model_path.display());
    }
    let grid = grid_msg(&map, Header::stamped(frame, stamp));
    tracing::info!(
        "mapped {} storey {:?} ({}x{} cells at {} m, {} walls, {} doors) in {:.2} s",
        model_path.display(),
        map.bim.storey.name,
        map.raster.grid.geometry.width,
        map.raster.grid.geometry.height,
        params.resolution,
        map.bim.walls.len(),
        map.bim.doors.len(),
        t.elapsed().as_secs_f64()
    );
    Ok(Current {
        model_path,
        storey,
        params,
        map,
        grid,
    })
}

fn main() -> anyhow::Result<()> {
    let node = Node::from_args("map_builder")?;
    let p: NodeParams = node.params()?;
    let params = p.map_params()?;
    let (frame, get_map_service) = (p.frame_id, p.get_map_service);

    let current = make_current(
        PathBuf::from(&p.model),
        p.storey,
        params,
        &frame,
        node.now_stamp(),
    )?;
    let out = Arc::new(Outputs {
        map: node.create_publisher::<GridMsg>("/map", Qos::MAP)?,
        walls: node.create_publisher::<BimWallArray>("/bim/walls", Qos::LATCHED)?,
        doors: node.create_publisher::<BimDoorArray>("/bim/doors", Qos::LATCHED)?,
        markers: node.create_publisher::<MarkerArray>("~/markers", Qos::LATCHED)?,
    });
    publish(&out, &current, &frame, node.now_stamp());
    let current = Arc::new(Mutex::new(current));

    {
        let current = current.clone();
        node.create_service::<GetMapRequest, GetMapResponse, _>(&get_map_service, move |_| {
            let cur = current.lock().unwrap_or_else(|p| p.into_inner());
            if fits_reply(&cur.grid) {
                GetMapResponse {
                    map: cur.grid.clone(),
                }
            } else {
                // An empty map, as map_server answers before it has one, instead of a reply
                // the DDS layer would mangle.
                tracing::error!(
                    "GetMap: the {}-cell map is too large for a service reply over RustDDS \
                     0.15.1 (limit {MAX_SERVICE_REPLY_BYTES} B); answering an empty map, \
                     subscribe /map (transient local) instead",
                    cur.grid.data.len()
                );
                GetMapResponse::default()
            }
        })?;
    }
    {
        let (current, out, frame) = (current.clone(), out.clone(), frame.clone());
        node.create_service::<BuildMapRequest, BuildMapResponse, _>("~/build_map", move |req| {
            let mut cur = current.lock().unwrap_or_else(|p| p.into_inner());
            let fail = |message: String| {
                tracing::error!("~/build_map: {message}");
                build_map_failure(message)
            };
            let (path, storey, params) =
                match requested_build(&cur.model_path, &cur.storey, &cur.params, &req) {
                    Ok(r) => r,
                    Err(e) => return fail(e),
                };
            match make_current(path, storey, params, &frame, wall_stamp()) {
                Ok(next) => {
                    *cur = next;
                    publish(&out, &cur, &frame, wall_stamp());
                    build_map_response(&cur.map, &cur.grid, fits_reply(&cur.grid))
                }
                // The previous map stays published: a bad request does not blank the robot's map.
                Err(e) => fail(format!("{e:#}")),
            }
        })?;
    }
    tracing::info!("map_builder ready: /map latched, ~/build_map and {get_map_service} served");
    node.spin_until_shutdown();
    Ok(())
}

/// Wall-clock stamp for replies made on the service thread.
fn wall_stamp() -> (i32, u32) {
    let d = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .unwrap_or_default();
    (d.as_secs() as i32, d.subsec_nanos())
}
