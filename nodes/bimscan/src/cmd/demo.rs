//! `bimscan demo`: the main job on the bundled default site, end to end and offline.
//!
//! Each step is the same `bimscan` subcommand a user would run (started as a child process,
//! so what the demo shows is exactly what the command line does):
//! site IFC → `map` → `plan` → lidar drive of the tour (`drive`: the simulated
//! Ridgeback and its UST-10LX in the world with obstacles the BIM does not know, with
//! injected localization faults) → `obstacles` (wall-hit-ratio gate, obstacle layer) →
//! `plan --updated` (re-plan around the obstacles) → `scan` (FARO workflow on the simulated
//! S70 over the as-built building) → `merge` → `walls` and `pipes`. A `summary.json` and
//! `index.html` tie the outputs together.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::Context;
use bimscan_bim::floorplan::{write_floorplan, FloorPlan, Variant};
use bimscan_formats::stations::StationsFile;
use bimscan_formats::world::WorldSpec;
use bimscan_sim::base::scenario::ScenarioFile;
use bimscan_sim::base::{LocalizationFault, SimParams};

/// The bundled default site description.
const DEFAULT_SITE: &str = include_str!("../../../../bim/models/demo_site.yaml");
/// Obstacles on the default site that the BIM does not know (pallets, a bin).
const DEFAULT_WORLD: &str = include_str!("../../../../launch_configs/demo/hidden_obstacles.yaml");

/// Where the robot starts on the default site (the corridor's west end).
const START: [f64; 2] = [1.0, 5.0];

/// Arguments of `bimscan demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Output folder.
    #[arg(short = 'o', long = "output", default_value = "out/demo")]
    pub output: PathBuf,
    /// A floor-plan YAML to use instead of the bundled site.
    #[arg(long)]
    pub site: Option<PathBuf>,
    /// FARO resolution divisor for the simulated station scans.
    #[arg(long, default_value_t = 16)]
    pub resolution: u32,
    /// Only write the site's design IFC to this path and stop (regenerates bim/models/demo_site.ifc).
    #[arg(long)]
    pub write_site: Option<PathBuf>,
}

struct Step {
    name: &'static str,
    seconds: f64,
}

/// Runs `bimscan <name> args` as a child process, as a user would type it.
fn run_step(
    steps: &mut Vec<Step>,
    name: &'static str,
    args: &[&dyn AsRef<std::ffi::OsStr>],
) -> anyhow::Result<()> {
    let exe = std::env::current_exe().context("locating the bimscan executable")?;
    let started = Instant::now();
    println!("\n== demo: bimscan {name}");
    let status = Command::new(&exe)
        .arg(name.split_whitespace().next().unwrap_or(name))
        .args(args.iter().map(|a| a.as_ref()))
        .status()
        .with_context(|| format!("starting {name}"))?;
    anyhow::ensure!(status.success(), "{name} failed ({status})");
    steps.push(Step {
        name,
        seconds: started.elapsed().as_secs_f64(),
    });
    Ok(())
}

/// The sim_base scenario of the lidar drive: the BIM map, the hidden world, the planned
/// tour as the route, and two localization faults the gate must catch.
fn drive_scenario(
    map_yaml: &Path,
    world_yaml: &str,
    stations_json: &Path,
    start: [f64; 2],
) -> anyhow::Result<String> {
    let world = WorldSpec::from_yaml(world_yaml)
        .context("the hidden-obstacle world is not a world file")?;
    let route: Vec<[f64; 3]> = StationsFile::read(stations_json)?
        .tour()
        .iter()
        .map(|s| [s.x, s.y, s.yaw])
        .chain(std::iter::once([start[0], start[1], 0.0]))
        .collect();
    let map = std::fs::canonicalize(map_yaml)
        .with_context(|| format!("locating {}", map_yaml.display()))?;
    let fault = |start_s, dx_m, dyaw_deg| LocalizationFault {
        start_s,
        duration_s: 2.0,
        dx_m,
        dy_m: 0.0,
        dyaw_deg,
    };
    let scenario = ScenarioFile {
        map: map.to_string_lossy().into_owned(),
        world,
        start: [start[0], start[1], 0.0],
        route,
        sim: SimParams {
            seed: 1,
            faults: vec![fault(8.0, 0.15, 0.0), fault(20.0, 0.0, 4.0)],
            ..SimParams::default()
        },
    };
    Ok(scenario.to_yaml()?)
}

