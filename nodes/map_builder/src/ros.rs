//! ROS messages for a built storey: the grid, the BIM walls and doors, and wall markers.
//!
//! Pure conversions (no DDS) so the node binary stays a thin wiring layer and the message
//! contents are unit tested.

use bimscan_bim::export::BimJson;
use bimscan_bim::walls::WallFace as BimFace;
use bimscan_maps::grid::ros::to_msg;
use std::path::{Path, PathBuf};

use bimscan_msgs::bimscan_msgs::{
    BimDoor, BimDoorArray, BimWall, BimWallArray, BuildMapRequest, BuildMapResponse, WallFace,
};
use bimscan_msgs::geometry_msgs::{Point, Pose, Quaternion, Vector3};
use bimscan_msgs::nav_msgs::OccupancyGrid as GridMsg;
use bimscan_msgs::std_msgs::{ColorRGBA, Header};
use bimscan_msgs::visualization_msgs::{Marker, MarkerArray};

use crate::{DoorMode, MapParams, StoreyMap};

/// `visualization_msgs/Marker` LINE_LIST.
const LINE_LIST: i32 = 5;
/// `visualization_msgs/Marker` DELETEALL: clears what an earlier storey left in RViz.
const DELETE_ALL: i32 = 3;

fn point(x: f64, y: f64, z: f64) -> Point {
    Point { x, y, z }
}

/// The storey's grid as `nav_msgs/OccupancyGrid`.
///
/// The map frame is the storey frame (REP-105 `map`): x, y as in the IFC world, z = 0 at the
/// storey elevation, so the origin z is 0.
pub fn grid_msg(map: &StoreyMap, header: Header) -> GridMsg {
    to_msg(&map.raster.grid, header)
}

/// A BIM face as the message's `n.x + d = 0` plane (bim stores `n.x = offset`); its extent
/// is the face's plan segment and z range, relative to the storey elevation.
fn face_msg(f: &BimFace, elevation: f64) -> WallFace {
    WallFace {
        normal: Vector3 {
            x: f.normal[0],
            y: f.normal[1],
            z: f.normal[2],
        },
        d: -f.offset,
        min: point(
            f.p0[0].min(f.p1[0]),
            f.p0[1].min(f.p1[1]),
            f.z_min - elevation,
        ),
        max: point(
            f.p0[0].max(f.p1[0]),
            f.p0[1].max(f.p1[1]),
            f.z_max - elevation,
        ),
    }
}

/// `/bim/walls`: every wall of the storey with its faces, axis, thickness and height.
///
/// Heights are metres above the storey elevation, like the map; a face's plane keeps world
/// x, y (planes are vertical, so z does not enter `d`).
pub fn walls_msg(bim: &BimJson, header: Header) -> BimWallArray {
    let elevation = bim.storey.elevation;
    let walls = bim
        .walls
        .iter()
        .map(|w| {
            let [a, b] = w.axis.unwrap_or([[f64::NAN; 2]; 2]);
            BimWall {
                global_id: w.global_id.clone(),
                name: w.name.clone(),
                storey: w
                    .container_storey
                    .clone()
                    .unwrap_or_else(|| bim.storey.name.clone()),
                faces: w.planes.iter().map(|f| face_msg(f, elevation)).collect(),
                axis_start: point(a[0], a[1], 0.0),
                axis_end: point(b[0], b[1], 0.0),
                thickness: w.thickness.unwrap_or(f64::NAN),
                height: w.height.unwrap_or(f64::NAN),
            }
        })
        .collect();
    BimWallArray { header, walls }
}

