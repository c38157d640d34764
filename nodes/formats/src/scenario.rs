//! The drive scenario file (YAML): which map, what the BIM does not know, where the base
//! starts, which route it drives and the simulator parameters (seed, drift, faults). One file
//! feeds the recorder (`sim_record`, `bimscan drive`), the `sim_base` node and the tests, so
//! they drive the same world.
//!
//! ```yaml
//! map: ../../../shared/data/ifc/reference/AC20-FZK-Haus/00_Erdgeschoss.yaml  # relative to this file
//! world:
//!   obstacles:
//!     - box: {center: [4.0, 1.6], size: [0.6, 0.4], yaw: 0.0}
//!     - cylinder: {center: [7.6, 2.6], radius: 0.2}
//!   people:
//!     - {from: [1.2, 3.0], to: [6.0, 3.3], speed: 1.2, radius: 0.15, start_s: 2.0, end_s: 14.0}
//! start: [1.2, 1.0, 0.0]        # x, y, yaw (rad)
//! route:                        # NavigateToPose goals, in order
//!   - [2.5, 2.0, 0.0]
//! sim:                          # the simulator's parameters; every key optional
//!   seed: 7
//!   faults:
//!     - {start_s: 4.0, duration_s: 1.5, dx_m: 0.10}
//! ```
//!
//! The `sim:` section is the simulator's own parameter struct (also its ROS parameters), so
//! the file type is generic over it: `ScenarioFile<SimParams>`.

use std::path::Path;

use serde::de::DeserializeOwned;
use serde::{Deserialize, Serialize};

use crate::error::{read_yaml, FormatError};
use crate::world::WorldSpec;

/// The parsed scenario file; `S` is the simulator's parameter struct (the `sim:` section).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile<S> {
    /// The BIM map (Nav2 YAML), relative to the scenario file.
    pub map: String,
    /// Hidden obstacles and people.
    #[serde(default)]
    pub world: WorldSpec,
    /// Start pose `[x, y, yaw]`.
    pub start: [f64; 3],
    /// Goals `[x, y, yaw]` driven in order.
    #[serde(default)]
    pub route: Vec<[f64; 3]>,
    /// Simulator parameters.
    #[serde(default)]
    pub sim: S,
}

impl<S: Serialize + DeserializeOwned + Default> ScenarioFile<S> {
    /// Parses a scenario file's text (not validated; see [`ScenarioFile::validate`]).
    pub fn from_yaml(text: &str) -> Result<Self, serde_yaml::Error> {
        serde_yaml::from_str(text)
    }

    /// Reads a scenario file (not validated; see [`ScenarioFile::validate`]).
    pub fn read(path: &Path) -> Result<Self, FormatError> {
        read_yaml(path)
    }

    /// The scenario file's YAML.
    pub fn to_yaml(&self) -> Result<String, serde_yaml::Error> {
        serde_yaml::to_string(self)
    }

    /// Checks that the start and route poses are finite and the world is valid (the `sim:`
    /// section is the simulator's to check).
    pub fn validate(&self) -> Result<(), FormatError> {
        for (k, g) in self
            .route
            .iter()
            .chain(std::iter::once(&self.start))
            .enumerate()
        {
            if !g.iter().all(|v| v.is_finite()) {
                return Err(FormatError::Invalid(format!(
                    "pose {k} of start/route is not finite: {g:?}"
                )));
            }
        }
        self.world.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Stands in for the simulator's parameters.
    #[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
    #[serde(default, deny_unknown_fields)]
    struct Params {
        seed: u64,
    }

    #[test]
    fn bad_scenarios_are_named() {
        let e = ScenarioFile::<Params>::from_yaml("map: m.yaml\nstart: [0, 0]\n");
        assert!(e.is_err(), "a 2-element start must be refused");
        let e =
            ScenarioFile::<Params>::from_yaml("map: m.yaml\nstart: [0, 0, 0]\nroute_typo: []\n");
        assert!(e.unwrap_err().to_string().contains("route_typo"));
        let f = ScenarioFile::<Params>::from_yaml(
            "map: nowhere.yaml\nstart: [0, 0, 0]\nworld:\n  obstacles:\n    - box: {center: [1, 2], size: [0.3, 0.4]}\n    - cylinder: {center: [3, 4], radius: 0.2}\nsim: {seed: 3}\n",
        )
        .unwrap();
        assert_eq!(f.world.obstacles.len(), 2);
        assert_eq!(f.sim.seed, 3);
        f.validate().unwrap();
        assert_eq!(ScenarioFile::from_yaml(&f.to_yaml().unwrap()).unwrap(), f);
        let mut g = f.clone();
        g.route.push([1.0, f64::NAN, 0.0]);
        let e = g.validate().unwrap_err().to_string();
        assert!(e.contains("pose 0 of start/route"), "{e}");
    }
}
