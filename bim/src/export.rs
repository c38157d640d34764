//! The `bim.json` layout: what one storey's map comes with (walls, doors, spaces, storey).
//!
//! Schema version 1. Lengths in metres, world coordinates (IFC global frame, z up,
//! IfcMapConversion not applied), the same frame as the map's YAML origin. Planes are
//! `normal . x = offset`. Readers: the station planner (doors), the wall inspector (walls).

use serde::{Deserialize, Serialize};

use crate::doors::{door_geometry, DoorGeometry};
use crate::model::{ElementKind, Model};
use crate::section::{interior_point, section_loops};
use crate::walls::{wall_geometry, WallFace};

/// Version of this layout; bumped on incompatible change.
pub const BIM_JSON_VERSION: u32 = 1;
/// Height above the storey elevation of the space footprint section (as the reference cut).
pub const SPACE_CUT_ABOVE_STOREY_M: f64 = 1.0;

/// `bim.json`: one storey of a model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BimJson {
    /// [`BIM_JSON_VERSION`].
    pub version: u32,
    /// The source model.
    pub source: SourceJson,
    /// The storey this file describes.
    pub storey: StoreyJson,
    /// Walls and curtain walls crossing the storey band or contained in the storey.
    pub walls: Vec<WallJson>,
    /// Doors contained in the storey or crossing its band.
    pub doors: Vec<DoorJson>,
    /// Spaces contained in the storey.
    pub spaces: Vec<SpaceJson>,
}

/// Source model facts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SourceJson {
    /// File name.
    pub file: String,
    /// sha256 of the file, hex.
    pub sha256: String,
    /// IFC schema (FILE_SCHEMA).
    pub schema: String,
    /// File length unit in metres.
    pub length_unit_to_m: f64,
}

/// The storey.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StoreyJson {
    /// Index in elevation order (0 = lowest), as in the map folder names.
    pub index: usize,
    /// Name.
    pub name: String,
    /// GlobalId.
    pub global_id: String,
    /// Elevation used (world z of the placement, else Elevation), metres.
    pub elevation: f64,
    /// Band of the map in world z, metres.
    pub band_world_z: [f64; 2],
}

/// A wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallJson {
    /// GlobalId.
    pub global_id: String,
    /// STEP id.
    pub step_id: u32,
    /// IFC class.
    pub class: String,
    /// Name.
    pub name: String,
    /// Name of the containing storey, if any.
    pub container_storey: Option<String>,
    /// Vertical face planes, largest first.
    pub planes: Vec<WallFace>,
    /// Plan axis segment (mid-plane of the two main faces).
    pub axis: Option<[[f64; 2]; 2]>,
    /// Thickness, metres.
    pub thickness: Option<f64>,
    /// Height (z extent), metres.
    pub height: Option<f64>,
    /// World z range of the wall body.
    pub z_range: Option<[f64; 2]>,
}

/// A door.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DoorJson {
    /// GlobalId.
    pub global_id: String,
    /// STEP id.
    pub step_id: u32,
    /// Name.
    pub name: String,
    /// Name of the containing storey, if any.
    pub container_storey: Option<String>,
    /// Clear width, metres: OverallWidth when given, else the measured width.
    pub width: Option<f64>,
    /// OverallHeight when given, else the measured height, metres.
    pub height: Option<f64>,
    /// OverallWidth attribute, metres.
    pub overall_width: Option<f64>,
    /// OverallHeight attribute, metres.
    pub overall_height: Option<f64>,
    /// GlobalId of the host wall (IfcRelFillsElement -> IfcRelVoidsElement).
    pub host_wall: Option<String>,
    /// World position of the door's placement origin.
    pub position: [f64; 3],
    /// Plan geometry: centre, the gap segment across the wall line, passage direction.
    pub geometry: Option<DoorGeometry>,
}

/// A space.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SpaceJson {
    /// GlobalId.
    pub global_id: String,
    /// STEP id.
    pub step_id: u32,
    /// Name.
    pub name: String,
    /// LongName.
    pub long_name: Option<String>,
    /// Plan loops of the space body cut 1 m above the storey elevation (largest first).
    pub footprint: Vec<Vec<[f64; 2]>>,
    /// Area of the footprint (even-odd), m^2.
    pub area: f64,
    /// A point inside the footprint, for locating the space on the map.
    pub interior_point: Option<[f64; 2]>,
}

