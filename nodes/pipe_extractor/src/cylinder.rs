//! Cylinder fitting for one segment: normal-based two-point RANSAC hypotheses scored by MSAC,
//! then least-squares refinement of the *unsquared* geometric residual `|axis distance| - r`.
//!
//! Why not PCL's `SACMODEL_CYLINDER` as is:
//! - the axis comes from `n1 × n2` of the two sampled normals (PCL #6342: degenerate axes
//!   from point sampling);
//! - refinement minimises `Σ (d_i - r)²`, not `Σ (d_i² - r²)²`, which biases the radius to
//!   `√(r² + σ²)` (PCL #6338), and the radius is kept positive and inside its bounds (PCL #5633);
//! - a fixed radius (a catalogue size) can be imposed, then only the axis is fitted (PCL #3002).

use crate::model::Cylinder;
use nalgebra::{Matrix4, Matrix5, Point3, Unit, Vector3, Vector4, Vector5};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};

/// Parameters of the cylinder RANSAC.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct RansacParams {
    /// Smallest accepted radius (m).
    pub min_radius: f64,
    /// Largest accepted radius (m).
    pub max_radius: f64,
    /// Inlier distance to the surface (m).
    pub tolerance: f64,
    /// Largest angle between a point normal and the cylinder's radial direction (degrees).
    pub normal_angle_deg: f64,
    /// Upper bound on hypotheses per cylinder.
    pub max_iterations: usize,
    /// Probability of drawing at least one all-inlier sample (adaptive stopping).
    pub confidence: f64,
    /// Smallest inlier count of an accepted cylinder.
    pub min_inliers: usize,
    /// Fixed radius (m): only the axis is estimated (catalogue size known).
    pub fixed_radius: Option<f64>,
    /// Points scored per hypothesis (a random subset; all inliers are used for refinement).
    pub score_sample: usize,
    /// Random seed: the same input gives the same result.
    pub seed: u64,
    /// Fits whose inlier normals crowd into two narrow angle windows more than this fraction
    /// are flat faces touched by a cylinder (wall-floor corners, beam and tray edges), not
    /// pipes; see [`concentrations`]. 1.0 disables the test.
    pub max_normal_concentration: f64,
    /// Half-width of those windows (degrees), a little above the normal-estimation noise.
    pub concentration_window_deg: f64,
    /// Fits whose inlier normals crowd into two such windows by more than this fraction above
    /// what the inliers' positions around the axis explain are faces too: a pipe's normals
    /// follow the points around the arc, a face's normals stay put while its points spread.
    /// This catches cylinders tucked into concave corners (wall-ceiling, beam-slab) whose face
    /// normals scatter by several degrees (oblique views, range noise), which dilutes the
    /// absolute concentration below `max_normal_concentration`; see
    /// [`concentrations`]. 1.0 disables the test.
    pub max_normal_excess: f64,
}

impl Default for RansacParams {
    fn default() -> Self {
        Self {
            min_radius: 0.008,
            max_radius: 0.35,
            tolerance: 0.006,
            normal_angle_deg: 25.0,
            max_iterations: 400,
            confidence: 0.999,
            min_inliers: 60,
            fixed_radius: None,
            score_sample: 1500,
            seed: 7,
            max_normal_concentration: 0.6,
            concentration_window_deg: 3.0,
            max_normal_excess: 0.25,
        }
    }
}

/// A fitted cylinder and the indices (into the input slice) of its inliers.
#[derive(Debug, Clone)]
pub struct CylinderFit {
    /// The refined cylinder.
    pub cylinder: Cylinder,
    /// Inlier indices.
    pub inliers: Vec<usize>,
    /// RMS of the unsquared surface residuals over the inliers (m).
    pub rms: f64,
}

