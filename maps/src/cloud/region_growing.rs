//! Region-growing segmentation by normal angle and curvature (PCL's `RegionGrowing`, seed 000
//! eq. 7-8), with the curvature test that actually works.
//!
//! Seeds are taken in ascending curvature. From the current point, each unlabelled neighbour
//! joins the region when `|n_cur · n_nb| > cos θ_th` (eq. 7; unoriented normals) and, when a
//! residual threshold is set, its distance to the current point's tangent plane is below it. A
//! joined neighbour becomes a seed itself (and so grows the region further) only when its
//! curvature is below `c_th`. PCL issue 4399: there the curvature check compares the wrong
//! variable and never stops growth; here a high-curvature point joins but never expands, which
//! is what stops regions at edges and fillets (tested).

use super::knn::{KnnIndex, KnnTable};
use super::normals::Normals;
use super::{CloudError, CloudResult};
use nalgebra::Point3;
use rayon::prelude::*;

/// Parameters of region growing.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RegionGrowingParams {
    /// Neighbours examined per point (the point itself included).
    pub k: usize,
    /// Maximum angle between neighbouring normals, degrees (θ_th of eq. 7-8).
    pub theta_th_deg: f32,
    /// Curvature (surface variation) below which a joined point becomes a seed (c_th).
    pub curvature_th: f32,
    /// Optional maximum distance (m) of a neighbour from the current point's tangent plane.
    pub residual_th: Option<f32>,
    /// Smooth mode (PCL default): compare with the current point's normal; otherwise with the
    /// region's initial seed normal (stricter, keeps regions planar).
    pub smooth_mode: bool,
    /// Regions with fewer points are discarded (their points end up unsegmented).
    pub min_size: usize,
    /// Regions with more points are discarded.
    pub max_size: usize,
}

impl Default for RegionGrowingParams {
    fn default() -> Self {
        Self {
            k: 16,
            theta_th_deg: 3.0,
            curvature_th: 0.05,
            residual_th: None,
            smooth_mode: true,
            min_size: 50,
            max_size: usize::MAX,
        }
    }
}

impl RegionGrowingParams {
    /// Rejects meaningless values with a message naming the parameter.
    pub fn validate(&self) -> CloudResult<()> {
        if self.k < 2 {
            return Err(CloudError::param(
                "k",
                format!(
                    "{} neighbours cannot connect points; use at least 2",
                    self.k
                ),
            ));
        }
        if !(self.theta_th_deg > 0.0 && self.theta_th_deg <= 90.0) {
            return Err(CloudError::param(
                "theta_th",
                format!("{} degrees is outside (0, 90]", self.theta_th_deg),
            ));
        }
        if !(self.curvature_th >= 0.0) {
            return Err(CloudError::param(
                "curvature_th",
                format!("{} is not a non-negative curvature", self.curvature_th),
            ));
        }
        if let Some(r) = self.residual_th {
            if !(r > 0.0 && r.is_finite()) {
                return Err(CloudError::param(
                    "residual_th",
                    format!("{r} is not a positive distance"),
                ));
            }
        }
        if self.min_size > self.max_size {
            return Err(CloudError::param(
                "min_size",
                format!("{} exceeds max_size {}", self.min_size, self.max_size),
            ));
        }
        Ok(())
    }
}

/// Label of points that belong to no kept region.
pub const UNSEGMENTED: i32 = -1;

/// The result of a segmentation.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Segmentation {
    /// Segment id per point, [`UNSEGMENTED`] (-1) for none; ids index `segments`.
    pub labels: Vec<i32>,
    /// Point indices of each kept segment, in the order the segments were grown (lowest-curvature
    /// seed first).
    pub segments: Vec<Vec<u32>>,
}

/// Segments `points` by region growing. `normals` must come from the same points (NaN
/// normals never join nor seed); `index` must be built over `points`.
pub fn region_growing(
    points: &[Point3<f32>],
    normals: &Normals,
    index: &KnnIndex,
    params: &RegionGrowingParams,
) -> CloudResult<Segmentation> {
    params.validate()?;
    let n = points.len();
    if normals.len() != n || index.len() != n {
        return Err(CloudError::param(
            "normals",
            format!(
                "normals ({}) and index ({}) must match the {n} points",
                normals.len(),
                index.len()
            ),
        ));
    }
    // Neighbour lists in one parallel pass in the index's Morton order (indices only, k per
    // point, sorted by distance then index): the sequential growth below is then pure array
    // walking.
    let (k, neighbours) = index.self_indices(params.k);
    Ok(grow(points, normals, &neighbours, k, params))
}