/// `/bim/doors`: doors with width, height, host wall and a pose at the opening's centre
/// whose x axis runs along the wall.
pub fn doors_msg(bim: &BimJson, header: Header) -> BimDoorArray {
    let doors = bim
        .doors
        .iter()
        .map(|d| {
            let (center, along) = match &d.geometry {
                Some(g) => (g.center, g.along),
                None => ([d.position[0], d.position[1]], [1.0, 0.0]),
            };
            let yaw = along[1].atan2(along[0]);
            BimDoor {
                global_id: d.global_id.clone(),
                name: d.name.clone(),
                storey: d
                    .container_storey
                    .clone()
                    .unwrap_or_else(|| bim.storey.name.clone()),
                host_wall_id: d.host_wall.clone().unwrap_or_default(),
                pose: Pose {
                    position: point(center[0], center[1], 0.0),
                    orientation: Quaternion::from_yaw(yaw),
                },
                width: d.width.unwrap_or(f64::NAN),
                height: d.height.unwrap_or(f64::NAN),
            }
        })
        .collect();
    BimDoorArray { header, doors }
}

/// Wall faces as one LINE_LIST (each face's rectangle outline), after a DELETEALL so a
/// rebuilt storey does not leave the old one's lines behind.
pub fn wall_markers(bim: &BimJson, header: Header) -> MarkerArray {
    let elevation = bim.storey.elevation;
    let mut points = Vec::new();
    for w in &bim.walls {
        for f in &w.planes {
            let (z0, z1) = (f.z_min - elevation, f.z_max - elevation);
            let c = [
                point(f.p0[0], f.p0[1], z0),
                point(f.p1[0], f.p1[1], z0),
                point(f.p1[0], f.p1[1], z1),
                point(f.p0[0], f.p0[1], z1),
            ];
            for i in 0..4 {
                points.push(c[i].clone());
                points.push(c[(i + 1) % 4].clone());
            }
        }
    }
    let clear = Marker {
        header: header.clone(),
        action: DELETE_ALL,
        ..Default::default()
    };
    let lines = Marker {
        header,
        ns: "bim_walls".into(),
        id: 0,
        r#type: LINE_LIST,
        // Pose::default() has the identity orientation (w = 1, as the IDL default says).
        pose: Pose::default(),
        scale: Vector3 {
            x: 0.02,
            y: 0.0,
            z: 0.0,
        },
        color: ColorRGBA {
            r: 0.9,
            g: 0.6,
            b: 0.1,
            a: 1.0,
        },
        points,
        ..Default::default()
    };
    MarkerArray {
        markers: vec![clear, lines],
    }
}

/// What a `~/build_map` request asks for, from what is served now (`model`, `storey`,
/// `params`): empty or zero fields keep the current value; a new model without a storey
/// maps its default storey.
pub fn requested_build(
    model: &Path,
    storey: &str,
    params: &MapParams,
    req: &BuildMapRequest,
) -> Result<(PathBuf, String, MapParams), String> {
    let mut params = params.clone();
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
        model.to_path_buf()
    } else {
        PathBuf::from(&req.model_path)
    };
    let storey = if req.storey.is_empty() && req.model_path.is_empty() {
        storey.to_string()
    } else {
        req.storey.clone()
    };
    Ok((path, storey, params))
}

/// The `~/build_map` reply for a built storey; `grid` is its message, sent along only when
/// `fits` (a service reply has a size limit; the map is on `/map` anyway).
pub fn build_map_response(map: &StoreyMap, grid: &GridMsg, fits: bool) -> BuildMapResponse {
    let g = &map.raster.grid.geometry;
    BuildMapResponse {
        success: true,
        message: format!(
            "{}x{} cells, {} walls, {} doors{}",
            g.width,
            g.height,
            map.bim.walls.len(),
            map.bim.doors.len(),
            if fits {
                ""
            } else {
                "; the map is on /map only (too large for a service reply)"
            }
        ),
        map: if fits {
            grid.clone()
        } else {
            GridMsg::default()
        },
        storey: map.bim.storey.name.clone(),
        elevation: map.bim.storey.elevation,
    }
}