/// The cylinder through two oriented points: axis `n1 × n2`, centre where the normal lines
/// meet in the plane perpendicular to the axis. `None` when degenerate.
pub fn cylinder_from_two_points(
    p1: &Point3<f64>,
    n1: &Vector3<f64>,
    p2: &Point3<f64>,
    n2: &Vector3<f64>,
) -> Option<Cylinder> {
    let axis = Unit::try_new(n1.cross(n2), 0.05)?; // normals < ~3° apart: axis undetermined
                                                   // Closest points of the lines p1 + s n1 and p2 + t n2; their projections coincide.
    let w0 = p1 - p2;
    let (a, b, c) = (n1.dot(n1), n1.dot(n2), n2.dot(n2));
    let (d, e) = (n1.dot(&w0), n2.dot(&w0));
    let den = a * c - b * b;
    if den.abs() < 1e-12 {
        return None;
    }
    let s = (b * e - c * d) / den;
    let center = p1 + n1 * s;
    let cyl = Cylinder {
        point: center,
        axis,
        radius: 0.0,
    };
    let r = 0.5 * (cyl.axis_distance(p1) + cyl.axis_distance(p2));
    Some(Cylinder { radius: r, ..cyl })
}

fn residual_ok(
    cyl: &Cylinder,
    p: &Point3<f64>,
    n: &Vector3<f64>,
    tol: f64,
    cos_normal: f64,
) -> Option<f64> {
    let q = p - cyl.point;
    let radial = q - cyl.axis.into_inner() * q.dot(&cyl.axis);
    let d = radial.norm();
    let res = d - cyl.radius;
    if res.abs() > tol || d < 1e-12 {
        return None;
    }
    // Normals may point in or out (unoriented estimation): compare the absolute cosine.
    if (radial.dot(n) / d).abs() < cos_normal {
        return None;
    }
    Some(res)
}

/// Validates RANSAC parameters; returns a message naming the bad one.
pub fn check_params(p: &RansacParams) -> Result<(), String> {
    let pos = |name: &str, v: f64| {
        if v.is_finite() && v > 0.0 {
            Ok(())
        } else {
            Err(format!("{name} = {v} must be a positive finite number"))
        }
    };
    pos("min_radius", p.min_radius)?;
    pos("max_radius", p.max_radius)?;
    pos("tolerance", p.tolerance)?;
    if p.min_radius >= p.max_radius {
        return Err(format!(
            "min_radius {} must be below max_radius {}",
            p.min_radius, p.max_radius
        ));
    }
    if !(p.normal_angle_deg > 0.0 && p.normal_angle_deg <= 90.0) {
        return Err(format!(
            "normal_angle_deg = {} must be in (0, 90]",
            p.normal_angle_deg
        ));
    }
    if !(p.confidence > 0.0 && p.confidence < 1.0) {
        return Err(format!("confidence = {} must be in (0, 1)", p.confidence));
    }
    if p.max_iterations == 0 || p.score_sample < 10 || p.min_inliers < 5 {
        return Err("max_iterations must be > 0, score_sample >= 10, min_inliers >= 5".into());
    }
    if let Some(r) = p.fixed_radius {
        pos("fixed_radius", r)?;
    }
    if !(p.max_normal_concentration > 0.0 && p.max_normal_concentration <= 1.0) {
        return Err(format!(
            "max_normal_concentration = {} must be in (0, 1]",
            p.max_normal_concentration
        ));
    }
    if !(p.max_normal_excess > 0.0 && p.max_normal_excess <= 1.0) {
        return Err(format!(
            "max_normal_excess = {} must be in (0, 1]",
            p.max_normal_excess
        ));
    }
    if !(p.concentration_window_deg >= 0.5 && p.concentration_window_deg <= 45.0) {
        return Err(format!(
            "concentration_window_deg = {} must be in [0.5, 45]",
            p.concentration_window_deg
        ));
    }
    Ok(())
}

