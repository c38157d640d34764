//! One-to-one matching of scanned wall planes to BIM wall faces (seed 001, Algorithm 2, as
//! an optimal assignment instead of a per-plane minimum).
//!
//! Every BIM wall has (at least) two vertical faces; a scanned plane shows one of them: the
//! face whose outward normal agrees with the scanned normal (which points into the room).
//! Cost of a pair = normal angle / max angle + centroid distance along the face normal / max
//! offset + (1 - overlap as a fraction of the shorter) + (1 - overlap as a fraction of the
//! scanned wall); pairs beyond any limit are forbidden. The Hungarian
//! method then minimises the total cost, so two planes never claim one face and a plane never
//! takes a face another plane fits much better.

use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::plane::Plane;

/// A vertical face of a design wall in the map frame.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DesignFace {
    /// GlobalId of the wall.
    pub wall_id: String,
    /// Wall name.
    pub wall_name: String,
    /// Face plane with the normal pointing out of the wall solid.
    pub plane: Plane,
    /// Plan end points of the face.
    pub p0: [f64; 2],
    /// See `p0`.
    pub p1: [f64; 2],
    /// Vertical range of the face.
    pub z_min: f64,
    /// See `z_min`.
    pub z_max: f64,
}

impl DesignFace {
    /// The faces a room can show of every wall of `model` (optionally of one storey): its
    /// long faces. End caps and door or window reveals are left out: they are only as wide
    /// as the wall is thick, and a cap at a reflex corner lies exactly where the
    /// neighbouring wall's room face is, so it would compete for that wall's plane.
    pub fn from_model(model: &bimscan_bim::Model, storey: Option<usize>) -> Vec<DesignFace> {
        model
            .walls()
            .filter(|w| storey.is_none() || w.element.storey == storey)
            .flat_map(|w| {
                let id = w.element.global_id.clone();
                let name = w.element.name.clone();
                let g = w.geometry();
                let main = g.faces.first().map(|f| f.normal);
                let thickness = g.thickness;
                g.faces
                    .into_iter()
                    .filter(move |f| {
                        let (Some(m), Some(th)) = (main, thickness) else {
                            return true;
                        };
                        let across = (f.normal[0] * m[0] + f.normal[1] * m[1]).abs() < 0.7;
                        let len =
                            ((f.p1[0] - f.p0[0]).powi(2) + (f.p1[1] - f.p0[1]).powi(2)).sqrt();
                        !(across && len <= 1.5 * th + 0.01)
                    })
                    .map(move |f| DesignFace {
                        wall_id: id.clone(),
                        wall_name: name.clone(),
                        plane: Plane {
                            normal: Vector3::from(f.normal).normalize(),
                            d: -f.offset,
                        },
                        p0: f.p0,
                        p1: f.p1,
                        z_min: f.z_min,
                        z_max: f.z_max,
                    })
            })
            .collect()
    }

    fn length(&self) -> f64 {
        ((self.p1[0] - self.p0[0]).powi(2) + (self.p1[1] - self.p0[1]).powi(2)).sqrt()
    }

    /// Position of a plan point along the face from `p0` (m).
    fn along(&self, p: &Point3<f64>) -> f64 {
        let len = self.length().max(1e-9);
        ((p.x - self.p0[0]) * (self.p1[0] - self.p0[0])
            + (p.y - self.p0[1]) * (self.p1[1] - self.p0[1]))
            / len
    }
}

/// A scanned wall as the matcher sees it (map frame).
#[derive(Debug, Clone, PartialEq)]
pub struct ScannedWall {
    /// Plane, normal into the room.
    pub plane: Plane,
    /// Centroid.
    pub centroid: Point3<f64>,
    /// The two plan ends of its surface.
    pub ends: [Point3<f64>; 2],
}

impl ScannedWall {
    /// Moves the scanned wall from the scan frame into the map frame.
    pub fn transformed(&self, t: &Isometry3<f64>) -> Self {
        Self {
            plane: self.plane.transformed(t),
            centroid: t * self.centroid,
            ends: [t * self.ends[0], t * self.ends[1]],
        }
    }
}

/// Matching limits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct MatchParams {
    /// Largest normal angle (deg).
    pub max_angle_deg: f64,
    /// Largest centroid distance along the face normal (m).
    pub max_offset: f64,
    /// Smallest overlap along the face, as a fraction of the shorter of the two.
    pub min_overlap: f64,
}

