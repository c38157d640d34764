//! Conversions from an inspection to ROS messages: `bimscan_msgs/WallInspection[Array]` for
//! `/walls/inspection` and the service reply, and a `visualization_msgs/MarkerArray` (one thin
//! box per wall coloured by flatness, the wireframe as a line list). Pure functions, so the
//! node binary stays a thin shell.

use bimscan_msgs::bimscan_msgs::{WallInspection, WallInspectionArray};
use bimscan_msgs::geometry_msgs::{Point, Pose, Vector3 as Vec3Msg};
use bimscan_msgs::std_msgs::{ColorRGBA, Header};
use bimscan_msgs::visualization_msgs::{Marker, MarkerArray};
use nalgebra::{Isometry3, Matrix3, Point3, Rotation3, Translation3, UnitQuaternion};

use crate::Inspection;

fn point(p: &[f64; 3]) -> Point {
    Point3::from(*p).into()
}

/// One message per inspected wall; absent values (no flatness patch, no ceiling, unmatched)
/// are NaN, since the message has no optional fields.
pub fn wall_msgs(ins: &Inspection) -> Vec<WallInspection> {
    ins.walls
        .iter()
        .map(|w| WallInspection {
            bim_id: w.bim_id.clone().unwrap_or_default(),
            plane_normal: w.plane.normal.into(),
            plane_d: w.plane.d,
            flatness_mm: w.flatness.flatness_mm.unwrap_or(f64::NAN),
            flatness_ptv_mm: w.flatness.ptv_mm.unwrap_or(f64::NAN),
            length_m: w.dims.length_m,
            height_m: w.dims.height_m.unwrap_or(f64::NAN),
            deviation_mm: w.deviation_mm.unwrap_or(f64::NAN),
            tilt_mm_per_m: w.dims.tilt_mm_per_m,
            points: w.points as u64,
            passed: w.flatness.pass,
        })
        .collect()
}

/// The `/walls/inspection` message (cloud frame `frame`).
pub fn inspection_msg(ins: &Inspection, frame: &str, stamp: (i32, u32)) -> WallInspectionArray {
    WallInspectionArray {
        header: Header::stamped(frame, stamp),
        walls: wall_msgs(ins),
        wireframe_vertices: ins.wireframe.vertices.iter().map(point).collect(),
        wireframe_edges: ins
            .wireframe
            .edges
            .iter()
            .flat_map(|e| [e[0] as u32, e[1] as u32])
            .collect(),
    }
}

/// Colour of a wall: green (flat) through yellow (at the tolerance), red beyond it, grey when
/// no straightedge patch was measurable.
pub fn flatness_colour(flatness_mm: Option<f64>, tolerance_mm: f64) -> ColorRGBA {
    let (r, g, b) = match flatness_mm {
        None => (0.6, 0.6, 0.6),
        Some(f) if f > tolerance_mm => (0.9, 0.1, 0.1),
        Some(f) => ((f / tolerance_mm).clamp(0.0, 1.0) as f32, 0.8, 0.1),
    };
    ColorRGBA { r, g, b, a: 0.6 }
}

/// Markers: DELETEALL (stale walls of an earlier request go), one CUBE per wall spanning its
/// observed surface (1 cm thick, coloured by [`flatness_colour`]), one LINE_LIST of the
/// wireframe edges.
pub fn markers(ins: &Inspection, frame: &str, stamp: (i32, u32), tolerance_mm: f64) -> MarkerArray {
    let h = Header::stamped(frame, stamp);
    let mut markers = vec![Marker {
        header: h.clone(),
        ns: "walls".into(),
        action: Marker::DELETEALL,
        ..Default::default()
    }];
    for (i, w) in ins.walls.iter().enumerate() {
        let g = &w.flatness.grid;
        let Some(e) = g.extent() else {
            continue;
        };
        let f = &g.frame;
        let centre = f.world((e[0] + e[1]) / 2.0, (e[2] + e[3]) / 2.0, 0.0);
        // The box's local x, y, z are the wall's u (along), v (up the face), n (into the room).
        let rot = Rotation3::from_matrix_unchecked(Matrix3::from_columns(&[f.u, f.v, f.n]));
        let pose = Isometry3::from_parts(
            Translation3::from(centre.coords),
            UnitQuaternion::from_rotation_matrix(&rot),
        );
        markers.push(Marker {
            header: h.clone(),
            ns: "walls".into(),
            id: i as i32,
            r#type: Marker::CUBE,
            action: Marker::ADD,
            pose: Pose::from(&pose),
            scale: Vec3Msg {
                x: e[1] - e[0],
                y: e[3] - e[2],
                z: 0.01,
            },
            color: flatness_colour(w.flatness.flatness_mm, tolerance_mm),
            ..Default::default()
        });
    }
    let wf = &ins.wireframe;
    if !wf.edges.is_empty() {
        markers.push(Marker {
            header: h.clone(),
            ns: "wireframe".into(),
            id: 0,
            r#type: Marker::LINE_LIST,
            action: Marker::ADD,
            pose: Pose::from(&Isometry3::identity()),
            scale: Vec3Msg {
                x: 0.02,
                y: 0.0,
                z: 0.0,
            },
            color: ColorRGBA {
                r: 0.1,
                g: 0.3,
                b: 0.9,
                a: 1.0,
            },
            points: wf
                .edges
                .iter()
                .flat_map(|e| [point(&wf.vertices[e[0]]), point(&wf.vertices[e[1]])])
                .collect(),
            ..Default::default()
        });
    }
    MarkerArray { markers }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn colours_follow_the_tolerance() {
        let ok = flatness_colour(Some(1.0), 4.0);
        assert!(ok.g > 0.5 && ok.r < 0.3);
        let bad = flatness_colour(Some(5.0), 4.0);
        assert!(bad.r > 0.8 && bad.g < 0.2);
        assert_eq!(flatness_colour(None, 4.0).r, flatness_colour(None, 4.0).g);
    }
}
