//! Planner parameters: scanner, robot, rooms, candidates, coverage, registration, tour.
//! Defaults come from `../shared/reference/hardware.md` (FARO Focus S70 on a Ridgeback).

use bimscan_core::params::{Layout, ParamError, ParamSet};
use serde::{Deserialize, Serialize};

use crate::error::PlanError;

/// The node name the planner's parameter files are read for (`station_planner:` or `/**`
/// blocks of a ROS 2 parameter file).
const NODE: &str = "/station_planner";

/// The FARO scanner as the planner models it.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScannerParams {
    /// Closest useful range, m (S70: 0.6 m).
    pub min_range_m: f64,
    /// Farthest useful range, m (S70: 70 m; point spacing usually limits it first).
    pub max_range_m: f64,
    /// Half-angle of the blind cone below the scanner, from the vertical, degrees (the
    /// mirror covers -62.5°..+90°, about a 60° cone; hardware.md).
    pub blind_cone_half_angle_deg: f64,
    /// Height of the scanner's optical centre above the floor, m; `None` = from the URDF's
    /// `scanner_link` (plus the floor offset), or 1.3 m without a URDF.
    pub mount_height_m: Option<f64>,
    /// Largest incidence angle (from the surface normal) at which a surface still counts as
    /// scanned, degrees (Soudarissanane and Lindenbergh 2011: quality drops beyond ~70°).
    pub max_incidence_deg: f64,
    /// Angular step of the scan, degrees (resolution 1/4: 360°/10240).
    pub angular_step_deg: f64,
    /// Largest acceptable point spacing on a wall, m: a wall cell counts only where
    /// `range · step / cos(incidence)` stays below it.
    pub max_point_spacing_m: f64,
}

impl Default for ScannerParams {
    fn default() -> Self {
        Self {
            min_range_m: 0.6,
            max_range_m: 70.0,
            blind_cone_half_angle_deg: 30.0,
            mount_height_m: None,
            max_incidence_deg: 70.0,
            angular_step_deg: 360.0 / 10240.0,
            max_point_spacing_m: 0.010,
        }
    }
}

/// The robot's footprint and driving clearance.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobotParams {
    /// URDF to read the footprint from (collision box of `footprint_link`) and the scanner
    /// height (`scanner_link`); relative paths are from the working directory.
    pub urdf: Option<String>,
    /// Link whose collision box is the footprint.
    pub footprint_link: String,
    /// Link at the scanner's optical centre.
    pub scanner_link: String,
    /// Footprint length along x, m, when no URDF is given (Ridgeback: 0.96 m).
    pub length_m: f64,
    /// Footprint width along y, m, when no URDF is given (Ridgeback: 0.80 m).
    pub width_m: f64,
    /// Extra clearance around the footprint, m.
    pub padding_m: f64,
}

impl Default for RobotParams {
    fn default() -> Self {
        Self {
            urdf: None,
            footprint_link: "chassis_link".into(),
            scanner_link: "faro_scanner".into(),
            length_m: 0.96,
            width_m: 0.80,
            padding_m: 0.0,
        }
    }
}

/// Room segmentation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RoomSegParams {
    /// Widest door to close when no BIM door widths are given, m.
    pub door_width_m: f64,
    /// Added to the widest BIM door, m.
    pub door_margin_m: f64,
    /// Smaller regions join a neighbouring room, m².
    pub min_room_area_m2: f64,
}

impl Default for RoomSegParams {
    fn default() -> Self {
        Self {
            door_width_m: 1.0,
            door_margin_m: 0.05,
            min_room_area_m2: 1.0,
        }
    }
}

/// Everything the planner needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PlannerParams {
    /// Scanner model.
    pub scanner: ScannerParams,
    /// Robot model.
    pub robot: RobotParams,
    /// Room segmentation.
    pub rooms: RoomSegParams,
    /// Smallest spacing of the candidate lattice, m.
    pub candidate_spacing_m: f64,
    /// Aim for about this many candidates per room (big rooms get a coarser lattice) ...
    pub candidates_per_room: usize,
    /// ... but never a lattice coarser than this, m (a big open floor needs candidates
    /// close enough together for neighbouring stations to register).
    pub max_candidate_spacing_m: f64,
    /// Fraction of a room's coverable wall cells its own stations must see before the
    /// planner moves on (the global verification then closes every remaining gap).
    pub room_coverage_target: f64,
    /// Weight of a floor sample relative to a wall cell in the greedy gain.
    pub floor_weight: f64,
    /// Floor samples every this many metres.
    pub floor_sample_m: f64,
    /// Registration: each station after the first shares at least this many wall cells ...
    pub min_overlap_wall_cells: usize,
    /// ... or this much seen floor (m²) with an earlier station.
    pub min_overlap_floor_m2: f64,
    /// Cell size of the grid the tour's shortest paths run on, m.
    pub tour_cell_m: f64,
}

