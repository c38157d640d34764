//! `bimscan demo`: the main job on the bundled default site, end to end and offline.
//!
//! Each step is the same `bimscan` subcommand a user would run (started as a child process,
//! so what the demo shows is exactly what the command line does):
//! site IFC → `map` → `plan` → `scan` (FARO workflow on the simulated S70 over the
//! as-built building with obstacles the BIM does not know) → `merge` → `walls` and `pipes`. A `summary.json` and `index.html` tie the outputs together.

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::Instant;

use anyhow::Context;
use bimscan_bim::floorplan::{write_floorplan, FloorPlan, Variant};

/// The bundled default site description.
const DEFAULT_SITE: &str = include_str!("../../../../bim/models/demo_site.yaml");
/// Obstacles on the default site that the BIM does not know (pallets, a bin).
const DEFAULT_WORLD: &str = include_str!("../../../../launch_configs/demo/hidden_obstacles.yaml");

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

fn run_step(
    steps: &mut Vec<Step>,
    name: &'static str,
    args: &[&dyn AsRef<std::ffi::OsStr>],
) -> anyhow::Result<()> {
    let exe = std::env::current_exe().context("locating the bimscan executable")?;
    let started = Instant::now();
    println!("\n== demo: bimscan {name}");
    let status = Command::new(exe)
        .arg(name)
        .args(args.iter().map(|a| a.as_ref()))
        .status()
        .with_context(|| format!("starting bimscan {name}"))?;
    anyhow::ensure!(status.success(), "bimscan {name} failed ({status})");
    steps.push(Step {
        name,
        seconds: started.elapsed().as_secs_f64(),
    });
    Ok(())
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
    run_step(
        &mut steps,
        "plan",
        &[
            &map_yaml, &"--bim", &bim_json, &"--start", &"1.0,5.0", &"-o", &plan_dir,
        ],
    )?;

    let stations_json = plan_dir.join("stations.json");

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
        "stations": super::scan::read_stations(&stations_json)?.len(),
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