impl Default for MatchParams {
    fn default() -> Self {
        Self {
            max_angle_deg: 15.0,
            max_offset: 0.3,
            min_overlap: 0.3,
        }
    }
}

/// The pair cost, or `None` when any limit is exceeded.
pub fn pair_cost(s: &ScannedWall, f: &DesignFace, p: &MatchParams) -> Option<f64> {
    let angle = s.plane.angle_deg(&f.plane);
    if angle > p.max_angle_deg {
        return None;
    }
    let dist = f.plane.signed_distance(&s.centroid).abs();
    if dist > p.max_offset {
        return None;
    }
    let (a, b) = (f.along(&s.ends[0]), f.along(&s.ends[1]));
    let (lo, hi) = (a.min(b), a.max(b));
    let overlap = (hi.min(f.length()) - lo.max(0.0)).max(0.0);
    let shorter = (hi - lo).min(f.length()).max(1e-6);
    let frac = (overlap / shorter).min(1.0);
    if frac < p.min_overlap {
        return None;
    }
    // How much of the scanned wall the face accounts for: of two faces that both cover a
    // short scanned piece, the one that also explains the rest of the scan wins.
    let explained = (overlap / (hi - lo).max(1e-6)).min(1.0);
    Some(angle / p.max_angle_deg + dist / p.max_offset + (1.0 - frac) + (1.0 - explained))
}

/// Result of matching: per scanned wall the index of its face, and faces nobody took.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Matching {
    /// `assignment[i]` = index into the faces for scanned wall `i`.
    pub assignment: Vec<Option<usize>>,
    /// Cost of each assigned pair.
    pub cost: Vec<Option<f64>>,
}

/// Optimal one-to-one assignment of scanned walls to design faces.
pub fn match_walls(
    scanned: &[ScannedWall],
    faces: &[DesignFace],
    params: &MatchParams,
) -> Matching {
    let n = scanned.len();
    let m = faces.len();
    if n == 0 || m == 0 {
        return Matching {
            assignment: vec![None; n],
            cost: vec![None; n],
        };
    }
    // Forbidden pairs get a cost above any sum of allowed ones, so they are taken only when
    // nothing else is possible, and then dropped.
    let forbidden = 1e6;
    let size = n.max(m);
    let mut cost = vec![vec![forbidden; size]; size];
    for (i, s) in scanned.iter().enumerate() {
        for (j, f) in faces.iter().enumerate() {
            if let Some(c) = pair_cost(s, f, params) {
                cost[i][j] = c;
            }
        }
    }
    let assign = hungarian(&cost);
    let mut out = Matching {
        assignment: vec![None; n],
        cost: vec![None; n],
    };
    for i in 0..n {
        let j = assign[i];
        if j < m && cost[i][j] < forbidden {
            out.assignment[i] = Some(j);
            out.cost[i] = Some(cost[i][j]);
        }
    }
    out
}

