//! Principal component analysis of small point sets: covariance and the 3x3 symmetric
//! eigen-decomposition shared by normals, plane fits and region growing.

use nalgebra::{Matrix3, Point3, SymmetricEigen, Vector3};

/// Mean and covariance (divided by n) of a point set, accumulated in f64 about a reference
/// point so far-from-origin coordinates keep their precision.
#[derive(Debug, Clone, Copy)]
pub struct Moments {
    /// Number of points.
    pub n: usize,
    /// Centroid.
    pub centroid: Point3<f64>,
    /// Covariance matrix.
    pub covariance: Matrix3<f64>,
}

impl Moments {
    /// Moments of the points yielded by `points`, centred on `reference` while summing.
    pub fn of<I>(reference: Point3<f32>, points: I) -> Self
    where
        I: IntoIterator<Item = Point3<f32>>,
    {
        let r = reference.cast::<f64>();
        let (mut n, mut s, mut ss) = (0usize, Vector3::<f64>::zeros(), Matrix3::<f64>::zeros());
        for p in points {
            let d = p.cast::<f64>() - r;
            n += 1;
            s += d;
            ss += d * d.transpose();
        }
        if n == 0 {
            return Self {
                n,
                centroid: r,
                covariance: Matrix3::zeros(),
            };
        }
        let mean = s / n as f64;
        let covariance = ss / n as f64 - mean * mean.transpose();
        Self {
            n,
            centroid: r + mean,
            covariance,
        }
    }
}

/// Eigenvalues in ascending order and the matching unit eigenvectors (columns).
#[derive(Debug, Clone, Copy)]
pub struct Eigen3 {
    /// λ0 <= λ1 <= λ2.
    pub values: [f64; 3],
    /// Eigenvector of λ0 (the plane normal of a planar set).
    pub smallest: Vector3<f64>,
}

impl Eigen3 {
    /// Surface variation λ0/(λ0+λ1+λ2): 0 on a plane, 1/3 for isotropic scatter.
    pub fn surface_variation(&self) -> f64 {
        let sum = self.values[0] + self.values[1] + self.values[2];
        if sum > 0.0 {
            self.values[0].max(0.0) / sum
        } else {
            f64::NAN
        }
    }
}

/// Eigen-decomposition of a symmetric 3x3 matrix: eigenvalues in closed form (trigonometric
/// method), the smallest eigenvector from the best-conditioned cross product of the rows of
/// `A - λ0 I`, with nalgebra's iterative solver as the fallback for near-repeated roots.
pub fn eigen_symmetric(a: &Matrix3<f64>) -> Eigen3 {
    let scale = a.abs().max();
    if !(scale > 0.0) || !scale.is_finite() {
        return Eigen3 {
            values: [0.0; 3],
            smallest: Vector3::new(f64::NAN, f64::NAN, f64::NAN),
        };
    }
    // Work on A / scale so thresholds are relative.
    let m = a / scale;
    let p1 = m[(0, 1)].powi(2) + m[(0, 2)].powi(2) + m[(1, 2)].powi(2);
    let q = m.trace() / 3.0;
    let p2 = (m[(0, 0)] - q).powi(2) + (m[(1, 1)] - q).powi(2) + (m[(2, 2)] - q).powi(2) + 2.0 * p1;
    let p = (p2 / 6.0).sqrt();
    let values = if p < 1e-12 {
        [q; 3]
    } else {
        let b = (m - Matrix3::identity() * q) / p;
        let r = (b.determinant() / 2.0).clamp(-1.0, 1.0);
        let phi = r.acos() / 3.0;
        let l2 = q + 2.0 * p * phi.cos();
        let l0 = q + 2.0 * p * (phi + 2.0 * std::f64::consts::FRAC_PI_3).cos();
        let l1 = 3.0 * q - l0 - l2;
        [l0, l1, l2]
    };
    let shifted = m - Matrix3::identity() * values[0];
    let (r0, r1, r2) = (
        shifted.row(0).transpose(),
        shifted.row(1).transpose(),
        shifted.row(2).transpose(),
    );
    let candidates = [r0.cross(&r1), r0.cross(&r2), r1.cross(&r2)];
    let best = candidates
        .iter()
        .max_by(|x, y| x.norm_squared().total_cmp(&y.norm_squared()))
        .copied()
        .unwrap_or_default();
    // A clean cross product needs λ0 well separated from λ1 (relative to the matrix scale).
    let smallest = if values[1] - values[0] > 1e-6 && best.norm_squared() > 1e-18 {
        best.normalize()
    } else {
        let eig = SymmetricEigen::new(m);
        let i = (0..3)
            .min_by(|&x, &y| eig.eigenvalues[x].total_cmp(&eig.eigenvalues[y]))
            .unwrap_or(0);
        eig.eigenvectors.column(i).into_owned()
    };
    Eigen3 {
        values: values.map(|v| v * scale),
        smallest,
    }
}
