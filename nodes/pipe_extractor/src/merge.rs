//! MergeGeometry: joins collinear pieces of one pipe (split by tile borders, by occluders in
//! front of the pipe, or by a wall it runs through) into one pipe.

use crate::model::Pipe;
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// Merge tolerances.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MergeParams {
    /// Largest angle between the two axes (degrees).
    pub angle_deg: f64,
    /// Largest distance of one piece's end points from the other's axis, as a fraction of the
    /// radius, with `min_distance` as a floor.
    pub distance_rel: f64,
    /// Floor of the lateral distance tolerance (m).
    pub min_distance: f64,
    /// Largest gap along the axis between the pieces (m); overlapping pieces always qualify.
    pub max_gap: f64,
    /// Largest relative radius difference.
    pub radius_rel: f64,
}

impl Default for MergeParams {
    fn default() -> Self {
        Self {
            angle_deg: 3.0,
            distance_rel: 0.35,
            min_distance: 0.012,
            max_gap: 2.5,
            radius_rel: 0.12,
        }
    }
}

fn lateral(p: &Point3<f64>, origin: &Point3<f64>, dir: &Vector3<f64>) -> f64 {
    let q = p - origin;
    (q - dir * q.dot(dir)).norm()
}

/// Can `a` and `b` be one pipe?
pub fn mergeable(a: &Pipe, b: &Pipe, p: &MergeParams) -> bool {
    let (da, db) = (a.direction().into_inner(), b.direction().into_inner());
    if da.dot(&db).abs() < p.angle_deg.to_radians().cos() {
        return false;
    }
    let r = a.radius.max(b.radius);
    if (a.radius - b.radius).abs() > p.radius_rel * r {
        return false;
    }
    let tol = (p.distance_rel * r).max(p.min_distance);
    let (sa, sb) = (a.start_point(), b.start_point());
    if lateral(&b.start_point(), &sa, &da) > tol || lateral(&b.end_point(), &sa, &da) > tol {
        return false;
    }
    if lateral(&a.start_point(), &sb, &db) > tol || lateral(&a.end_point(), &sb, &db) > tol {
        return false;
    }
    // Gap along a's axis between the two extents.
    let ta = (0.0, a.length());
    let (t1, t2) = (
        (b.start_point() - sa).dot(&da),
        (b.end_point() - sa).dot(&da),
    );
    let tb = (t1.min(t2), t1.max(t2));
    let gap = (tb.0 - ta.1).max(ta.0 - tb.1);
    gap <= p.max_gap
}

/// One pipe from two: the axis is the inlier-weighted mean, the extent covers both.
pub fn merge_pair(a: &Pipe, b: &Pipe) -> Pipe {
    let (wa, wb) = (a.inliers.max(1) as f64, b.inliers.max(1) as f64);
    let da = a.direction().into_inner();
    let mut db = b.direction().into_inner();
    if da.dot(&db) < 0.0 {
        db = -db;
    }
    let dir = (da * wa + db * wb).normalize();
    let mid = |p: &Pipe| nalgebra::center(&p.start_point(), &p.end_point());
    let centre = Point3::from((mid(a).coords * wa + mid(b).coords * wb) / (wa + wb));
    let ts = [
        a.start_point(),
        a.end_point(),
        b.start_point(),
        b.end_point(),
    ]
    .map(|q| (q - centre).dot(&dir));
    let lo = ts.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = ts.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let rms = ((a.rms_mm.powi(2) * wa + b.rms_mm.powi(2) * wb) / (wa + wb)).sqrt();
    let (radius, nominal) = if wa >= wb {
        (a.radius, a.nominal.clone())
    } else {
        (b.radius, b.nominal.clone())
    };
    Pipe {
        id: a.id.min(b.id),
        start: (centre + dir * lo).coords.into(),
        end: (centre + dir * hi).coords.into(),
        radius,
        nominal,
        inliers: a.inliers + b.inliers,
        rms_mm: rms,
        bim_type: a.bim_type.clone().or_else(|| b.bim_type.clone()),
    }
}

/// Merges until no pair qualifies; the closest pairs (smallest gap) merge first, so a chain of
/// pieces along a pipe collapses in order. Output ids are renumbered from 0 by length rank.
pub fn merge_pipes(mut pipes: Vec<Pipe>, p: &MergeParams) -> Vec<Pipe> {
    loop {
        let mut best: Option<(f64, usize, usize)> = None;
        for i in 0..pipes.len() {
            for j in i + 1..pipes.len() {
                if mergeable(&pipes[i], &pipes[j], p) {
                    let gap = end_gap(&pipes[i], &pipes[j]);
                    if best.is_none_or(|b| gap < b.0) {
                        best = Some((gap, i, j));
                    }
                }
            }
        }
        let Some((_, i, j)) = best else { break };
        let merged = merge_pair(&pipes[i], &pipes[j]);
        pipes.swap_remove(j);
        pipes[i] = merged;
    }
    pipes.sort_by(|a, b| {
        b.length()
            .total_cmp(&a.length())
            .then(a.start[0].total_cmp(&b.start[0]))
    });
    for (k, pipe) in pipes.iter_mut().enumerate() {
        pipe.id = k as u32;
    }
    pipes
}

fn end_gap(a: &Pipe, b: &Pipe) -> f64 {
    let da = a.direction().into_inner();
    let sa = a.start_point();
    let (t1, t2) = (
        (b.start_point() - sa).dot(&da),
        (b.end_point() - sa).dot(&da),
    );
    (t1.min(t2) - a.length()).max(-t1.max(t2))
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
    fn pieces_across_a_gap_merge_but_neighbours_in_a_rack_do_not() {
        let pieces = vec![
            pipe(0, [0.0, 0.0, 3.0], [2.0, 0.0, 3.0], 0.05),
            pipe(1, [2.2, 0.002, 3.0], [5.0, 0.001, 3.0], 0.05),
            pipe(2, [5.0, 0.0, 3.0], [4.0, 0.0, 3.0], 0.05), // overlapping, reversed
            pipe(3, [0.0, 0.16, 3.0], [5.0, 0.16, 3.0], 0.05), // 6 cm gap to the first: a neighbour
        ];
        let merged = merge_pipes(pieces, &MergeParams::default());
        assert_eq!(merged.len(), 2, "{merged:?}");
        // Both results are 5 m long, so pick them by their lateral position, not by rank.
        let joined = merged.iter().find(|p| p.start[1].abs() < 0.01).unwrap();
        assert!((joined.length() - 5.0).abs() < 0.01, "{}", joined.length());
        assert_eq!(joined.inliers, 300);
        let neighbour = merged
            .iter()
            .find(|p| (p.start[1] - 0.16).abs() < 1e-9)
            .unwrap();
        assert_eq!(neighbour.inliers, 100);
        assert!(!mergeable(&merged[0], &merged[1], &MergeParams::default()));
    }

    #[test]
    fn different_sizes_or_directions_stay_apart() {
        let a = pipe(0, [0.0, 0.0, 0.0], [2.0, 0.0, 0.0], 0.05);
        let b = pipe(1, [2.1, 0.0, 0.0], [4.0, 0.0, 0.0], 0.08);
        let c = pipe(2, [2.1, 0.0, 0.0], [4.0, 0.3, 0.0], 0.05);
        let p = MergeParams::default();
        assert!(!mergeable(&a, &b, &p));
        assert!(!mergeable(&a, &c, &p));
    }
}
