//! Planning benchmark: every shared IFC reference storey and a synthetic 100 m x 100 m floor
//! at 0.05 m (4 M cells, 49 rooms). Prints per map the time, stations, coverage and peak
//! memory (VmHWM); with `--out DIR` also writes stations.json and the images per map. Times:
//! wall and process CPU (user + system, all threads) of the whole plan, then per stage
//! (rooms, reach, candidates, visibility, selection, tour) in ms.
//!
//! `cargo run --release -p bimscan-station-planner --bin bench_plan -- [--out DIR] [--only NAME] [MAP.yaml ...]`

use std::path::{Path, PathBuf};
use std::time::Instant;

use bimscan_maps::grid::nav2::read_map;
use bimscan_maps::grid::OccupancyGrid;
use bimscan_station_planner::output::StationsFile;
use bimscan_station_planner::{
    plan, process_cpu_seconds, render, synthetic, PlanRequest, PlannerParams,
};

fn peak_rss_mb() -> f64 {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM"))
                .map(|l| l.to_string())
        })
        .and_then(|l| {
            l.split_whitespace()
                .nth(1)
                .and_then(|v| v.parse::<f64>().ok())
        })
        .map_or(f64::NAN, |kb| kb / 1024.0)
}

fn shared_maps() -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/ifc/reference");
    let mut out = Vec::new();
    if let Ok(dirs) = std::fs::read_dir(&root) {
        for d in dirs.flatten() {
            if let Ok(files) = std::fs::read_dir(d.path()) {
                for f in files.flatten() {
                    let p = f.path();
                    let name = p
                        .file_name()
                        .map(|n| n.to_string_lossy().into_owned())
                        .unwrap_or_default();
                    if name.ends_with(".yaml")
                        && !name.contains("_touched")
                        && !name.contains("_with_windows")
                    {
                        out.push(p);
                    }
                }
            }
        }
    }
    out.sort();
    out
}

fn run(name: &str, grid: &OccupancyGrid, params: &PlannerParams, out: Option<&Path>) {
    let t = Instant::now();
    let cpu = process_cpu_seconds();
    let req = PlanRequest {
        map: grid,
        updated: None,
        start: None,
        door_widths_m: &[],
        scanned: &[],
    };
    match plan(&req, params) {
        Ok(p) => {
            let secs = t.elapsed().as_secs_f64();
            let cpu = process_cpu_seconds() - cpu;
            let s = &p.stats;
            let ms = |v: [f64; 6]| v.map(|x| (x * 1000.0).round() as i64);
            println!(
                "{name:<48} {:>5}x{:<5} {:>6.3} s (cpu {:>6.3} s)  stations {:>3}  rooms {:>3}  wall {:>6.2} %  floor {:>5.1} %  unseeable {:>4}  unreg {}  cand {:>5}  stage ms {:?} cpu ms {:?}  peak {:.0} MB",
                grid.geometry.width,
                grid.geometry.height,
                secs,
                cpu,
                p.stations.len(),
                p.rooms.rooms.len(),
                100.0 * p.wall_coverage,
                100.0 * p.floor_coverage,
                p.unseeable.len(),
                s.unregistered.len(),
                s.candidates,
                ms(s.seconds),
                ms(s.cpu_seconds),
                peak_rss_mb()
            );
            if let Some(dir) = out {
                let d = dir.join(name.replace('/', "__"));
                std::fs::create_dir_all(&d).ok();
                let json =
                    serde_json::to_string_pretty(&StationsFile::from_plan(&p)).unwrap_or_default();
                std::fs::write(d.join("stations.json"), json).ok();
                render::rooms_png(grid, &p, &d.join("rooms.png")).ok();
                render::plan_png(grid, &p, &d.join("plan.png")).ok();
            }
        }
        Err(e) => println!(
            "{name:<48} {:>5}x{:<5} no plan: {e}",
            grid.geometry.width, grid.geometry.height
        ),
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut out: Option<PathBuf> = None;
    let mut only: Option<String> = None;
    let mut maps = Vec::new();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = args.next().map(PathBuf::from),
            "--only" => only = args.next(),
            _ => maps.push(PathBuf::from(a)),
        }
    }
    let params = PlannerParams::default();
    if maps.is_empty() {
        maps = shared_maps();
    }
    for m in &maps {
        let name = format!(
            "{}/{}",
            m.parent()
                .and_then(|p| p.file_name())
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default(),
            m.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        );
        if only.as_ref().is_some_and(|o| !name.contains(o.as_str())) {
            continue;
        }
        match read_map(m) {
            Ok(g) => run(&name, &g, &params, out.as_deref()),
            Err(e) => println!("{name}: {e}"),
        }
    }
    // BENCH_SYNTH=size_m,nx,ny plans a custom synthetic floor instead.
    if let Ok(spec) = std::env::var("BENCH_SYNTH") {
        let v: Vec<f64> = spec.split(',').filter_map(|x| x.parse().ok()).collect();
        if v.len() == 3 {
            let g = synthetic::floor(v[0], v[1] as usize, v[2] as usize, 0.9, 0.15, 0.05);
            run(&format!("synthetic/{spec}"), &g, &params, out.as_deref());
            return;
        }
    }
    if only
        .as_ref()
        .is_none_or(|o| "synthetic".contains(o.as_str()))
    {
        let g = synthetic::floor(100.0, 7, 7, 0.9, 0.15, 0.05);
        run("synthetic/100m_7x7_rooms", &g, &params, out.as_deref());
    }
}