/// Finds the best-supported cylinder among `points` with unit `normals` (same length).
/// Returns `None` when no hypothesis reaches `min_inliers` after refinement.
pub fn fit_cylinder(
    points: &[Point3<f64>],
    normals: &[Vector3<f64>],
    p: &RansacParams,
    rng: &mut ChaCha8Rng,
) -> Option<CylinderFit> {
    let n = points.len();
    if n < p.min_inliers.max(2) || normals.len() != n {
        return None;
    }
    let cos_normal = p.normal_angle_deg.to_radians().cos();
    let sample: Vec<usize> = if n <= p.score_sample {
        (0..n).collect()
    } else {
        (0..p.score_sample).map(|_| rng.gen_range(0..n)).collect()
    };
    let tol2 = p.tolerance * p.tolerance;
    let mut best: Option<(f64, Cylinder, usize)> = None;
    let mut needed = p.max_iterations;
    let mut it = 0;
    while it < needed.min(p.max_iterations) {
        it += 1;
        let i = rng.gen_range(0..n);
        let j = rng.gen_range(0..n);
        if i == j {
            continue;
        }
        let Some(mut cyl) =
            cylinder_from_two_points(&points[i], &normals[i], &points[j], &normals[j])
        else {
            continue;
        };
        if let Some(r) = p.fixed_radius {
            cyl.radius = r;
        }
        if !(cyl.radius >= p.min_radius && cyl.radius <= p.max_radius) {
            continue;
        }
        // MSAC: truncated quadratic cost, outliers pay the full tolerance.
        let mut cost = 0.0;
        let mut count = 0usize;
        for &k in &sample {
            match residual_ok(&cyl, &points[k], &normals[k], p.tolerance, cos_normal) {
                Some(r) => {
                    cost += r * r;
                    count += 1;
                }
                None => cost += tol2,
            }
        }
        if best.as_ref().is_none_or(|b| cost < b.0) {
            best = Some((cost, cyl, count));
            let w = (count as f64 / sample.len() as f64).clamp(1e-6, 1.0 - 1e-9);
            let est = ((1.0 - p.confidence).ln() / (1.0 - w * w).ln()).ceil();
            needed = if est.is_finite() {
                (est as usize).max(20)
            } else {
                p.max_iterations
            };
        }
    }
    let (_, cyl, _) = best?;
    refine(points, normals, cyl, p)
}

fn collect_inliers(
    points: &[Point3<f64>],
    normals: &[Vector3<f64>],
    cyl: &Cylinder,
    tol: f64,
    cos_normal: f64,
) -> Vec<usize> {
    (0..points.len())
        .filter(|&k| residual_ok(cyl, &points[k], &normals[k], tol, cos_normal).is_some())
        .collect()
}

/// Least-squares refinement (Levenberg-Marquardt on the unsquared residual), alternating with
/// re-selection of inliers. Free parameters: axis point (2), axis direction (2), radius (1,
/// unless fixed).
pub fn refine(
    points: &[Point3<f64>],
    normals: &[Vector3<f64>],
    mut cyl: Cylinder,
    p: &RansacParams,
) -> Option<CylinderFit> {
    let cos_normal = p.normal_angle_deg.to_radians().cos();
    let mut inliers = collect_inliers(points, normals, &cyl, p.tolerance, cos_normal);
    for _round in 0..4 {
        if inliers.len() < p.min_inliers {
            return None;
        }
        cyl = gauss_newton(points, &inliers, cyl, p.fixed_radius)?;
        if !(cyl.radius >= p.min_radius && cyl.radius <= p.max_radius) {
            return None;
        }
        let next = collect_inliers(points, normals, &cyl, p.tolerance, cos_normal);
        let same = next == inliers;
        inliers = next;
        if same {
            break;
        }
    }
    if inliers.len() < p.min_inliers {
        return None;
    }
    let rms = (inliers
        .iter()
        .map(|&k| cyl.surface_distance(&points[k]).powi(2))
        .sum::<f64>()
        / inliers.len() as f64)
        .sqrt();
    Some(CylinderFit {
        cylinder: cyl,
        inliers,
        rms,
    })
}

