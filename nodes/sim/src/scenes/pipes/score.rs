//! Scoring predicted pipes and elbows against a known-answer scene, exactly as issue 6 defines:
//! a predicted pipe matches a true one when the axes agree within 5°, both predicted end points
//! lie within max(0.5 r, 20 mm) of the true axis, the radius is within max(15 %, 5 mm), and at
//! least half of the predicted length overlaps the true pipe; an elbow matches within
//! max(r, 30 mm) (corner distance) and 10° (deflection angle).

use nalgebra::{Point3, Unit, Vector3};
use serde::Serialize;

use super::{Hit, Obstacle, PipeScene, Scan, TrueElbow, TruePipe};

/// A straight pipe an extractor found, as the scoring sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictedPipe {
    /// The extractor's id, reported back for false positives.
    pub id: u32,
    /// Axis start.
    pub start: [f64; 3],
    /// Axis end.
    pub end: [f64; 3],
    /// Outside radius.
    pub radius: f64,
}

impl PredictedPipe {
    fn start_point(&self) -> Point3<f64> {
        Point3::from(self.start)
    }
    fn end_point(&self) -> Point3<f64> {
        Point3::from(self.end)
    }
    fn length(&self) -> f64 {
        (self.end_point() - self.start_point()).norm()
    }
    fn direction(&self) -> Unit<Vector3<f64>> {
        Unit::try_new(self.end_point() - self.start_point(), 1e-12).unwrap_or(Vector3::x_axis())
    }
}

/// An elbow an extractor found, as the scoring sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct PredictedElbow {
    /// Intersection of the two pipe axes.
    pub corner: [f64; 3],
    /// Deflection angle (degrees).
    pub angle_deg: f64,
}

/// Everything an extractor found.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Prediction {
    /// Straight pipes.
    pub pipes: Vec<PredictedPipe>,
    /// Elbows.
    pub elbows: Vec<PredictedElbow>,
}

/// Does `pred` match `truth` (the straight-pipe rule)?
pub fn pipe_matches(pred: &PredictedPipe, truth: &TruePipe) -> bool {
    let ts = Point3::from(truth.start);
    let te = Point3::from(truth.end);
    let tl = (te - ts).norm();
    if tl < 1e-9 || pred.length() < 1e-9 {
        return false;
    }
    let ta = (te - ts) / tl;
    let pa = pred.direction().into_inner();
    if ta.dot(&pa).abs() < 5f64.to_radians().cos() {
        return false;
    }
    let axis_dist = |p: Point3<f64>| {
        let q = p - ts;
        (q - ta * q.dot(&ta)).norm()
    };
    let end_tol = (0.5 * truth.radius).max(0.020);
    if axis_dist(pred.start_point()) > end_tol || axis_dist(pred.end_point()) > end_tol {
        return false;
    }
    if (pred.radius - truth.radius).abs() > (0.15 * truth.radius).max(0.005) {
        return false;
    }
    let (a, b) = (
        (pred.start_point() - ts).dot(&ta),
        (pred.end_point() - ts).dot(&ta),
    );
    let (lo, hi) = (a.min(b), a.max(b));
    let overlap = (hi.min(tl) - lo.max(0.0)).max(0.0);
    overlap >= 0.5 * (hi - lo)
}

/// Does `pred` match `truth` (the elbow rule)?
pub fn elbow_matches(pred: &PredictedElbow, truth: &TrueElbow) -> bool {
    let d = (Point3::from(pred.corner) - Point3::from(truth.corner)).norm();
    d <= truth.radius.max(0.030) && (pred.angle_deg - truth.angle_deg).abs() <= 10.0
}

/// How much of each true pipe the scan saw.
#[derive(Debug, Clone, Serialize)]
pub struct Visibility {
    /// Points on the pipe.
    pub points: usize,
    /// Length of the axis covered by seen points (bins of 5 cm), metres.
    pub seen_length: f64,
    /// Number of separate seen stretches (gaps of more than 0.3 m split them).
    pub stretches: usize,
}

