//! The simulated world: the BIM map plus what the BIM does not know.

use std::path::Path;

use bimscan_maps::grid::raycast::GridRay;
use bimscan_maps::grid::{nav2, GridGeometry, OccupancyGrid};
use serde::{Deserialize, Serialize};

use crate::SimError;

/// A static obstacle hidden from the BIM map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Shape {
    /// A box standing on the floor.
    Box {
        /// Centre `[x, y]` in the map frame (m).
        center: [f64; 2],
        /// Edge lengths `[length, width]` (m).
        size: [f64; 2],
        /// Rotation about z (rad).
        #[serde(default)]
        yaw: f64,
    },
    /// A vertical cylinder (column formwork, a bin, a pipe bundle).
    Cylinder {
        /// Centre `[x, y]` (m).
        center: [f64; 2],
        /// Radius (m).
        radius: f64,
    },
}

impl Shape {
    /// Distance along the ray `o + t·d` (|d| = 1) to the shape's boundary, if hit.
    pub fn ray_hit(&self, o: [f64; 2], d: [f64; 2]) -> Option<f64> {
        match *self {
            Shape::Cylinder { center, radius } => {
                let (px, py) = (o[0] - center[0], o[1] - center[1]);
                let b = px * d[0] + py * d[1];
                let c = px * px + py * py - radius * radius;
                let disc = b * b - c;
                if disc < 0.0 {
                    return None;
                }
                let s = disc.sqrt();
                let t0 = -b - s;
                if t0 >= 0.0 {
                    Some(t0)
                } else if -b + s >= 0.0 {
                    Some(0.0) // origin inside
                } else {
                    None
                }
            }
            Shape::Box { center, size, yaw } => {
                // Slab test in the box frame.
                let (s, c) = yaw.sin_cos();
                let (px, py) = (o[0] - center[0], o[1] - center[1]);
                let lo = [c * px + s * py, -s * px + c * py];
                let ld = [c * d[0] + s * d[1], -s * d[0] + c * d[1]];
                let half = [size[0] / 2.0, size[1] / 2.0];
                let (mut tmin, mut tmax) = (f64::NEG_INFINITY, f64::INFINITY);
                for k in 0..2 {
                    if ld[k].abs() < 1e-12 {
                        if lo[k].abs() > half[k] {
                            return None;
                        }
                    } else {
                        let t1 = (-half[k] - lo[k]) / ld[k];
                        let t2 = (half[k] - lo[k]) / ld[k];
                        tmin = tmin.max(t1.min(t2));
                        tmax = tmax.min(t1.max(t2));
                    }
                }
                if tmax < tmin.max(0.0) {
                    None
                } else {
                    Some(tmin.max(0.0))
                }
            }
        }
    }

    /// True when the world point is inside the shape.
    pub fn contains(&self, p: [f64; 2]) -> bool {
        match *self {
            Shape::Cylinder { center, radius } => {
                (p[0] - center[0]).hypot(p[1] - center[1]) <= radius
            }
            Shape::Box { center, size, yaw } => {
                let (s, c) = yaw.sin_cos();
                let (px, py) = (p[0] - center[0], p[1] - center[1]);
                (c * px + s * py).abs() <= size[0] / 2.0
                    && (-s * px + c * py).abs() <= size[1] / 2.0
            }
        }
    }

    /// Smallest extent across (m): the "at least 0.3 m across".
    pub fn min_extent(&self) -> f64 {
        match *self {
            Shape::Cylinder { radius, .. } => 2.0 * radius,
            Shape::Box { size, .. } => size[0].min(size[1]),
        }
    }
}

/// A person walking back and forth between two points.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Walker {
    /// One end of the walk (m).
    pub from: [f64; 2],
    /// The other end (m).
    pub to: [f64; 2],
    /// Walking speed (m/s).
    #[serde(default = "default_walk_speed")]
    pub speed: f64,
    /// Body radius seen by the lidar at 0.26 m height (legs, m).
    #[serde(default = "default_walker_radius")]
    pub radius: f64,
    /// Simulation time the walk starts (s); before it the person is not there.
    #[serde(default)]
    pub start_s: f64,
    /// Simulation time the person leaves the scene (s); `None` = never.
    #[serde(default)]
    pub end_s: Option<f64>,
}

fn default_walk_speed() -> f64 {
    1.2
}
fn default_walker_radius() -> f64 {
    0.2
}

impl Walker {
    /// Centre at time `t`, or `None` when absent.
    pub fn position(&self, t: f64) -> Option<[f64; 2]> {
        if t < self.start_s || self.end_s.is_some_and(|e| t > e) {
            return None;
        }
        let len = (self.to[0] - self.from[0]).hypot(self.to[1] - self.from[1]);
        if len < 1e-9 || self.speed <= 0.0 {
            return Some(self.from);
        }
        let s = ((t - self.start_s) * self.speed) % (2.0 * len);
        let f = if s <= len { s / len } else { 2.0 - s / len };
        Some([
            self.from[0] + f * (self.to[0] - self.from[0]),
            self.from[1] + f * (self.to[1] - self.from[1]),
        ])
    }
}