/// Concentrations of the inliers around the axis: (normals, positions).
///
/// Normals: the fraction of the inliers whose normals fall into the two densest windows of
/// `window_deg` half-width in the angle the normal makes around the axis. A pipe's normals
/// turn evenly over the seen arc, so any two narrow windows hold few of them; flat faces that
/// a cylinder only touches keep one normal each, so one or two windows hold nearly all points.
///
/// Positions: the same fraction for the inliers' positions around the axis, i.e. what the
/// normals' concentration would be if every normal pointed exactly radially. A pipe seen
/// over a narrow arc has both high; a face touched by the cylinder has its normals far more
/// concentrated than its positions.
pub fn concentrations(
    cyl: &Cylinder,
    points: &[Point3<f64>],
    normals: &[Vector3<f64>],
    inliers: &[usize],
    window_deg: f64,
) -> (f64, f64) {
    let (e1, e2) = perpendicular_basis(&cyl.axis);
    let of_normals = two_window_fraction(
        inliers.iter().filter_map(|&k| {
            let radial = radial_of(cyl, &points[k]);
            // Unoriented normals: flip to the radial side before taking the angle.
            let nk = if normals[k].dot(&radial) < 0.0 {
                -normals[k]
            } else {
                normals[k]
            };
            angle_around(&nk, &e1, &e2)
        }),
        window_deg,
    );
    let of_positions = two_window_fraction(
        inliers
            .iter()
            .filter_map(|&k| angle_around(&radial_of(cyl, &points[k]), &e1, &e2)),
        window_deg,
    );
    (of_normals, of_positions)
}

fn radial_of(cyl: &Cylinder, p: &Point3<f64>) -> Vector3<f64> {
    let q = p - cyl.point;
    q - cyl.axis.into_inner() * q.dot(&cyl.axis)
}

/// Angle (degrees, [0, 360)) of `v` in the plane spanned by `e1`, `e2`; None for a zero
/// projection.
fn angle_around(v: &Vector3<f64>, e1: &Vector3<f64>, e2: &Vector3<f64>) -> Option<f64> {
    let (x, y) = (v.dot(e1), v.dot(e2));
    (x != 0.0 || y != 0.0).then(|| y.atan2(x).to_degrees().rem_euclid(360.0))
}

/// Fraction of `angles` (degrees) in the two densest windows of `window_deg` half-width
/// (1.0 for no angles).
fn two_window_fraction(angles: impl Iterator<Item = f64>, window_deg: f64) -> f64 {
    const BINS: usize = 360;
    let mut hist = [0usize; BINS];
    let mut n = 0usize;
    for deg in angles {
        hist[(deg as usize).min(BINS - 1)] += 1;
        n += 1;
    }
    if n == 0 {
        return 1.0;
    }
    let w = window_deg.round().max(0.0) as usize;
    let mut taken = 0usize;
    for _ in 0..2 {
        let window = |c: usize, h: &[usize; BINS]| {
            (0..=2 * w)
                .map(|d| h[(c + BINS * 2 + d - w) % BINS])
                .sum::<usize>()
        };
        let Some(best) = (0..BINS).max_by_key(|&c| window(c, &hist)) else {
            break;
        };
        taken += window(best, &hist);
        for d in 0..=2 * w {
            hist[(best + BINS * 2 + d - w) % BINS] = 0;
        }
    }
    taken as f64 / n as f64
}

/// Is this fit a flat face (or two) that the cylinder only touches, not a pipe? Normals too
/// concentrated in absolute terms, or much more concentrated than the positions explain.
pub fn is_face(
    cyl: &Cylinder,
    points: &[Point3<f64>],
    normals: &[Vector3<f64>],
    inliers: &[usize],
    p: &RansacParams,
) -> bool {
    if p.max_normal_concentration >= 1.0 && p.max_normal_excess >= 1.0 {
        return false;
    }
    let (nc, pc) = concentrations(cyl, points, normals, inliers, p.concentration_window_deg);
    nc > p.max_normal_concentration || (p.max_normal_excess < 1.0 && nc - pc > p.max_normal_excess)
}

/// Orthonormal pair perpendicular to `a`.
pub fn perpendicular_basis(a: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let helper = if a.x.abs() < 0.6 {
        Vector3::x()
    } else {
        Vector3::y()
    };
    let e1 = a.cross(&helper).normalize();
    let e2 = a.cross(&e1);
    (e1, e2)
}

