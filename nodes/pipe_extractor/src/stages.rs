//! The cloud-side components run per tile: LoD, filtering, normals, region growing and the
//! per-segment cylinder RANSAC (seed paper C4-C6), then ScanToGeometry (C7) on each fit.

use crate::cylinder::{check_params, extract_cylinders, RansacParams};
use crate::error::{PipeError, Result};
use crate::geometry::{pipe_from_fit, GeometryParams};
use crate::model::Pipe;
use bimscan_bim::rules::Catalogue;
use bimscan_maps::cloud::filters::{
    crop_box, radius_outliers_from_table, statistical_outliers_from_table, StatisticalParams,
};
use bimscan_maps::cloud::normals::{estimate_normals_from_table, NormalParams};
use bimscan_maps::cloud::region_growing::{
    region_growing_from_table, RegionGrowingParams, UNSEGMENTED,
};
use bimscan_maps::cloud::voxel::{voxel_downsample, VoxelParams};
use bimscan_maps::cloud::{self_knn_table, Aabb, KnnTable, PointCloud};
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// A bounding-box filter: keep the inside (`inner`) or the outside (`outer`) of the box.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BoxFilter {
    /// `inner` keeps points inside, `outer` keeps points outside.
    pub mode: BoxMode,
    /// Corner (x1, y1, z1).
    pub min: [f32; 3],
    /// Corner (x2, y2, z2).
    pub max: [f32; 3],
}

/// Box filter mode (eq. 6).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum BoxMode {
    /// Keep inside.
    Inner,
    /// Keep outside.
    Outer,
}

/// Radius outlier filter (eq. 5: distance, minimum point count).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RadiusFilter {
    /// Neighbourhood radius (m).
    pub distance: f32,
    /// Minimum neighbours within it.
    pub min_count: usize,
}

/// Filtering parameters (C5, eq. 4-6).
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct FilterParams {
    /// k-NN statistical outlier removal.
    pub statistical: Option<StatisticalParams>,
    /// Radius outlier removal.
    pub radius: Option<RadiusFilter>,
    /// Bounding boxes, applied in order.
    pub boxes: Vec<BoxFilter>,
}

/// Segmentation parameters (C6): region growing (eq. 7-8) and which segments go to RANSAC.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct SegmentationParams {
    /// Neighbours per point for growing.
    pub k: usize,
    /// θ_th (degrees).
    pub theta_th: f32,
    /// Curvature below which a point seeds further growth.
    pub curvature_th: f32,
    /// Optional distance to the tangent plane (m).
    pub residual_th: Option<f32>,
    /// Smallest segment (points).
    pub min_size: usize,
    /// Segments whose median curvature is below this are planar (walls, slabs): skipped.
    pub min_curvature: f32,
    /// Segments whose median curvature is above this are clutter: skipped.
    pub max_curvature: f32,
    /// Most cylinders extracted from one segment.
    pub max_cylinders_per_segment: usize,
    /// Segments with at least this fraction of points within the RANSAC tolerance of their
    /// best-fit plane are planar (walls, slabs, tray bottoms) and skipped; 1.0 disables.
    pub planar_fraction: f64,
}

impl Default for SegmentationParams {
    fn default() -> Self {
        Self {
            k: 16,
            theta_th: 8.0,
            curvature_th: 0.08,
            residual_th: None,
            min_size: 60,
            min_curvature: 0.0,
            max_curvature: 1.0,
            max_cylinders_per_segment: 12,
            planar_fraction: 0.9,
        }
    }
}

/// Everything the per-tile stages need.
#[derive(Debug, Clone, Default)]
pub struct TileStages {
    /// LoD (None: skipped).
    pub lod: Option<VoxelParams>,
    /// Filtering (None: skipped).
    pub filtering: Option<FilterParams>,
    /// Normals (None: the input carries normals).
    pub normals: Option<NormalParams>,
    /// Segmentation (None: the input carries segment ids).
    pub segmentation: Option<SegmentationParams>,
    /// Stop after this cloud component (lod, filtering or normals) and return the points.
    pub stop_after: Option<crate::config::Component>,
    /// RANSAC.
    pub ransac: RansacParams,
    /// ScanToGeometry.
    pub geometry: GeometryParams,
}

/// What one tile produced.
#[derive(Debug, Clone, Default)]
pub struct TileResult {
    /// Processed points (after LoD and filtering).
    pub points: Vec<Point3<f32>>,
    /// Their unit normals (NaN where undefined).
    pub normals: Vec<Vector3<f32>>,
    /// Cylinder id per point (-1: none), local to the tile.
    pub cylinder: Vec<i32>,
    /// Pipes, `pipes[k]` from cylinder id `k` (None when ScanToGeometry dropped it).
    pub pipes: Vec<Option<Pipe>>,
    /// Points of curved segments left over by RANSAC (candidate bend points).
    pub leftovers: Vec<Point3<f64>>,
    /// Counters for the report.
    pub stats: TileStats,
}

