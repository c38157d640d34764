//! The wall_extractor node's algorithm, usable without DDS.
//!
//! Pipeline ([`inspect`]): planes from the cloud ([`segment`]: voxel level of detail,
//! normals, region growing, robust refit; classification into walls, floor, ceiling and
//! other, door reveals and furniture rejected), one-to-one matching of wall planes to BIM wall
//! faces ([`matching`]), 2 m straightedge flatness ([`flatness`]), as-built dimensions and
//! the room wireframe ([`geometry`]); [`output`] writes `walls.json`, `wireframe.obj`, heat
//! maps and `report.html`. [`run`] goes from files to files (shared by `bimscan walls` and
//! the node's service), [`ros`] turns an inspection into messages and markers. The known-answer rooms live in
//! `bimscan-sim` (`scenes::walls`), used by this crate's tests and benchmark only.

pub mod flatness;
pub mod geometry;
pub mod lod;
pub mod matching;
pub mod output;
pub mod plane;
pub mod ros;
pub mod run;
pub mod segment;

/// Re-exported so callers (the CLI) use the same nalgebra as the library.
pub use nalgebra;

use bimscan_core::params::ParamValue;
use bimscan_maps::cloud::{CloudError, PointCloud};
use nalgebra::{Isometry3, Point3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::flatness::{FlatnessParams, WallFlatness};
use crate::geometry::{GeometryParams, WallDims, WallInput, Wireframe};
use crate::matching::{DesignFace, MatchParams, ScannedWall};
use crate::plane::Plane;
use crate::segment::{PlaneClass, SegmentParams, SegmentTimings};
use bimscan_core::resources::{Clock, StageTime};

/// What can go wrong in a wall inspection.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A point-cloud primitive refused its input.
    #[error("point cloud: {0}")]
    Cloud(#[from] CloudError),
    /// Not enough points for a stage.
    #[error("{stage}: {points} points, at least {needed} needed")]
    TooFewPoints {
        /// The stage.
        stage: &'static str,
        /// Points there were.
        points: usize,
        /// Points needed.
        needed: usize,
    },
    /// The cloud holds NaN or infinite coordinates.
    #[error("the cloud has {0} non-finite points; drop them first")]
    NonFinite(usize),
    /// A parameter is unknown or its value is meaningless.
    #[error("parameter {key}: {message}")]
    Param {
        /// Parameter name.
        key: String,
        /// What is wrong.
        message: String,
    },
}

/// All inspection parameters; [`InspectParams::set`] takes `key:=value` assignments.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct InspectParams {
    /// Plane extraction.
    pub segment: SegmentParams,
    /// Straightedge flatness.
    pub flatness: FlatnessParams,
    /// BIM matching.
    pub matching: MatchParams,
    /// Dimensions and wireframe.
    pub geometry: GeometryParams,
}

