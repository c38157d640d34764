//! Point filters returning keep-masks (apply with [`PointCloud::retain_mask`]): statistical
//! outlier removal, radius outlier removal, inner/outer axis-aligned boxes.
//!
//! [`PointCloud::retain_mask`]: super::PointCloud::retain_mask

use super::knn::{KnnIndex, KnnTable};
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

fn check_statistical(params: &StatisticalParams) -> CloudResult<()> {
    if params.k == 0 {
        return Err(CloudError::param("k", "at least 1 neighbour"));
    }
    if !(params.std_mul.is_finite()) {
        return Err(CloudError::param(
            "std_mul",
            format!("{} is not a finite multiplier", params.std_mul),
        ));
    }
    Ok(())
}

/// Mean distance of a point to its neighbours from its `k + 1` nearest, the first of which is
/// the point itself (distance 0; duplicates count as neighbours).
#[inline]
fn mean_neighbour_distance(sq_dists: impl Iterator<Item = f32>) -> f32 {
    let (mut s, mut n) = (0f64, 0usize);
    for d in sq_dists.skip(1) {
        s += d.sqrt() as f64;
        n += 1;
    }
    s as f32 / n.max(1) as f32
}

/// Keep-flags from the mean neighbour distances (any order): `d <= mean + std_mul * std`.
fn statistical_keep(mean_dist: &[f32], std_mul: f32) -> Vec<bool> {
    let n = mean_dist.len() as f64;
    let (s, ss) = mean_dist
        .par_iter()
        .map(|&d| (d as f64, d as f64 * d as f64))
        .reduce(|| (0.0, 0.0), |a, b| (a.0 + b.0, a.1 + b.1));
    let mean = s / n;
    let std = ((ss - s * s / n) / (n - 1.0)).max(0.0).sqrt();
    let limit = (mean + std_mul as f64 * std) as f32;
    mean_dist.par_iter().map(|&d| d <= limit).collect()
}

/// Statistical outlier removal over `points`, `index` built over the same points.
pub fn statistical_outliers(
    points: &[Point3<f32>],
    index: &KnnIndex,
    params: &StatisticalParams,
) -> CloudResult<FilterMask> {
    check_statistical(params)?;
    index.check_built_over(points)?;
    if points.len() < 2 {
        return Ok(FilterMask::from_keep(vec![true; points.len()]));
    }
    // Mean distance per point in the index's internal order (statistics do not depend on the
    // order; the mask is put back in cloud order at the end).
    let mean_dist: Vec<f32> = index.map_self_nearest(params.k + 1, None, |_, hits| {
        mean_neighbour_distance(hits.iter().map(|h| h.0))
    });
    let keep = statistical_keep(&mean_dist, params.std_mul);
    Ok(FilterMask::from_keep(index.to_cloud_order(&keep)))
}

/// [`statistical_outliers`] from a precomputed self k-NN table of the same points
/// ([`super::knn::self_knn_table`]) with at least `k + 1` columns (the point itself and its `k`
/// neighbours); only the first `k + 1` are used, so one wider table also serves normals and
/// region growing. Same result as [`statistical_outliers`].
pub fn statistical_outliers_from_table(
    table: &KnnTable,
    params: &StatisticalParams,
) -> CloudResult<FilterMask> {
    check_statistical(params)?;
    let n = table.len();
    table.check_rows(n, params.k + 1, "statistical outlier removal")?;
    if n < 2 {
        return Ok(FilterMask::from_keep(vec![true; n]));
    }
    let use_k = (params.k + 1).min(table.k);
    let mean_dist: Vec<f32> = (0..n)
        .into_par_iter()
        .with_min_len(4096)
        .map(|i| {
            let row = &table.row(i)[..use_k];
            let d = &table.row_sq_dists(i)[..use_k];
            let valid = row.iter().take_while(|&&j| j != u32::MAX).count();
            mean_neighbour_distance(d[..valid].iter().copied())
        })
        .collect();
    Ok(FilterMask::from_keep(statistical_keep(
        &mean_dist,
        params.std_mul,
    )))
}

/// [`radius_outliers`] from a precomputed self k-NN table with at least `min_neighbours + 1`
/// columns. Same result as [`radius_outliers`].
pub fn radius_outliers_from_table(
    table: &KnnTable,
    radius: f32,
    min_neighbours: usize,
) -> CloudResult<FilterMask> {
    check_radius(radius)?;
    let n = table.len();
    table.check_rows(n, min_neighbours + 1, "radius outlier removal")?;
    let use_k = (min_neighbours + 1).min(table.k);
    let r2 = radius * radius;
    let keep: Vec<bool> = (0..n)
        .into_par_iter()
        .with_min_len(4096)
        .map(|i| {
            let within = table.row(i)[..use_k]
                .iter()
                .zip(&table.row_sq_dists(i)[..use_k])
                .filter(|(&j, &d)| j != u32::MAX && d <= r2)
                .count();
            within > min_neighbours
        })
        .collect();
    Ok(FilterMask::from_keep(keep))
}

fn check_radius(radius: f32) -> CloudResult<()> {
    if !(radius.is_finite() && radius > 0.0) {
        return Err(CloudError::param(
            "radius",
            format!("{radius} is not a positive distance"),
        ));
    }
    Ok(())
}

/// Radius outlier removal: keep points with at least `min_neighbours` other points within
/// `radius`.
pub fn radius_outliers(
    points: &[Point3<f32>],
    index: &KnnIndex,
    radius: f32,
    min_neighbours: usize,
) -> CloudResult<FilterMask> {
    check_radius(radius)?;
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
