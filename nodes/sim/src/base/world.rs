//! The simulated world: the BIM map plus what the BIM does not know (the world file,
//! [`WorldSpec`], read and validated by `bimscan-formats`).

use std::path::Path;

use bimscan_formats::world::{Shape, Walker, WorldSpec};
use bimscan_maps::grid::raycast::GridRay;
use bimscan_maps::grid::{nav2, GridGeometry, OccupancyGrid};

use crate::base::SimError;

/// The world the simulated lidar sees and the simulated base drives in.
#[derive(Debug, Clone)]
pub struct World {
    /// The BIM map (what the robot is told).
    pub map: OccupancyGrid,
    /// Occupied cells of the world grid: map walls plus the obstacle layer, if any.
    solid: Vec<bool>,
    /// Hidden shapes.
    pub obstacles: Vec<Shape>,
    /// People.
    pub people: Vec<Walker>,
}

impl World {
    /// A world from the map and a spec; `base_dir` resolves a relative `obstacle_layer`.
    pub fn new(map: OccupancyGrid, spec: WorldSpec, base_dir: &Path) -> Result<Self, SimError> {
        let g = map.geometry;
        let mut solid: Vec<bool> = map.data.iter().map(|&v| v >= 65).collect();
        if let Some(layer) = &spec.obstacle_layer {
            let p = base_dir.join(layer);
            let extra = nav2::read_map(&p).map_err(|e| SimError::World(e.to_string()))?;
            if extra.geometry != g {
                return Err(SimError::World(format!(
                    "{}: obstacle layer grid {:?} differs from the map grid {:?}",
                    p.display(),
                    extra.geometry,
                    g
                )));
            }
            for (s, &v) in solid.iter_mut().zip(&extra.data) {
                *s |= v >= 65;
            }
        }
        spec.validate()
            .map_err(|e| SimError::World(e.to_string()))?;
        Ok(Self {
            map,
            solid,
            obstacles: spec.obstacles,
            people: spec.people,
        })
    }

    /// Reads a world YAML (`WorldSpec`) next to an already loaded map.
    pub fn load(map: OccupancyGrid, spec_path: &Path) -> Result<Self, SimError> {
        let spec = WorldSpec::read(spec_path).map_err(|e| SimError::World(e.to_string()))?;
        Self::new(map, spec, spec_path.parent().unwrap_or(Path::new(".")))
    }

    /// The grid geometry.
    pub fn geometry(&self) -> GridGeometry {
        self.map.geometry
    }

    /// True when the world cell holds a wall or a layer obstacle.
    pub fn solid_cell(&self, index: usize) -> bool {
        self.solid[index]
    }

    /// True when a world point is inside anything solid at time `t` (walls, hidden
    /// obstacles, people); outside the grid counts as solid.
    pub fn blocked(&self, p: [f64; 2], t: f64) -> bool {
        let g = self.geometry();
        match g.cell_of(p[0], p[1]) {
            None => true,
            Some((c, r)) => {
                self.solid[r * g.width + c]
                    || self.obstacles.iter().any(|o| o.contains(p))
                    || self.people.iter().any(|w| {
                        w.position(t)
                            .is_some_and(|c| (p[0] - c[0]).hypot(p[1] - c[1]) <= w.radius)
                    })
            }
        }
    }

    /// Cells whose centre lies in a hidden obstacle (shapes and layer): the ground truth.
    pub fn hidden_cells(&self) -> Vec<bool> {
        let g = self.geometry();
        (0..g.len())
            .map(|i| {
                let (c, r) = (i % g.width, i / g.width);
                let layer = self.solid[i] && self.map.data[i] < 65;
                layer
                    || self
                        .obstacles
                        .iter()
                        .any(|o| o.contains(g.cell_center(c, r)))
            })
            .collect()
    }

