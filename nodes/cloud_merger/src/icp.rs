//! Robust point-to-plane ICP, started from a prior pose and damped towards it.
//!
//! Each iteration pairs every source point with its nearest target point (within a
//! correspondence distance that shrinks over the schedule), and solves the linearised
//! point-to-plane problem Σ w ((R p + t − q)·n)² for a small rotation and translation.
//! Weights come from a Geman–McClure kernel whose scale follows the current distance, so
//! clutter and parts seen by one station only do not pull the pose. A damping term keeps
//! directions the geometry does not constrain (a long corridor's axis) at the prior pose
//! instead of letting them drift: the station poses from the robot are good to a few cm.
//! Pairs whose normals (both oriented towards their scanner) disagree are skipped: the two
//! faces of a 25 cm wall lie within the coarse correspondence distance, and a room's inner
//! face paired with the corridor face seen by earlier stations pulls the station through
//! the wall.

use nalgebra::{Isometry3, Matrix6, Point3, Translation3, UnitQuaternion, Vector3, Vector6};

/// A surface the source is aligned to: nearest point and its unit normal.
pub trait TargetSurface: Sync {
    /// Nearest target point to `p` within `max_dist`, with its normal.
    fn nearest(&self, p: &Point3<f64>, max_dist: f64) -> Option<(Point3<f64>, Vector3<f64>)>;
}

/// Parameters of [`align`].
#[derive(Debug, Clone, PartialEq)]
pub struct IcpParams {
    /// Correspondence distances, one stage each, coarse to fine (metres).
    pub schedule: Vec<f64>,
    /// Iterations per stage at most.
    pub max_iterations: usize,
    /// Stop a stage when the update is below this (metres / radians).
    pub convergence: f64,
    /// Damping towards the prior pose, relative to the information matrix trace.
    pub damping: f64,
    /// Largest angle between a source normal (rotated into the target frame) and its
    /// target point's normal for the pair to count, degrees (used when source normals are
    /// given).
    pub max_normal_angle_deg: f64,
}

impl Default for IcpParams {
    fn default() -> Self {
        Self {
            schedule: vec![0.5, 0.2, 0.08, 0.03],
            max_iterations: 30,
            convergence: 1e-5,
            damping: 1e-6,
            max_normal_angle_deg: 45.0,
        }
    }
}

/// Outcome of an alignment.
#[derive(Debug, Clone, PartialEq)]
pub struct IcpResult {
    /// Refined pose (source frame → target frame).
    pub pose: Isometry3<f64>,
    /// Correspondences used in the last iteration.
    pub inliers: usize,
    /// Share of source points with a correspondence in the last iteration.
    pub overlap: f64,
    /// RMS point-to-plane distance of the last iteration's correspondences (metres).
    pub rms: f64,
    /// Iterations run over all stages.
    pub iterations: usize,
    /// Smallest eigenvalue of the normalised information matrix: near zero means a
    /// direction the geometry does not constrain.
    pub conditioning: f64,
}

