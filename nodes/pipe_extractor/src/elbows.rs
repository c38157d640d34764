//! Elbows from the end points of straight pipes (seed paper §4.1.3): pair nearby ends of pipes
//! of the same size whose axes (nearly) intersect; the corner is the intersection of the axes,
//! the deflection angle the angle between the flow directions (90° for a right-angle elbow,
//! 45° for a 45° elbow, never the 135° between the axes), and the bend radius is measured by a
//! torus fit when points of the bend itself were seen.

use crate::model::{Elbow, Pipe};
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// Elbow detection tolerances.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ElbowParams {
    /// Largest distance between the two axes at their closest approach, as a fraction of the
    /// radius, floored by `min_axis_gap`.
    pub axis_gap_rel: f64,
    /// Floor of the axis gap tolerance (m).
    pub min_axis_gap: f64,
    /// Largest distance from a pipe end to the corner, in radii, plus `reach_abs`.
    pub reach_rel: f64,
    /// Absolute part of the reach (m): covers occluded stretches next to the bend.
    pub reach_abs: f64,
    /// Smallest deflection angle (degrees); below it two pipes are a straight run.
    pub min_angle_deg: f64,
    /// Largest deflection angle (degrees).
    pub max_angle_deg: f64,
    /// Largest relative radius difference between the two pipes.
    pub radius_rel: f64,
    /// Smallest number of points on the bend for a torus fit of the bend radius.
    pub min_bend_points: usize,
    /// Tube-surface tolerance for bend points (m).
    pub bend_tolerance: f64,
}

impl Default for ElbowParams {
    fn default() -> Self {
        Self {
            axis_gap_rel: 0.5,
            min_axis_gap: 0.02,
            reach_rel: 6.0,
            reach_abs: 0.25,
            min_angle_deg: 15.0,
            max_angle_deg: 120.0,
            radius_rel: 0.15,
            min_bend_points: 30,
            bend_tolerance: 0.008,
        }
    }
}

/// Closest points of the lines `p + s u` and `q + t v`: (s, t), or None when parallel.
fn closest_params(
    p: &Point3<f64>,
    u: &Vector3<f64>,
    q: &Point3<f64>,
    v: &Vector3<f64>,
) -> Option<(f64, f64)> {
    let w = p - q;
    let (a, b, c, d, e) = (u.dot(u), u.dot(v), v.dot(v), u.dot(&w), v.dot(&w));
    let den = a * c - b * b;
    (den.abs() > 1e-12).then(|| ((b * e - c * d) / den, (a * e - b * d) / den))
}

/// A bend arc: (centre, u from the centre to the arc start, v the tangent at the start,
/// angle rad).
pub type BendFrame = (Point3<f64>, Vector3<f64>, Vector3<f64>, f64);

/// Centre and frame of the bend arc for a corner, flow directions in/out and a bend radius:
/// (centre, u from the centre to the arc start, v the tangent at the start, angle rad).
pub fn bend_frame(
    corner: &Point3<f64>,
    d_in: &Vector3<f64>,
    d_out: &Vector3<f64>,
    bend_radius: f64,
) -> Option<BendFrame> {
    let theta = d_in.dot(d_out).clamp(-1.0, 1.0).acos();
    let inward = d_out - d_in * d_in.dot(d_out);
    if inward.norm() < 1e-9 {
        return None;
    }
    let inward = inward.normalize();
    let t1 = corner - d_in * bend_radius * (theta / 2.0).tan();
    let centre = t1 + inward * bend_radius;
    Some((centre, -inward, *d_in, theta))
}

/// Number of `points` within `tol` of the tube of radius `r` around the bend arc, and their
/// mean squared residual.
fn bend_support(
    points: &[Point3<f64>],
    frame: &BendFrame,
    bend: f64,
    r: f64,
    tol: f64,
) -> (usize, f64) {
    let (centre, u, v, theta) = (&frame.0, &frame.1, &frame.2, frame.3);
    let mut n = 0;
    let mut ss = 0.0;
    for p in points {
        let q = p - centre;
        let phi = q.dot(v).atan2(q.dot(u));
        if !(0.0..=theta).contains(&phi) {
            continue;
        }
        let on_arc = centre + (u * phi.cos() + v * phi.sin()) * bend;
        let res = (p - on_arc).norm() - r;
        if res.abs() <= tol {
            n += 1;
            ss += res * res;
        }
    }
    (n, if n > 0 { ss / n as f64 } else { f64::INFINITY })
}

