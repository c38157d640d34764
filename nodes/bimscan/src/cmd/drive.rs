//! The demo's lidar drive: the simulated Ridgeback drives the planned tour once through the
//! world with hidden obstacles, recording `/scan`, `/tf`, `/tf_static` into an MCAP bag.

use std::path::Path;

/// Records the drive; returns a one-line summary.
pub fn record_drive(
    map_yaml: &Path,
    world_yaml: &Path,
    stations_json: &Path,
    bag: &Path,
    start: [f64; 2],
) -> anyhow::Result<String> {
    let _ = (map_yaml, world_yaml, stations_json, bag, start);
    anyhow::bail!("the simulated drive recorder is not wired yet")
}