/// Aligns `source` (points in their own frame) to `target`, starting from `prior`.
/// `source_normals` (one per point, oriented like the target's, or empty to skip the test)
/// reject pairs on opposite faces.
pub fn align(
    source: &[Point3<f64>],
    source_normals: &[Vector3<f64>],
    target: &dyn TargetSurface,
    prior: &Isometry3<f64>,
    params: &IcpParams,
) -> IcpResult {
    use rayon::prelude::*;
    let check_normals = source_normals.len() == source.len();
    let min_cos = params.max_normal_angle_deg.to_radians().cos();
    let mut pose = *prior;
    let mut result = IcpResult {
        pose,
        inliers: 0,
        overlap: 0.0,
        rms: f64::NAN,
        iterations: 0,
        conditioning: 0.0,
    };
    for &max_dist in &params.schedule {
        for _ in 0..params.max_iterations {
            result.iterations += 1;
            // Kernel scale: a third of the correspondence distance.
            let scale2 = (max_dist / 3.0).powi(2);
            let (h, g, n, sq) = (0..source.len())
                .into_par_iter()
                .fold(
                    || {
                        (
                            Matrix6::<f64>::zeros(),
                            Vector6::<f64>::zeros(),
                            0usize,
                            0.0f64,
                        )
                    },
                    |(mut h, mut g, mut n, mut sq), i| {
                        let pw = pose * source[i];
                        let hit = target.nearest(&pw, max_dist).filter(|(_, normal)| {
                            !check_normals
                                || (pose.rotation * source_normals[i]).dot(normal) >= min_cos
                        });
                        if let Some((q, normal)) = hit {
                            let r = (pw - q).dot(&normal);
                            let w = scale2 / (scale2 + r * r).powi(2) * scale2;
                            let j = Vector6::new(
                                pw.coords.cross(&normal).x,
                                pw.coords.cross(&normal).y,
                                pw.coords.cross(&normal).z,
                                normal.x,
                                normal.y,
                                normal.z,
                            );
                            h += j * j.transpose() * w;
                            g += j * (w * r);
                            n += 1;
                            sq += r * r;
                        }
                        (h, g, n, sq)
                    },
                )
                .reduce(
                    || (Matrix6::zeros(), Vector6::zeros(), 0, 0.0),
                    |a, b| (a.0 + b.0, a.1 + b.1, a.2 + b.2, a.3 + b.3),
                );
            result.inliers = n;
            result.overlap = n as f64 / source.len().max(1) as f64;
            result.rms = if n > 0 {
                (sq / n as f64).sqrt()
            } else {
                f64::NAN
            };
            if n < 6 {
                break;
            }
            let trace = h.trace().max(1e-12);
            let eig = (h / trace).symmetric_eigenvalues();
            result.conditioning = eig.iter().copied().fold(f64::INFINITY, f64::min);
            let damped = h + Matrix6::identity() * (params.damping * trace);
            let Some(chol) = damped.cholesky() else { break };
            let dx = chol.solve(&(-g));
            let rot = UnitQuaternion::from_scaled_axis(Vector3::new(dx[0], dx[1], dx[2]));
            let delta = Isometry3::from_parts(Translation3::new(dx[3], dx[4], dx[5]), rot);
            pose = delta * pose;
            if dx.norm() < params.convergence {
                break;
            }
        }
    }
    result.pose = pose;
    result
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Three perpendicular planes (a room corner) as an analytic target.
    struct Corner;
    impl TargetSurface for Corner {
        fn nearest(&self, p: &Point3<f64>, max_dist: f64) -> Option<(Point3<f64>, Vector3<f64>)> {
            let candidates = [
                (p.x.abs(), Point3::new(0.0, p.y, p.z), Vector3::x()),
                (p.y.abs(), Point3::new(p.x, 0.0, p.z), Vector3::y()),
                (p.z.abs(), Point3::new(p.x, p.y, 0.0), Vector3::z()),
            ];
            let best = candidates.into_iter().min_by(|a, b| a.0.total_cmp(&b.0))?;
            (best.0 <= max_dist).then_some((best.1, best.2))
        }
    }

    fn corner_points() -> Vec<Point3<f64>> {
        let mut pts = Vec::new();
        for i in 1..30 {
            for j in 1..30 {
                let (a, b) = (i as f64 * 0.1, j as f64 * 0.1);
                pts.push(Point3::new(0.0, a, b));
                pts.push(Point3::new(a, 0.0, b));
                pts.push(Point3::new(a, b, 0.0));
            }
        }
        pts
    }

    #[test]
    fn recovers_a_known_offset() {
        let truth = Isometry3::identity();
        let prior = Isometry3::new(
            Vector3::new(0.06, -0.04, 0.03),
            Vector3::new(0.01, -0.02, 0.03),
        );
        let r = align(
            &corner_points(),
            &[],
            &Corner,
            &prior,
            &IcpParams::default(),
        );
        let err = r.pose.inverse() * truth;
        assert!(
            err.translation.vector.norm() < 1e-4,
            "{:?}",
            err.translation
        );
        assert!(err.rotation.angle() < 1e-4);
        assert!(r.overlap > 0.95 && r.rms < 1e-4, "{r:?}");
    }

    #[test]
    fn an_unconstrained_direction_stays_at_the_prior() {
        // Only the floor plane: x, y and yaw are unconstrained.
        struct Floor;
        impl TargetSurface for Floor {
            fn nearest(
                &self,
                p: &Point3<f64>,
                max_dist: f64,
            ) -> Option<(Point3<f64>, Vector3<f64>)> {
                (p.z.abs() <= max_dist).then_some((Point3::new(p.x, p.y, 0.0), Vector3::z()))
            }
        }
        let pts: Vec<_> = (0..400)
            .map(|i| Point3::new((i % 20) as f64 * 0.1, (i / 20) as f64 * 0.1, 0.0))
            .collect();
        let prior = Isometry3::translation(0.3, -0.2, 0.05);
        let r = align(&pts, &[], &Floor, &prior, &IcpParams::default());
        assert!(
            r.pose.translation.z.abs() < 1e-6,
            "z is constrained: {:?}",
            r.pose.translation
        );
        assert!(
            (r.pose.translation.x - 0.3).abs() < 1e-3,
            "x stays: {:?}",
            r.pose.translation
        );
        assert!(
            r.conditioning < 1e-6,
            "degeneracy is reported: {}",
            r.conditioning
        );
    }

    /// A 25 cm wall seen from both sides, plus a floor and two side walls. The target
    /// holds the wall's corridor face (x = 0, normal -x) and the room's far wall (x = 4,
    /// normal -x, seen from inside); the source, scanned inside the room, holds the wall's
    /// room face (x = 0.25, normal +x) and the same far wall and floor. The true pose is
    /// the identity; the prior is 4 cm off in x.
    #[test]
    fn the_other_face_of_a_thin_wall_does_not_pull_the_station() {
        struct Room;
        impl TargetSurface for Room {
            fn nearest(
                &self,
                p: &Point3<f64>,
                max_dist: f64,
            ) -> Option<(Point3<f64>, Vector3<f64>)> {
                let candidates = [
                    (p.x.abs(), Point3::new(0.0, p.y, p.z), -Vector3::x()),
                    ((p.x - 4.0).abs(), Point3::new(4.0, p.y, p.z), -Vector3::x()),
                    (p.z.abs(), Point3::new(p.x, p.y, 0.0), Vector3::z()),
                    (p.y.abs(), Point3::new(p.x, 0.0, p.z), Vector3::y()),
                ];
                let best = candidates.into_iter().min_by(|a, b| a.0.total_cmp(&b.0))?;
                (best.0 <= max_dist).then_some((best.1, best.2))
            }
        }
        let (mut pts, mut normals) = (Vec::new(), Vec::new());
        for i in 1..40 {
            for j in 1..25 {
                let (a, b) = (i as f64 * 0.1, j as f64 * 0.1);
                // The wall's room face dominates, as in a station next to it.
                for k in 0..3 {
                    pts.push(Point3::new(0.25, a, b + k as f64 * 0.03));
                    normals.push(Vector3::x());
                }
                pts.push(Point3::new(4.0, a, b));
                normals.push(-Vector3::x());
                pts.push(Point3::new(0.25 + a * 0.09, b, 0.0));
                normals.push(Vector3::z());
                pts.push(Point3::new(0.25 + a * 0.09, 0.0, b));
                normals.push(Vector3::y());
            }
        }
        let prior = Isometry3::translation(0.04, 0.0, 0.0);
        let with = align(&pts, &normals, &Room, &prior, &IcpParams::default());
        assert!(
            with.pose.translation.vector.norm() < 0.005,
            "with the normal test: {:?}",
            with.pose.translation
        );
        // Without it the room face pairs with the corridor face 25 cm away.
        let without = align(&pts, &[], &Room, &prior, &IcpParams::default());
        assert!(
            without.pose.translation.x < -0.05,
            "without the normal test: {:?}",
            without.pose.translation
        );
    }
}
