//! Surface normals and curvature by PCA over each point's neighbourhood (k nearest, optionally
//! capped by a radius), in parallel. Curvature is the surface variation λ0/(λ0+λ1+λ2).

use super::knn::{KnnIndex, KnnTable};
use super::pca::{eigen_symmetric, Moments};
use super::{CloudError, CloudResult};
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

/// Parameters of normal estimation.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NormalParams {
    /// Neighbours per point, the point itself included (PCL's `setKSearch`). At least 3.
    pub k: usize,
    /// Optional neighbourhood radius (m): neighbours farther than this are ignored.
    pub radius: Option<f32>,
    /// Orient every normal towards this point (the scanner position) when given; PCA signs are
    /// arbitrary otherwise.
    pub viewpoint: Option<Point3<f32>>,
}

impl Default for NormalParams {
    fn default() -> Self {
        Self {
            k: 16,
            radius: None,
            viewpoint: None,
        }
    }
}

impl NormalParams {
    /// Rejects meaningless values with a message naming the parameter.
    pub fn validate(&self) -> CloudResult<()> {
        if self.k < 3 {
            return Err(CloudError::param(
                "k",
                format!(
                    "{} neighbours cannot define a plane; use at least 3",
                    self.k
                ),
            ));
        }
        if let Some(r) = self.radius {
            if !(r.is_finite() && r > 0.0) {
                return Err(CloudError::param(
                    "radius",
                    format!("{r} is not a positive distance"),
                ));
            }
        }
        if let Some(v) = self.viewpoint {
            if !v.iter().all(|c| c.is_finite()) {
                return Err(CloudError::param("viewpoint", "not finite"));
            }
        }
        Ok(())
    }
}

/// Per-point normals and curvature, aligned with the cloud.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Normals {
    /// Unit normals; NaN where the neighbourhood is degenerate.
    pub normals: Vec<Vector3<f32>>,
    /// Surface variation in 0..1/3; NaN where the neighbourhood is degenerate.
    pub curvature: Vec<f32>,
}

impl Normals {
    /// Number of entries.
    pub fn len(&self) -> usize {
        self.normals.len()
    }

    /// True when empty.
    pub fn is_empty(&self) -> bool {
        self.normals.is_empty()
    }

    /// Points whose normal could be estimated.
    pub fn valid_count(&self) -> usize {
        self.curvature.par_iter().filter(|c| c.is_finite()).count()
    }
}

/// Normal and curvature from a neighbourhood, NaN when it is degenerate (fewer than 3 points,
/// coincident or collinear points).
pub fn normal_from_points<I>(reference: Point3<f32>, points: I) -> (Vector3<f32>, f32)
where
    I: IntoIterator<Item = Point3<f32>>,
{
    const NAN: (Vector3<f32>, f32) = (Vector3::new(f32::NAN, f32::NAN, f32::NAN), f32::NAN);
    let m = Moments::of(reference, points);
    if m.n < 3 {
        return NAN;
    }
    let e = eigen_symmetric(&m.covariance);
    // Collinear (or coincident) points: λ1 vanishes next to λ2 and the normal is undefined.
    if !(e.values[1] > 1e-10 * e.values[2]) || !e.smallest.iter().all(|c| c.is_finite()) {
        return NAN;
    }
    (e.smallest.cast::<f32>(), e.surface_variation() as f32)
}

/// `normal` at `q` flipped, if need be, to face `viewpoint` (unchanged without one).
fn towards_viewpoint(
    normal: Vector3<f32>,
    q: Point3<f32>,
    viewpoint: Option<Point3<f32>>,
) -> Vector3<f32> {
    match viewpoint {
        Some(v) if normal.dot(&(v - q)) < 0.0 => -normal,
        _ => normal,
    }
}

/// Estimates normals and curvature of every point of `points`, using `index` built over the
/// same points.
pub fn estimate_normals(
    points: &[Point3<f32>],
    index: &KnnIndex,
    params: &NormalParams,
) -> CloudResult<Normals> {
    params.validate()?;
    index.check_built_over(points)?;
    // One k-NN pass in the index's Morton order (neighbour coordinates come from its sorted
    // copy, so they are close in memory), then one scatter back to cloud order.
    let sorted = index.sorted_points();
    let per_position: Vec<[f32; 4]> = index.map_self_nearest(params.k, params.radius, |p, hits| {
        let q = sorted[p];
        let (normal, curv) = normal_from_points(q, hits.iter().map(|h| sorted[h.2 as usize]));
        let normal = towards_viewpoint(normal, q, params.viewpoint);
        [normal.x, normal.y, normal.z, curv]
    });
    let per_point = index.to_cloud_order(&per_position);
    drop(per_position);
    let (normals, curvature) = per_point
        .par_iter()
        .map(|v| (Vector3::new(v[0], v[1], v[2]), v[3]))
        .unzip();
    Ok(Normals { normals, curvature })
}

/// [`estimate_normals`] from a precomputed self k-NN table of the same points
/// ([`super::knn::self_knn_table`], or one passed through [`KnnTable::retain`] after a
/// filter): each point's first `params.k` entries (padding skipped, `params.radius` applied to
/// the stored distances). On an unfiltered table the result is that of [`estimate_normals`].
pub fn estimate_normals_from_table(
    points: &[Point3<f32>],
    table: &KnnTable,
    params: &NormalParams,
) -> CloudResult<Normals> {
    params.validate()?;
    table.check_rows(points.len(), params.k, "normals")?;
    let use_k = params.k.min(table.k);
    let r2 = params.radius.map_or(f32::INFINITY, |r| r * r);
    let (normals, curvature) = (0..points.len())
        .into_par_iter()
        .with_min_len(2048)
        .map(|i| {
            let q = points[i];
            let row = &table.row(i)[..use_k];
            let d = &table.row_sq_dists(i)[..use_k];
            let nbs = row
                .iter()
                .zip(d)
                .take_while(|(&j, _)| j != u32::MAX)
                .filter(|(_, &d)| d <= r2)
                .map(|(&j, _)| points[j as usize]);
            let (normal, curv) = normal_from_points(q, nbs);
            (towards_viewpoint(normal, q, params.viewpoint), curv)
        })
        .unzip();
    Ok(Normals { normals, curvature })
}
