//! Planes `n·x + d = 0` in f64 and their total-least-squares fits.

use nalgebra::{Matrix3, Point3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// An oriented plane `normal·x + d = 0` with a unit normal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Plane {
    /// Unit normal; for walls it points into the room.
    pub normal: Vector3<f64>,
    /// Offset: `normal·x + d` is the signed distance of `x` on the normal's side.
    pub d: f64,
}

impl Plane {
    /// The plane through `point` with `normal` (normalised here).
    pub fn from_point_normal(point: &Point3<f64>, normal: &Vector3<f64>) -> Self {
        let n = normal.normalize();
        Self {
            normal: n,
            d: -n.dot(&point.coords),
        }
    }

    /// Signed distance of `p` (positive on the normal's side).
    pub fn signed_distance(&self, p: &Point3<f64>) -> f64 {
        self.normal.dot(&p.coords) + self.d
    }

    /// The same plane with the normal reversed.
    pub fn flipped(&self) -> Self {
        Self {
            normal: -self.normal,
            d: -self.d,
        }
    }

    /// The orthogonal projection of `p` onto the plane.
    pub fn project(&self, p: &Point3<f64>) -> Point3<f64> {
        p - self.normal * self.signed_distance(p)
    }

    /// The plane moved by the rigid transform `t` (rotation + translation, 4x4 row-major
    /// semantics of nalgebra).
    pub fn transformed(&self, t: &nalgebra::Isometry3<f64>) -> Self {
        let n = t.rotation * self.normal;
        let p = t * Point3::from(-self.normal * self.d);
        Self::from_point_normal(&p, &n)
    }

    /// Angle between the two normals in degrees (orientation matters).
    pub fn angle_deg(&self, other: &Plane) -> f64 {
        self.normal
            .dot(&other.normal)
            .clamp(-1.0, 1.0)
            .acos()
            .to_degrees()
    }
}

/// The point where three planes meet, or `None` when they are (nearly) dependent.
pub fn intersect_three(a: &Plane, b: &Plane, c: &Plane) -> Option<Point3<f64>> {
    let m = Matrix3::from_rows(&[
        a.normal.transpose(),
        b.normal.transpose(),
        c.normal.transpose(),
    ]);
    if m.determinant().abs() < 1e-6 {
        return None;
    }
    let rhs = Vector3::new(-a.d, -b.d, -c.d);
    m.lu().solve(&rhs).map(Point3::from)
}

/// Running first and second moments of a point set, about a fixed reference point so that
/// f64 sums of metre-scale coordinates keep sub-micrometre precision.
#[derive(Debug, Clone, Copy)]
pub struct Moments {
    reference: Vector3<f64>,
    count: f64,
    sum: Vector3<f64>,
    sum_sq: Matrix3<f64>,
}

impl Moments {
    /// Empty moments about `reference` (choose a point near the data).
    pub fn new(reference: Vector3<f64>) -> Self {
        Self {
            reference,
            count: 0.0,
            sum: Vector3::zeros(),
            sum_sq: Matrix3::zeros(),
        }
    }

    /// Adds one point with weight 1.
    pub fn add(&mut self, p: &Vector3<f64>) {
        let q = p - self.reference;
        self.count += 1.0;
        self.sum += q;
        self.sum_sq += q * q.transpose();
    }

    /// Merges moments taken about the same reference.
    pub fn merge(mut self, other: &Moments) -> Self {
        self.count += other.count;
        self.sum += other.sum;
        self.sum_sq += other.sum_sq;
        self
    }

    /// Number of points added.
    pub fn count(&self) -> usize {
        self.count as usize
    }

    /// The total-least-squares plane: normal = eigenvector of the smallest covariance
    /// eigenvalue. `None` for fewer than 3 points or a degenerate (collinear) set.
    pub fn fit(&self) -> Option<PlaneFit> {
        if self.count < 3.0 {
            return None;
        }
        let mean = self.sum / self.count;
        let cov = self.sum_sq / self.count - mean * mean.transpose();
        let eig = cov.symmetric_eigen();
        let mut order = [0usize, 1, 2];
        order.sort_by(|&i, &j| eig.eigenvalues[i].total_cmp(&eig.eigenvalues[j]));
        let (l0, l1) = (
            eig.eigenvalues[order[0]].max(0.0),
            eig.eigenvalues[order[1]].max(0.0),
        );
        if l1 <= 1e-18 {
            return None;
        }
        let normal = eig.eigenvectors.column(order[0]).into_owned().normalize();
        let centroid = Point3::from(mean + self.reference);
        Some(PlaneFit {
            plane: Plane::from_point_normal(&centroid, &normal),
            centroid,
            rms: l0.sqrt(),
            count: self.count as usize,
        })
    }
}

