//! The scene the simulated S70 sees: an IFC model's solid elements plus obstacles the BIM
//! does not know (a sim_base world file), as one triangle [`Scene`].

use anyhow::Context;
use bimscan_bim::{ElementKind, Model};
use nalgebra::Point3;

use crate::Scene;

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

/// Obstacle triangles from a sim_base world file (`obstacles:` boxes and cylinders).
pub fn world_obstacles(
    path: &std::path::Path,
    height: f64,
) -> anyhow::Result<Vec<[Point3<f64>; 3]>> {
    let text =
        std::fs::read_to_string(path).with_context(|| format!("reading {}", path.display()))?;
    let spec: bimscan_sim_base::WorldSpec = serde_yaml::from_str(&text)
        .with_context(|| format!("{} is not a sim_base world", path.display()))?;
    let mut tris = Vec::new();
    for shape in &spec.obstacles {
        let outline: Vec<[f64; 2]> = match *shape {
            bimscan_sim_base::Shape::Box { center, size, yaw } => {
                let (s, c) = yaw.sin_cos();
                [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
                    .iter()
                    .map(|[u, v]| {
                        let (dx, dy) = (u * size[0], v * size[1]);
                        [center[0] + c * dx - s * dy, center[1] + s * dx + c * dy]
                    })
                    .collect()
            }
            bimscan_sim_base::Shape::Cylinder { center, radius } => (0..24)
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

/// The scene the simulated scanner sees: every solid element of the model (door leaves
/// left out: doors stand open during a scan) plus the obstacles.
pub fn building_scene(model: &Model, extra: Vec<[Point3<f64>; 3]>) -> anyhow::Result<Scene> {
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
    Scene::from_triangles(&tris).context("building the scan scene")
}
