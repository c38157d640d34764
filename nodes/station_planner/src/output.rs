//! `stations.json`, exactly as issue 5 lays it out:
//! `{"frame":"map","stations":[{"id","x","y","yaw","room","order"}],"coverage":{"wall":ratio,"floor":ratio},"uncovered":[[x,y],...],"rooms":N}`.

use serde::{Deserialize, Serialize};

use crate::Plan;

/// The file's top level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StationsFile {
    /// Always `map`.
    pub frame: String,
    /// Stations in tour order.
    pub stations: Vec<StationEntry>,
    /// Coverage ratios.
    pub coverage: CoverageEntry,
    /// Wall points no station sees, `[x, y]` m.
    pub uncovered: Vec<[f64; 2]>,
    /// Number of rooms.
    pub rooms: usize,
}

/// One station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StationEntry {
    /// Id (`s01`, ...).
    pub id: String,
    /// Position, m.
    pub x: f64,
    /// Position, m.
    pub y: f64,
    /// Heading, rad.
    pub yaw: f64,
    /// Room label.
    pub room: u32,
    /// Tour position, 0-based.
    pub order: usize,
}

/// Coverage ratios, 0..1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoverageEntry {
    /// Coverable wall surface seen.
    pub wall: f64,
    /// Floor seen.
    pub floor: f64,
}

/// Rounds to millimetres / 1e-4 so the file stays readable.
fn mm(v: f64) -> f64 {
    (v * 1000.0).round() / 1000.0
}

impl StationsFile {
    /// The file for `plan`.
    pub fn from_plan(plan: &Plan) -> Self {
        Self {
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
}
