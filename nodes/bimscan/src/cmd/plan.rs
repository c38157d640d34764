//! `bimscan plan MAP.yaml [--bim bim.json] [--start x,y] [--params planner.yaml]
//! [--updated map_updated.yaml] -o DIR`: rooms and scan stations for a Nav2 map; writes
//! `stations.json`, `rooms.png`, `plan.png`. `--updated` re-plans around the obstacles that
//! `bimscan obstacles` (or the obstacle_mapper node) added to the same grid.

use std::path::PathBuf;

use anyhow::Context;

use bimscan_maps::grid::nav2::read_map;
use bimscan_station_planner::output::stations_file;
use bimscan_station_planner::{bim, plan, render, PlanRequest, PlannerParams};

/// Arguments of `bimscan plan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Nav2 map (YAML + PGM/PNG).
    pub map: PathBuf,
    /// bim.json from `bimscan map`: door widths size the room split.
    #[arg(long)]
    pub bim: Option<PathBuf>,
    /// Start position `x,y` in metres (map frame); default: the middle of the largest
    /// drivable region.
    #[arg(long, value_parser = parse_xy)]
    pub start: Option<[f64; 2]>,
    /// Planner parameters (YAML; plain keys or a ROS 2 parameter file).
    #[arg(long)]
    pub params: Option<PathBuf>,
    /// The BIM map plus lidar obstacles on the same grid (`map_updated.yaml`): obstacles block
    /// sight, footprints and paths but are not surfaces to scan.
    #[arg(long)]
    pub updated: Option<PathBuf>,
    /// Output folder.
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
}

fn parse_xy(s: &str) -> Result<[f64; 2], String> {
    let parts: Vec<&str> = s.split(',').collect();
    let bad = || format!("expected x,y in metres, got {s:?}");
    if parts.len() != 2 {
        return Err(bad());
    }
    let x: f64 = parts[0].trim().parse().map_err(|_| bad())?;
    let y: f64 = parts[1].trim().parse().map_err(|_| bad())?;
    if !(x.is_finite() && y.is_finite()) {
        return Err(bad());
    }
    Ok([x, y])
}

/// Runs `bimscan plan`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let params = match &args.params {
        Some(p) => {
            let text =
                std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?;
            PlannerParams::from_yaml(&text).with_context(|| format!("in {}", p.display()))?
        }
        None => PlannerParams::default(),
    };
    let grid =
        read_map(&args.map).with_context(|| format!("reading map {}", args.map.display()))?;
    let updated = match &args.updated {
        Some(p) => {
            let u = read_map(p).with_context(|| format!("reading updated map {}", p.display()))?;
            anyhow::ensure!(
                u.geometry == grid.geometry,
                "{} is not on the grid of {} ({:?} vs {:?})",
                p.display(),
                args.map.display(),
                u.geometry,
                grid.geometry
            );
            Some(u)
        }
        None => None,
    };
    let doors = match &args.bim {
        Some(p) => bim::door_widths(p)?,
        None => Vec::new(),
    };
    let t = std::time::Instant::now();
    let plan = plan(
        &PlanRequest {
            map: &grid,
            updated: updated.as_ref(),
            start: args.start,
            door_widths_m: &doors,
            scanned: &[],
        },
        &params,
    )?;
    let secs = t.elapsed().as_secs_f64();
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("creating {}", args.out.display()))?;
    let sp = args.out.join("stations.json");
    stations_file(&plan).write(&sp)?;
    render::rooms_png(&grid, &plan, &args.out.join("rooms.png")).context("writing rooms.png")?;
    render::plan_png(&grid, &plan, &args.out.join("plan.png")).context("writing plan.png")?;
    let s = &plan.stats;
    println!(
        "{} stations ({} per room, {} verification, {} redundant removed), {} rooms, {} doors (closing {:.2} m)",
        plan.stations.len(),
        s.from_rooms,
        s.from_verification,
        s.removed,
        plan.rooms.rooms.len(),
        plan.rooms.doors.len(),
        s.door_width_m
    );
    println!(
        "wall coverage {:.2} % of {} coverable cells ({} wall cells, {} seen from nowhere), floor {:.1} %, tour {:.1} m, {} candidates, {:.3} s",
        100.0 * plan.wall_coverage,
        s.coverable_wall_cells,
        s.wall_cells,
        plan.unseeable.len(),
        100.0 * plan.floor_coverage,
        plan.tour_length_m,
        s.candidates,
        secs
    );
    if !s.unregistered.is_empty() {
        println!(
            "warning: {} stations share too little with any earlier one to register",
            s.unregistered.len()
        );
    }
    if !s.rooms_without_station.is_empty() {
        println!(
            "warning: rooms without a station: {:?}",
            s.rooms_without_station
        );
    }
    println!("wrote {}", args.out.display());
    Ok(())
}
