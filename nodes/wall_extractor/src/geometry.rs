//! As-built dimensions and the room wireframe from plane intersections (seed 001, III-C):
//! a wall's edges are poorly sampled, so its length is taken between the lines where it meets
//! its neighbouring walls at floor level, and its height between floor and ceiling planes at
//! mid length.

use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::flatness::WallFrame;
use crate::plane::{intersect_three, Plane};

/// A wall as the dimensioning sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct WallInput {
    /// Plane, normal into the room.
    pub plane: Plane,
    /// Frame of the wall (origin on the plane near its centroid).
    pub frame: WallFrame,
    /// Surface extent along u (min, max) in the frame.
    pub u_range: [f64; 2],
    /// Surface extent along v (min, max) in the frame.
    pub v_range: [f64; 2],
}

/// One end of a wall.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WallEnd {
    /// The neighbouring wall meeting here, if one was found.
    pub neighbour: Option<usize>,
    /// Floor-level end point.
    pub floor: Point3<f64>,
    /// Ceiling-level end point, when a ceiling plane exists.
    pub ceiling: Option<Point3<f64>>,
}

/// As-built dimensions of one wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallDims {
    /// Start (u min) and end (u max) of the wall.
    pub ends: [WallEnd; 2],
    /// Floor-level length between the ends (m).
    pub length_m: f64,
    /// Floor-to-ceiling height along the face at mid length (m), when both planes exist.
    pub height_m: Option<f64>,
    /// Lean: horizontal displacement per metre of height, positive = top into the room.
    pub tilt_mm_per_m: f64,
    /// Mid-length, mid-height point on the wall plane.
    pub mid_point: Point3<f64>,
}

/// Room wireframe: corner vertices and edges; also the `wireframe` of `walls.json`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct Wireframe {
    /// Vertices (m, cloud frame).
    pub vertices: Vec<[f64; 3]>,
    /// Edges as vertex index pairs.
    pub edges: Vec<[usize; 2]>,
}

/// Dimensioning parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GeometryParams {
    /// How far (m) the intersection with a neighbour may lie beyond or inside a wall's
    /// observed end and still be its corner.
    pub corner_search: f64,
    /// Walls closer to parallel than this never meet in a corner (deg).
    pub min_corner_angle_deg: f64,
}

impl Default for GeometryParams {
    fn default() -> Self {
        Self {
            corner_search: 0.6,
            min_corner_angle_deg: 30.0,
        }
    }
}

/// Lean of a plane in mm per m (positive = top towards the normal side).
pub fn tilt_mm_per_m(plane: &Plane) -> f64 {
    let n = plane.normal;
    -n.z / (n.x * n.x + n.y * n.y).sqrt().max(1e-12) * 1000.0
}