/// Minimum-cost perfect assignment on a square matrix (Kuhn-Munkres with potentials,
/// O(n^3)); returns the column of each row.
pub fn hungarian(cost: &[Vec<f64>]) -> Vec<usize> {
    let n = cost.len();
    let inf = f64::INFINITY;
    let (mut u, mut v) = (vec![0.0; n + 1], vec![0.0; n + 1]);
    let mut p = vec![0usize; n + 1]; // p[j] = row matched to column j (1-based), 0 = none
    let mut way = vec![0usize; n + 1];
    for i in 1..=n {
        p[0] = i;
        let mut j0 = 0;
        let mut minv = vec![inf; n + 1];
        let mut used = vec![false; n + 1];
        loop {
            used[j0] = true;
            let i0 = p[j0];
            let mut delta = inf;
            let mut j1 = 0;
            for j in 1..=n {
                if !used[j] {
                    let cur = cost[i0 - 1][j - 1] - u[i0] - v[j];
                    if cur < minv[j] {
                        minv[j] = cur;
                        way[j] = j0;
                    }
                    if minv[j] < delta {
                        delta = minv[j];
                        j1 = j;
                    }
                }
            }
            for j in 0..=n {
                if used[j] {
                    u[p[j]] += delta;
                    v[j] -= delta;
                } else {
                    minv[j] -= delta;
                }
            }
            j0 = j1;
            if p[j0] == 0 {
                break;
            }
        }
        loop {
            let j1 = way[j0];
            p[j0] = p[j1];
            j0 = j1;
            if j0 == 0 {
                break;
            }
        }
    }
    let mut row_to_col = vec![0usize; n];
    for j in 1..=n {
        if p[j] > 0 {
            row_to_col[p[j] - 1] = j - 1;
        }
    }
    row_to_col
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hungarian_beats_greedy() {
        // Greedy row by row takes (0,0)=1 then (1,1)=10: 11. Optimal: (0,1)+(1,0) = 2+2 = 4.
        let cost = vec![vec![1.0, 2.0], vec![2.0, 10.0]];
        assert_eq!(hungarian(&cost), vec![1, 0]);
        let cost = vec![
            vec![4.0, 1.0, 3.0],
            vec![2.0, 0.0, 5.0],
            vec![3.0, 2.0, 2.0],
        ];
        let a = hungarian(&cost);
        let total: f64 = a.iter().enumerate().map(|(i, &j)| cost[i][j]).sum();
        assert_eq!(total, 5.0);
    }

    fn face(id: &str, n: [f64; 3], offset: f64, p0: [f64; 2], p1: [f64; 2]) -> DesignFace {
        DesignFace {
            wall_id: id.into(),
            wall_name: id.into(),
            plane: Plane {
                normal: Vector3::from(n),
                d: -offset,
            },
            p0,
            p1,
            z_min: 0.0,
            z_max: 2.7,
        }
    }

    #[test]
    fn the_face_shown_is_chosen_and_far_planes_stay_unmatched() {
        // Wall along y = 0 between x = 0..5, 0.2 m thick: room face (normal +y at y = 0) and
        // outer face (normal -y at y = -0.2).
        let faces = vec![
            face("A", [0.0, 1.0, 0.0], 0.0, [0.0, 0.0], [5.0, 0.0]),
            face("A", [0.0, -1.0, 0.0], 0.2, [0.0, -0.2], [5.0, -0.2]),
        ];
        let near = ScannedWall {
            plane: Plane {
                normal: Vector3::y(),
                d: -0.015,
            },
            centroid: Point3::new(2.5, 0.015, 1.3),
            ends: [Point3::new(0.0, 0.015, 0.0), Point3::new(5.0, 0.015, 0.0)],
        };
        let far = ScannedWall {
            plane: Plane {
                normal: Vector3::y(),
                d: -1.0,
            },
            centroid: Point3::new(2.5, 1.0, 1.3),
            ends: [Point3::new(0.0, 1.0, 0.0), Point3::new(5.0, 1.0, 0.0)],
        };
        let m = match_walls(&[far, near], &faces, &MatchParams::default());
        assert_eq!(m.assignment, vec![None, Some(0)]);
    }

    #[test]
    fn an_end_cap_at_a_reflex_corner_does_not_take_the_neighbours_plane() {
        // Reflex corner at (3.5, 3.5): wall A's room face y = 3.5 (normal -y, x 3.5..7) ends
        // in a cap x = 3.5 (normal -x, 0.24 m wide); wall B's room face x = 3.5 (normal -x,
        // y 3.5..6) starts with a cap y = 3.5 (normal -y). Each cap lies in the other wall's
        // room plane and covers the scanned piece next to the corner.
        let faces = vec![
            face("A", [0.0, -1.0, 0.0], -3.5, [3.5, 3.5], [7.0, 3.5]),
            face("A", [-1.0, 0.0, 0.0], -3.5, [3.5, 3.5], [3.5, 3.74]),
            face("B", [-1.0, 0.0, 0.0], -3.5, [3.5, 3.5], [3.5, 6.0]),
            face("B", [0.0, -1.0, 0.0], -3.5, [3.5, 3.5], [3.74, 3.5]),
        ];
        let wall = |n: [f64; 3], d: f64, c: [f64; 3], a: [f64; 2], b: [f64; 2]| ScannedWall {
            plane: Plane {
                normal: Vector3::from(n),
                d,
            },
            centroid: Point3::from(c),
            ends: [Point3::new(a[0], a[1], 0.0), Point3::new(b[0], b[1], 0.0)],
        };
        let along_b = wall(
            [-1.0, 0.0, 0.0],
            3.482,
            [3.482, 4.75, 1.4],
            [3.482, 3.495],
            [3.482, 6.0],
        );
        let along_a = wall(
            [0.0, -1.0, 0.0],
            3.495,
            [5.25, 3.495, 1.4],
            [3.482, 3.495],
            [7.0, 3.495],
        );
        let m = match_walls(&[along_b, along_a], &faces, &MatchParams::default());
        assert_eq!(m.assignment, vec![Some(2), Some(0)]);
    }
}