/// Counters per tile.
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct TileStats {
    /// Points in.
    pub input: usize,
    /// After LoD.
    pub after_lod: usize,
    /// Removed by filters.
    pub filtered: usize,
    /// Region-grown segments.
    pub segments: usize,
    /// Segments sent to RANSAC.
    pub curved_segments: usize,
    /// Cylinders found.
    pub cylinders: usize,
    /// Wall seconds in LoD (summed over tiles, which run in parallel).
    pub lod_s: f64,
    /// Wall seconds in filtering (summed over tiles).
    pub filtering_s: f64,
    /// Wall seconds in k-NN index and normals (summed over tiles).
    pub normals_s: f64,
    /// Wall seconds in region growing (summed over tiles).
    pub segmentation_s: f64,
    /// Wall seconds in RANSAC and ScanToGeometry (summed over tiles).
    pub cylinders_s: f64,
}

fn cloud_err(e: impl std::fmt::Display) -> PipeError {
    PipeError::Cloud(e.to_string())
}

/// Validates the per-tile parameters.
pub fn check_stages(s: &TileStages) -> Result<()> {
    check_params(&s.ransac).map_err(|e| PipeError::param("cylinders", "", &e))?;
    if let Some(n) = &s.normals {
        n.validate()
            .map_err(|e| PipeError::param("normals", "", &e.to_string()))?;
    }
    if let Some(seg) = &s.segmentation {
        // NaN-rejecting on purpose: a NaN bound is refused too.
        if seg
            .min_curvature
            .partial_cmp(&seg.max_curvature)
            .is_none_or(|o| o.is_gt())
        {
            return Err(PipeError::param(
                "segmentation.min_curvature",
                seg.min_curvature,
                "must not exceed max_curvature",
            ));
        }
        rg_params(seg)
            .validate()
            .map_err(|e| PipeError::param("segmentation", "", &e.to_string()))?;
    }
    if let Some(l) = &s.lod {
        if l.size.is_none() && l.point_count.is_none() {
            return Err(PipeError::param(
                "lod",
                "{}",
                "give size and/or point_count",
            ));
        }
    }
    let g = &s.geometry;
    for (name, v) in [
        ("snap_abs", g.snap_abs),
        ("snap_rel", g.snap_rel),
        ("min_length", g.min_length),
        ("end_trim", g.end_trim),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(PipeError::param(
                &format!("scan_to_geometry.{name}"),
                v,
                "must be a non-negative number",
            ));
        }
    }
    if g.end_trim >= 0.5 {
        return Err(PipeError::param(
            "scan_to_geometry.end_trim",
            g.end_trim,
            "must be below 0.5",
        ));
    }
    Ok(())
}

fn rg_params(s: &SegmentationParams) -> RegionGrowingParams {
    RegionGrowingParams {
        k: s.k,
        theta_th_deg: s.theta_th,
        curvature_th: s.curvature_th,
        residual_th: s.residual_th,
        smooth_mode: true,
        min_size: s.min_size,
        max_size: usize::MAX,
    }
}

/// Extra columns of the shared k-NN table beyond what the later stages read: after the
/// filter drops its outliers, a row still holds the exact `k` nearest of the kept points
/// unless more than this many of its first `k + SHARED_EXTRA` were removed, and only those
/// rows are recomputed (`KnnTable::retain_exact`). Rows left one or two short (plain
/// `retain`) moved normals and segments at silhouette edges enough to split a pipe in the
/// known-answer scenes (seeds 2 and 5).
const SHARED_EXTRA: usize = 4;