/// Dimensions of every wall and the wireframe.
pub fn dimensions(
    walls: &[WallInput],
    floor: Option<&Plane>,
    ceiling: Option<&Plane>,
    params: &GeometryParams,
) -> (Vec<WallDims>, Wireframe) {
    let cos_max = params.min_corner_angle_deg.to_radians().cos();
    // The level where lengths are taken: the floor, else the lowest observed wall bottom.
    let level = floor.copied().unwrap_or_else(|| {
        let z = walls
            .iter()
            .map(|w| w.frame.world(0.0, w.v_range[0], 0.0).z)
            .fold(f64::INFINITY, f64::min);
        Plane {
            normal: Vector3::z(),
            d: -z,
        }
    });
    // Candidate corner for each wall end: (neighbour, point, gap).
    // Candidate corner for one end: (gap to the observed end, neighbour, point).
    let find = |i: usize,
                end: usize,
                exclude: Option<usize>|
     -> Option<(f64, usize, Point3<f64>)> {
        let w = &walls[i];
        let u_end = w.u_range[end];
        let mut best: Option<(f64, usize, Point3<f64>)> = None;
        for (j, o) in walls.iter().enumerate() {
            if j == i || Some(j) == exclude || w.plane.normal.dot(&o.plane.normal).abs() > cos_max {
                continue;
            }
            let Some(p) = intersect_three(&w.plane, &o.plane, &level) else {
                continue;
            };
            let gap = (w.frame.local(&p).x - u_end).abs();
            let uj = o.frame.local(&p).x;
            let tol = params.corner_search;
            if gap > tol || uj < o.u_range[0] - tol || uj > o.u_range[1] + tol {
                continue;
            }
            if best.as_ref().is_none_or(|b| gap < b.0) {
                best = Some((gap, j, p));
            }
        }
        best
    };
    let mut dims = Vec::with_capacity(walls.len());
    for (i, w) in walls.iter().enumerate() {
        // Three planes meet in one point, so one neighbour can close one end only (a short
        // wall could otherwise find the same corner within reach of both ends): the nearer
        // end keeps it, the other looks again without it.
        let mut found = [find(i, 0, None), find(i, 1, None)];
        if let (Some(a), Some(b)) = (found[0], found[1]) {
            if a.1 == b.1 {
                let far = if a.0 <= b.0 { 1 } else { 0 };
                found[far] = find(i, far, Some(a.1));
            }
        }
        let make_end = |end: usize| -> WallEnd {
            let (neighbour, floor_pt) = match found[end] {
                Some((_, j, p)) => (Some(j), p),
                None => {
                    // Open end: the observed end on the level line.
                    let a = w.frame.world(w.u_range[end], w.v_range[0], 0.0);
                    let p = line_level(&w.plane, &w.frame, &a, &level).unwrap_or(a);
                    (None, p)
                }
            };
            let ceiling_pt = ceiling.and_then(|c| match neighbour {
                Some(j) => intersect_three(&w.plane, &walls[j].plane, c),
                None => line_level(&w.plane, &w.frame, &floor_pt, c),
            });
            WallEnd {
                neighbour,
                floor: floor_pt,
                ceiling: ceiling_pt,
            }
        };
        let ends = [make_end(0), make_end(1)];
        let length_m = (ends[1].floor - ends[0].floor).norm();
        let mid_floor = Point3::from((ends[0].floor.coords + ends[1].floor.coords) / 2.0);
        let mid_ceiling = ceiling.and_then(|c| line_level(&w.plane, &w.frame, &mid_floor, c));
        let height_m = mid_ceiling.map(|c| (c - mid_floor).norm());
        let mid_point = match mid_ceiling {
            Some(c) => Point3::from((mid_floor.coords + c.coords) / 2.0),
            None => {
                let l = w.frame.local(&mid_floor);
                w.frame.world(l.x, (w.v_range[0] + w.v_range[1]) / 2.0, 0.0)
            }
        };
        dims.push(WallDims {
            ends,
            length_m,
            height_m,
            tilt_mm_per_m: tilt_mm_per_m(&w.plane),
            mid_point,
        });
    }
    let wireframe = wireframe(&dims);
    (dims, wireframe)
}

/// The point of the wall plane on `level` with the same position along the wall as `p`.
fn line_level(
    plane: &Plane,
    frame: &WallFrame,
    p: &Point3<f64>,
    level: &Plane,
) -> Option<Point3<f64>> {
    let across = Plane::from_point_normal(p, &frame.u);
    intersect_three(plane, level, &across)
}

