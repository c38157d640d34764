//! Wall geometry from meshes: vertical face planes, axis, thickness, height.
//!
//! Faces are found the way the reference (`ifc_reference.py`, `vertical_planes`) finds them:
//! vertical triangles (|n_z| < 0.02) binned by normal angle (0.5 deg) and offset (5 mm),
//! kept when their area reaches 0.05 m^2; the plane is the area-weighted mean.

use std::collections::HashMap;

use serde::{Deserialize, Serialize};

use crate::mesh::TriMesh;

/// Smallest face kept, m^2 (as the reference).
pub const MIN_FACE_AREA_M2: f64 = 0.05;
const VERTICAL_NZ: f64 = 0.02;
const ANGLE_BIN_DEG: f64 = 0.5;
const OFFSET_BIN_M: f64 = 0.005;

/// A vertical planar face of a wall: points x with `normal . x = offset`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallFace {
    /// Outward unit normal (horizontal, z = 0).
    pub normal: [f64; 3],
    /// Plane offset d in `normal . x = d`, metres.
    pub offset: f64,
    /// Face area, m^2.
    pub area: f64,
    /// Lowest point of the face, world z.
    pub z_min: f64,
    /// Highest point of the face, world z.
    pub z_max: f64,
    /// Plan end points of the face on the plane (min and max along the face tangent).
    pub p0: [f64; 2],
    /// See `p0`.
    pub p1: [f64; 2],
}

/// A wall's derived geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallGeometry {
    /// Vertical faces, largest first.
    pub faces: Vec<WallFace>,
    /// Plan axis segment (the mid-plane between the two main faces), when the wall has two
    /// opposite faces.
    pub axis: Option<[[f64; 2]; 2]>,
    /// Distance between the two main opposite faces, metres.
    pub thickness: Option<f64>,
    /// Vertical extent of the mesh, metres.
    pub height: Option<f64>,
    /// Lowest world z of the mesh.
    pub z_min: Option<f64>,
    /// Highest world z of the mesh.
    pub z_max: Option<f64>,
}

struct Bin {
    area: f64,
    normal_sum: [f64; 2],
    offset_sum: f64,
    points: Vec<[f64; 3]>,
}

/// Vertical faces of a mesh with area >= `min_area`, largest first.
pub fn vertical_faces(mesh: &TriMesh, min_area: f64) -> Vec<WallFace> {
    let mut bins: HashMap<(i64, i64), Bin> = HashMap::new();
    for [a, b, c] in mesh.triangle_soup() {
        let e1 = [b[0] - a[0], b[1] - a[1], b[2] - a[2]];
        let e2 = [c[0] - a[0], c[1] - a[1], c[2] - a[2]];
        let n = [
            e1[1] * e2[2] - e1[2] * e2[1],
            e1[2] * e2[0] - e1[0] * e2[2],
            e1[0] * e2[1] - e1[1] * e2[0],
        ];
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        if !(len > 1e-12) || (n[2] / len).abs() >= VERTICAL_NZ {
            continue;
        }
        let h = (n[0] * n[0] + n[1] * n[1]).sqrt();
        let nh = [n[0] / h, n[1] / h];
        let d = nh[0] * a[0] + nh[1] * a[1];
        let angle = nh[1].atan2(nh[0]).to_degrees();
        let key = ((angle / ANGLE_BIN_DEG).round() as i64).rem_euclid(720);
        let key = (key, (d / OFFSET_BIN_M).round() as i64);
        let area = 0.5 * len;
        let bin = bins.entry(key).or_insert(Bin {
            area: 0.0,
            normal_sum: [0.0; 2],
            offset_sum: 0.0,
            points: Vec::new(),
        });
        bin.area += area;
        bin.normal_sum[0] += nh[0] * area;
        bin.normal_sum[1] += nh[1] * area;
        bin.offset_sum += d * area;
        bin.points.extend_from_slice(&[a, b, c]);
    }
    let mut faces: Vec<WallFace> = bins
        .into_values()
        .filter(|b| b.area >= min_area)
        .map(|b| {
            let l = (b.normal_sum[0].powi(2) + b.normal_sum[1].powi(2)).sqrt();
            let n = [b.normal_sum[0] / l, b.normal_sum[1] / l];
            let d = b.offset_sum / b.area;
            let t = [-n[1], n[0]];
            let (mut s0, mut s1, mut z0, mut z1) = (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            );
            for p in &b.points {
                let s = p[0] * t[0] + p[1] * t[1];
                s0 = s0.min(s);
                s1 = s1.max(s);
                z0 = z0.min(p[2]);
                z1 = z1.max(p[2]);
            }
            WallFace {
                normal: [n[0], n[1], 0.0],
                offset: d,
                area: b.area,
                z_min: z0,
                z_max: z1,
                p0: [n[0] * d + t[0] * s0, n[1] * d + t[1] * s0],
                p1: [n[0] * d + t[0] * s1, n[1] * d + t[1] * s1],
            }
        })
        .collect();
    // Largest first; ties (the two faces of a straight wall have the same area) broken by the
    // normal and offset so that the result does not depend on the hash map's iteration order.
    faces.sort_by(|a, b| {
        b.area
            .total_cmp(&a.area)
            .then(a.normal[0].total_cmp(&b.normal[0]))
            .then(a.normal[1].total_cmp(&b.normal[1]))
            .then(a.offset.total_cmp(&b.offset))
    });
    faces
}