/// The single storey folder `bimscan map` wrote.
fn storey_dir(map_dir: &Path) -> anyhow::Result<PathBuf> {
    let mut dirs: Vec<PathBuf> = std::fs::read_dir(map_dir)?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.join("map.yaml").exists())
        .collect();
    dirs.sort();
    dirs.into_iter()
        .next()
        .with_context(|| format!("{}: no storey map was written", map_dir.display()))
}

/// Runs `bimscan demo`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let site_text = match &args.site {
        Some(p) => {
            std::fs::read_to_string(p).with_context(|| format!("reading {}", p.display()))?
        }
        None => DEFAULT_SITE.to_string(),
    };
    let plan: FloorPlan = serde_yaml::from_str(&site_text)
        .context("the site description is not a valid floor plan")?;
    if let Some(path) = &args.write_site {
        let (text, _) = write_floorplan(&plan, Variant::Design)?;
        std::fs::write(path, text).with_context(|| format!("writing {}", path.display()))?;
        println!("demo: wrote {}", path.display());
        return Ok(());
    }
    let out = &args.output;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let started = Instant::now();
    let mut steps = Vec::new();

    // The design model the robot is given, and the building as it really stands.
    let design = out.join("site.ifc");
    let truth = out.join("site_asbuilt_truth.ifc");
    let world = out.join("hidden_obstacles.yaml");
    std::fs::write(&design, write_floorplan(&plan, Variant::Design)?.0)?;
    std::fs::write(&truth, write_floorplan(&plan, Variant::AsBuilt)?.0)?;
    std::fs::write(&world, DEFAULT_WORLD)?;
    println!(
        "demo: site {} ({} walls, {} doors, {} pipes)",
        plan.name,
        plan.walls.len(),
        plan.doors.len(),
        plan.pipes.len()
    );

    let map_dir = out.join("map");
    run_step(&mut steps, "map", &[&design, &"-o", &map_dir])?;
    let storey = storey_dir(&map_dir)?;
    let (map_yaml, bim_json) = (storey.join("map.yaml"), storey.join("bim.json"));
    let plan_dir = out.join("plan");
    let start_arg = format!("{},{}", START[0], START[1]);
    run_step(
        &mut steps,
        "plan",
        &[
            &map_yaml, &"--bim", &bim_json, &"--start", &start_arg, &"-o", &plan_dir,
        ],
    )?;

    let first_plan = plan_dir.join("stations.json");

    // Drive the tour once with nothing but the BIM known; the lidar finds what stands in the
    // way, the gate keeps only well-localized scans, and the stations are planned again.
    let scenario = out.join("drive_scenario.yaml");
    std::fs::write(
        &scenario,
        drive_scenario(&map_yaml, DEFAULT_WORLD, &first_plan, START)?,
    )?;
    let drive = out.join("drive.mcap");
    run_step(
        &mut steps,
        "drive",
        &[&scenario, &"--skip-failed", &"-o", &drive],
    )?;
    let obstacles = out.join("obstacles");
    run_step(
        &mut steps,
        "obstacles",
        &[&"--map", &map_yaml, &"--bag", &drive, &"-o", &obstacles],
    )?;
    let replan_dir = out.join("replan");
    let updated = obstacles.join("map_updated.yaml");
    run_step(
        &mut steps,
        "plan --updated",
        &[
            &map_yaml,
            &"--bim",
            &bim_json,
            &"--start",
            &start_arg,
            &"--updated",
            &updated,
            &"-o",
            &replan_dir,
        ],
    )?;
    let stations_json = replan_dir.join("stations.json");

    let scans = out.join("scans");
    let resolution = args.resolution.to_string();
    run_step(
        &mut steps,
        "scan",
        &[
            &"--stations",
            &stations_json,
            &"--ifc",
            &truth,
            &"--world",
            &world,
            &"--resolution",
            &resolution,
            &"-o",
            &scans,
        ],
    )?;
    let merged = out.join("merged");
    run_step(
        &mut steps,
        "merge",
        &[&scans, &"--voxel", &"0.004", &"-o", &merged],
    )?;
    let site_cloud = merged.join("site.ply");
    let walls_dir = out.join("walls");
    run_step(
        &mut steps,
        "walls",
        &[&site_cloud, &"--bim", &design, &"-o", &walls_dir],
    )?;
    let pipes_dir = out.join("pipes");
    run_step(&mut steps, "pipes", &[&site_cloud, &"-o", &pipes_dir])?;

    let summary = serde_json::json!({
        "site": plan.name,
        "output": out.to_string_lossy(),
        "seconds": started.elapsed().as_secs_f64(),
        "steps": steps.iter().map(|s| serde_json::json!({"step": s.name, "seconds": s.seconds})).collect::<Vec<_>>(),
        "stations_first_plan": StationsFile::read(&first_plan)?.stations.len(),
        "stations": StationsFile::read(&stations_json)?.stations.len(),
    });
    std::fs::write(
        out.join("summary.json"),
        serde_json::to_string_pretty(&summary)?,
    )?;
    std::fs::write(out.join("index.html"), index_html(out, &summary))?;
    println!(
        "\ndemo: done in {:.1} s; open {}",
        started.elapsed().as_secs_f64(),
        out.join("index.html").display()
    );
    Ok(())
}