/// [`region_growing`] from a precomputed self k-NN table of the same points
/// ([`super::knn::self_knn_table`], or one passed through [`KnnTable::retain`] after a
/// filter) with at least `params.k` columns; only the first `params.k` of each row are used.
/// On an unfiltered table the result is that of [`region_growing`].
pub fn region_growing_from_table(
    points: &[Point3<f32>],
    normals: &Normals,
    table: &KnnTable,
    params: &RegionGrowingParams,
) -> CloudResult<Segmentation> {
    params.validate()?;
    let n = points.len();
    if normals.len() != n {
        return Err(CloudError::param(
            "normals",
            format!("normals ({}) must match the {n} points", normals.len()),
        ));
    }
    table.check_rows(n, params.k, "region growing")?;
    Ok(grow_strided(
        points,
        normals,
        &table.indices,
        table.k,
        params.k.min(table.k),
        params,
    ))
}

/// Region growing over precomputed neighbour lists (`k` per point, `u32::MAX` padding).
pub fn grow(
    points: &[Point3<f32>],
    normals: &Normals,
    neighbours: &[u32],
    k: usize,
    params: &RegionGrowingParams,
) -> Segmentation {
    grow_strided(points, normals, neighbours, k, k, params)
}

/// [`grow`] over rows of `stride` neighbours of which the first `k` are used.
pub fn grow_strided(
    points: &[Point3<f32>],
    normals: &Normals,
    neighbours: &[u32],
    stride: usize,
    k: usize,
    params: &RegionGrowingParams,
) -> Segmentation {
    let n = points.len();
    let k = k.min(stride);
    let cos_th = params.theta_th_deg.to_radians().cos();
    let mut order: Vec<u32> = (0..n as u32)
        .filter(|&i| normals.curvature[i as usize].is_finite())
        .collect();
    order.par_sort_unstable_by(|&a, &b| {
        normals.curvature[a as usize]
            .total_cmp(&normals.curvature[b as usize])
            .then(a.cmp(&b))
    });

    const FREE: i32 = i32::MIN;
    const REJECTED: i32 = i32::MIN + 1;
    let mut labels = vec![FREE; n];
    let mut segments: Vec<Vec<u32>> = Vec::new();
    let mut members: Vec<u32> = Vec::new();
    let mut queue: Vec<u32> = Vec::new();
    for &seed in &order {
        if labels[seed as usize] != FREE {
            continue;
        }
        let id = segments.len() as i32;
        let seed_normal = normals.normals[seed as usize];
        members.clear();
        queue.clear();
        labels[seed as usize] = id;
        members.push(seed);
        queue.push(seed);
        let mut head = 0;
        while head < queue.len() {
            let cur = queue[head] as usize;
            head += 1;
            let reference = if params.smooth_mode {
                normals.normals[cur]
            } else {
                seed_normal
            };
            for &nb in &neighbours[cur * stride..cur * stride + k] {
                let j = nb as usize;
                if nb == u32::MAX || labels[j] != FREE {
                    continue;
                }
                let nj = normals.normals[j];
                // NaN normals fail this comparison and never join.
                if !(reference.dot(&nj).abs() > cos_th) {
                    continue;
                }
                if let Some(r) = params.residual_th {
                    let dist = normals.normals[cur].dot(&(points[j] - points[cur])).abs();
                    if !(dist < r) {
                        continue;
                    }
                }
                labels[j] = id;
                members.push(nb);
                if normals.curvature[j] < params.curvature_th {
                    queue.push(nb);
                }
            }
        }
        if members.len() >= params.min_size && members.len() <= params.max_size {
            segments.push(members.clone());
        } else {
            for &m in &members {
                labels[m as usize] = REJECTED;
            }
        }
    }
    labels.par_iter_mut().for_each(|l| {
        if *l < 0 {
            *l = UNSEGMENTED;
        }
    });
    Segmentation { labels, segments }
}
