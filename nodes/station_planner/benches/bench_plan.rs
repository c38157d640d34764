//! Planning benchmark: every shared IFC reference storey and a synthetic 100 m x 100 m floor
//! at 0.05 m (4 M cells, 49 rooms). Prints per map the time, stations, coverage and peak
//! memory (VmHWM); with `--out DIR` also writes stations.json and the images per map. Times:
//! wall and process CPU (user + system, all threads) of the whole plan, then per stage
//! (rooms, reach, candidates, visibility, selection, tour) in ms.
//!
//! `cargo bench -p bimscan-station-planner --bench bench_plan -- [--out DIR] [--only NAME] [--repeat N] [MAP.yaml ...]`
//!
//! A `bim.json` beside a map (as `bimscan map` writes) gives the door widths.

use std::path::{Path, PathBuf};
use std::time::Instant;

use bimscan_core::resources::{peak_rss_mb, process_cpu_s};
use bimscan_maps::grid::nav2::read_map;
use bimscan_maps::grid::OccupancyGrid;
use bimscan_sim::scenes::floors as synthetic;
use bimscan_station_planner::bim::door_widths;
use bimscan_station_planner::output::stations_file;
use bimscan_station_planner::{plan, render, PlanRequest, PlannerParams};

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

/// Plans `grid` `repeat` times; prints the fastest run's wall and CPU time with each stage's
/// fastest time (min of N filters the other engineers' builds on this shared machine).
fn run(
    name: &str,
    grid: &OccupancyGrid,
    doors: &[f64],
    params: &PlannerParams,
    repeat: usize,
    out: Option<&Path>,
) {
    let req = PlanRequest {
        map: grid,
        updated: None,
        start: None,
        door_widths_m: doors,
        scanned: &[],
    };
    let (mut best, mut best_cpu) = (f64::INFINITY, f64::INFINITY);
    let (mut stage, mut stage_cpu) = ([f64::INFINITY; 6], [f64::INFINITY; 6]);
    let mut last = None;
    for _ in 0..repeat.max(1) {
        let t = Instant::now();
        let cpu = process_cpu_s();
        match plan(&req, params) {
            Ok(p) => {
                best = best.min(t.elapsed().as_secs_f64());
                best_cpu = best_cpu.min(process_cpu_s() - cpu);
                for k in 0..6 {
                    stage[k] = stage[k].min(p.stats.seconds[k]);
                    stage_cpu[k] = stage_cpu[k].min(p.stats.cpu_seconds[k]);
                }
                last = Some(p);
            }
            Err(e) => {
                println!(
                    "{name:<48} {:>5}x{:<5} no plan: {e}",
                    grid.geometry.width, grid.geometry.height
                );
                return;
            }
        }
    }
    let Some(p) = last else { return };
    let s = &p.stats;
    let ms = |v: [f64; 6]| v.map(|x| (x * 1000.0).round() as i64);
    println!(
        "{name:<48} {:>5}x{:<5} {:>6.3} s (cpu {:>6.3} s)  stations {:>3}  rooms {:>3} (reached {:>3}, no station {})  wall {:>6.2} %  floor {:>5.1} %  unseeable {:>4}  unreg {} (bridges {}, route cand {})  cand {:>5}  stage ms {:?} cpu ms {:?}  peak {:.0} MB",
        grid.geometry.width,
        grid.geometry.height,
        best,
        best_cpu,
        p.stations.len(),
        p.rooms.rooms.len(),
        s.rooms_reached,
        s.rooms_without_station.len(),
        100.0 * p.wall_coverage,
        100.0 * p.floor_coverage,
        p.unseeable.len(),
        s.unregistered.len(),
        s.bridges,
        s.route_candidates,
        s.candidates,
        ms(stage),
        ms(stage_cpu),
        peak_rss_mb()
    );
    if let Some(dir) = out {
        let d = dir.join(name.replace('/', "__"));
        std::fs::create_dir_all(&d).ok();
        let json = serde_json::to_string_pretty(&stations_file(&p)).unwrap_or_default();
        std::fs::write(d.join("stations.json"), json).ok();
        render::rooms_png(grid, &p, &d.join("rooms.png")).ok();
        render::plan_png(grid, &p, &d.join("plan.png")).ok();
    }
}

/// `model/storey` from `.../model/storey.yaml` (the shared references) or
/// `.../model/storey/map.yaml` (what `bimscan map` writes).
fn map_name(m: &Path) -> String {
    let stem = |p: Option<&Path>| {
        p.and_then(|p| p.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default()
    };
    let parent = m.parent();
    if stem(Some(m)) == "map" {
        format!("{}/{}", stem(parent.and_then(Path::parent)), stem(parent))
    } else {
        format!("{}/{}", stem(parent), stem(Some(m)))
    }
}

fn main() {
    let mut args = std::env::args().skip(1);
    let mut out: Option<PathBuf> = None;
    let mut only: Option<String> = None;
    let mut repeat = 1usize;
    let mut maps = Vec::new();
    while let Some(a) = args.next() {
        match a.as_str() {
            "--out" => out = args.next().map(PathBuf::from),
            "--only" => only = args.next(),
            "--repeat" => match args.next().and_then(|v| v.parse().ok()) {
                Some(n) => repeat = n,
                None => {
                    eprintln!("--repeat needs a count");
                    std::process::exit(2);
                }
            },
            // `cargo bench` passes `--bench` to every benchmark binary.
            "--bench" => {}
            _ => maps.push(PathBuf::from(a)),
        }
    }
    let params = PlannerParams::default();
    if maps.is_empty() {
        maps = shared_maps();
    }
    for m in &maps {
        let name = map_name(m);
        if only.as_ref().is_some_and(|o| !name.contains(o.as_str())) {
            continue;
        }
        // Door widths from a bim.json beside the map (as `bimscan map` writes it).
        let bim = m.with_file_name("bim.json");
        let doors = if bim.exists() {
            match door_widths(&bim) {
                Ok(d) => d,
                Err(e) => {
                    println!("{name}: {e}");
                    continue;
                }
            }
        } else {
            Vec::new()
        };
        match read_map(m) {
            Ok(g) => run(&name, &g, &doors, &params, repeat, out.as_deref()),
            Err(e) => println!("{name}: {e}"),
        }
    }
    // BENCH_SYNTH=size_m,nx,ny plans a custom synthetic floor instead.
    if let Ok(spec) = std::env::var("BENCH_SYNTH") {
        let v: Vec<f64> = spec.split(',').filter_map(|x| x.parse().ok()).collect();
        if v.len() == 3 {
            let g = synthetic::floor(v[0], v[1] as usize, v[2] as usize, 0.9, 0.15, 0.05);
            run(
                &format!("synthetic/{spec}"),
                &g,
                &[],
                &params,
                repeat,
                out.as_deref(),
            );
            return;
        }
    }
    if only
        .as_ref()
        .is_none_or(|o| "synthetic".contains(o.as_str()))
    {
        let g = synthetic::floor(100.0, 7, 7, 0.9, 0.15, 0.05);
        run(
            "synthetic/100m_7x7_rooms",
            &g,
            &[],
            &params,
            repeat,
            out.as_deref(),
        );
    }
}