impl InspectParams {
    /// Names accepted by [`InspectParams::set`].
    pub const KEYS: &'static [&'static str] = &[
        "voxel",
        "k",
        "theta_deg",
        "curvature",
        "min_region",
        "merge_angle_deg",
        "merge_offset",
        "inlier_band",
        "min_wall_width",
        "min_wall_height_fraction",
        "edge_margin",
        "tolerance_mm",
        "patch_size",
        "patch_step",
        "min_coverage",
        "cell",
        "local_cells",
        "max_angle_deg",
        "max_offset",
        "min_overlap",
        "corner_search",
    ];

    /// Sets one parameter (a value of a `name:=value` assignment, parsed by
    /// [`bimscan_core::params`]); unknown keys and meaningless values are errors.
    pub fn set(&mut self, key: &str, value: &ParamValue) -> Result<(), Error> {
        let bad = |m: String| Error::Param {
            key: key.to_string(),
            message: m,
        };
        let num = |v: &ParamValue| -> Result<f64, Error> {
            let x = match *v {
                ParamValue::Double(x) => x,
                ParamValue::Integer(i) => i as f64,
                _ => return Err(bad(format!("{v} is not a number"))),
            };
            if !x.is_finite() || x <= 0.0 {
                return Err(bad(format!("{x} must be a positive finite number")));
            }
            Ok(x)
        };
        let count = |v: &ParamValue| -> Result<usize, Error> {
            match *v {
                ParamValue::Integer(i) if i > 0 => usize::try_from(i).ok(),
                _ => None,
            }
            .ok_or_else(|| bad(format!("{v} is not a positive integer")))
        };
        let fraction = |v: &ParamValue| -> Result<f64, Error> {
            let x = num(v)?;
            if x > 1.0 {
                return Err(bad(format!("{x} is not a fraction in (0, 1]")));
            }
            Ok(x)
        };
        let s = &mut self.segment;
        let f = &mut self.flatness;
        match key {
            "voxel" => s.voxel = num(value)? as f32,
            "k" => s.k = count(value)?.max(3),
            "theta_deg" => s.theta_deg = num(value)?.min(90.0) as f32,
            "curvature" => s.curvature = num(value)? as f32,
            "min_region" => s.min_region = count(value)?,
            "merge_angle_deg" => s.merge_angle_deg = num(value)?,
            "merge_offset" => s.merge_offset = num(value)?,
            "inlier_band" => s.inlier_band = num(value)?,
            "min_wall_width" => s.min_wall_width = num(value)?,
            "min_wall_height_fraction" => s.min_wall_height_fraction = fraction(value)?,
            "edge_margin" => s.edge_margin = num(value)?,
            "tolerance_mm" => f.tolerance_mm = num(value)?,
            "patch_size" => f.patch_size = num(value)?,
            "patch_step" => f.patch_step = num(value)?,
            "min_coverage" => f.min_coverage = fraction(value)?,
            "cell" => f.cell = num(value)?,
            "local_cells" => f.local_cells = count(value)?,
            "max_angle_deg" => self.matching.max_angle_deg = num(value)?,
            "max_offset" => self.matching.max_offset = num(value)?,
            "min_overlap" => self.matching.min_overlap = fraction(value)?,
            "corner_search" => self.geometry.corner_search = num(value)?,
            _ => {
                return Err(bad(format!(
                    "unknown; known parameters: {}",
                    Self::KEYS.join(", ")
                )))
            }
        }
        if f.cell * 4.0 > f.patch_size {
            return Err(bad(format!(
                "cell {} m is too coarse for a {} m straightedge",
                f.cell, f.patch_size
            )));
        }
        Ok(())
    }
}

/// One inspected wall.
#[derive(Debug, Clone, PartialEq)]
pub struct WallReport {
    /// GlobalId of the matched BIM wall.
    pub bim_id: Option<String>,
    /// Name of the matched BIM wall.
    pub bim_name: Option<String>,
    /// Index of the matched design face in the faces given to [`inspect`].
    pub design_face: Option<usize>,
    /// Plane in the cloud frame, normal into the room.
    pub plane: Plane,
    /// Plane in the map frame.
    pub plane_map: Plane,
    /// Straightedge flatness.
    pub flatness: WallFlatness,
    /// As-built dimensions (cloud frame).
    pub dims: WallDims,
    /// Signed offset from the design face at mid length and mid height, positive into the
    /// room (mm).
    pub deviation_mm: Option<f64>,
    /// Points on the wall.
    pub points: usize,
}

/// Stage wall and CPU times.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Timings {
    /// Segmentation stages.
    pub segment: SegmentTimings,
    /// Flatness of all walls.
    pub flatness: StageTime,
    /// Matching, dimensions, wireframe.
    pub match_dims: StageTime,
}

/// Result of a wall inspection.
#[derive(Debug, Clone, PartialEq)]
pub struct Inspection {
    /// Inspected walls.
    pub walls: Vec<WallReport>,
    /// Floor plane (cloud frame), if seen.
    pub floor: Option<Plane>,
    /// Ceiling plane (cloud frame), if seen.
    pub ceiling: Option<Plane>,
    /// Room wireframe (cloud frame).
    pub wireframe: Wireframe,
    /// GlobalIds of BIM walls none of whose faces was matched.
    pub unseen_bim_walls: Vec<String>,
    /// Planes classified other (not walls, floor or ceiling).
    pub other_planes: usize,
    /// Stage timings.
    pub timings: Timings,
}