fn index_html(out: &Path, summary: &serde_json::Value) -> String {
    let link = |rel: &str, label: &str| {
        if out.join(rel).exists() {
            format!("<li><a href=\"{rel}\">{label}</a></li>")
        } else {
            String::new()
        }
    };
    let mut items = String::new();
    for (rel, label) in [
        ("map", "IFC to occupancy map (map/)"),
        ("plan/plan.png", "first station plan"),
        (
            "obstacles/map_updated.png",
            "map updated from the lidar drive",
        ),
        ("obstacles/gate.csv", "wall-hit-ratio gate per scan"),
        ("replan/plan.png", "re-planned stations"),
        ("scans/index.json", "persisted station scans"),
        ("merged/merge.json", "merge report"),
        ("walls/report.html", "wall inspection report"),
        ("walls/walls.json", "walls.json"),
        ("pipes/report.html", "pipe extraction report"),
        ("pipes/pipes.ifc", "pipes.ifc"),
    ] {
        items.push_str(&link(rel, label));
    }
    format!(
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>bimscan demo</title></head><body>\
         <h1>bimscan demo: {}</h1><ul>{items}</ul><pre>{}</pre></body></html>",
        summary["site"].as_str().unwrap_or(""),
        serde_json::to_string_pretty(summary).unwrap_or_default()
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_drive_scenario_reads_back_with_the_tour_the_world_and_two_faults() {
        let dir = tempfile::tempdir().unwrap();
        let map = dir.path().join("map.yaml");
        std::fs::write(&map, "image: map.pgm\n").unwrap();
        let stations = dir.path().join("stations.json");
        std::fs::write(
            &stations,
            r#"{"frame":"map","stations":[
                {"id":"s02","x":4.0,"y":5.0,"yaw":0.5,"room":2,"order":1},
                {"id":"s01","x":2.0,"y":3.0,"yaw":0.0,"room":1,"order":0}],
              "coverage":{"wall":1.0,"floor":1.0},"uncovered":[],"rooms":2}"#,
        )
        .unwrap();
        let text = drive_scenario(&map, DEFAULT_WORLD, &stations, START).unwrap();
        let back = ScenarioFile::from_yaml(&text).unwrap();
        back.validate().unwrap();
        assert_eq!(
            back.map,
            std::fs::canonicalize(&map).unwrap().to_string_lossy()
        );
        assert_eq!(back.world, WorldSpec::from_yaml(DEFAULT_WORLD).unwrap());
        assert_eq!(
            back.route,
            vec![[2.0, 3.0, 0.0], [4.0, 5.0, 0.5], [START[0], START[1], 0.0]]
        );
        assert_eq!(back.start, [START[0], START[1], 0.0]);
        let expected = SimParams {
            seed: 1,
            faults: vec![
                LocalizationFault {
                    start_s: 8.0,
                    duration_s: 2.0,
                    dx_m: 0.15,
                    dy_m: 0.0,
                    dyaw_deg: 0.0,
                },
                LocalizationFault {
                    start_s: 20.0,
                    duration_s: 2.0,
                    dx_m: 0.0,
                    dy_m: 0.0,
                    dyaw_deg: 4.0,
                },
            ],
            ..SimParams::default()
        };
        assert_eq!(back.sim, expected);
    }
}