fn gauss_newton(
    points: &[Point3<f64>],
    idx: &[usize],
    mut cyl: Cylinder,
    fixed_radius: Option<f64>,
) -> Option<Cylinder> {
    // Re-centre the axis point at the inlier centroid's projection: keeps q·a small.
    let centroid = idx
        .iter()
        .fold(Vector3::zeros(), |acc, &k| acc + points[k].coords)
        / idx.len() as f64;
    cyl.point = cyl.at(cyl.axial(&Point3::from(centroid)));
    let cost = |c: &Cylinder| {
        idx.iter()
            .map(|&k| c.surface_distance(&points[k]).powi(2))
            .sum::<f64>()
    };
    let mut lambda = 1e-3;
    let mut current = cost(&cyl);
    for _ in 0..30 {
        let a = cyl.axis.into_inner();
        let (e1, e2) = perpendicular_basis(&a);
        // J^T J and J^T f for parameters (s, t, u, v, r).
        let mut jtj = Matrix5::<f64>::zeros();
        let mut jtf = Vector5::<f64>::zeros();
        for &k in idx {
            let q = points[k] - cyl.point;
            let qa = q.dot(&a);
            let w = q - a * qa;
            let d = w.norm();
            if d < 1e-12 {
                continue;
            }
            let rho = w / d;
            let f = d - cyl.radius;
            let (r1, r2) = (rho.dot(&e1), rho.dot(&e2));
            let j = Vector5::new(-r1, -r2, -qa * r1, -qa * r2, -1.0);
            jtj += j * j.transpose();
            jtf += j * f;
        }
        let step = if fixed_radius.is_some() {
            let m4: Matrix4<f64> = jtj.fixed_view::<4, 4>(0, 0).into_owned();
            let g4: Vector4<f64> = jtf.fixed_rows::<4>(0).into_owned();
            let damped =
                m4 + Matrix4::from_diagonal(&m4.diagonal()) * lambda + Matrix4::identity() * 1e-12;
            let s = damped.lu().solve(&(-g4))?;
            Vector5::new(s[0], s[1], s[2], s[3], 0.0)
        } else {
            let damped = jtj
                + Matrix5::from_diagonal(&jtj.diagonal()) * lambda
                + Matrix5::identity() * 1e-12;
            damped.lu().solve(&(-jtf))?
        };
        let new_axis = Unit::new_normalize(a + e1 * step[2] + e2 * step[3]);
        let candidate = Cylinder {
            point: cyl.point + e1 * step[0] + e2 * step[1],
            axis: new_axis,
            radius: (cyl.radius + step[4]).abs(),
        };
        let c = cost(&candidate);
        if c <= current {
            let converged = (current - c) <= 1e-12 * current.max(1e-30) || step.norm() < 1e-10;
            cyl = candidate;
            current = c;
            lambda = (lambda * 0.3).max(1e-9);
            if converged {
                break;
            }
        } else {
            lambda *= 10.0;
            if lambda > 1e6 {
                break;
            }
        }
    }
    if let Some(r) = fixed_radius {
        cyl.radius = r;
    }
    cyl.radius.is_finite().then_some(cyl)
}

