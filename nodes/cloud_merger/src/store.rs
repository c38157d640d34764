//! Merging a scan store (the scan_station node's folder of persisted stations) into one
//! site cloud on disk: `site.ply` and `merge.json`, as the CLI and the node both do it.

use std::path::{Path, PathBuf};

use anyhow::Context;
use bimscan_formats::merge_report::MergeReport;
use bimscan_formats::scan_store::ScanStore;
use bimscan_maps::cloud::io::ply::{write_ply, PlyWriteOptions};
use bimscan_maps::cloud::io::read_cloud;

use crate::{merge_stations, MergeParams, MergeResult, StationCloud};

/// What [`merge_store`] wrote.
pub struct StoreMerge {
    /// The merged cloud file (`site.ply`, in `map`).
    pub ply: PathBuf,
    /// The report (`merge.json`).
    pub report: PathBuf,
    /// The merge itself.
    pub result: MergeResult,
    /// Seconds from reading the first station to the written files.
    pub seconds: f64,
}

/// Reads every station of the store at `store_dir`, merges them and writes `site.ply` and
/// `merge.json` into `output`. A station whose file does not hold the points its record
/// announces is an error naming it (a half-written scan is never merged).
pub fn merge_store(
    store_dir: &Path,
    params: &MergeParams,
    output: &Path,
) -> anyhow::Result<StoreMerge> {
    let started = std::time::Instant::now();
    let store = ScanStore::open(store_dir)?;
    let records = store.records()?;
    anyhow::ensure!(
        !records.is_empty(),
        "{}: the scan store holds no stations",
        store_dir.display()
    );
    let mut stations = Vec::with_capacity(records.len());
    for r in &records {
        let (cloud, report) = read_cloud(&r.uri)
            .with_context(|| format!("station {}: reading {}", r.station_id, r.uri))?;
        anyhow::ensure!(
            cloud.len() as u64 == r.point_count,
            "station {}: {} holds {} points, the record says {} ({report:?})",
            r.station_id,
            r.uri,
            cloud.len(),
            r.point_count
        );
        stations.push(StationCloud {
            id: r.station_id.clone(),
            cloud,
            prior: r.pose,
        });
    }
    let result = merge_stations(&stations, params)?;
    std::fs::create_dir_all(output).with_context(|| format!("creating {}", output.display()))?;
    let ply = output.join("site.ply");
    write_ply(&ply, &result.cloud, &PlyWriteOptions::default())
        .with_context(|| format!("writing {}", ply.display()))?;
    let seconds = started.elapsed().as_secs_f64();
    let report = output.join("merge.json");
    MergeReport {
        frame: "map".into(),
        cloud: ply.to_string_lossy().into_owned(),
        points: result.cloud.len(),
        seconds,
        stations: result.stations.clone(),
    }
    .write(&report)?;
    Ok(StoreMerge {
        ply,
        report,
        result,
        seconds,
    })
}