impl Default for PlannerParams {
    fn default() -> Self {
        Self {
            scanner: ScannerParams::default(),
            robot: RobotParams::default(),
            rooms: RoomSegParams::default(),
            candidate_spacing_m: 0.5,
            candidates_per_room: 40,
            max_candidate_spacing_m: 3.0,
            room_coverage_target: 0.98,
            floor_weight: 0.05,
            floor_sample_m: 0.25,
            min_overlap_wall_cells: 60,
            min_overlap_floor_m2: 2.0,
            tour_cell_m: 0.2,
        }
    }
}

impl PlannerParams {
    /// Reads a parameter file: either these keys at the top level, or a ROS 2 parameter file
    /// (`station_planner: ros__parameters: {...}` or `/**: ros__parameters: {...}`).
    pub fn from_yaml(text: &str) -> Result<Self, PlanError> {
        let mut set = ParamSet::new(NODE);
        set.apply_yaml(text, "planner parameters", Layout::RosOrPlain)
            .map_err(params_error)?;
        let p: PlannerParams = set.into_params().map_err(params_error)?;
        p.validate()?;
        Ok(p)
    }

    /// These parameters with `name:=value` (or `name=value`) assignments applied, dotted
    /// names for nested ones (`scanner.max_incidence_deg:=65`), validated.
    pub fn with_overrides<S: AsRef<str>>(&self, assignments: &[S]) -> Result<Self, PlanError> {
        let mut set = ParamSet::from_struct(NODE, self).map_err(params_error)?;
        set.apply_assignments(assignments, "request")
            .map_err(params_error)?;
        let p: PlannerParams = set.into_params().map_err(params_error)?;
        p.validate()?;
        Ok(p)
    }

    /// Refuses absurd values with a message naming the parameter.
    pub fn validate(&self) -> Result<(), PlanError> {
        let s = &self.scanner;
        let bad =
            |name: &str, v: f64, why: &str| Err(PlanError::Params(format!("{name} = {v}: {why}")));
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !(s.min_range_m.is_finite() && s.min_range_m >= 0.0) {
            return bad("scanner.min_range_m", s.min_range_m, "must be ≥ 0");
        }
        if !pos(s.max_range_m) || s.max_range_m <= s.min_range_m {
            return bad(
                "scanner.max_range_m",
                s.max_range_m,
                "must be > min_range_m",
            );
        }
        if !(0.0..90.0).contains(&s.blind_cone_half_angle_deg) {
            return bad(
                "scanner.blind_cone_half_angle_deg",
                s.blind_cone_half_angle_deg,
                "must be in [0, 90)",
            );
        }
        if let Some(h) = s.mount_height_m {
            if !(pos(h) && h < 10.0) {
                return bad("scanner.mount_height_m", h, "must be in (0, 10) m");
            }
        }
        if !(s.max_incidence_deg > 0.0 && s.max_incidence_deg < 90.0) {
            return bad(
                "scanner.max_incidence_deg",
                s.max_incidence_deg,
                "must be in (0, 90)",
            );
        }
        if !(pos(s.angular_step_deg) && s.angular_step_deg < 5.0) {
            return bad(
                "scanner.angular_step_deg",
                s.angular_step_deg,
                "must be in (0, 5)",
            );
        }
        if !pos(s.max_point_spacing_m) {
            return bad(
                "scanner.max_point_spacing_m",
                s.max_point_spacing_m,
                "must be > 0",
            );
        }
        let r = &self.robot;
        if !(pos(r.length_m) && r.length_m < 10.0) {
            return bad("robot.length_m", r.length_m, "must be in (0, 10) m");
        }
        if !(pos(r.width_m) && r.width_m < 10.0) {
            return bad("robot.width_m", r.width_m, "must be in (0, 10) m");
        }
        if !(r.padding_m.is_finite() && (0.0..2.0).contains(&r.padding_m)) {
            return bad("robot.padding_m", r.padding_m, "must be in [0, 2) m");
        }
        if !(pos(self.rooms.door_width_m) && self.rooms.door_width_m < 10.0) {
            return bad(
                "rooms.door_width_m",
                self.rooms.door_width_m,
                "must be in (0, 10) m",
            );
        }
        if !(self.rooms.door_margin_m.is_finite() && self.rooms.door_margin_m.abs() < 1.0) {
            return bad(
                "rooms.door_margin_m",
                self.rooms.door_margin_m,
                "must be in (-1, 1) m",
            );
        }
        if !(self.rooms.min_room_area_m2.is_finite() && self.rooms.min_room_area_m2 >= 0.0) {
            return bad(
                "rooms.min_room_area_m2",
                self.rooms.min_room_area_m2,
                "must be ≥ 0",
            );
        }
        if !(pos(self.candidate_spacing_m) && self.candidate_spacing_m < 20.0) {
            return bad(
                "candidate_spacing_m",
                self.candidate_spacing_m,
                "must be in (0, 20) m",
            );
        }
        if !(self.max_candidate_spacing_m >= self.candidate_spacing_m
            && self.max_candidate_spacing_m < 50.0)
        {
            return bad(
                "max_candidate_spacing_m",
                self.max_candidate_spacing_m,
                "must be in [candidate_spacing_m, 50) m",
            );
        }
        if self.candidates_per_room == 0 {
            return bad("candidates_per_room", 0.0, "must be ≥ 1");
        }
        if !(self.room_coverage_target > 0.0 && self.room_coverage_target <= 1.0) {
            return bad(
                "room_coverage_target",
                self.room_coverage_target,
                "must be in (0, 1]",
            );
        }
        if !(self.floor_weight.is_finite() && self.floor_weight >= 0.0) {
            return bad("floor_weight", self.floor_weight, "must be ≥ 0");
        }
        if !(pos(self.floor_sample_m) && self.floor_sample_m < 10.0) {
            return bad(
                "floor_sample_m",
                self.floor_sample_m,
                "must be in (0, 10) m",
            );
        }
        if !(self.min_overlap_floor_m2.is_finite() && self.min_overlap_floor_m2 >= 0.0) {
            return bad(
                "min_overlap_floor_m2",
                self.min_overlap_floor_m2,
                "must be ≥ 0",
            );
        }
        if !(pos(self.tour_cell_m) && self.tour_cell_m < 5.0) {
            return bad("tour_cell_m", self.tour_cell_m, "must be in (0, 5) m");
        }
        Ok(())
    }
}