/// Repeatedly extracts cylinders from one segment, removing the inliers each time, until no
/// more cylinder with `min_inliers` support is found. Fits that fail the flat-face test
/// ([`concentrations`] above `max_normal_concentration`) are not returned, but their
/// inliers are removed too (they are explained, as faces), so the search goes on past them. Deterministic for a given `p.seed` and
/// `segment_key` (so tiles processed in parallel give the same result as sequentially).
pub fn extract_cylinders(
    points: &[Point3<f64>],
    normals: &[Vector3<f64>],
    p: &RansacParams,
    segment_key: u64,
    max_cylinders: usize,
) -> Vec<CylinderFit> {
    let mut rng =
        ChaCha8Rng::seed_from_u64(p.seed ^ segment_key.wrapping_mul(0x9E37_79B9_7F4A_7C15));
    let mut remaining: Vec<usize> = (0..points.len()).collect();
    let mut out = Vec::new();
    let mut failures = 0;
    let mut rejected = 0;
    while remaining.len() >= p.min_inliers && out.len() + rejected < max_cylinders && failures < 2 {
        let pts: Vec<Point3<f64>> = remaining.iter().map(|&i| points[i]).collect();
        let nrm: Vec<Vector3<f64>> = remaining.iter().map(|&i| normals[i]).collect();
        match fit_cylinder(&pts, &nrm, p, &mut rng) {
            Some(mut fit) => {
                failures = 0;
                let face = is_face(&fit.cylinder, &pts, &nrm, &fit.inliers, p);
                let mut taken = vec![false; pts.len()];
                for &k in &fit.inliers {
                    taken[k] = true;
                }
                fit.inliers = fit.inliers.iter().map(|&k| remaining[k]).collect();
                remaining = remaining
                    .iter()
                    .zip(&taken)
                    .filter(|(_, t)| !**t)
                    .map(|(i, _)| *i)
                    .collect();
                if face {
                    rejected += 1;
                } else {
                    out.push(fit);
                }
            }
            None => failures += 1,
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand_distr::{Distribution, Normal};

    /// Points on a partial cylinder surface with Gaussian radial noise and exact normals.
    fn synthetic(
        r: f64,
        sigma: f64,
        n: usize,
        arc: f64,
        seed: u64,
    ) -> (Vec<Point3<f64>>, Vec<Vector3<f64>>, Cylinder) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let axis = Unit::new_normalize(Vector3::new(0.3, -0.2, 1.0));
        let truth = Cylinder {
            point: Point3::new(1.0, 2.0, 0.5),
            axis,
            radius: r,
        };
        let (e1, e2) = perpendicular_basis(&axis);
        let noise = Normal::new(0.0, sigma).unwrap();
        let mut pts = Vec::new();
        let mut nrm = Vec::new();
        for _ in 0..n {
            let th: f64 = rng.gen_range(0.0..arc);
            let t: f64 = rng.gen_range(-1.0..1.0);
            let radial = e1 * th.cos() + e2 * th.sin();
            pts.push(truth.point + axis.into_inner() * t + radial * (r + noise.sample(&mut rng)));
            nrm.push(radial);
        }
        (pts, nrm, truth)
    }

    #[test]
    fn two_point_hypothesis_is_exact_on_clean_points() {
        let (pts, nrm, truth) = synthetic(0.05, 0.0, 2, std::f64::consts::PI, 1);
        let c = cylinder_from_two_points(&pts[0], &nrm[0], &pts[1], &nrm[1]).unwrap();
        assert!((c.radius - 0.05).abs() < 1e-9);
        assert!(c.axis.dot(&truth.axis).abs() > 1.0 - 1e-9);
        assert!(truth.axis_distance(&c.point) < 1e-9);
    }

    #[test]
    fn radius_is_unbiased_with_noise_on_a_half_visible_pipe() {
        // σ = 2 mm on a 25 mm pipe: squared residuals would give √(r²+σ²) and worse on a half arc.
        let (pts, nrm, truth) = synthetic(0.025, 0.002, 4000, std::f64::consts::PI, 2);
        let p = RansacParams::default();
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        let fit = fit_cylinder(&pts, &nrm, &p, &mut rng).unwrap();
        assert!(
            (fit.cylinder.radius - truth.radius).abs() < 0.0008,
            "radius {}",
            fit.cylinder.radius
        );
        assert!(fit.cylinder.axis.dot(&truth.axis).abs() > (1.0f64).to_radians().cos());
        assert!(fit.inliers.len() > 3600);
        assert!((fit.rms - 0.002).abs() < 0.0006, "rms {}", fit.rms);
    }

    #[test]
    fn fixed_radius_keeps_the_catalogue_size() {
        let (pts, nrm, truth) = synthetic(0.0571, 0.0015, 3000, 4.0, 4);
        let p = RansacParams {
            fixed_radius: Some(0.0571),
            ..Default::default()
        };
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let fit = fit_cylinder(&pts, &nrm, &p, &mut rng).unwrap();
        assert_eq!(fit.cylinder.radius, 0.0571);
        assert!(truth.axis_distance(&fit.cylinder.point) < 0.002);
    }

    #[test]
    fn a_plane_is_not_a_cylinder() {
        let mut rng = ChaCha8Rng::seed_from_u64(6);
        let pts: Vec<Point3<f64>> = (0..3000)
            .map(|_| Point3::new(rng.gen_range(0.0..2.0), rng.gen_range(0.0..2.0), 0.0))
            .collect();
        let nrm = vec![Vector3::z(); pts.len()];
        assert!(fit_cylinder(&pts, &nrm, &RansacParams::default(), &mut rng).is_none());
    }

    #[test]
    fn two_pipes_in_one_segment_are_both_found() {
        let (mut pts, mut nrm, _) = synthetic(0.03, 0.001, 2000, 3.5, 7);
        let (p2, n2, _) = synthetic(0.08, 0.001, 3000, 3.5, 8);
        pts.extend(p2.iter().map(|p| p + Vector3::new(0.5, 0.0, 0.0)));
        nrm.extend(n2);
        let fits = extract_cylinders(&pts, &nrm, &RansacParams::default(), 1, 10);
        let mut radii: Vec<f64> = fits.iter().map(|f| f.cylinder.radius).collect();
        radii.sort_by(f64::total_cmp);
        assert_eq!(radii.len(), 2, "{radii:?}");
        assert!(
            (radii[0] - 0.03).abs() < 0.001 && (radii[1] - 0.08).abs() < 0.001,
            "{radii:?}"
        );
    }

    fn face_tests_off() -> RansacParams {
        RansacParams {
            max_normal_concentration: 1.0,
            max_normal_excess: 1.0,
            ..Default::default()
        }
    }

    /// A wall-floor corner (two faces at 90°, normals with 1° noise) sampled densely.
    fn corner(seed: u64) -> (Vec<Point3<f64>>, Vec<Vector3<f64>>) {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let noise = Normal::new(0.0, 1f64.to_radians()).unwrap();
        let mut pts = Vec::new();
        let mut nrm = Vec::new();
        for _ in 0..6000 {
            let (x, u) = (rng.gen_range(0.0..2.0), rng.gen_range(0.0..0.4));
            let jitter = Vector3::new(
                noise.sample(&mut rng),
                noise.sample(&mut rng),
                noise.sample(&mut rng),
            );
            if rng.gen_bool(0.5) {
                pts.push(Point3::new(x, u, 0.0));
                nrm.push((Vector3::z() + jitter).normalize());
            } else {
                pts.push(Point3::new(x, 0.0, u));
                nrm.push((Vector3::y() + jitter).normalize());
            }
        }
        (pts, nrm)
    }

    #[test]
    fn a_corner_between_two_faces_is_not_a_pipe() {
        let (pts, nrm) = corner(9);
        // Without the flat-face test RANSAC does find cylinders tangent to both faces...
        let off = face_tests_off();
        let fits = extract_cylinders(&pts, &nrm, &off, 1, 10);
        assert!(!fits.is_empty(), "the corner must tempt the RANSAC");
        let (conc, _) = concentrations(&fits[0].cylinder, &pts, &nrm, &fits[0].inliers, 3.0);
        assert!(conc > 0.8, "{conc}");
        // ...and the test rejects every one of them.
        let fits = extract_cylinders(&pts, &nrm, &RansacParams::default(), 1, 10);
        assert!(
            fits.is_empty(),
            "{:?}",
            fits.iter().map(|f| f.cylinder).collect::<Vec<_>>()
        );
    }

    /// A concave wall-ceiling corner scanned like the known-answer scenes (8 mm spacing, 2 mm
    /// noise) with k-NN normals, which blend across the corner line: RANSAC without the face
    /// tests finds cylinders tucked into it; with them none of pipe size survives.
    #[test]
    fn a_concave_corner_with_blended_normals_is_not_a_pipe() {
        use bimscan_maps::cloud::normals::{estimate_normals, NormalParams};
        use bimscan_maps::cloud::KnnIndex;
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        let noise = Normal::new(0.0, 0.002).unwrap();
        let mut pts32 = Vec::new();
        for i in 0..250 {
            for j in 0..40 {
                let (x, u) = (i as f64 * 0.008, j as f64 * 0.008);
                let e = noise.sample(&mut rng);
                // Ceiling z = 0 seen from below (y > 0) and wall y = 0 (z < 0).
                pts32.push(Point3::new(x as f32, u as f32, e as f32));
                pts32.push(Point3::new(x as f32, (e) as f32, (-u - 0.004) as f32));
            }
        }
        let index = KnnIndex::build(&pts32).unwrap();
        let nr = estimate_normals(&pts32, &index, &NormalParams::default()).unwrap();
        let pts: Vec<Point3<f64>> = pts32.iter().map(|p| p.cast()).collect();
        let nrm: Vec<Vector3<f64>> = nr.normals.iter().map(|n| n.cast()).collect();
        let off = face_tests_off();
        let tempting = extract_cylinders(&pts, &nrm, &off, 1, 10);
        assert!(!tempting.is_empty(), "the corner must tempt the RANSAC");
        // What still passes is a fillet about the size of the k-NN neighbourhood (k = 16 at
        // 8 mm spacing: ~15 mm), where the blended normals really turn like a small pipe's:
        // a known limit, see the README. Nothing larger survives.
        let fits = extract_cylinders(&pts, &nrm, &RansacParams::default(), 1, 10);
        assert!(
            fits.iter().all(|f| f.cylinder.radius < 0.02),
            "{:?}",
            fits.iter().map(|f| f.cylinder).collect::<Vec<_>>()
        );
    }

    /// The 30 mm "pipe" of the known-answer scene (seed 2) in a beam-ceiling corner: the
    /// inliers are the two faces' tangent strips, whose k-NN normals (obliquely scanned faces,
    /// 2 mm range noise) scatter by several degrees, so fewer than 60 % fall into the two
    /// ±3° windows; the normals are still far more concentrated than the positions.
    #[test]
    fn noisy_face_normals_in_a_corner_are_a_face_not_a_pipe() {
        let cyl = Cylinder {
            point: Point3::new(0.0, 0.03, -0.03),
            axis: Unit::new_normalize(Vector3::x()),
            radius: 0.03,
        };
        let mut rng = ChaCha8Rng::seed_from_u64(31);
        let jitter = Normal::new(0.0, 5f64.to_radians()).unwrap();
        let (mut pts, mut nrm) = (Vec::new(), Vec::new());
        for k in 0..2000 {
            let x = rng.gen_range(0.0..2.0);
            let u: f64 = rng.gen_range(-0.019..0.019);
            let j = Vector3::new(0.0, jitter.sample(&mut rng), jitter.sample(&mut rng));
            // Ceiling strip (z = 0) and wall strip (y = 0) around the tangent lines.
            if k % 2 == 0 {
                pts.push(Point3::new(x, 0.03 + u, 0.0));
                nrm.push((Vector3::z() + j).normalize());
            } else {
                pts.push(Point3::new(x, 0.0, -0.03 + u));
                nrm.push((Vector3::y() + j).normalize());
            }
        }
        let all: Vec<usize> = (0..pts.len()).collect();
        let (nc, pc) = concentrations(&cyl, &pts, &nrm, &all, 3.0);
        assert!(nc < 0.6 && nc - pc > 0.25, "{nc} {pc}");
        let abs_only = RansacParams {
            max_normal_excess: 1.0,
            ..Default::default()
        };
        assert!(!is_face(&cyl, &pts, &nrm, &all, &abs_only));
        assert!(is_face(&cyl, &pts, &nrm, &all, &RansacParams::default()));
    }

    #[test]
    fn normals_of_a_pipe_are_spread_over_its_arc() {
        // A 90° arc is about what a scanner sees of a pipe close to a wall.
        let (pts, nrm, truth) = synthetic(0.03, 0.001, 3000, std::f64::consts::FRAC_PI_2, 10);
        let all: Vec<usize> = (0..pts.len()).collect();
        let (conc, pos) = concentrations(&truth, &pts, &nrm, &all, 3.0);
        assert!(conc < 0.2, "{conc}");
        assert!((conc - pos).abs() < 0.05, "{conc} vs {pos}");
        assert!(!is_face(&truth, &pts, &nrm, &all, &RansacParams::default()));
        let fit = fit_cylinder(
            &pts,
            &nrm,
            &RansacParams::default(),
            &mut ChaCha8Rng::seed_from_u64(11),
        );
        assert!(fit.is_some());
    }

    #[test]
    fn bad_parameters_are_named() {
        let e = check_params(&RansacParams {
            min_radius: 0.5,
            max_radius: 0.1,
            ..Default::default()
        })
        .unwrap_err();
        assert!(e.contains("min_radius"));
        assert!(check_params(&RansacParams {
            tolerance: f64::NAN,
            ..Default::default()
        })
        .unwrap_err()
        .contains("tolerance"));
    }
}
