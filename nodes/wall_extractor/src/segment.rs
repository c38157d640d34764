//! Planes from a room cloud and their classification into walls, floor, ceiling and other.
//!
//! Segmentation runs on a voxel level of detail ([`crate::lod`]; one k-NN table from
//! `bimscan_maps::cloud` serves normals and region growing, then robust refits), coplanar
//! pieces of one face (split by a door, a pillar or an occluding cabinet) are merged, and the
//! full-resolution points are then given back to the plane of their voxel's level-of-detail
//! point, so flatness sees every point.
//! Door reveals (narrow), furniture faces (low) and tilted planes never become walls.

use bimscan_maps::cloud::normals::{estimate_normals_from_table, NormalParams};
use bimscan_maps::cloud::region_growing::{region_growing_from_table, RegionGrowingParams};
use bimscan_maps::cloud::{self_knn_table, PointCloud};
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::flatness::WallFrame;
use crate::lod::{voxel_lod, Lod};
use crate::plane::{fit_plane_robust, Plane};
use crate::Error;
use bimscan_core::resources::{Clock, StageTime};

/// What a plane is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PlaneClass {
    /// A wall face.
    Wall,
    /// The floor.
    Floor,
    /// The ceiling.
    Ceiling,
    /// Anything else planar (table tops, furniture sides, door reveals, sloped parts).
    Other,
}

/// Segmentation parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct SegmentParams {
    /// Voxel edge of the level of detail segmentation runs on (m).
    pub voxel: f32,
    /// Neighbours for normals and region growing.
    pub k: usize,
    /// Region growing: maximum normal angle between neighbours (deg).
    pub theta_deg: f32,
    /// Region growing: curvature below which a point keeps growing its region.
    pub curvature: f32,
    /// Smallest region kept (level-of-detail points).
    pub min_region: usize,
    /// Coplanar merge: maximum angle (deg) and offset (m) between two pieces.
    pub merge_angle_deg: f64,
    /// See `merge_angle_deg`.
    pub merge_offset: f64,
    /// Distance from its plane within which a full-resolution point belongs to it (m).
    pub inlier_band: f64,
    /// Planes within this angle of vertical are wall candidates, of horizontal floor or
    /// ceiling candidates (deg).
    pub orientation_tolerance_deg: f64,
    /// Narrowest wall face (m); door reveals are as wide as the wall is thick.
    pub min_wall_width: f64,
    /// Lowest wall face as a fraction of the clear height; furniture is lower.
    pub min_wall_height_fraction: f64,
    /// Points closer than this to another wall, the floor or the ceiling are left out of a
    /// wall's flatness (corner fillets and the lines where planes meet) (m).
    pub edge_margin: f64,
}

impl Default for SegmentParams {
    fn default() -> Self {
        Self {
            voxel: 0.03,
            k: 16,
            theta_deg: 4.0,
            curvature: 0.02,
            min_region: 150,
            merge_angle_deg: 3.0,
            merge_offset: 0.04,
            inlier_band: 0.025,
            orientation_tolerance_deg: 10.0,
            min_wall_width: 0.45,
            min_wall_height_fraction: 0.6,
            edge_margin: 0.03,
        }
    }
}

/// A classified plane with its full-resolution points.
#[derive(Debug, Clone, PartialEq)]
pub struct ExtractedPlane {
    /// Class.
    pub class: PlaneClass,
    /// Robust TLS plane of its points; walls and floors/ceilings have the normal into the room.
    pub plane: Plane,
    /// Centroid of its points.
    pub centroid: Point3<f64>,
    /// Indices of its full-resolution points (empty for `Other`).
    pub points: Vec<u32>,
    /// Level-of-detail point indices of the merged region.
    pub lod_members: Vec<u32>,
    /// Extent in its own frame (u min, u max, v min, v max) from the level-of-detail points;
    /// only meaningful for non-horizontal planes.
    pub extent: [f64; 4],
}