/// What a world file (YAML) holds besides the map.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WorldSpec {
    /// Hidden static obstacles: YAML tags (`- !box {...}`) or one-key maps
    /// (`- box: {...}`, what other YAML tools read without custom tags).
    #[serde(default, deserialize_with = "tagged_or_singleton_map")]
    pub obstacles: Vec<Shape>,
    /// A Nav2 map (YAML) on the same grid whose occupied cells are extra hidden obstacles.
    #[serde(default)]
    pub obstacle_layer: Option<String>,
    /// People walking around.
    #[serde(default)]
    pub people: Vec<Walker>,
}

/// Reads shapes written either as YAML-tagged enums or as one-key maps.
fn tagged_or_singleton_map<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<Shape>, D::Error> {
    use serde::de::Error;
    let values = Vec::<serde_yaml::Value>::deserialize(d)?;
    values
        .into_iter()
        .enumerate()
        .map(|(k, v)| {
            // `!box {..}` becomes `{box: {..}}`: one form to read.
            let v = match v {
                serde_yaml::Value::Tagged(t) => {
                    let name = t.tag.to_string();
                    let mut m = serde_yaml::Mapping::new();
                    m.insert(name.trim_start_matches('!').into(), t.value);
                    serde_yaml::Value::Mapping(m)
                }
                other => other,
            };
            let shape: Result<Shape, _> = serde_yaml::with::singleton_map::deserialize(v);
            shape.map_err(|e| D::Error::custom(format!("obstacles[{k}]: {e}")))
        })
        .collect()
}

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
        for (k, o) in spec.obstacles.iter().enumerate() {
            let ok = match *o {
                Shape::Box { center, size, yaw } => {
                    center.iter().chain(size.iter()).all(|v| v.is_finite())
                        && yaw.is_finite()
                        && size.iter().all(|&s| s > 0.0)
                }
                Shape::Cylinder { center, radius } => {
                    center.iter().all(|v| v.is_finite()) && radius > 0.0
                }
            };
            if !ok {
                return Err(SimError::World(format!(
                    "obstacle {k}: sizes must be positive and values finite: {o:?}"
                )));
            }
        }
        for (k, w) in spec.people.iter().enumerate() {
            if !(w.speed.is_finite() && w.speed >= 0.0 && w.radius > 0.0) {
                return Err(SimError::World(format!(
                    "person {k}: speed must be >= 0 and radius > 0"
                )));
            }
        }
        Ok(Self {
            map,
            solid,
            obstacles: spec.obstacles,
            people: spec.people,
        })
    }

    /// Reads a world YAML (`WorldSpec`) next to an already loaded map.
    pub fn load(map: OccupancyGrid, spec_path: &Path) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(spec_path)
            .map_err(|e| SimError::World(format!("{}: {e}", spec_path.display())))?;
        let spec: WorldSpec = serde_yaml::from_str(&text)
            .map_err(|e| SimError::World(format!("{}: {e}", spec_path.display())))?;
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
    fn rotated_box_and_walker_motion() {
        let b = Shape::Box {
            center: [0.0, 0.0],
            size: [2.0, 1.0],
            yaw: std::f64::consts::FRAC_PI_2,
        };
        assert!(b.contains([0.0, 0.9]) && !b.contains([0.9, 0.0]));
        let d = b.ray_hit([-5.0, 0.0], [1.0, 0.0]).unwrap();
        assert!((d - 4.5).abs() < 1e-9);
        let w = Walker {
            from: [0.0, 0.0],
            to: [2.0, 0.0],
            speed: 1.0,
            radius: 0.2,
            start_s: 0.0,
            end_s: Some(10.0),
        };
        assert_eq!(w.position(1.0), Some([1.0, 0.0]));
        assert_eq!(w.position(3.0), Some([1.0, 0.0]));
        assert_eq!(w.position(11.0), None);
    }

    #[test]
    fn bad_world_specs_are_named() {
        let spec = WorldSpec {
            obstacles: vec![Shape::Cylinder {
                center: [0.0, 0.0],
                radius: -1.0,
            }],
            ..Default::default()
        };
        let e = World::new(room(), spec, Path::new("."))
            .unwrap_err()
            .to_string();
        assert!(e.contains("obstacle 0"), "{e}");
        let bad: Result<WorldSpec, _> =
            serde_yaml::from_str("obstacles: [{sphere: {center: [0,0]}}]");
        assert!(bad.unwrap_err().to_string().contains("sphere"));
        // Both spellings of a shape read the same.
        let tagged: WorldSpec = serde_yaml::from_str(
            "obstacles:\n  - !box { center: [3.0, 8.2], size: [1.2, 1.0], yaw: 0.3 }\n  - !cylinder { center: [1, 2], radius: 0.4 }\n",
        )
        .unwrap();
        let mapped: WorldSpec = serde_yaml::from_str(
            "obstacles:\n  - box: { center: [3.0, 8.2], size: [1.2, 1.0], yaw: 0.3 }\n  - cylinder: { center: [1, 2], radius: 0.4 }\n",
        )
        .unwrap();
        assert_eq!(tagged, mapped);
        assert_eq!(tagged.obstacles.len(), 2);
        // The bundled demo world still reads.
        let demo = include_str!("../../../launch_configs/demo/hidden_obstacles.yaml");
        let demo: WorldSpec = serde_yaml::from_str(demo).unwrap();
        assert_eq!(demo.obstacles.len(), 3);
    }
}
