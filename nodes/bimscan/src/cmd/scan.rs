//! `bimscan scan`: run the FARO station workflow for every station of a plan, on the
//! simulated S70 over a building model (plus obstacles the BIM does not know), persisting
//! each station in a scan store.

use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::Context;
use bimscan_bim::Model;
use bimscan_formats::scan_store::{ScanSettings, ScanStore, StationRecord};
use bimscan_formats::stations::StationsFile;
use bimscan_scan_station::{
    run_station, scanner_pose, SimulatedFaro, StationRequest, WorkflowOptions,
};
use bimscan_sim::scanner::NoiseModel;
use bimscan_sim::scenes::site::{building_scene, world_obstacles};
use nalgebra::Isometry3;

/// Arguments of `bimscan scan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// `stations.json` written by `bimscan plan`.
    #[arg(long)]
    pub stations: PathBuf,
    /// The building the simulated scanner sees (IFC; an as-built truth model for tests).
    #[arg(long)]
    pub ifc: PathBuf,
    /// Obstacles the BIM does not know (a sim_base world YAML with `obstacles:`).
    #[arg(long)]
    pub world: Option<PathBuf>,
    /// Height of the obstacles in the world file (metres).
    #[arg(long, default_value_t = 1.5)]
    pub obstacle_height: f64,
    /// Resolution divisor 1/n (1, 2, 4, 5, 8, 10, 16, 20, 32).
    #[arg(long, default_value_t = 16)]
    pub resolution: u32,
    /// Quality 1..=4.
    #[arg(long, default_value_t = 3)]
    pub quality: u32,
    /// Scanner optical centre above the floor (metres).
    #[arg(long, default_value_t = 1.3)]
    pub mount_height: f64,
    /// Localization error of the robot at each station, one sigma, cm (the merger corrects it).
    #[arg(long, default_value_t = 2.0)]
    pub pose_error_cm: f64,
    /// Pace the simulated scanner: 1 = real S70 timing (minutes per station), 0 = as fast as possible.
    #[arg(long, default_value_t = 0.0)]
    pub time_scale: f64,
    /// Random seed (noise and pose errors).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Scan store folder.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

/// Gaussian-ish deterministic perturbation of a pose: the robot's localization error.
fn perturb(pose: Isometry3<f64>, sigma_m: f64, seed: u64, k: usize) -> Isometry3<f64> {
    // A small LCG keeps this free of extra dependencies; three uniforms summed approximate a normal.
    let mut state = seed
        .wrapping_mul(6364136223846793005)
        .wrapping_add(1442695040888963407 ^ k as u64);
    let mut unit = || {
        let mut acc = 0.0;
        for _ in 0..3 {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            acc += (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5;
        }
        acc * 2.0
    };
    let (dx, dy, dyaw) = (unit() * sigma_m, unit() * sigma_m, unit() * sigma_m * 0.3);
    bimscan_core::pose::planar(dx, dy, dyaw) * pose
}

/// Scans every planned station; returns the records with the poses the robot believed.
pub fn scan_all(args: &Args) -> anyhow::Result<Vec<StationRecord>> {
    let stations = StationsFile::read(&args.stations)?.tour();
    anyhow::ensure!(
        !stations.is_empty(),
        "{}: the plan has no stations",
        args.stations.display()
    );
    let (model, warnings) =
        Model::open(&args.ifc).with_context(|| format!("reading {}", args.ifc.display()))?;
    if !warnings.is_empty() {
        eprintln!(
            "scan: {} warnings while reading {}",
            warnings.len(),
            args.ifc.display()
        );
    }
    let obstacles = match &args.world {
        Some(w) => world_obstacles(w, args.obstacle_height)?,
        None => Vec::new(),
    };
    let scene = Arc::new(building_scene(&model, obstacles)?);
    let settings = ScanSettings {
        resolution: args.resolution,
        quality: args.quality,
        ..Default::default()
    };
    settings.validate()?;
    anyhow::ensure!(
        args.pose_error_cm.is_finite() && (0.0..=50.0).contains(&args.pose_error_cm),
        "--pose-error-cm {} must be 0..=50",
        args.pose_error_cm
    );
    let store = ScanStore::open(&args.output)?;
    let mut faro = SimulatedFaro::new(
        Arc::clone(&scene),
        NoiseModel::default(),
        args.seed,
        args.time_scale,
    );
    let cancel = AtomicBool::new(false);
    let mut records = Vec::with_capacity(stations.len());
    for (k, s) in stations.iter().enumerate() {
        let truth = scanner_pose(s.x, s.y, s.yaw, args.mount_height);
        // The scanner stands at the true pose; the robot reports where it believes it is.
        let believed = perturb(truth, args.pose_error_cm / 100.0, args.seed, k);
        let request = StationRequest {
            // Planner ids are already names (`s01`); bare numbers get an `s` prefix.
            station_id: if s.id.starts_with(|c: char| c.is_ascii_alphabetic()) {
                s.id.clone()
            } else {
                format!("s{}", s.id)
            },
            scanner_pose: truth,
            settings: settings.clone(),
        };
        let started = std::time::Instant::now();
        let mut record = run_station(
            &mut faro,
            &request,
            &store,
            WorkflowOptions::default(),
            &cancel,
            |_| {},
        )?;
        record.pose = believed;
        store.replace_record(&record)?;
        println!(
            "scan: station {} ({}/{}) {} points in {:.1} s (S70 estimate {:.0} s)",
            record.station_id,
            k + 1,
            stations.len(),
            record.point_count,
            started.elapsed().as_secs_f64(),
            settings.estimated_seconds()
        );
        records.push(record);
    }
    Ok(records)
}

/// Runs `bimscan scan`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let records = scan_all(&args)?;
    println!(
        "scan: {} stations persisted in {}",
        records.len(),
        args.output.display()
    );
    Ok(())
}