/// Visibility of every true pipe in a simulated scan.
pub fn visibility(scene: &PipeScene, scan: &Scan) -> Vec<Visibility> {
    const BIN: f64 = 0.05;
    let mut bins: Vec<Vec<u32>> = scene
        .pipes
        .iter()
        .map(|p| {
            vec![
                0;
                ((Point3::from(p.end) - Point3::from(p.start)).norm() / BIN).ceil() as usize + 1
            ]
        })
        .collect();
    let mut counts = vec![0usize; scene.pipes.len()];
    for (p, h) in scan.points.iter().zip(&scan.hits) {
        if let Hit::Pipe(i) = h {
            let tp = &scene.pipes[*i];
            let s = Point3::from(tp.start);
            let a: Vector3<f64> = (Point3::from(tp.end) - s).normalize();
            let t = (Point3::new(f64::from(p.x), f64::from(p.y), f64::from(p.z)) - s).dot(&a);
            let k = ((t / BIN).floor().max(0.0) as usize).min(bins[*i].len() - 1);
            bins[*i][k] += 1;
            counts[*i] += 1;
        }
    }
    bins.iter()
        .zip(counts)
        .map(|(b, points)| {
            // A bin counts as seen with >= 3 points: a few stray hits do not make a view.
            let seen: Vec<bool> = b.iter().map(|&c| c >= 3).collect();
            let seen_length = seen.iter().filter(|s| **s).count() as f64 * BIN;
            let mut stretches = 0;
            let mut gap = usize::MAX;
            for s in &seen {
                if *s {
                    if gap as f64 * BIN > 0.3 {
                        stretches += 1;
                    }
                    gap = 0;
                } else if gap != usize::MAX {
                    gap += 1;
                }
            }
            Visibility {
                points,
                seen_length,
                stretches,
            }
        })
        .collect()
}

/// Scores of one run.
#[derive(Debug, Clone, Serialize)]
pub struct Score {
    /// True pipes counted (reasonably visible).
    pub visible_pipes: usize,
    /// Of those, matched by at least one prediction.
    pub matched_pipes: usize,
    /// Predicted pipes.
    pub predicted_pipes: usize,
    /// Predicted pipes matching some true pipe (visible or not).
    pub correct_predictions: usize,
    /// Straight-pipe recall over visible pipes.
    pub recall: f64,
    /// Straight-pipe precision.
    pub precision: f64,
    /// Visible true pipes seen in one continuous stretch yet matched by two or more predictions.
    pub split_pipes: Vec<usize>,
    /// Visible true elbows (both pipes visible).
    pub visible_elbows: usize,
    /// Matched visible elbows.
    pub matched_elbows: usize,
    /// Elbow recall.
    pub elbow_recall: f64,
    /// Median |predicted - true| radius over matched pipes, mm.
    pub median_radius_error_mm: f64,
    /// True pipes counted visible but missed (indices), for diagnosis.
    pub missed: Vec<usize>,
    /// Predicted pipes matching nothing (ids), for diagnosis.
    pub false_positives: Vec<u32>,
}