/// Applies the box filters, then the k-NN filters from one self k-NN table of `k_later`
/// columns or more (the most any later stage needs, 0 for none). Returns the points removed and
/// the exact table of the kept points (`KnnTable::retain_exact`), when one was built.
fn apply_filters(
    cloud: &mut PointCloud,
    f: &FilterParams,
    k_later: usize,
) -> Result<(usize, Option<KnnTable>)> {
    let before = cloud.len();
    for b in &f.boxes {
        let aabb = Aabb::new(Point3::from(b.min), Point3::from(b.max));
        let mask = crop_box(&cloud.points, &aabb, b.mode == BoxMode::Inner);
        cloud.retain_mask(&mask.keep).map_err(cloud_err)?;
    }
    let mut table = None;
    if (f.statistical.is_some() || f.radius.is_some()) && cloud.len() > 1 {
        let k = [
            f.statistical.map_or(0, |s| s.k + 1),
            f.radius.map_or(0, |r| r.min_count + 1),
            if k_later > 0 {
                k_later + SHARED_EXTRA
            } else {
                0
            },
        ]
        .into_iter()
        .max()
        .unwrap_or(0);
        let t = self_knn_table(&cloud.points, k).map_err(cloud_err)?;
        let mut keep = vec![true; cloud.len()];
        if let Some(sp) = &f.statistical {
            let m = statistical_outliers_from_table(&t, sp).map_err(cloud_err)?;
            keep.iter_mut().zip(&m.keep).for_each(|(k, m)| *k &= *m);
        }
        if let Some(rp) = &f.radius {
            let m = radius_outliers_from_table(&t, rp.distance, rp.min_count).map_err(cloud_err)?;
            keep.iter_mut().zip(&m.keep).for_each(|(k, m)| *k &= *m);
        }
        let removed = cloud.retain_mask(&keep).map_err(cloud_err)?;
        table = Some(if removed > 0 {
            t.retain_exact(&keep, &cloud.points, k_later)
                .map_err(cloud_err)?
        } else {
            t
        });
    }
    Ok((before - cloud.len(), table))
}

/// True when at least `fraction` of the segment lies within `tol` of its least-squares plane.
fn is_planar(points: &[Point3<f32>], idx: &[u32], tol: f64, fraction: f64) -> bool {
    match bimscan_maps::cloud::plane::fit_plane_subset(points, idx.to_vec()) {
        Ok(fit) => {
            let near = idx
                .iter()
                .filter(|&&i| fit.plane.signed_distance(&points[i as usize]).abs() <= tol)
                .count();
            near as f64 >= fraction * idx.len() as f64
        }
        Err(_) => false,
    }
}

fn median(mut v: Vec<f32>) -> f32 {
    if v.is_empty() {
        return f32::NAN;
    }
    let m = v.len() / 2;
    *v.select_nth_unstable_by(m, f32::total_cmp).1
}

