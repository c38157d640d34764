//! A scenario file: which map, what the BIM does not know, where the base starts, which route
//! it drives and the simulator parameters (seed, drift, faults). One YAML file feeds the
//! recorder (`sim_record`), the `sim_base` node and the tests, so they drive the same world.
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
//! sim:                          # SimParams; every key optional
//!   seed: 7
//!   faults:
//!     - {start_s: 4.0, duration_s: 1.5, dx_m: 0.10}
//! ```

use std::path::{Path, PathBuf};

use bimscan_core::robot::RobotModel;
use bimscan_core::Pose2;
use bimscan_maps::grid::{nav2, OccupancyGrid};

use crate::base::sim::{SimParams, Simulator};
use crate::base::world::World;
use crate::base::SimError;

/// The parsed scenario file, with the simulator's parameters as its `sim:` section.
pub type ScenarioFile = bimscan_formats::scenario::ScenarioFile<SimParams>;

/// A scenario with its map loaded.
#[derive(Debug, Clone)]
pub struct Scenario {
    /// Where the map came from.
    pub map_path: PathBuf,
    /// The BIM map.
    pub map: OccupancyGrid,
    /// The directory relative paths of the file resolve against.
    pub base_dir: PathBuf,
    /// The file's content.
    pub file: ScenarioFile,
}

impl Scenario {
    /// Reads a scenario YAML and the map it names.
    pub fn load(path: &Path) -> Result<Self, SimError> {
        let file = ScenarioFile::read(path).map_err(|e| SimError::World(e.to_string()))?;
        let base_dir = path.parent().unwrap_or(Path::new(".")).to_path_buf();
        Self::from_file(file, &base_dir)
    }

    /// A scenario from its parsed content; `base_dir` resolves the relative paths.
    pub fn from_file(file: ScenarioFile, base_dir: &Path) -> Result<Self, SimError> {
        let map_path = base_dir.join(&file.map);
        let map = nav2::read_map(&map_path)
            .map_err(|e| SimError::World(format!("map {}: {e}", map_path.display())))?;
        file.validate()
            .map_err(|e| SimError::World(e.to_string()))?;
        file.sim.validate()?;
        Ok(Self {
            map_path,
            map,
            base_dir: base_dir.to_path_buf(),
            file,
        })
    }

    /// The route as poses.
    pub fn route(&self) -> Vec<Pose2> {
        self.file
            .route
            .iter()
            .map(|g| Pose2::new(g[0], g[1], g[2]))
            .collect()
    }

    /// The start pose.
    pub fn start(&self) -> Pose2 {
        let s = self.file.start;
        Pose2::new(s[0], s[1], s[2])
    }

    /// The world (map + hidden obstacles + people).
    pub fn world(&self) -> Result<World, SimError> {
        World::new(self.map.clone(), self.file.world.clone(), &self.base_dir)
    }

    /// The simulator standing at the start pose, with the bundled Ridgeback whose front
    /// laser is named `sim.laser_frame`.
    pub fn simulator(&self) -> Result<Simulator, SimError> {
        let robot = RobotModel::ridgeback(&self.file.sim.laser_frame)?;
        Simulator::new(self.world()?, robot, self.file.sim.clone(), self.start())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bad_scenarios_are_named() {
        let e: Result<ScenarioFile, _> = serde_yaml::from_str("map: m.yaml\nstart: [0, 0]\n");
        assert!(e.is_err(), "a 2-element start must be refused");
        let e: Result<ScenarioFile, _> =
            serde_yaml::from_str("map: m.yaml\nstart: [0, 0, 0]\nroute_typo: []\n");
        assert!(e.unwrap_err().to_string().contains("route_typo"));
        let f: ScenarioFile = serde_yaml::from_str(
            "map: nowhere.yaml\nstart: [0, 0, 0]\nworld:\n  obstacles:\n    - box: {center: [1, 2], size: [0.3, 0.4]}\n    - cylinder: {center: [3, 4], radius: 0.2}\nsim: {seed: 3, faults: [{start_s: 1, duration_s: 1, dx_m: 0.1}]}\n",
        )
        .unwrap();
        assert_eq!(f.world.obstacles.len(), 2);
        assert_eq!(f.sim.seed, 3);
        assert_eq!(f.sim.faults[0].dx_m, 0.1);
        let e = Scenario::from_file(f, Path::new("/nonexistent")).unwrap_err();
        assert!(e.to_string().contains("nowhere.yaml"), "{e}");
    }
}