    /// Distance from `o` along unit direction `d` to the first surface at time `t`, up to
    /// `max_range`.
    pub fn ray_cast(&self, o: [f64; 2], d: [f64; 2], max_range: f64, t: f64) -> Option<f64> {
        let mut best = self.grid_hit(o, d, max_range);
        for s in &self.obstacles {
            if let Some(h) = s.ray_hit(o, d) {
                best = Some(best.map_or(h, |b: f64| b.min(h)));
            }
        }
        for w in &self.people {
            if let Some(c) = w.position(t) {
                if let Some(h) = (Shape::Cylinder {
                    center: c,
                    radius: w.radius,
                })
                .ray_hit(o, d)
                {
                    best = Some(best.map_or(h, |b: f64| b.min(h)));
                }
            }
        }
        best.filter(|&b| b <= max_range)
    }

    /// Exact distance to the first solid grid cell's boundary.
    fn grid_hit(&self, o: [f64; 2], d: [f64; 2], max_range: f64) -> Option<f64> {
        let g = self.geometry();
        let to = [o[0] + d[0] * max_range, o[1] + d[1] * max_range];
        GridRay::world(&g, o, to)
            .find(|c| self.solid[c.row * g.width + c.col])
            .map(|c| c.entry * g.resolution)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bimscan_maps::grid::{FREE, OCCUPIED};

    fn room() -> OccupancyGrid {
        let g = GridGeometry {
            width: 100,
            height: 80,
            resolution: 0.05,
            origin: [0.0, 0.0],
        };
        let mut m = OccupancyGrid::filled(g, FREE);
        for c in 0..100 {
            m.set(c, 0, OCCUPIED);
            m.set(c, 79, OCCUPIED);
        }
        for r in 0..80 {
            m.set(0, r, OCCUPIED);
            m.set(99, r, OCCUPIED);
        }
        m
    }

    #[test]
    fn rays_hit_walls_boxes_cylinders_and_people() {
        let spec = WorldSpec {
            obstacles: vec![
                Shape::Box {
                    center: [3.0, 2.0],
                    size: [0.4, 0.4],
                    yaw: 0.0,
                },
                Shape::Cylinder {
                    center: [1.0, 3.0],
                    radius: 0.2,
                },
            ],
            obstacle_layer: None,
            people: vec![Walker {
                from: [1.0, 1.0],
                to: [1.0, 1.0],
                speed: 0.0,
                radius: 0.2,
                start_s: 10.0,
                end_s: None,
            }],
        };
        let w = World::new(room(), spec, Path::new(".")).unwrap();
        // Wall at x = 4.95 (inner face of column 99).
        let d = w.ray_cast([1.0, 0.5], [1.0, 0.0], 10.0, 0.0).unwrap();
        assert!((d - 3.95).abs() < 1e-9, "{d}");
        // Box face at x = 2.8.
        let d = w.ray_cast([1.0, 2.0], [1.0, 0.0], 10.0, 0.0).unwrap();
        assert!((d - 1.8).abs() < 1e-9, "{d}");
        // Cylinder from below.
        let d = w.ray_cast([1.0, 2.0], [0.0, 1.0], 10.0, 0.0).unwrap();
        assert!((d - 0.8).abs() < 1e-9, "{d}");
        // The person appears at t = 10.
        let before = w.ray_cast([0.5, 1.0], [1.0, 0.0], 10.0, 0.0).unwrap();
        let after = w.ray_cast([0.5, 1.0], [1.0, 0.0], 10.0, 11.0).unwrap();
        assert!(
            before > 4.0 && (after - 0.3).abs() < 1e-9,
            "{before} {after}"
        );
        assert!(w.ray_cast([1.0, 0.5], [1.0, 0.0], 2.0, 0.0).is_none());
        let hidden = w.hidden_cells();
        assert_eq!(
            hidden.iter().filter(|&&h| h).count(),
            64 + 52,
            "8x8 box cells + cylinder cells"
        );
    }

    #[test]
    fn bad_world_specs_are_named() {
        // The spec's own checks (bimscan-formats) run when the world is built.
        let spec =
            WorldSpec::from_yaml("obstacles: [{cylinder: {center: [0, 0], radius: -1}}]").unwrap();
        let e = World::new(room(), spec, Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.contains("obstacle 0"), "{e}");
    }
}