fn params_error(e: ParamError) -> PlanError {
    PlanError::Params(e.to_string())
}

/// The station_planner node's own parameters (the planner's come from `params_file`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NodeParams {
    /// Planner parameter file ("" = the defaults).
    pub params_file: String,
    /// Plan from (`start_x`, `start_y`) instead of the middle of the largest drivable region.
    pub use_start: bool,
    /// Start x, m.
    pub start_x: f64,
    /// Start y, m.
    pub start_y: f64,
    /// Frame of the published plan.
    pub frame_id: String,
}

impl Default for NodeParams {
    fn default() -> Self {
        NodeParams {
            params_file: String::new(),
            use_start: false,
            start_x: 0.0,
            start_y: 0.0,
            frame_id: "map".into(),
        }
    }
}

impl NodeParams {
    /// The planner parameters `params_file` names (the defaults for "").
    pub fn planner(&self) -> Result<PlannerParams, PlanError> {
        if self.params_file.is_empty() {
            return Ok(PlannerParams::default());
        }
        let text = std::fs::read_to_string(&self.params_file)
            .map_err(|e| PlanError::Params(format!("reading {}: {e}", self.params_file)))?;
        PlannerParams::from_yaml(&text)
            .map_err(|e| PlanError::Params(format!("in {}: {e}", self.params_file)))
    }

    /// The start position, when `use_start` says to use one.
    pub fn start(&self) -> Option<[f64; 2]> {
        self.use_start.then_some([self.start_x, self.start_y])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_absurd_values_are_named() {
        PlannerParams::default().validate().unwrap();
        let mut p = PlannerParams::default();
        p.scanner.max_incidence_deg = 95.0;
        let e = p.validate().unwrap_err().to_string();
        assert!(e.contains("scanner.max_incidence_deg"), "{e}");
        let e = PlannerParams::from_yaml("candidate_spacing_m: -1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("candidate_spacing_m"), "{e}");
        let e = PlannerParams::from_yaml("candidate_spacin_m: 1\n")
            .unwrap_err()
            .to_string();
        assert!(e.contains("candidate_spacin_m"), "{e}");
    }

    #[test]
    fn reads_plain_and_ros_parameter_files() {
        let p = PlannerParams::from_yaml("scanner:\n  max_incidence_deg: 60\n").unwrap();
        assert_eq!(p.scanner.max_incidence_deg, 60.0);
        let p = PlannerParams::from_yaml(
            "station_planner:\n  ros__parameters:\n    candidate_spacing_m: 0.75\n    rooms:\n      door_width_m: 1.2\n",
        )
        .unwrap();
        assert_eq!(p.candidate_spacing_m, 0.75);
        assert_eq!(p.rooms.door_width_m, 1.2);
        // the shipped file reads and keeps the defaults it spells out
        let shipped = include_str!("../../../launch_configs/params/station_planner.yaml");
        let p = PlannerParams::from_yaml(shipped).unwrap();
        assert_eq!(p.scanner, ScannerParams::default());
        assert_eq!(
            p.robot.urdf.as_deref(),
            Some("nodes/sim_base/urdf/ridgeback.urdf")
        );
    }

    #[test]
    fn overrides_in_both_spellings_and_unknown_names() {
        let d = PlannerParams::default();
        let p = d
            .with_overrides(&["scanner.max_incidence_deg=65", "candidates_per_room:=20"])
            .unwrap();
        assert_eq!(p.scanner.max_incidence_deg, 65.0);
        assert_eq!(p.candidates_per_room, 20);
        assert_eq!(p.rooms, d.rooms);
        let p = d.with_overrides(&["scanner.mount_height_m=1.5"]).unwrap();
        assert_eq!(p.scanner.mount_height_m, Some(1.5));
        let e = d
            .with_overrides(&["scanner.max_incidenc=65"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("scanner.max_incidenc"), "{e}");
        let e = d
            .with_overrides(&["scanner.max_incidence_deg=95"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("scanner.max_incidence_deg"), "{e}");
        assert!(d.with_overrides(&["candidates_per_room"]).is_err());
    }
}