/// Fits the bend radius to points seen on the bend: a scan over candidate radii (from r to
/// `max_bend`) maximising support, refined by a finer scan. None with too few points.
pub fn fit_bend_radius(
    points: &[Point3<f64>],
    corner: &Point3<f64>,
    d_in: &Vector3<f64>,
    d_out: &Vector3<f64>,
    r: f64,
    max_bend: f64,
    p: &ElbowParams,
) -> Option<f64> {
    let eval = |bend: f64| -> (usize, f64) {
        match bend_frame(corner, d_in, d_out, bend) {
            Some(frame) => bend_support(points, &frame, bend, r, p.bend_tolerance),
            None => (0, f64::INFINITY),
        }
    };
    let better = |a: (usize, f64), b: (usize, f64)| a.0 > b.0 || (a.0 == b.0 && a.1 < b.1);
    let lo = r * 1.0;
    let hi = max_bend.max(lo * 1.01);
    let steps = 60;
    let mut best = (lo, (0usize, f64::INFINITY));
    for k in 0..=steps {
        let b = lo + (hi - lo) * k as f64 / steps as f64;
        let s = eval(b);
        if better(s, best.1) {
            best = (b, s);
        }
    }
    let step = (hi - lo) / steps as f64;
    for k in -10..=10 {
        let b = best.0 + step * k as f64 / 10.0;
        if b > 0.0 {
            let s = eval(b);
            if better(s, best.1) {
                best = (b, s);
            }
        }
    }
    (best.1 .0 >= p.min_bend_points).then_some(best.0)
}

