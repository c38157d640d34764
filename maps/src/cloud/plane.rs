//! Plane fits: total least squares through the 3x3 covariance eigen-decomposition, and a robust
//! refit that rejects outliers by a MAD-scaled residual threshold and fits again.

use super::pca::{eigen_symmetric, Moments};
use super::{CloudError, CloudResult};
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

/// A plane `normal · x + d = 0` with a unit normal.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Plane {
    /// Unit normal.
    pub normal: Vector3<f64>,
    /// Offset: `d = -normal · point_on_plane`.
    pub d: f64,
}

impl Plane {
    /// Signed distance of `p` (positive on the normal's side).
    #[inline]
    pub fn signed_distance(&self, p: &Point3<f32>) -> f64 {
        self.normal.dot(&p.coords.cast::<f64>()) + self.d
    }

    /// The same plane with the normal flipped.
    pub fn flipped(&self) -> Self {
        Self {
            normal: -self.normal,
            d: -self.d,
        }
    }

    /// The plane with the normal turned towards `p` (`signed_distance(p) >= 0`).
    pub fn oriented_towards(&self, p: &Point3<f32>) -> Self {
        if self.signed_distance(p) < 0.0 {
            self.flipped()
        } else {
            *self
        }
    }
}

/// A fitted plane with its quality figures.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct PlaneFit {
    /// The plane.
    pub plane: Plane,
    /// Centroid of the points used.
    pub centroid: Point3<f64>,
    /// Root-mean-square orthogonal residual of the points used (m).
    pub rms: f64,
    /// Covariance eigenvalues λ0 <= λ1 <= λ2 (m²): λ0 is the mean squared residual; λ1, λ2
    /// say how far the points spread in the plane.
    pub eigenvalues: [f64; 3],
    /// Points used in the final fit (indices into the slice passed in).
    pub inliers: Vec<u32>,
}

/// Total-least-squares plane through `points` (all of them).
pub fn fit_plane(points: &[Point3<f32>]) -> CloudResult<PlaneFit> {
    let all: Vec<u32> = (0..points.len() as u32).collect();
    fit_plane_subset(points, all)
}

/// Total-least-squares plane through `points[i]` for `i` in `subset`.
pub fn fit_plane_subset(points: &[Point3<f32>], subset: Vec<u32>) -> CloudResult<PlaneFit> {
    if subset.len() < 3 {
        return Err(CloudError::param(
            "points",
            format!("{} points cannot define a plane", subset.len()),
        ));
    }
    let reference = points[subset[0] as usize];
    let m = Moments::of(reference, subset.iter().map(|&i| points[i as usize]));
    let e = eigen_symmetric(&m.covariance);
    if !(e.values[1] > 1e-12 * e.values[2]) || !e.smallest.iter().all(|c| c.is_finite()) {
        return Err(CloudError::param(
            "points",
            "points are collinear or coincident: no unique plane",
        ));
    }
    let normal = e.smallest.normalize();
    let d = -normal.dot(&m.centroid.coords);
    Ok(PlaneFit {
        plane: Plane { normal, d },
        centroid: m.centroid,
        rms: e.values[0].max(0.0).sqrt(),
        eigenvalues: e.values,
        inliers: subset,
    })
}

/// Parameters of the robust refit.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RobustPlaneParams {
    /// Points farther than `k_sigma · σ` are outliers, σ = 1.4826 · MAD of the residuals.
    pub k_sigma: f64,
    /// Floor of the outlier threshold (m), so a near-perfect plane does not shed good points.
    pub min_threshold: f64,
    /// Fit-reject rounds at most.
    pub max_iterations: usize,
}

impl Default for RobustPlaneParams {
    fn default() -> Self {
        Self {
            k_sigma: 3.0,
            min_threshold: 0.0005,
            max_iterations: 10,
        }
    }
}

/// Robust total-least-squares plane: fit, drop points beyond `k_sigma` robust sigmas, refit,
/// until the inlier set stops changing. Inliers index `points`.
pub fn fit_plane_robust(
    points: &[Point3<f32>],
    params: &RobustPlaneParams,
) -> CloudResult<PlaneFit> {
    if !(params.k_sigma > 0.0) || !(params.min_threshold >= 0.0) || params.max_iterations == 0 {
        return Err(CloudError::param(
            "robust plane",
            format!("{params:?}: k_sigma > 0, min_threshold >= 0, max_iterations >= 1"),
        ));
    }
    let mut fit = fit_plane(points)?;
    for _ in 0..params.max_iterations {
        let residuals: Vec<f64> = points
            .par_iter()
            .map(|p| fit.plane.signed_distance(p).abs())
            .collect();
        let mut sorted = residuals.clone();
        let mid = sorted.len() / 2;
        let (_, median, _) = sorted.select_nth_unstable_by(mid, f64::total_cmp);
        // Residuals are absolute distances to the plane, so their median is the MAD about 0.
        let sigma = 1.4826 * *median;
        let threshold = (params.k_sigma * sigma).max(params.min_threshold);
        let inliers: Vec<u32> = (0..points.len() as u32)
            .filter(|&i| residuals[i as usize] <= threshold)
            .collect();
        if inliers == fit.inliers {
            break;
        }
        fit = fit_plane_subset(points, inliers)?;
    }
    Ok(fit)
}