/// A pipe is "reasonably visible" with >= `min_points` points and >= `min_seen` m of axis seen.
pub fn score(
    scene: &PipeScene,
    vis: &[Visibility],
    net: &Prediction,
    min_points: usize,
    min_seen: f64,
) -> Score {
    let visible: Vec<bool> = vis
        .iter()
        .map(|v| v.points >= min_points && v.seen_length >= min_seen)
        .collect();
    let mut matched_by: Vec<Vec<usize>> = vec![Vec::new(); scene.pipes.len()];
    let mut correct = 0;
    let mut false_positives = Vec::new();
    let mut radius_errors = Vec::new();
    for (pi, p) in net.pipes.iter().enumerate() {
        let mut any = false;
        for (ti, t) in scene.pipes.iter().enumerate() {
            if pipe_matches(p, t) {
                matched_by[ti].push(pi);
                if !any {
                    radius_errors.push((p.radius - t.radius).abs() * 1000.0);
                }
                any = true;
            }
        }
        if any {
            correct += 1;
        } else {
            false_positives.push(p.id);
        }
    }
    let visible_pipes = visible.iter().filter(|v| **v).count();
    let matched_pipes = (0..scene.pipes.len())
        .filter(|&i| visible[i] && !matched_by[i].is_empty())
        .count();
    let missed = (0..scene.pipes.len())
        .filter(|&i| visible[i] && matched_by[i].is_empty())
        .collect();
    let split_pipes = (0..scene.pipes.len())
        .filter(|&i| visible[i] && vis[i].stretches <= 1 && matched_by[i].len() > 1)
        .collect();
    let visible_elbow: Vec<bool> = scene
        .elbows
        .iter()
        .map(|e| visible[e.pipes[0]] && visible[e.pipes[1]])
        .collect();
    let visible_elbows = visible_elbow.iter().filter(|v| **v).count();
    let matched_elbows = scene
        .elbows
        .iter()
        .enumerate()
        .filter(|(i, t)| visible_elbow[*i] && net.elbows.iter().any(|e| elbow_matches(e, t)))
        .count();
    radius_errors.sort_by(f64::total_cmp);
    let median = if radius_errors.is_empty() {
        f64::NAN
    } else {
        radius_errors[radius_errors.len() / 2]
    };
    let ratio = |a: usize, b: usize| if b == 0 { 1.0 } else { a as f64 / b as f64 };
    Score {
        visible_pipes,
        matched_pipes,
        predicted_pipes: net.pipes.len(),
        correct_predictions: correct,
        recall: ratio(matched_pipes, visible_pipes),
        precision: ratio(correct, net.pipes.len()),
        split_pipes,
        visible_elbows,
        matched_elbows,
        elbow_recall: ratio(matched_elbows, visible_elbows),
        median_radius_error_mm: median,
        missed,
        false_positives,
    }
}

/// Why a predicted pipe matches no true pipe, for diagnosis: the nearest true pipe (by the
/// mean distance of the predicted end points from its axis) with the first rule it fails, the
/// nearest elbow corner and the nearest obstacle surface.
pub fn explain(pred: &PredictedPipe, scene: &PipeScene) -> String {
    let mid = nalgebra::center(&pred.start_point(), &pred.end_point());
    let axis_dist = |t: &TruePipe, p: &Point3<f64>| {
        let ts = Point3::from(t.start);
        let ta: Vector3<f64> = (Point3::from(t.end) - ts).normalize();
        let q = p - ts;
        (q - ta * q.dot(&ta)).norm()
    };
    let near = scene
        .pipes
        .iter()
        .enumerate()
        .map(|(i, t)| {
            (
                0.5 * (axis_dist(t, &pred.start_point()) + axis_dist(t, &pred.end_point())),
                i,
            )
        })
        .min_by(|a, b| a.0.total_cmp(&b.0));
    let mut out = format!(
        "pred {} r={:.1}mm len={:.2}m mid=({:.2},{:.2},{:.2})",
        pred.id,
        pred.radius * 1000.0,
        pred.length(),
        mid.x,
        mid.y,
        mid.z
    );
    if let Some((d, i)) = near {
        let t = &scene.pipes[i];
        let ts = Point3::from(t.start);
        let ta: Vector3<f64> = (Point3::from(t.end) - ts).normalize();
        let angle = ta
            .dot(&pred.direction())
            .abs()
            .clamp(0.0, 1.0)
            .acos()
            .to_degrees();
        let (a, b) = (
            (pred.start_point() - ts).dot(&ta),
            (pred.end_point() - ts).dot(&ta),
        );
        out += &format!(
            "; nearest true pipe {i} (r={:.1}mm): mean end offset {:.1}mm, angle {:.1}deg, \
             extent [{:.2},{:.2}] of [0,{:.2}]",
            t.radius * 1000.0,
            d * 1000.0,
            angle,
            a.min(b),
            a.max(b),
            (Point3::from(t.end) - ts).norm()
        );
    }
    if let Some((d, i)) = scene
        .elbows
        .iter()
        .enumerate()
        .map(|(i, e)| ((Point3::from(e.corner) - mid).norm(), i))
        .min_by(|a, b| a.0.total_cmp(&b.0))
    {
        out += &format!("; elbow {i} corner {:.2}m away", d);
    }
    if let Some((d, i)) = scene
        .obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| (box_distance(o, &mid), i))
        .min_by(|a, b| a.0.total_cmp(&b.0))
    {
        out += &format!("; {} {i} surface {:.3}m away", scene.obstacles[i].kind, d);
    }
    out
}