/// Builds the `bim.json` of storey `storey` with the map band `band` (above elevation).
pub fn bim_json(model: &Model, storey: usize, band: [f64; 2]) -> BimJson {
    let s = &model.storeys()[storey];
    let band_world = [s.elevation + band[0], s.elevation + band[1]];
    let storey_name = |i: Option<usize>| i.map(|i| model.storeys()[i].name.clone());
    let crosses =
        |z: Option<[f64; 2]>| z.is_some_and(|[lo, hi]| hi >= band_world[0] && lo <= band_world[1]);

    let mut walls = Vec::new();
    for w in model.walls() {
        let e = w.element;
        let g = wall_geometry(&e.mesh);
        let z_range = g.z_min.zip(g.z_max).map(|(a, b)| [a, b]);
        if !(e.storey == Some(storey) || crosses(z_range)) {
            continue;
        }
        walls.push(WallJson {
            global_id: e.global_id.clone(),
            step_id: e.step_id,
            class: e.class.clone(),
            name: e.name.clone(),
            container_storey: storey_name(e.storey),
            planes: g.faces,
            axis: g.axis,
            thickness: g.thickness,
            height: g.height,
            z_range,
        });
    }

    let mut doors = Vec::new();
    for d in model.doors() {
        let e = &model.elements()[d.element];
        let geometry = door_geometry(model, d);
        let in_band = crosses(geometry.as_ref().map(|g| g.z_range));
        if !(e.storey == Some(storey) || (e.storey.is_none() && in_band)) {
            continue;
        }
        let measured_height = geometry.as_ref().map(|g| g.z_range[1] - g.z_range[0]);
        doors.push(DoorJson {
            global_id: e.global_id.clone(),
            step_id: e.step_id,
            name: e.name.clone(),
            container_storey: storey_name(e.storey),
            width: d.overall_width.or(geometry.as_ref().map(|g| g.width)),
            height: d.overall_height.or(measured_height),
            overall_width: d.overall_width,
            overall_height: d.overall_height,
            host_wall: d.host_wall.map(|w| model.elements()[w].global_id.clone()),
            position: [
                e.placement[(0, 3)],
                e.placement[(1, 3)],
                e.placement[(2, 3)],
            ],
            geometry,
        });
    }

    let mut spaces = Vec::new();
    for sp in model.spaces() {
        let e = &model.elements()[sp.element];
        if e.storey != Some(storey) || e.kind != ElementKind::Space {
            continue;
        }
        let footprint = section_loops(&e.mesh, s.elevation + SPACE_CUT_ABOVE_STOREY_M);
        let area = even_odd_area(&footprint);
        spaces.push(SpaceJson {
            global_id: e.global_id.clone(),
            step_id: e.step_id,
            name: e.name.clone(),
            long_name: sp.long_name.clone(),
            interior_point: interior_point(&footprint),
            footprint,
            area,
        });
    }

    BimJson {
        version: BIM_JSON_VERSION,
        source: SourceJson {
            file: model.info().file_name.clone(),
            sha256: model.info().sha256.clone(),
            schema: model.info().schema.clone(),
            length_unit_to_m: model.info().length_unit_to_m,
        },
        storey: StoreyJson {
            index: storey,
            name: s.name.clone(),
            global_id: s.global_id.clone(),
            elevation: s.elevation,
            band_world_z: band_world,
        },
        walls,
        doors,
        spaces,
    }
}

/// Area of nested loops: the largest is the outline, loops inside it are holes. Loops are
/// disjoint or nested in a section of a closed mesh, so |sum| of areas signed by nesting
/// depth parity is the even-odd area.
fn even_odd_area(loops: &[Vec<[f64; 2]>]) -> f64 {
    use bimscan_maps::grid::raster::polygon_area;
    let inside = |p: [f64; 2], l: &[[f64; 2]]| {
        let mut c = false;
        for i in 0..l.len() {
            let (a, b) = (l[i], l[(i + 1) % l.len()]);
            if (a[1] > p[1]) != (b[1] > p[1])
                && p[0] < a[0] + (p[1] - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
            {
                c = !c;
            }
        }
        c
    };
    loops
        .iter()
        .enumerate()
        .map(|(i, l)| {
            let depth = loops
                .iter()
                .enumerate()
                .filter(|(j, o)| *j != i && inside(l[0], o))
                .count();
            let a = polygon_area(l).abs();
            if depth % 2 == 0 {
                a
            } else {
                -a
            }
        })
        .sum::<f64>()
        .max(0.0)
}