/// Faces, axis, thickness and height of a wall mesh.
pub fn wall_geometry(mesh: &TriMesh) -> WallGeometry {
    let faces = vertical_faces(mesh, MIN_FACE_AREA_M2);
    let bounds = mesh.bounds();
    let (axis, thickness) = match faces.first() {
        Some(main) => {
            let opposite = faces
                .iter()
                .filter(|f| f.normal[0] * main.normal[0] + f.normal[1] * main.normal[1] < -0.99)
                .max_by(|a, b| a.area.total_cmp(&b.area));
            match opposite {
                Some(o) => {
                    let n = [main.normal[0], main.normal[1]];
                    let t = [-n[1], n[0]];
                    // main: n.x = d0; opposite: -n.x = d1, i.e. n.x = -d1.
                    let thickness = (main.offset + o.offset).abs();
                    let mid = 0.5 * (main.offset - o.offset);
                    let along = |p: [f64; 2]| p[0] * t[0] + p[1] * t[1];
                    let ss = [along(main.p0), along(main.p1), along(o.p0), along(o.p1)];
                    let s0 = ss.iter().cloned().fold(f64::INFINITY, f64::min);
                    let s1 = ss.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
                    let point = |s: f64| [n[0] * mid + t[0] * s, n[1] * mid + t[1] * s];
                    (Some([point(s0), point(s1)]), Some(thickness))
                }
                None => (None, None),
            }
        }
        None => (None, None),
    };
    WallGeometry {
        faces,
        axis,
        thickness,
        height: bounds.map(|(lo, hi)| hi[2] - lo[2]),
        z_min: bounds.map(|(lo, _)| lo[2]),
        z_max: bounds.map(|(_, hi)| hi[2]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Closed box mesh [x0,x1]x[y0,y1]x[z0,z1].
    pub(crate) fn box_mesh(lo: [f64; 3], hi: [f64; 3]) -> TriMesh {
        let v = |i: usize| {
            [
                if i & 1 == 0 { lo[0] } else { hi[0] },
                if i & 2 == 0 { lo[1] } else { hi[1] },
                if i & 4 == 0 { lo[2] } else { hi[2] },
            ]
        };
        let vertices = (0..8).map(v).collect();
        // outward-facing quads as two triangles each
        let quads = [
            [0, 2, 3, 1],
            [4, 5, 7, 6],
            [0, 1, 5, 4],
            [2, 6, 7, 3],
            [0, 4, 6, 2],
            [1, 3, 7, 5],
        ];
        let triangles = quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect();
        TriMesh {
            vertices,
            triangles,
        }
    }

    #[test]
    fn equal_faces_give_the_same_axis_whatever_the_hash_order() {
        // Every std HashMap gets its own random seed, so repeated calls see different bin
        // orders; the two 15 m² faces tie on area and must not swap the axis direction.
        let m = box_mesh([0.0, 0.0, 0.0], [5.0, 0.2, 3.0]);
        let first = wall_geometry(&m).axis.unwrap();
        for _ in 0..64 {
            assert_eq!(wall_geometry(&m).axis.unwrap(), first);
        }
    }

    #[test]
    fn box_wall_has_four_faces_axis_and_thickness() {
        let m = box_mesh([0.0, 0.0, 0.0], [5.0, 0.2, 3.0]);
        let g = wall_geometry(&m);
        assert_eq!(g.faces.len(), 4);
        assert!((g.faces[0].area - 15.0).abs() < 1e-9);
        assert!((g.thickness.unwrap() - 0.2).abs() < 1e-9);
        let axis = g.axis.unwrap();
        let ys = [axis[0][1], axis[1][1]];
        assert!(ys.iter().all(|y| (y - 0.1).abs() < 1e-9), "{axis:?}");
        let xs = [axis[0][0].min(axis[1][0]), axis[0][0].max(axis[1][0])];
        assert!(
            (xs[0] - 0.0).abs() < 1e-9 && (xs[1] - 5.0).abs() < 1e-9,
            "{axis:?}"
        );
        assert!((g.height.unwrap() - 3.0).abs() < 1e-12);
        for f in &g.faces {
            // every corner of the face lies on its plane
            for p in [f.p0, f.p1] {
                assert!((f.normal[0] * p[0] + f.normal[1] * p[1] - f.offset).abs() < 1e-9);
            }
        }
        // the +y face: normal (0,1), d = 0.2
        assert!(g
            .faces
            .iter()
            .any(|f| f.normal[1] > 0.999 && (f.offset - 0.2).abs() < 1e-9));
        assert!(g
            .faces
            .iter()
            .any(|f| f.normal[1] < -0.999 && (f.offset - 0.0).abs() < 1e-9));
    }

    #[test]
    fn small_faces_are_dropped() {
        let m = box_mesh([0.0, 0.0, 0.0], [0.1, 0.1, 0.1]);
        assert!(vertical_faces(&m, MIN_FACE_AREA_M2).is_empty());
        assert_eq!(vertical_faces(&m, 0.0).len(), 4);
    }
}