/// The `~/build_map` reply for a refused or failed request.
pub fn build_map_failure(message: String) -> BuildMapResponse {
    BuildMapResponse {
        success: false,
        message,
        ..Default::default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{build_maps, MapParams, StoreySelection};
    use bimscan_bim::Model;
    use bimscan_maps::grid::ros::from_msg;

    fn demo_site() -> Vec<StoreyMap> {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../bim/models/demo_site.ifc");
        let (model, _) = Model::open(&path).expect("demo_site.ifc reads");
        build_maps(&model, &StoreySelection::All, &MapParams::default()).unwrap()
    }

    #[test]
    fn messages_carry_the_storey_exactly() {
        let maps = demo_site();
        let m = &maps[0];
        let header = Header {
            frame_id: "map".into(),
            ..Header::default()
        };
        let grid = grid_msg(m, header.clone());
        assert_eq!(from_msg(&grid).unwrap(), m.raster.grid);

        let walls = walls_msg(&m.bim, header.clone());
        assert_eq!(walls.walls.len(), m.bim.walls.len());
        assert!(!walls.walls.is_empty());
        for (w, src) in walls.walls.iter().zip(&m.bim.walls) {
            assert_eq!(w.global_id, src.global_id);
            assert_eq!(w.global_id.len(), 22);
            assert_eq!(w.faces.len(), src.planes.len());
            for (f, s) in w.faces.iter().zip(&src.planes) {
                // both plan end points of the face lie on the message's plane n.x + d = 0
                for p in [s.p0, s.p1] {
                    let r = f.normal.x * p[0] + f.normal.y * p[1] + f.d;
                    assert!(r.abs() < 1e-9, "{}: face residual {r}", w.global_id);
                }
                assert!(f.min.z < f.max.z && f.min.z > -1.0);
            }
            assert!(w.thickness > 0.0 && w.height > 1.0, "{w:?}");
        }

        let doors = doors_msg(&m.bim, header.clone());
        assert_eq!(doors.doors.len(), m.bim.doors.len());
        assert!(!doors.doors.is_empty());
        let wall_ids: Vec<&str> = walls.walls.iter().map(|w| w.global_id.as_str()).collect();
        for d in &doors.doors {
            assert!(d.width > 0.5 && d.width < 3.0, "{d:?}");
            assert!(
                wall_ids.contains(&d.host_wall_id.as_str()),
                "door {} host {:?} is not a wall of the storey",
                d.global_id,
                d.host_wall_id
            );
        }

        let markers = wall_markers(&m.bim, header);
        let faces: usize = m.bim.walls.iter().map(|w| w.planes.len()).sum();
        assert_eq!(markers.markers[0].action, DELETE_ALL);
        assert_eq!(markers.markers[1].points.len(), 8 * faces);

        let r = build_map_response(m, &grid, true);
        assert!(
            r.success && r.map == grid && r.storey == m.bim.storey.name,
            "{}",
            r.message
        );
        let r = build_map_response(m, &grid, false);
        assert!(r.success && r.map.data.is_empty() && r.message.contains("/map only"));
    }

    #[test]
    fn requests_keep_what_they_leave_empty() {
        let cur = MapParams::default();
        let model = Path::new("a.ifc");
        let req = BuildMapRequest::default();
        let (path, storey, p) = requested_build(model, "1", &cur, &req).unwrap();
        assert_eq!((path.as_path(), storey.as_str(), &p), (model, "1", &cur));
        let req = BuildMapRequest {
            model_path: "b.ifc".into(),
            resolution: 0.1,
            doors: "closed".into(),
            ..Default::default()
        };
        let (path, storey, p) = requested_build(model, "1", &cur, &req).unwrap();
        assert_eq!((path.to_str(), storey.as_str()), (Some("b.ifc"), ""));
        assert_eq!((p.resolution, p.doors), (0.1, DoorMode::Closed));
        let req = BuildMapRequest {
            doors: "ajar".into(),
            ..Default::default()
        };
        assert!(requested_build(model, "", &cur, &req)
            .unwrap_err()
            .contains("ajar"));
        let req = BuildMapRequest {
            band_min: 2.0,
            band_max: 1.0,
            ..Default::default()
        };
        assert!(requested_build(model, "", &cur, &req).is_err());
    }
}
