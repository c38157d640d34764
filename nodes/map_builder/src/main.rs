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

use std::path::{Path, PathBuf};
use std::sync::{Arc, Mutex};

use anyhow::{bail, Context};

use bimscan_bim::Model;
use bimscan_map_builder::ros::{doors_msg, grid_msg, wall_markers, walls_msg};
use bimscan_map_builder::{build_maps, DoorMode, MapParams, StoreyMap, StoreySelection};
use bimscan_msgs::bimscan_msgs::{BimDoorArray, BimWallArray, BuildMapRequest, BuildMapResponse};
use bimscan_msgs::builtin_interfaces::Time;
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

/// The storey to map when none is named: the lowest one with walls.
fn default_storey(maps: &[StoreyMap]) -> Option<usize> {
    maps.iter()
        .position(|m| !m.bim.walls.is_empty())
        .or((!maps.is_empty()).then_some(0))
}

/// Reads `path` and maps `storey` ("" = default) with `params`.
fn build(path: &Path, storey: &str, params: &MapParams) -> anyhow::Result<StoreyMap> {
    let (model, warnings) =
        Model::open(path).with_context(|| format!("reading {}", path.display()))?;
    for w in &warnings {
        tracing::warn!("{}: {w}", path.display());
    }
    let selection = if storey.is_empty() {
        StoreySelection::All
    } else {
        StoreySelection::One(storey.to_string())
    };
    let mut maps = build_maps(&model, &selection, params)?;
    let pick = if storey.is_empty() {
        default_storey(&maps)
    } else {
        Some(0)
    };
    match pick {
        Some(i) => Ok(maps.swap_remove(i)),
        None => bail!("{}: the model has no storey", path.display()),
    }
}

fn publish(out: &Outputs, cur: &Current, frame: &str, stamp: (i32, u32)) {
    let header = Header {
        stamp: Time {
            sec: stamp.0,
            nanosec: stamp.1,
        },
        frame_id: frame.to_string(),
    };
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
    let map = build(&model_path, &storey, &params)?;
    let header = Header {
        stamp: Time {
            sec: stamp.0,
            nanosec: stamp.1,
        },
        frame_id: frame.to_string(),
    };
    let grid = grid_msg(&map, header);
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

/// The parameters of a BuildMap request: empty or zero fields keep the current value.
fn requested(cur: &Current, req: &BuildMapRequest) -> Result<(PathBuf, String, MapParams), String> {
    let mut params = cur.params.clone();
    if req.resolution != 0.0 {
        params.resolution = req.resolution;
    }
    if req.band_min != 0.0 || req.band_max != 0.0 {
        params.band = [req.band_min, req.band_max];
    }
    if !req.doors.is_empty() {
        params.doors = req.doors.parse::<DoorMode>().map_err(|e| e.to_string())?;
    }
    params.validate().map_err(|e| e.to_string())?;
    let path = if req.model_path.is_empty() {
        cur.model_path.clone()
    } else {
        PathBuf::from(&req.model_path)
    };
    let storey = if req.storey.is_empty() && req.model_path.is_empty() {
        cur.storey.clone()
    } else {
        req.storey.clone()
    };
    Ok((path, storey, params))
}

fn main() -> anyhow::Result<()> {
    let node = Node::from_args("map_builder")?;
    let model: String = node.param("model", String::new())?;
    let storey: String = node.param("storey", String::new())?;
    let resolution: f64 = node.param_in_range("resolution", 0.05, 0.001, 10.0)?;
    let band_min: f64 = node.param_in_range("band_min", 0.2, -10.0, 100.0)?;
    let band_max: f64 = node.param_in_range("band_max", 1.8, -10.0, 100.0)?;
    let doors: String = node.param("doors", "open".to_string())?;
    let frame: String = node.param("frame_id", "map".to_string())?;
    let get_map_service: String = node.param("get_map_service", "/map_server/map".to_string())?;
    node.finish_params()?;
    if model.is_empty() {
        bail!("parameter `model` (path of the IFC file) is required");
    }
    let params = MapParams {
        resolution,
        band: [band_min, band_max],
        doors: doors.parse().context("parameter `doors`")?,
        ..MapParams::default()
    };
    params.validate().context("map parameters")?;

    let current = make_current(
        PathBuf::from(&model),
        storey,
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
                BuildMapResponse {
                    success: false,
                    message,
                    ..Default::default()
                }
            };
            let (path, storey, params) = match requested(&cur, &req) {
                Ok(r) => r,
                Err(e) => return fail(e),
            };
            match make_current(path, storey, params, &frame, wall_stamp()) {
                Ok(next) => {
                    *cur = next;
                    publish(&out, &cur, &frame, wall_stamp());
                    let g = &cur.map.raster.grid.geometry;
                    let fits = fits_reply(&cur.grid);
                    BuildMapResponse {
                        success: true,
                        message: format!(
                            "{}x{} cells, {} walls, {} doors{}",
                            g.width,
                            g.height,
                            cur.map.bim.walls.len(),
                            cur.map.bim.doors.len(),
                            if fits {
                                ""
                            } else {
                                "; the map is on /map only (too large for a service reply)"
                            }
                        ),
                        map: if fits {
                            cur.grid.clone()
                        } else {
                            GridMsg::default()
                        },
                        storey: cur.map.bim.storey.name.clone(),
                        elevation: cur.map.bim.storey.elevation,
                    }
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