/// Wall and CPU time of the segmentation stages.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct SegmentTimings {
    /// Voxel level of detail (with every point's voxel and the check that all are finite).
    pub voxel: StageTime,
    /// k-NN index and the one neighbour table normals and region growing share.
    pub knn: StageTime,
    /// Normals and curvature from the table.
    pub normals: StageTime,
    /// Region growing over the table.
    pub region_growing: StageTime,
    /// Refits, merging, classification.
    pub classify: StageTime,
    /// Full-resolution point assignment.
    pub assign: StageTime,
    /// Robust refits on the full-resolution points.
    pub refit: StageTime,
    /// Points in the level of detail.
    pub lod_points: usize,
    /// Regions grown.
    pub regions: usize,
}

struct Region {
    members: Vec<u32>,
    plane: Plane,
    centroid: Point3<f64>,
}

/// Extracts and classifies the planes of a room cloud.
pub fn extract_planes(
    cloud: &PointCloud,
    params: &SegmentParams,
) -> Result<(Vec<ExtractedPlane>, SegmentTimings), Error> {
    let mut timings = SegmentTimings::default();
    let mut clock = Clock::start();
    let lod = voxel_lod(&cloud.points, params.voxel)?;
    timings.voxel = clock.lap();
    timings.lod_points = lod.points.len();
    if lod.points.len() < params.min_region {
        return Err(Error::TooFewPoints {
            stage: "voxel level of detail",
            points: lod.points.len(),
            needed: params.min_region,
        });
    }

    // One k-NN pass (maps' shared table): the same neighbour rows serve normals and region
    // growing, which would otherwise each query a tree for every point.
    let table = self_knn_table(&lod.points, params.k)?;
    timings.knn = clock.lap();
    let normals = estimate_normals_from_table(
        &lod.points,
        &table,
        &NormalParams {
            k: params.k,
            radius: None,
            viewpoint: None,
        },
    )?;
    timings.normals = clock.lap();
    let rg = RegionGrowingParams {
        k: params.k,
        theta_th_deg: params.theta_deg,
        curvature_th: params.curvature,
        residual_th: None,
        smooth_mode: true,
        min_size: params.min_region,
        max_size: usize::MAX,
    };
    let seg = region_growing_from_table(&lod.points, &normals, &table, &rg)?;
    drop(table);
    timings.region_growing = clock.lap();
    timings.regions = seg.segments.len();

    let lod64: Vec<Point3<f64>> = lod.points.iter().map(|p| p.cast()).collect();
    let regions: Vec<Region> = seg
        .segments
        .par_iter()
        .filter_map(|members| {
            let (fit, _) = fit_plane_robust(&lod.points, members, 3.0, 0.005, 4)?;
            Some(Region {
                members: members.clone(),
                plane: fit.plane,
                centroid: fit.centroid,
            })
        })
        .collect();
    let merged = merge_coplanar(regions, &lod.points, params);
    let mut planes = classify(merged, &lod64, params);
    timings.classify = clock.lap();

    assign_full_resolution(cloud, &lod, &mut planes, params);
    drop(lod);
    timings.assign = clock.lap();
    refit_on_full_resolution(cloud, &mut planes);
    timings.refit = clock.lap();
    Ok((planes, timings))
}

/// Union of regions whose planes agree in angle and offset (both ways).
fn merge_coplanar(
    regions: Vec<Region>,
    lod: &[Point3<f32>],
    params: &SegmentParams,
) -> Vec<Region> {
    let n = regions.len();
    let mut parent: Vec<usize> = (0..n).collect();
    fn root(p: &mut [usize], mut i: usize) -> usize {
        while p[i] != i {
            p[i] = p[p[i]];
            i = p[i];
        }
        i
    }
    let cos_max = params.merge_angle_deg.to_radians().cos();
    for i in 0..n {
        for j in i + 1..n {
            let (a, b) = (&regions[i], &regions[j]);
            if a.plane.normal.dot(&b.plane.normal).abs() < cos_max {
                continue;
            }
            if a.plane.signed_distance(&b.centroid).abs() > params.merge_offset
                || b.plane.signed_distance(&a.centroid).abs() > params.merge_offset
            {
                continue;
            }
            let (ri, rj) = (root(&mut parent, i), root(&mut parent, j));
            parent[ri.max(rj)] = ri.min(rj);
        }
    }
    let mut groups: Vec<Vec<usize>> = vec![Vec::new(); n];
    for i in 0..n {
        let r = root(&mut parent, i);
        groups[r].push(i);
    }
    let mut slots: Vec<Option<Region>> = regions.into_iter().map(Some).collect();
    groups
        .into_iter()
        .filter(|g| !g.is_empty())
        .filter_map(|g| {
            if g.len() == 1 {
                return slots[g[0]].take();
            }
            let members: Vec<u32> = g
                .iter()
                .flat_map(|&i| slots[i].take().map(|r| r.members).unwrap_or_default())
                .collect();
            let (fit, _) = fit_plane_robust(lod, &members, 3.0, 0.005, 4)?;
            Some(Region {
                members,
                plane: fit.plane,
                centroid: fit.centroid,
            })
        })
        .collect()
}