/// Runs LoD, filtering, normals, segmentation and RANSAC on one tile's cloud.
/// `given_normals` / `given_segments` replace the normals / segmentation stages when a run
/// starts from a segmented cloud. `key` seeds the RANSAC (tile id).
pub fn process_tile(
    mut cloud: PointCloud,
    given_normals: Option<Vec<Vector3<f32>>>,
    given_segments: Option<Vec<i32>>,
    s: &TileStages,
    catalogue: Option<&Catalogue>,
    key: u64,
) -> Result<TileResult> {
    let mut stats = TileStats {
        input: cloud.len(),
        ..Default::default()
    };
    let restarted = given_normals.is_some();
    use crate::config::Component;
    let normal_k = s.normals.unwrap_or_default().k;
    let seg_k = s.segmentation.clone().unwrap_or_default().k;
    // Columns the stages after filtering will read from the shared table.
    let k_later = match s.stop_after {
        Some(t) if t < Component::Normals => 0,
        Some(Component::Normals) => normal_k,
        _ if given_segments.is_some() => 0,
        _ => normal_k.max(seg_k),
    };
    let mut table: Option<KnnTable> = None;
    let mut clock = std::time::Instant::now();
    let mut lap = |acc: &mut f64| {
        let now = std::time::Instant::now();
        *acc += (now - clock).as_secs_f64();
        clock = now;
    };
    if !restarted {
        if let Some(l) = &s.lod {
            if !cloud.is_empty() {
                cloud = voxel_downsample(&cloud, l).map_err(cloud_err)?.cloud;
            }
        }
        stats.after_lod = cloud.len();
        lap(&mut stats.lod_s);
        if let Some(f) = &s.filtering {
            let (removed, t) = apply_filters(&mut cloud, f, k_later)?;
            stats.filtered = removed;
            table = t;
        }
        lap(&mut stats.filtering_s);
    } else {
        stats.after_lod = cloud.len();
    }
    // One k-NN table for normals and region growing (shared with the filters when they ran).
    let mut table_for = |points: &[Point3<f32>], k: usize| -> Result<KnnTable> {
        match table.take() {
            Some(t) if t.k >= k.min(points.len()) && t.len() == points.len() => Ok(t),
            _ => self_knn_table(points, k).map_err(cloud_err),
        }
    };
    let n = cloud.len();
    if s.stop_after.is_some_and(|t| t < Component::Normals) {
        return Ok(TileResult {
            points: cloud.points,
            normals: vec![Vector3::repeat(f32::NAN); n],
            cylinder: vec![-1; n],
            stats,
            ..Default::default()
        });
    }
    if s.stop_after == Some(Component::Normals) {
        let t = table_for(&cloud.points, normal_k)?;
        let nr = estimate_normals_from_table(&cloud.points, &t, &s.normals.unwrap_or_default())
            .map_err(cloud_err)?;
        return Ok(TileResult {
            points: cloud.points,
            normals: nr.normals,
            cylinder: vec![-1; n],
            stats,
            ..Default::default()
        });
    }
    if n < s.ransac.min_inliers {
        return Ok(TileResult {
            points: cloud.points,
            normals: vec![Vector3::repeat(f32::NAN); n],
            cylinder: vec![-1; n],
            stats,
            ..Default::default()
        });
    }
    let (normals, curvature, segments) = match (given_normals, given_segments) {
        (Some(nr), Some(sg)) => {
            let max = sg.iter().copied().max().unwrap_or(-1);
            let mut segs: Vec<Vec<u32>> = vec![Vec::new(); (max + 1).max(0) as usize];
            for (i, &g) in sg.iter().enumerate() {
                if g >= 0 {
                    segs[g as usize].push(i as u32);
                }
            }
            (nr, None, segs)
        }
        _ => {
            let t = table_for(&cloud.points, normal_k.max(seg_k))?;
            let np = s.normals.unwrap_or_default();
            let nr = estimate_normals_from_table(&cloud.points, &t, &np).map_err(cloud_err)?;
            lap(&mut stats.normals_s);
            let seg_params = s.segmentation.clone().unwrap_or_default();
            let seg = region_growing_from_table(&cloud.points, &nr, &t, &rg_params(&seg_params))
                .map_err(cloud_err)?;
            drop(t);
            lap(&mut stats.segmentation_s);
            (nr.normals, Some(nr.curvature), seg.segments)
        }
    };
    stats.segments = segments.len();
    let seg_params = s.segmentation.clone().unwrap_or_default();
    let pts64: Vec<Point3<f64>> = cloud.points.iter().map(|p| p.cast::<f64>()).collect();
    let nrm64: Vec<Vector3<f64>> = normals.iter().map(|v| v.cast::<f64>()).collect();
    let mut cylinder = vec![UNSEGMENTED; n];
    let mut pipes = Vec::new();
    let mut leftovers = Vec::new();
    // Segments are independent: RANSAC them in parallel, then number the fits in segment order.
    use rayon::prelude::*;
    let fits: Vec<(usize, Vec<crate::cylinder::CylinderFit>, Vec<u32>)> = segments
        .par_iter()
        .enumerate()
        .filter_map(|(si, seg)| {
            let idx: Vec<u32> = seg
                .iter()
                .copied()
                .filter(|&i| nrm64[i as usize].iter().all(|c| c.is_finite()))
                .collect();
            if idx.len() < s.ransac.min_inliers {
                return None;
            }
            if let Some(curv) = &curvature {
                let m = median(idx.iter().map(|&i| curv[i as usize]).collect());
                if m < seg_params.min_curvature || m > seg_params.max_curvature {
                    return None;
                }
            }
            if seg_params.planar_fraction < 1.0
                && is_planar(
                    &cloud.points,
                    &idx,
                    s.ransac.tolerance,
                    seg_params.planar_fraction,
                )
            {
                return None;
            }
            let sp: Vec<Point3<f64>> = idx.iter().map(|&i| pts64[i as usize]).collect();
            let sn: Vec<Vector3<f64>> = idx.iter().map(|&i| nrm64[i as usize]).collect();
            let f = extract_cylinders(
                &sp,
                &sn,
                &s.ransac,
                key.wrapping_mul(1_000_003) ^ si as u64,
                seg_params.max_cylinders_per_segment,
            );
            Some((si, f, idx))
        })
        .collect();
    stats.curved_segments = fits.len();
    for (_, seg_fits, idx) in fits {
        let mut taken = vec![false; idx.len()];
        for mut f in seg_fits {
            for k in f.inliers.iter_mut() {
                taken[*k] = true;
                *k = idx[*k] as usize;
            }
            let id = pipes.len() as i32;
            let pipe = pipe_from_fit(&f, &pts64, &nrm64, catalogue, &s.ransac, &s.geometry);
            if pipe.is_some() {
                for &k in &f.inliers {
                    cylinder[k] = id;
                }
            }
            pipes.push(pipe);
        }
        if taken.iter().any(|t| *t) {
            leftovers.extend(
                idx.iter()
                    .zip(&taken)
                    .filter(|(_, t)| !**t)
                    .map(|(i, _)| pts64[*i as usize]),
            );
        }
    }
    stats.cylinders = pipes.iter().filter(|p| p.is_some()).count();
    lap(&mut stats.cylinders_s);
    Ok(TileResult {
        points: cloud.points,
        normals,
        cylinder,
        pipes,
        leftovers,
        stats,
    })
}
