//! `bimscan obstacles`: add the obstacles a recorded drive saw to the BIM map.
//!
//! `bimscan obstacles --map MAP.yaml --bag DRIVE [--scan-topic /scan] -o DIR` writes
//! `DIR/map_updated.{yaml,pgm,png}` (Nav2 format, the input map's grid), `DIR/gate.csv`
//! (`stamp,ratio,accepted`, one row per scan; `nan,0` for a scan TF could not place) and
//! `DIR/obstacles.json` (the blobs with their footprints, and the gate counters).

use std::path::PathBuf;

use anyhow::Context;
use bimscan_maps::grid::{nav2, preview};
use bimscan_obstacle_mapper::params::NodeParams;
use bimscan_obstacle_mapper::{gate_csv, offline, MapperParams, Outcome};

/// Arguments of `bimscan obstacles`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The BIM map (Nav2 YAML) the drive was localized in.
    #[arg(long)]
    pub map: PathBuf,
    /// The drive: a rosbag2 folder or an .mcap file with the scans, /tf and /tf_static.
    #[arg(long)]
    pub bag: PathBuf,
    /// LaserScan topic.
    #[arg(long, default_value = "/scan")]
    pub scan_topic: String,
    /// Mapper parameters: the node's ROS 2 parameter file, or its keys at the top level
    /// (nested `evidence:`).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// Frame the map is in (e.g. `odom` for a bag without localization).
    #[arg(long)]
    pub map_frame: Option<String>,
    /// Output directory.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

/// Runs `bimscan obstacles`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let map = nav2::read_map(&args.map)?;
    let mut params = match &args.params {
        None => MapperParams::default(),
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            NodeParams::from_yaml(&text, &p.display().to_string())
                .with_context(|| format!("{}: not obstacle_mapper parameters", p.display()))?
                .mapper
        }
    };
    if let Some(f) = args.map_frame {
        params.map_frame = f;
    }
    let run = offline::run(map, &args.bag, &args.scan_topic, params)
        .with_context(|| format!("running the mapper over {}", args.bag.display()))?;
    std::fs::create_dir_all(&args.output)
        .with_context(|| format!("creating {}", args.output.display()))?;
    let yaml = args.output.join("map_updated.yaml");
    nav2::write_map(&run.map_updated, &yaml)?;
    preview::write_png(&run.map_updated, &args.output.join("map_updated.png"))?;
    let csv = args.output.join("gate.csv");
    std::fs::write(&csv, gate_csv(&run.outcomes))
        .with_context(|| format!("writing {}", csv.display()))?;
    let skipped: Vec<&str> = run
        .outcomes
        .iter()
        .filter_map(|o| match o {
            Outcome::Skipped { reason, .. } => Some(reason.as_str()),
            Outcome::Gated(_) => None,
        })
        .collect();
    let report = serde_json::json!({
        "scans": run.outcomes.len(),
        "accepted": run.stats.accepted,
        "rejected": run.stats.rejected,
        "skipped": skipped.len(),
        "first_skip_reason": skipped.first(),
        "bad_transforms": run.bad_transforms,
        "blobs": run.blobs.iter().map(|b| serde_json::json!({
            "area_m2": b.area_m2,
            "centroid": b.centroid,
            "bounds": b.bounds,
            "footprint": b.footprint,
            "cells": b.cells.len() + b.filled.len(),
        })).collect::<Vec<_>>(),
    });
    let json = args.output.join("obstacles.json");
    std::fs::write(&json, serde_json::to_string_pretty(&report)?)
        .with_context(|| format!("writing {}", json.display()))?;
    println!(
        "{} scans: {} accepted, {} rejected, {} without a pose; {} obstacle blobs -> {}",
        run.outcomes.len(),
        run.stats.accepted,
        run.stats.rejected,
        skipped.len(),
        run.blobs.len(),
        args.output.display()
    );
    if let Some(r) = skipped.first() {
        eprintln!("first scan without a pose: {r}");
    }
    if !run.bad_transforms.is_empty() {
        eprintln!(
            "{} transforms ignored, first: {}",
            run.bad_transforms.len(),
            run.bad_transforms[0]
        );
    }
    Ok(())
}