fn extent_of(frame: &WallFrame, members: &[u32], lod: &[Point3<f64>]) -> [f64; 4] {
    let mut us: Vec<f64> = Vec::with_capacity(members.len());
    let mut vs: Vec<f64> = Vec::with_capacity(members.len());
    for &i in members {
        let l = frame.local(&lod[i as usize]);
        us.push(l.x);
        vs.push(l.y);
    }
    // 0.5 % / 99.5 % quantiles: a few stray points must not stretch a face.
    let q = |v: &mut Vec<f64>, f: f64| {
        let k = ((v.len() - 1) as f64 * f).round() as usize;
        *v.select_nth_unstable_by(k, f64::total_cmp).1
    };
    [
        q(&mut us, 0.005),
        q(&mut us, 0.995),
        q(&mut vs, 0.005),
        q(&mut vs, 0.995),
    ]
}

fn classify(
    regions: Vec<Region>,
    lod: &[Point3<f64>],
    params: &SegmentParams,
) -> Vec<ExtractedPlane> {
    let sin_tol = params.orientation_tolerance_deg.to_radians().sin();
    let cos_tol = params.orientation_tolerance_deg.to_radians().cos();
    let z_median = {
        let mut z: Vec<f64> = lod.iter().map(|p| p.z).collect();
        let mid = z.len() / 2;
        *z.select_nth_unstable_by(mid, f64::total_cmp).1
    };
    // Floor: the largest horizontal region below the median height; ceiling: above.
    let horizontal = |r: &Region| r.plane.normal.z.abs() >= cos_tol;
    let pick = |below: bool| {
        regions
            .iter()
            .enumerate()
            .filter(|(_, r)| horizontal(r) && (r.centroid.z < z_median) == below)
            .max_by_key(|(_, r)| r.members.len())
            .map(|(i, _)| i)
    };
    let (floor, ceiling) = (pick(true), pick(false));
    let floor_z = floor.map(|i| regions[i].centroid.z);
    let ceiling_z = ceiling.map(|i| regions[i].centroid.z);
    let clear = match (floor_z, ceiling_z) {
        (Some(f), Some(c)) => c - f,
        _ => {
            let (lo, hi) = lod
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                    (lo.min(p.z), hi.max(p.z))
                });
            hi - lo
        }
    };
    let floor_members: Vec<Point3<f64>> = floor
        .map(|i| {
            regions[i]
                .members
                .iter()
                .step_by(7)
                .map(|&k| lod[k as usize])
                .collect()
        })
        .unwrap_or_default();
    let cloud_centre =
        lod.iter().fold(Vector3::zeros(), |a, p| a + p.coords) / lod.len().max(1) as f64;

    regions
        .into_iter()
        .enumerate()
        .map(|(i, r)| {
            let mut plane = r.plane;
            let class = if Some(i) == floor {
                if plane.normal.z < 0.0 {
                    plane = plane.flipped();
                }
                PlaneClass::Floor
            } else if Some(i) == ceiling {
                if plane.normal.z > 0.0 {
                    plane = plane.flipped();
                }
                PlaneClass::Ceiling
            } else if plane.normal.z.abs() <= sin_tol {
                PlaneClass::Wall
            } else {
                PlaneClass::Other
            };
            let mut extent = [0.0; 4];
            let mut class = class;
            if class == PlaneClass::Wall {
                plane = orient_into_room(plane, &r.centroid, &floor_members, cloud_centre);
                let frame = WallFrame::new(&plane, &r.centroid);
                extent = extent_of(&frame, &r.members, lod);
                let (width, height) = (extent[1] - extent[0], extent[3] - extent[2]);
                if width < params.min_wall_width || height < params.min_wall_height_fraction * clear
                {
                    class = PlaneClass::Other;
                }
            }
            ExtractedPlane {
                class,
                plane,
                centroid: r.centroid,
                points: Vec::new(),
                lod_members: r.members,
                extent,
            }
        })
        .collect()
}