/// Inspects the walls of a room cloud against design faces.
///
/// `scan_to_map` takes cloud-frame coordinates to the map (BIM) frame; all reported
/// geometry stays in the cloud frame, matching and deviations are computed in the map frame.
pub fn inspect(
    cloud: &PointCloud,
    faces: &[DesignFace],
    scan_to_map: &Isometry3<f64>,
    params: &InspectParams,
) -> Result<Inspection, Error> {
    // Non-finite coordinates are refused by the level of detail, in its bounding-box pass.
    let (planes, seg_timings) = segment::extract_planes(cloud, &params.segment)?;
    let mut clock = Clock::start();
    let pick = |c: PlaneClass| planes.iter().find(|p| p.class == c).map(|p| p.plane);
    let (floor, ceiling) = (pick(PlaneClass::Floor), pick(PlaneClass::Ceiling));
    // Walls and their flatness, kept together: a wall whose surface grid cannot be built
    // (never for a wall of 100 points or more) drops out as a whole, so indices stay aligned.
    let (walls, flat): (Vec<&segment::ExtractedPlane>, Vec<WallFlatness>) = planes
        .iter()
        .filter(|p| p.class == PlaneClass::Wall && p.points.len() >= 100)
        .filter_map(|w| {
            let pts: Vec<Point3<f64>> = w
                .points
                .par_iter()
                .map(|&i| cloud.points[i as usize].cast())
                .collect();
            flatness::measure(&pts, &w.plane, &params.flatness).map(|f| (w, f))
        })
        .unzip();
    let flatness = clock.lap();

    let inputs: Vec<WallInput> = walls
        .iter()
        .zip(&flat)
        .map(|(w, f)| {
            let e = f.grid.extent().unwrap_or([0.0; 4]);
            WallInput {
                plane: w.plane,
                frame: f.grid.frame,
                u_range: [e[0], e[1]],
                v_range: [e[2], e[3]],
            }
        })
        .collect();
    let (dims, wireframe) =
        geometry::dimensions(&inputs, floor.as_ref(), ceiling.as_ref(), &params.geometry);
    let scanned: Vec<ScannedWall> = walls
        .iter()
        .zip(&dims)
        .map(|(w, d)| {
            ScannedWall {
                plane: w.plane,
                centroid: w.centroid,
                ends: [d.ends[0].floor, d.ends[1].floor],
            }
            .transformed(scan_to_map)
        })
        .collect();
    let m = matching::match_walls(&scanned, faces, &params.matching);
    let mut reports = Vec::with_capacity(walls.len());
    for (i, ((w, f), d)) in walls.iter().zip(flat).zip(dims).enumerate() {
        let face = m.assignment[i].map(|j| &faces[j]);
        let deviation_mm =
            face.map(|f| f.plane.signed_distance(&(scan_to_map * d.mid_point)) * 1e3);
        reports.push(WallReport {
            bim_id: face.map(|f| f.wall_id.clone()),
            bim_name: face.map(|f| f.wall_name.clone()),
            design_face: m.assignment[i],
            plane: w.plane,
            plane_map: scanned[i].plane,
            flatness: f,
            dims: d,
            deviation_mm,
            points: w.points.len(),
        });
    }
    let mut unseen: Vec<String> = faces.iter().map(|f| f.wall_id.clone()).collect();
    unseen.sort();
    unseen.dedup();
    unseen.retain(|id| !reports.iter().any(|r| r.bim_id.as_deref() == Some(id)));
    let match_dims = clock.lap();
    Ok(Inspection {
        walls: reports,
        floor,
        ceiling,
        wireframe,
        unseen_bim_walls: unseen,
        other_planes: planes
            .iter()
            .filter(|p| p.class == PlaneClass::Other)
            .count(),
        timings: Timings {
            segment: seg_timings,
            flatness,
            match_dims,
        },
    })
}

/// As-built IFC corrections: each matched BIM wall moved along its design face normal (map
/// frame) by the measured offset; a wall seen from both sides moves by the mean of the two.
pub fn asbuilt_corrections(
    ins: &Inspection,
    faces: &[DesignFace],
) -> Vec<bimscan_bim::asbuilt::WallCorrection> {
    let mut by_wall: Vec<(String, nalgebra::Vector3<f64>, usize)> = Vec::new();
    for w in &ins.walls {
        let (Some(j), Some(dev)) = (w.design_face, w.deviation_mm) else {
            continue;
        };
        let t = faces[j].plane.normal * (dev / 1e3);
        match by_wall
            .iter_mut()
            .find(|(id, _, _)| *id == faces[j].wall_id)
        {
            Some(e) => {
                e.1 += t;
                e.2 += 1;
            }
            None => by_wall.push((faces[j].wall_id.clone(), t, 1)),
        }
    }
    by_wall
        .into_iter()
        .map(|(global_id, t, n)| {
            let t = t / n as f64;
            bimscan_bim::asbuilt::WallCorrection {
                global_id,
                translation: [t.x, t.y, t.z],
            }
        })
        .collect()
}
