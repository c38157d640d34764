//! Where a door is in plan: the gap it leaves in its wall and the direction through it.

use serde::{Deserialize, Serialize};

use crate::mesh::TriMesh;
use crate::model::{Door, Model};

/// Plan geometry of a door.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DoorGeometry {
    /// Centre of the door's plan footprint (world x, y).
    pub center: [f64; 2],
    /// Unit vector along the host wall (the door's width direction).
    pub along: [f64; 2],
    /// Unit vector across the wall: the direction a robot drives through the door.
    pub passage: [f64; 2],
    /// The clear segment across the wall line: the two jambs at the door centre line.
    pub segment: [[f64; 2]; 2],
    /// Measured width along the wall (opening or door body), metres.
    pub width: f64,
    /// Measured depth across the wall, metres.
    pub depth: f64,
    /// Lowest and highest world z of the footprint source.
    pub z_range: [f64; 2],
    /// Which mesh it was measured on: `opening` (the void in the wall) or `body`.
    pub source: String,
}

/// Measures a door in plan. The width direction is the host wall's axis when the door has
/// one, else the door placement's local x axis.
pub fn door_geometry(model: &Model, door: &Door) -> Option<DoorGeometry> {
    let element = &model.elements()[door.element];
    let opening_mesh = door
        .opening
        .and_then(|o| model.element_by_step_id(o))
        .map(|o| &o.mesh)
        .filter(|m| !m.is_empty());
    let (mesh, source): (&TriMesh, &str) = match opening_mesh {
        Some(m) => (m, "opening"),
        None if !element.mesh.is_empty() => (&element.mesh, "body"),
        None => return None,
    };
    let wall_dir = door
        .host_wall
        .and_then(|w| crate::walls::wall_geometry(&model.elements()[w].mesh).axis)
        .map(|a| [a[1][0] - a[0][0], a[1][1] - a[0][1]]);
    let x_axis = [element.placement[(0, 0)], element.placement[(1, 0)]];
    let dir = wall_dir.unwrap_or(x_axis);
    let len = (dir[0] * dir[0] + dir[1] * dir[1]).sqrt();
    if !(len > 1e-9) {
        return None;
    }
    let along = [dir[0] / len, dir[1] / len];
    let passage = [-along[1], along[0]];
    let (mut s0, mut s1, mut t0, mut t1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    let (mut z0, mut z1) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in &mesh.vertices {
        let s = v[0] * along[0] + v[1] * along[1];
        let t = v[0] * passage[0] + v[1] * passage[1];
        s0 = s0.min(s);
        s1 = s1.max(s);
        t0 = t0.min(t);
        t1 = t1.max(t);
        z0 = z0.min(v[2]);
        z1 = z1.max(v[2]);
    }
    // Openings are often extruded far through the wall; the depth that matters is the wall's.
    let tm = 0.5 * (t0 + t1);
    let sm = 0.5 * (s0 + s1);
    let at = |s: f64, t: f64| [along[0] * s + passage[0] * t, along[1] * s + passage[1] * t];
    Some(DoorGeometry {
        center: at(sm, tm),
        along,
        passage,
        segment: [at(s0, tm), at(s1, tm)],
        width: s1 - s0,
        depth: t1 - t0,
        z_range: [z0, z1],
        source: source.to_string(),
    })
}