/// Finds elbows between `pipes`. `bend_points` are the points not explained by any straight
/// pipe (candidates for the bends); pass an empty slice to skip the bend-radius fit.
pub fn find_elbows(pipes: &[Pipe], bend_points: &[Point3<f64>], p: &ElbowParams) -> Vec<Elbow> {
    // Candidate (cost, pipe i, end of i, pipe j, end of j, corner).
    let mut cands = Vec::new();
    let ends = |pipe: &Pipe, which: usize| {
        if which == 0 {
            (pipe.start_point(), pipe.end_point())
        } else {
            (pipe.end_point(), pipe.start_point())
        }
    };
    for i in 0..pipes.len() {
        for j in i + 1..pipes.len() {
            let (a, b) = (&pipes[i], &pipes[j]);
            let r = a.radius.max(b.radius);
            if (a.radius - b.radius).abs() > p.radius_rel * r {
                continue;
            }
            for ei in 0..2 {
                for ej in 0..2 {
                    let (near_a, far_a) = ends(a, ei);
                    let (near_b, far_b) = ends(b, ej);
                    let d_in = (near_a - far_a).normalize(); // flow into the corner along a
                    let d_out = (far_b - near_b).normalize(); // and out along b
                    let angle = d_in.dot(&d_out).clamp(-1.0, 1.0).acos().to_degrees();
                    if angle < p.min_angle_deg || angle > p.max_angle_deg {
                        continue;
                    }
                    let Some((s, t)) = closest_params(&near_a, &d_in, &near_b, &(-d_out)) else {
                        continue;
                    };
                    let pa = near_a + d_in * s;
                    let pb = near_b - d_out * t;
                    let gap = (pa - pb).norm();
                    if gap > (p.axis_gap_rel * r).max(p.min_axis_gap) {
                        continue;
                    }
                    // The corner must lie beyond both near ends (small overshoot allowed: end
                    // points are estimated from noisy inliers), within reach.
                    let reach = p.reach_rel * r + p.reach_abs;
                    let slack = r.max(0.02);
                    if s < -slack || t < -slack || s > reach || t > reach {
                        continue;
                    }
                    let corner = nalgebra::center(&pa, &pb);
                    cands.push((
                        s.abs() + t.abs() + gap,
                        i,
                        ei,
                        j,
                        ej,
                        corner,
                        d_in,
                        d_out,
                        angle,
                        r,
                        s,
                        t,
                    ));
                }
            }
        }
    }
    cands.sort_by(|x, y| x.0.total_cmp(&y.0));
    let mut used = vec![[false; 2]; pipes.len()];
    let mut out = Vec::new();
    for (_, i, ei, j, ej, corner, d_in, d_out, angle, r, s, t) in cands {
        if used[i][ei] || used[j][ej] {
            continue;
        }
        used[i][ei] = true;
        used[j][ej] = true;
        // Bend radius: the tangent length is at most the distance from corner to the nearer
        // pipe end, so bend <= min(s, t) / tan(θ/2) bounds the search, with slack for gaps.
        let tan_half = (angle.to_radians() / 2.0).tan().max(1e-3);
        let max_bend = ((s.max(t) + r) / tan_half).max(2.0 * r);
        let local: Vec<Point3<f64>> = bend_points
            .iter()
            .filter(|q| (*q - corner).norm() <= max_bend * tan_half + 2.0 * r)
            .copied()
            .collect();
        let bend_radius = if local.len() >= p.min_bend_points {
            fit_bend_radius(&local, &corner, &d_in, &d_out, r, max_bend, p)
        } else {
            None
        };
        out.push(Elbow {
            id: out.len() as u32,
            pipes: [pipes[i].id, pipes[j].id],
            corner: corner.coords.into(),
            angle_deg: angle,
            radius: 0.5 * (pipes[i].radius + pipes[j].radius),
            bend_radius,
        });
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pipe(id: u32, s: [f64; 3], e: [f64; 3], r: f64) -> Pipe {
        Pipe {
            id,
            start: s,
            end: e,
            radius: r,
            nominal: None,
            inliers: 100,
            rms_mm: 1.0,
            bim_type: None,
        }
    }

    #[test]
    fn right_angle_and_45_degree_elbows() {
        let pipes = vec![
            pipe(0, [0.0, 0.0, 0.0], [0.8, 0.0, 0.0], 0.05),
            pipe(1, [1.0, 0.2, 0.0], [1.0, 2.0, 0.0], 0.05),
            // A 45° offset elsewhere: along x then at 45° in x-z.
            pipe(2, [5.0, 0.0, 0.0], [5.9, 0.0, 0.0], 0.03),
            pipe(3, [6.0 + 0.07, 0.0, 0.07], [7.0, 0.0, 1.0], 0.03),
        ];
        let elbows = find_elbows(&pipes, &[], &ElbowParams::default());
        assert_eq!(elbows.len(), 2, "{elbows:?}");
        let e90 = elbows.iter().find(|e| e.pipes == [0, 1]).unwrap();
        assert!((e90.angle_deg - 90.0).abs() < 1e-6);
        assert!((Point3::from(e90.corner) - Point3::new(1.0, 0.0, 0.0)).norm() < 1e-6);
        let e45 = elbows.iter().find(|e| e.pipes == [2, 3]).unwrap();
        assert!((e45.angle_deg - 45.0).abs() < 1e-6, "{}", e45.angle_deg);
    }

    #[test]
    fn parallel_and_skew_pipes_make_no_elbow() {
        let pipes = vec![
            pipe(0, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.05),
            pipe(1, [1.1, 0.0, 0.3], [1.1, 2.0, 0.3], 0.05),
            pipe(2, [0.0, 0.2, 0.0], [1.0, 0.2, 0.0], 0.05),
        ];
        assert!(find_elbows(&pipes, &[], &ElbowParams::default()).is_empty());
    }

    #[test]
    fn bend_radius_from_points_on_the_torus() {
        let (corner, d_in, d_out) = (Point3::new(1.0, 0.0, 0.0), Vector3::x(), Vector3::y());
        let (r, bend) = (0.05, 0.15);
        let (c, u, v, th) = bend_frame(&corner, &d_in, &d_out, bend).unwrap();
        let w = u.cross(&v);
        let mut pts = Vec::new();
        for a in 0..20 {
            let phi = th * a as f64 / 19.0;
            let radial = u * phi.cos() + v * phi.sin();
            for b in 0..10 {
                let psi = std::f64::consts::PI * b as f64 / 9.0;
                pts.push(c + radial * bend + (radial * psi.cos() + w * psi.sin()) * r);
            }
        }
        let got = fit_bend_radius(
            &pts,
            &corner,
            &d_in,
            &d_out,
            r,
            0.5,
            &ElbowParams::default(),
        )
        .unwrap();
        assert!((got - bend).abs() < 0.01, "{got}");
    }
}