/// Distance from `p` to the surface of an (unrotated, yaw ignored) obstacle box.
fn box_distance(o: &Obstacle, p: &Point3<f64>) -> f64 {
    let mut outside = 0.0f64;
    let mut inside = f64::INFINITY;
    for k in 0..3 {
        let d = (p[k] - o.center[k]).abs() - o.half_extents[k];
        outside += d.max(0.0).powi(2);
        inside = inside.min(-d);
    }
    if outside > 0.0 {
        outside.sqrt()
    } else {
        inside.max(0.0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pipe(start: [f64; 3], end: [f64; 3], radius: f64) -> PredictedPipe {
        PredictedPipe {
            id: 0,
            start,
            end,
            radius,
        }
    }

    #[test]
    fn matching_rule_thresholds() {
        let t = TruePipe {
            start: [0.0, 0.0, 0.0],
            end: [4.0, 0.0, 0.0],
            radius: 0.05,
        };
        assert!(pipe_matches(
            &pipe([0.5, 0.0, 0.0], [3.0, 0.01, 0.0], 0.052),
            &t
        ));
        // End point 30 mm off the axis (> max(25 mm, 20 mm)).
        assert!(!pipe_matches(
            &pipe([0.5, 0.03, 0.0], [3.0, 0.0, 0.0], 0.05),
            &t
        ));
        // Radius off by 8 mm (> max(7.5 mm, 5 mm)).
        assert!(!pipe_matches(
            &pipe([0.5, 0.0, 0.0], [3.0, 0.0, 0.0], 0.058),
            &t
        ));
        // Axis 6° off.
        let a = 6f64.to_radians();
        assert!(!pipe_matches(
            &pipe([0.0, 0.0, 0.0], [0.19 * a.cos(), 0.19 * a.sin(), 0.0], 0.05),
            &t
        ));
        // Mostly beyond the true end.
        assert!(!pipe_matches(
            &pipe([3.5, 0.0, 0.0], [6.0, 0.0, 0.0], 0.05),
            &t
        ));
        // Reversed direction is the same pipe.
        assert!(pipe_matches(
            &pipe([3.0, 0.0, 0.0], [1.0, 0.0, 0.0], 0.05),
            &t
        ));
    }

    #[test]
    fn elbow_rule_thresholds() {
        let t = TrueElbow {
            pipes: [0, 1],
            corner: [1.0, 1.0, 1.0],
            angle_deg: 90.0,
            radius: 0.05,
            bend_radius: 0.15,
            center: [0.0; 3],
            u: [1.0, 0.0, 0.0],
            v: [0.0, 1.0, 0.0],
        };
        let e = |c: [f64; 3], a: f64| PredictedElbow {
            corner: c,
            angle_deg: a,
        };
        assert!(elbow_matches(&e([1.04, 1.0, 1.0], 84.0), &t));
        assert!(!elbow_matches(&e([1.06, 1.0, 1.0], 90.0), &t));
        assert!(!elbow_matches(&e([1.0, 1.0, 1.0], 135.0), &t));
    }
}