fn wireframe(dims: &[WallDims]) -> Wireframe {
    let mut wf = Wireframe::default();
    // Shared corners: vertex key (smaller wall, larger wall, level) for neighbour corners,
    // (wall, end, level) for open ends.
    let mut keys: std::collections::HashMap<(usize, usize, u8, bool), usize> = Default::default();
    let mut vertex =
        |wf: &mut Wireframe, key: (usize, usize, u8, bool), p: &Point3<f64>| -> usize {
            *keys.entry(key).or_insert_with(|| {
                wf.vertices.push([p.x, p.y, p.z]);
                wf.vertices.len() - 1
            })
        };
    let mut edges = std::collections::BTreeSet::new();
    for (i, d) in dims.iter().enumerate() {
        let mut ids = [[None, None], [None, None]];
        for (e, end) in d.ends.iter().enumerate() {
            let base = match end.neighbour {
                // A corner seen from both walls: average the two estimates through one key.
                Some(j) => (i.min(j), i.max(j), 0u8),
                None => (i, e, 1u8),
            };
            ids[e][0] = Some(vertex(&mut wf, (base.0, base.1, base.2, false), &end.floor));
            if let Some(c) = &end.ceiling {
                ids[e][1] = Some(vertex(&mut wf, (base.0, base.1, base.2, true), c));
            }
        }
        // The floor edge and the ceiling edge along the wall.
        for (start, end) in ids[0].iter().zip(&ids[1]) {
            if let (Some(a), Some(b)) = (*start, *end) {
                edges.insert([a.min(b), a.max(b)]);
            }
        }
        for end in ids {
            if let (Some(a), Some(b)) = (end[0], end[1]) {
                edges.insert([a.min(b), a.max(b)]);
            }
        }
    }
    wf.edges = edges.into_iter().collect();
    wf
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall(n: [f64; 3], through: [f64; 3], u: [f64; 2]) -> WallInput {
        let plane = Plane::from_point_normal(&Point3::from(through), &Vector3::from(n));
        let frame = WallFrame::new(&plane, &Point3::from(through));
        WallInput {
            plane,
            frame,
            u_range: u,
            v_range: [-1.2, 1.2],
        }
    }

    #[test]
    fn a_box_room_has_eight_corners_and_twelve_edges() {
        // 5 x 4 room, corners observed 0.1 m short of the true intersections.
        let walls = vec![
            wall([0.0, 1.0, 0.0], [2.5, 0.0, 1.3], [-2.4, 2.4]),
            wall([-1.0, 0.0, 0.0], [5.0, 2.0, 1.3], [-1.9, 1.9]),
            wall([0.0, -1.0, 0.0], [2.5, 4.0, 1.3], [-2.4, 2.4]),
            wall([1.0, 0.0, 0.0], [0.0, 2.0, 1.3], [-1.9, 1.9]),
        ];
        let floor = Plane {
            normal: Vector3::z(),
            d: 0.0,
        };
        let ceiling = Plane {
            normal: -Vector3::z(),
            d: 2.7,
        };
        let (dims, wf) = dimensions(
            &walls,
            Some(&floor),
            Some(&ceiling),
            &GeometryParams::default(),
        );
        assert!((dims[0].length_m - 5.0).abs() < 1e-9);
        assert!((dims[1].length_m - 4.0).abs() < 1e-9);
        assert!((dims[2].height_m.unwrap() - 2.7).abs() < 1e-9);
        assert_eq!(wf.vertices.len(), 8);
        assert_eq!(wf.edges.len(), 12);
    }

    #[test]
    fn tilt_sign_is_top_into_the_room() {
        // Normal into the room (+x) tipped down: the face's top is further into the room.
        let p = Plane::from_point_normal(&Point3::origin(), &Vector3::new(1.0, 0.0, -0.002));
        assert!((tilt_mm_per_m(&p) - 2.0).abs() < 1e-6);
    }

    #[test]
    fn a_short_wall_does_not_close_both_ends_on_one_neighbour() {
        // A 0.5 m pier along y = 0 (x 0..0.5) next to a wall x = 0: the corner is within
        // reach of both of the pier's ends, but closes only the near one (u runs along -x
        // here, so that is the u-max end).
        let walls = vec![
            wall([0.0, 1.0, 0.0], [0.25, 0.0, 1.3], [-0.25, 0.25]),
            wall([1.0, 0.0, 0.0], [0.0, 2.0, 1.3], [-1.9, 1.9]),
        ];
        let floor = Plane {
            normal: Vector3::z(),
            d: 0.0,
        };
        let (dims, _) = dimensions(&walls, Some(&floor), None, &GeometryParams::default());
        let e = &dims[0].ends;
        assert_eq!(
            (e[0].neighbour, e[1].neighbour),
            (None, Some(1)),
            "{:?}",
            dims[0]
        );
        assert!(
            (dims[0].length_m - 0.5).abs() < 1e-9,
            "{}",
            dims[0].length_m
        );
    }
}