/// A fitted plane with its support.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PlaneFit {
    /// The plane (normal orientation arbitrary until oriented by the caller).
    pub plane: Plane,
    /// Centroid of the points.
    pub centroid: Point3<f64>,
    /// Root mean square distance of the points from the plane (metres).
    pub rms: f64,
    /// Number of points.
    pub count: usize,
}

/// Total-least-squares plane through `points`.
pub fn fit_plane<'a>(points: impl IntoIterator<Item = &'a Point3<f64>>) -> Option<PlaneFit> {
    let mut iter = points.into_iter().peekable();
    let reference = iter.peek().map(|p| p.coords).unwrap_or_else(Vector3::zeros);
    let mut m = Moments::new(reference);
    for p in iter {
        m.add(&p.coords);
    }
    m.fit()
}

/// Chunk of a subset whose moments are summed sequentially; chunks are merged in order, so
/// sums do not depend on the thread count, and a subset of one chunk gets the plain
/// sequential sum.
const MOMENT_CHUNK: usize = 1 << 15;

/// Moments of `points[subset[p]]` for the positions `p` where `take(p)` holds, about the
/// first such point, summed per fixed chunk of positions in parallel and merged in chunk order.
fn subset_moments(
    points: &[Point3<f32>],
    subset: &[u32],
    take: impl Fn(usize) -> bool + Sync,
) -> Moments {
    let at = |p: usize| points[subset[p] as usize].coords.cast::<f64>();
    let reference = (0..subset.len())
        .into_par_iter()
        .find_first(|&p| take(p))
        .map_or_else(Vector3::zeros, at);
    let parts: Vec<Moments> = (0..subset.len().div_ceil(MOMENT_CHUNK))
        .into_par_iter()
        .map(|c| {
            let mut m = Moments::new(reference);
            for p in c * MOMENT_CHUNK..((c + 1) * MOMENT_CHUNK).min(subset.len()) {
                if take(p) {
                    m.add(&at(p));
                }
            }
            m
        })
        .collect();
    parts
        .iter()
        .fold(Moments::new(reference), |a, b| a.merge(b))
}

/// The `rank`-th smallest (0-based) of the non-negative values `values[p]` with `take(p)`,
/// exactly what `select_nth_unstable` on them would give: a parallel histogram of the values'
/// top bits (the bits of a non-negative f64 order as the value) finds the bucket holding it,
/// then only that bucket is selected in. `None` when fewer values are taken.
fn nth_smallest(values: &[f64], take: impl Fn(usize) -> bool + Sync, rank: usize) -> Option<f64> {
    // Exponent and the top 5 mantissa bits: 32 buckets per binade.
    const SHIFT: u32 = 47;
    const BUCKETS: usize = 1 << (63 - SHIFT);
    let bucket = |v: f64| (v.to_bits() >> SHIFT) as usize & (BUCKETS - 1);
    let counts = (0..values.len())
        .into_par_iter()
        .with_min_len(1 << 18)
        .fold(
            || vec![0u32; BUCKETS],
            |mut h, p| {
                if take(p) {
                    h[bucket(values[p])] += 1;
                }
                h
            },
        )
        .reduce(
            || vec![0u32; BUCKETS],
            |mut a, b| {
                a.iter_mut().zip(b).for_each(|(x, y)| *x += y);
                a
            },
        );
    let mut below = 0usize;
    let (b, below) = counts.iter().enumerate().find_map(|(b, &c)| {
        let c = c as usize;
        if rank < below + c {
            Some((b, below))
        } else {
            below += c;
            None
        }
    })?;
    let mut inside: Vec<f64> = (0..values.len())
        .into_par_iter()
        .filter(|&p| take(p) && bucket(values[p]) == b)
        .map(|p| values[p])
        .collect();
    Some(
        *inside
            .select_nth_unstable_by(rank - below, f64::total_cmp)
            .1,
    )
}