/// The room is on the side of a wall where the floor is; the cloud centre decides when no
/// floor was seen near the wall.
fn orient_into_room(
    plane: Plane,
    centroid: &Point3<f64>,
    floor: &[Point3<f64>],
    centre: Vector3<f64>,
) -> Plane {
    let frame = WallFrame::new(&plane, centroid);
    let mut votes = 0i64;
    for p in floor {
        let l = frame.local(p);
        if l.z.abs() < 1.0 && l.x.abs() < 3.0 {
            votes += if l.z > 0.0 { 1 } else { -1 };
        }
    }
    let into = if votes != 0 {
        votes > 0
    } else {
        plane.signed_distance(&Point3::from(centre)) > 0.0
    };
    if into {
        plane
    } else {
        plane.flipped()
    }
}

/// Gives every full-resolution point to the wall, floor or ceiling its voxel's
/// level-of-detail point belongs to, when it lies within the inlier band; wall points close
/// to another wall, the floor or the ceiling are left out. Lists come out in point order.
fn assign_full_resolution(
    cloud: &PointCloud,
    lod: &Lod,
    planes: &mut [ExtractedPlane],
    params: &SegmentParams,
) {
    let mut label = vec![u32::MAX; lod.points.len()];
    let kept: Vec<usize> = (0..planes.len())
        .filter(|&i| planes[i].class != PlaneClass::Other)
        .collect();
    for &pi in &kept {
        for &m in &planes[pi].lod_members {
            label[m as usize] = pi as u32;
        }
    }
    let planes_ro: &[ExtractedPlane] = planes;
    let margins: Vec<Vec<Plane>> = planes_ro
        .iter()
        .enumerate()
        .map(|(i, p)| {
            if p.class != PlaneClass::Wall {
                return Vec::new();
            }
            kept.iter()
                .filter(|&&j| j != i)
                .map(|&j| planes_ro[j].plane)
                .collect()
        })
        .collect();
    const CHUNK: usize = 1 << 16;
    let per_chunk: Vec<Vec<Vec<u32>>> = cloud
        .points
        .par_chunks(CHUNK)
        .zip(lod.voxel_of.par_chunks(CHUNK))
        .enumerate()
        .map(|(c, (points, voxels))| {
            let mut lists: Vec<Vec<u32>> = vec![Vec::new(); planes_ro.len()];
            for (j, (p, &v)) in points.iter().zip(voxels).enumerate() {
                let l = label[v as usize];
                if l == u32::MAX {
                    continue;
                }
                let q: Point3<f64> = p.cast();
                if planes_ro[l as usize].plane.signed_distance(&q).abs() > params.inlier_band
                    || margins[l as usize]
                        .iter()
                        .any(|o| o.signed_distance(&q).abs() < params.edge_margin)
                {
                    continue;
                }
                lists[l as usize].push((c * CHUNK + j) as u32);
            }
            lists
        })
        .collect();
    for (i, p) in planes.iter_mut().enumerate() {
        p.points = Vec::with_capacity(per_chunk.iter().map(|l| l[i].len()).sum());
        for lists in &per_chunk {
            p.points.extend_from_slice(&lists[i]);
        }
    }
}

/// Robust TLS refit of every kept plane on its full-resolution points, keeping orientation.
fn refit_on_full_resolution(cloud: &PointCloud, planes: &mut [ExtractedPlane]) {
    planes
        .par_iter_mut()
        .filter(|p| p.class != PlaneClass::Other && p.points.len() >= 3)
        .for_each(|p| {
            if let Some((fit, keep)) = fit_plane_robust(&cloud.points, &p.points, 4.0, 0.02, 3) {
                let mut plane = fit.plane;
                if plane.normal.dot(&p.plane.normal) < 0.0 {
                    plane = plane.flipped();
                }
                p.plane = plane;
                p.centroid = fit.centroid;
                p.points = keep;
            }
        });
}
