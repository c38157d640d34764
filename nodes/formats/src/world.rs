//! The world file (YAML): what stands on the site that the BIM does not know. Hidden
//! static obstacles (boxes, cylinders, or a Nav2 obstacle layer on the map's grid) and people
//! walking back and forth. The simulated base drives among them, the simulated scanner sees
//! them.
//!
//! ```yaml
//! obstacles:
//!   - box: {center: [4.0, 1.6], size: [0.6, 0.4], yaw: 0.0}   # or `- !box {...}`
//!   - cylinder: {center: [7.6, 2.6], radius: 0.2}
//! obstacle_layer: layer.yaml                                  # optional, relative to the file
//! people:
//!   - {from: [1.2, 3.0], to: [6.0, 3.3], speed: 1.2, radius: 0.15, start_s: 2.0, end_s: 14.0}
//! ```

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::error::{read_yaml, FormatError};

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

    /// Smallest extent across (m): the issue's "at least 0.3 m across".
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

impl WorldSpec {
    /// Parses a world file's text (not validated; see [`WorldSpec::validate`]).
    pub fn from_yaml(text: &str) -> Result<Self, serde_yaml::Error> {
        serde_yaml::from_str(text)
    }

    /// Reads a world file (not validated; see [`WorldSpec::validate`]).
    pub fn read(path: &Path) -> Result<Self, FormatError> {
        read_yaml(path)
    }

    /// The world file's YAML (shapes written as YAML tags, `- !box {...}`, which
    /// [`WorldSpec::from_yaml`] reads back).
    pub fn to_yaml(&self) -> Result<String, serde_yaml::Error> {
        serde_yaml::to_string(self)
    }

    /// Checks sizes and values, naming the first bad obstacle or person.
    pub fn validate(&self) -> Result<(), FormatError> {
        for (k, o) in self.obstacles.iter().enumerate() {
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
                return Err(FormatError::Invalid(format!(
                    "obstacle {k}: sizes must be positive and values finite: {o:?}"
                )));
            }
        }
        for (k, w) in self.people.iter().enumerate() {
            if !(w.speed.is_finite() && w.speed >= 0.0 && w.radius > 0.0) {
                return Err(FormatError::Invalid(format!(
                    "person {k}: speed must be >= 0 and radius > 0"
                )));
            }
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        let e = spec.validate().unwrap_err().to_string();
        assert!(e.contains("obstacle 0"), "{e}");
        let spec = WorldSpec {
            people: vec![Walker {
                from: [0.0, 0.0],
                to: [1.0, 0.0],
                speed: -1.0,
                radius: 0.2,
                start_s: 0.0,
                end_s: None,
            }],
            ..Default::default()
        };
        let e = spec.validate().unwrap_err().to_string();
        assert!(e.contains("person 0"), "{e}");
        let bad = WorldSpec::from_yaml("obstacles: [{sphere: {center: [0,0]}}]");
        assert!(bad.unwrap_err().to_string().contains("sphere"));
        // Both spellings of a shape read the same.
        let tagged = WorldSpec::from_yaml(
            "obstacles:\n  - !box { center: [3.0, 8.2], size: [1.2, 1.0], yaw: 0.3 }\n  - !cylinder { center: [1, 2], radius: 0.4 }\n",
        )
        .unwrap();
        let mapped = WorldSpec::from_yaml(
            "obstacles:\n  - box: { center: [3.0, 8.2], size: [1.2, 1.0], yaw: 0.3 }\n  - cylinder: { center: [1, 2], radius: 0.4 }\n",
        )
        .unwrap();
        assert_eq!(tagged, mapped);
        assert_eq!(tagged.obstacles.len(), 2);
        // The bundled demo world still reads, and what is written reads back the same.
        let demo = include_str!("../../../launch_configs/demo/hidden_obstacles.yaml");
        let demo = WorldSpec::from_yaml(demo).unwrap();
        assert_eq!(demo.obstacles.len(), 3);
        demo.validate().unwrap();
        assert_eq!(
            WorldSpec::from_yaml(&demo.to_yaml().unwrap()).unwrap(),
            demo
        );
    }
}