/// Robust total-least-squares fit of the points `points[i]`, `i` in `subset` (computed in
/// f64): fits, drops points farther than `k_sigma` times the robust residual scale (at least
/// `min_band`), refits; a few rounds. Returns the fit and the inliers kept (a subsequence of
/// `subset`). Parallel inside (one residual pass per round, an exact histogram median), so
/// one plane of millions of points does not hold up the rest.
pub fn fit_plane_robust(
    points: &[Point3<f32>],
    subset: &[u32],
    k_sigma: f64,
    min_band: f64,
    rounds: usize,
) -> Option<(PlaneFit, Vec<u32>)> {
    // Which positions of `subset` are kept, and how many.
    let mut keep = vec![true; subset.len()];
    let mut kept = subset.len();
    let mut fit = subset_moments(points, subset, |_| true).fit()?;
    for _ in 0..rounds {
        if kept == 0 {
            return None;
        }
        let residual: Vec<f64> = subset
            .par_iter()
            .map(|&i| fit.plane.signed_distance(&points[i as usize].cast()).abs())
            .collect();
        let median = nth_smallest(&residual, |p| keep[p], kept / 2)?;
        // 1.4826 * MAD of a zero-centred residual is the Gaussian sigma.
        let band = (k_sigma * 1.4826 * median).max(min_band);
        let next: Vec<bool> = residual.par_iter().map(|&r| r <= band).collect();
        let next_kept = next.par_iter().filter(|&&k| k).count();
        if next == keep {
            // The same points again: the refit would be this fit.
            break;
        }
        let refit = subset_moments(points, subset, |p| next[p]).fit()?;
        let stable = next_kept == kept;
        (keep, kept) = (next, next_kept);
        fit = refit;
        if stable {
            break;
        }
    }
    let inliers = subset
        .par_iter()
        .zip(&keep)
        .filter(|(_, &k)| k)
        .map(|(&i, _)| i)
        .collect();
    Some((fit, inliers))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tls_recovers_a_tilted_plane() {
        let n = Vector3::new(0.3, -0.2, 0.93).normalize();
        let plane = Plane { normal: n, d: -1.7 };
        let u = n.cross(&Vector3::x()).normalize();
        let v = n.cross(&u);
        let origin = Point3::from(-n * plane.d);
        let pts: Vec<Point3<f64>> = (0..400)
            .map(|i| {
                let a = (i % 20) as f64 * 0.1;
                let b = (i / 20) as f64 * 0.1;
                origin + u * a + v * b
            })
            .collect();
        let fit = fit_plane(&pts).unwrap();
        let sign = fit.plane.normal.dot(&n).signum();
        assert!((fit.plane.normal * sign - n).norm() < 1e-9);
        assert!((fit.plane.d * sign - plane.d).abs() < 1e-9);
        // rms is the square root of the smallest covariance eigenvalue, which f64 carries
        // only to about eps * largest eigenvalue (0.33 m² here): on exact points it comes
        // out near sqrt(2e-16 * 0.33) = 1e-8 m, not zero. Normal and offset are exact.
        assert!(fit.rms < 1e-7, "rms {} on exact points", fit.rms);
        // Points alternately 0.5 mm either side: rms is exactly 0.5 mm.
        let off: Vec<Point3<f64>> = pts
            .iter()
            .enumerate()
            .map(|(i, p)| p + n * if (i + i / 20) % 2 == 0 { 5e-4 } else { -5e-4 })
            .collect();
        let fit = fit_plane(&off).unwrap();
        assert!((fit.rms - 5e-4).abs() < 1e-9, "rms {}", fit.rms);
        assert!((fit.plane.normal * fit.plane.normal.dot(&n).signum() - n).norm() < 1e-9);
    }

    #[test]
    fn robust_fit_ignores_outliers() {
        let mut pts: Vec<Point3<f64>> = (0..900)
            .map(|i| Point3::new((i % 30) as f64 * 0.05, (i / 30) as f64 * 0.05, 2.0))
            .collect();
        pts.extend((0..50).map(|i| Point3::new(i as f64 * 0.02, 0.5, 2.3)));
        let pts: Vec<Point3<f32>> = pts.iter().map(|p| p.cast()).collect();
        let all: Vec<u32> = (0..pts.len() as u32).collect();
        let (fit, keep) = fit_plane_robust(&pts, &all, 3.0, 0.005, 5).unwrap();
        assert_eq!(keep, (0..900).collect::<Vec<u32>>());
        assert!((fit.plane.normal.z.abs() - 1.0).abs() < 1e-12);
        assert!((fit.centroid.z - 2.0).abs() < 1e-12);
    }

    #[test]
    fn histogram_median_is_the_selected_element() {
        let values: Vec<f64> = (0..300_000u64)
            .map(|i| ((i * 2_654_435_761) % 1_000_003) as f64 * 1e-9 + (i % 7) as f64 * 1e-3)
            .collect();
        let take = |p: usize| !p.is_multiple_of(3);
        let mut taken: Vec<f64> = (0..values.len())
            .filter(|&p| take(p))
            .map(|p| values[p])
            .collect();
        for rank in [0, 1, taken.len() / 2, taken.len() - 1] {
            let want = *taken.select_nth_unstable_by(rank, f64::total_cmp).1;
            assert_eq!(nth_smallest(&values, take, rank), Some(want), "rank {rank}");
        }
        assert_eq!(nth_smallest(&values, take, taken.len()), None);
    }

    #[test]
    fn three_planes_meet_at_a_corner() {
        let a = Plane {
            normal: Vector3::x(),
            d: -1.0,
        };
        let b = Plane {
            normal: Vector3::y(),
            d: -2.0,
        };
        let c = Plane {
            normal: Vector3::z(),
            d: -3.0,
        };
        let p = intersect_three(&a, &b, &c).unwrap();
        assert!((p - Point3::new(1.0, 2.0, 3.0)).norm() < 1e-12);
        assert!(intersect_three(&a, &a, &c).is_none());
    }
}
