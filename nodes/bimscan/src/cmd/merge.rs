//! `bimscan merge`: station clouds of a scan store -> one site cloud in `map`.

use std::path::PathBuf;

use anyhow::Context;
use bimscan_cloud_merger::store::merge_store as merge_scan_store;
use bimscan_cloud_merger::MergeParams;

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
    let merged = merge_scan_store(&args.store, &params, &args.output)?;
    for s in &merged.result.stations {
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
        merged.result.cloud.len(),
        merged.ply.display(),
        merged.seconds
    );
    Ok(merged.ply)
}

/// Runs `bimscan merge`.
pub fn run(args: Args) -> anyhow::Result<()> {
    merge_store(&args).map(|_| ())
}
