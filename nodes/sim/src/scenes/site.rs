//! The scene a terrestrial scanner sees on a site: an IFC model's solid elements plus the
//! obstacles the BIM does not know (a world file), as one triangle mesh.

use std::path::Path;

use anyhow::Context;
use bimscan_bim::{ElementKind, Model};
use bimscan_formats::world::{Shape, WorldSpec};
use nalgebra::Point3;

use crate::scanner::{MeshShape, Scene};

/// Triangles of a vertical prism over a 2D outline, from z = 0 to `height`.
fn prism(outline: &[[f64; 2]], height: f64) -> Vec<[Point3<f64>; 3]> {
    let mut tris = Vec::new();
    let n = outline.len();
    let p = |v: [f64; 2], z: f64| Point3::new(v[0], v[1], z);
    for k in 0..n {
        let (a, b) = (outline[k], outline[(k + 1) % n]);
        tris.push([p(a, 0.0), p(b, 0.0), p(b, height)]);
        tris.push([p(a, 0.0), p(b, height), p(a, height)]);
    }
    for k in 1..n - 1 {
        tris.push([
            p(outline[0], height),
            p(outline[k], height),
            p(outline[k + 1], height),
        ]);
    }
    tris
}

/// Obstacle triangles of a world file (`obstacles:` boxes and cylinders, `height` tall).
pub fn world_obstacles(path: &Path, height: f64) -> anyhow::Result<Vec<[Point3<f64>; 3]>> {
    let spec =
        WorldSpec::read(path).with_context(|| format!("{} is not a world file", path.display()))?;
    let mut tris = Vec::new();
    for shape in &spec.obstacles {
        let outline: Vec<[f64; 2]> = match *shape {
            Shape::Box { center, size, yaw } => {
                let (s, c) = yaw.sin_cos();
                [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
                    .iter()
                    .map(|[u, v]| {
                        let (dx, dy) = (u * size[0], v * size[1]);
                        [center[0] + c * dx - s * dy, center[1] + s * dx + c * dy]
                    })
                    .collect()
            }
            Shape::Cylinder { center, radius } => (0..24)
                .map(|k| {
                    let a = k as f64 / 24.0 * std::f64::consts::TAU;
                    [center[0] + radius * a.cos(), center[1] + radius * a.sin()]
                })
                .collect(),
        };
        tris.extend(prism(&outline, height));
    }
    Ok(tris)
}

/// The mesh of a site: every solid element of the model (door leaves left out: doors stand
/// open during a scan) plus `extra` triangles.
pub fn building_mesh(model: &Model, extra: Vec<[Point3<f64>; 3]>) -> anyhow::Result<MeshShape> {
    use ElementKind::*;
    let kinds = [
        Wall,
        CurtainWall,
        Column,
        Slab,
        Window,
        Stair,
        Railing,
        Pipe,
        PipeFitting,
        Part,
        Other,
    ];
    let mut tris = extra;
    for e in model.meshes(&kinds) {
        tris.extend(
            e.mesh
                .triangle_soup()
                .map(|t| t.map(|v| Point3::new(v[0], v[1], v[2]))),
        );
    }
    MeshShape::from_triangles(&tris).context("building the scan scene")
}

/// [`building_mesh`] as a scanner scene (label 0).
pub fn building_scene(model: &Model, extra: Vec<[Point3<f64>; 3]>) -> anyhow::Result<Scene> {
    Ok(Scene::with(building_mesh(model, extra)?, 0))
}
