//! `stations.json` of a plan. The file's schema, reader and writer are
//! [`bimscan_formats::stations`]; this is the planner's side: a [`Plan`] rounded into it.

use bimscan_formats::stations::{CoverageEntry, StationEntry, StationsFile};

use crate::Plan;

/// Rounds to millimetres / 1e-4 so the file stays readable.
fn mm(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

/// The `stations.json` content for `plan`.
pub fn stations_file(plan: &Plan) -> StationsFile {
    StationsFile {
        frame: "map".into(),
        stations: plan
            .stations
            .iter()
            .map(|s| StationEntry {
                id: s.id.clone(),
                x: mm(s.x),
                y: mm(s.y),
                yaw: (s.yaw * 1e4).round() / 1e4,
                room: s.room,
                order: s.order,
            })
            .collect(),
        coverage: CoverageEntry {
            wall: (plan.wall_coverage * 1e4).round() / 1e4,
            floor: (plan.floor_coverage * 1e4).round() / 1e4,
        },
        uncovered: plan
            .uncovered
            .iter()
            .map(|p| [mm(p[0]), mm(p[1])])
            .collect(),
        rooms: plan.rooms.rooms.len(),
    }
}
