//! `bimscan merge`: station clouds of a scan store -> one site cloud in `map`.

use std::path::PathBuf;

use anyhow::Context;
use bimscan_cloud_merger::{merge_stations, MergeParams, StationCloud};
use bimscan_maps::cloud::io::ply::{write_ply, PlyWriteOptions};
use bimscan_maps::cloud::io::read_cloud;
use bimscan_scan_station::ScanStore;

/// Arguments of `bimscan merge`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scan store folder written by `bimscan scan` or the scan_station node.
    pub store: PathBuf,
    /// Merge parameters (YAML, keys of the merger's parameters).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Keep one point per voxel of this size in the output (metres, 0 keeps all).
    #[arg(long, default_value_t = 0.0)]
    pub voxel: f64,
    /// Output folder: `site.ply` and `merge.json`.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

/// Merges the store; returns the path of the merged cloud.
pub fn merge_store(args: &Args) -> anyhow::Result<PathBuf> {
    let mut params: MergeParams = match &args.params {
        Some(p) => serde_yaml::from_str(
            &std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?,
        )
        .with_context(|| format!("{}: invalid merge parameters", p.display()))?,
        None => MergeParams::default(),
    };
    params.output_voxel_m = args.voxel;
    let store = ScanStore::open(&args.store)?;
    let records = store.records()?;
    anyhow::ensure!(
        !records.is_empty(),
        "{}: the scan store holds no stations",
        args.store.display()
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
            prior: r.isometry(),
        });
    }
    let started = std::time::Instant::now();
    let result = merge_stations(&stations, &params)?;
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("creating {}", args.output.display()))?;
    let ply = args.output.join("site.ply");
    write_ply(&ply, &result.cloud, &PlyWriteOptions::default())
        .with_context(|| format!("writing {}", ply.display()))?;
    let report = serde_json::json!({
        "frame": "map",
        "cloud": ply.to_string_lossy(),
        "points": result.cloud.len(),
        "seconds": started.elapsed().as_secs_f64(),
        "stations": result.stations,
    });
    std::fs::write(
        args.output.join("merge.json"),
        serde_json::to_string_pretty(&report)?,
    )?;
    for s in &result.stations {
        println!(
            "merge: {} corrected by {:.1} mm / {:.3} deg, overlap {:.0} %, rms {:.1} mm{}",
            s.id,
            s.correction_m * 1000.0,
            s.correction_deg,
            s.overlap * 100.0,
            s.rms_mm,
            s.note
                .as_deref()
                .map(|n| format!(" ({n})"))
                .unwrap_or_default()
        );
    }
    println!(
        "merge: {} points -> {} in {:.1} s",
        result.cloud.len(),
        ply.display(),
        started.elapsed().as_secs_f64()
    );
    Ok(ply)
}

/// Runs `bimscan merge`.
pub fn run(args: Args) -> anyhow::Result<()> {
    merge_store(&args).map(|_| ())
}
