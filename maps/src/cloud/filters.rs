//! Point filters returning keep-masks (apply with [`PointCloud::retain_mask`]): statistical
//! outlier removal, radius outlier removal, inner/outer axis-aligned boxes.
//!
//! [`PointCloud::retain_mask`]: super::PointCloud::retain_mask

use super::knn::KnnIndex;
use super::{Aabb, CloudError, CloudResult};
use nalgebra::Point3;
use rayon::prelude::*;

/// Statistical outlier removal (PCL `StatisticalOutlierRemoval` semantics): a point is an
/// outlier when the mean distance to its `k` nearest neighbours (itself excluded) exceeds
/// `mean + std_mul * stddev` of that figure over the whole cloud.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StatisticalParams {
    /// Neighbours (excluding the point itself).
    pub k: usize,
    /// Standard-deviation multiplier.
    pub std_mul: f32,
}

impl Default for StatisticalParams {
    fn default() -> Self {
        Self {
            k: 16,
            std_mul: 1.0,
        }
    }
}

/// What a filter decided.
#[derive(Debug, Clone, PartialEq)]
pub struct FilterMask {
    /// `true` for points kept.
    pub keep: Vec<bool>,
    /// Points removed.
    pub removed: usize,
}

impl FilterMask {
    fn from_keep(keep: Vec<bool>) -> Self {
        let removed = keep.par_iter().filter(|k| !**k).count();
        Self { keep, removed }
    }
}

/// Statistical outlier removal over `points`, `index` built over the same points.
pub fn statistical_outliers(
    points: &[Point3<f32>],
    index: &KnnIndex,
    params: &StatisticalParams,
) -> CloudResult<FilterMask> {
    if params.k == 0 {
        return Err(CloudError::param("k", "at least 1 neighbour"));
    }
    if !(params.std_mul.is_finite()) {
        return Err(CloudError::param(
            "std_mul",
            format!("{} is not a finite multiplier", params.std_mul),
        ));
    }
    index.check_built_over(points)?;
    if points.len() < 2 {
        return Ok(FilterMask::from_keep(vec![true; points.len()]));
    }
    // Mean distance per point in the index's internal order (statistics do not depend on the
    // order; the mask is put back in cloud order at the end).
    let mean_dist: Vec<f32> = index.map_self_nearest(params.k + 1, None, |_, hits| {
        // The first neighbour is the point itself (distance 0); duplicates count as neighbours.
        let rest = &hits[1.min(hits.len())..];
        rest.iter().map(|h| h.0.sqrt() as f64).sum::<f64>() as f32 / rest.len().max(1) as f32
    });
    let n = mean_dist.len() as f64;
    let (s, ss) = mean_dist
        .par_iter()
        .map(|&d| (d as f64, d as f64 * d as f64))
        .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    let mean = s / n;
    let std = ((ss - s * s / n) / (n - 1.0)).max(0.0).sqrt();
    let limit = (mean + params.std_mul as f64 * std) as f32;
    let keep: Vec<bool> = mean_dist.par_iter().map(|&d| d <= limit).collect();
    Ok(FilterMask::from_keep(index.to_cloud_order(&keep)))
}

/// Radius outlier removal: keep points with at least `min_neighbours` other points within
/// `radius`.
pub fn radius_outliers(
    points: &[Point3<f32>],
    index: &KnnIndex,
    radius: f32,
    min_neighbours: usize,
) -> CloudResult<FilterMask> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(CloudError::param(
            "radius",
            format!("{radius} is not a positive distance"),
        ));
    }
    index.check_built_over(points)?;
    // Asking for min_neighbours + 1 nearest within the radius is enough to decide.
    let keep: Vec<bool> = index.map_self_nearest(min_neighbours + 1, Some(radius), |_, hits| {
        hits.len() > min_neighbours
    });
    Ok(FilterMask::from_keep(index.to_cloud_order(&keep)))
}

/// Keeps the points inside `aabb` (inner box, `keep_inside`) or outside it (outer box).
pub fn crop_box(points: &[Point3<f32>], aabb: &Aabb, keep_inside: bool) -> FilterMask {
    FilterMask::from_keep(
        points
            .par_iter()
            .map(|p| aabb.contains(p) == keep_inside)
            .collect(),
    )
}
