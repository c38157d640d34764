//! `bimscan walls CLOUD [--bim MODEL.ifc] [--storey NAME] [--frame-transform 4x4]
//! [-p key=value] -o DIR`: wall inspection (planes, BIM matching, flatness, as-built
//! dimensions, wireframe) writing `walls.json`, `wireframe.obj`, `wireframe.png`, heat maps,
//! `report.html` and (with `--bim`) `asbuilt.ifc` into DIR. The work is
//! `bimscan_wall_extractor::run`, shared with the node's `~/inspect_walls` service.

use std::path::PathBuf;

use anyhow::Context;
use bimscan_wall_extractor::nalgebra::Isometry3;
use bimscan_wall_extractor::run::{frame_transform, run as run_inspection, RunRequest};

/// Arguments of `bimscan walls`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Room point cloud (PLY, PCD, E57, LAS, XYZ).
    pub cloud: PathBuf,
    /// Design model (IFC); without it the walls are measured but not matched, and no
    /// asbuilt.ifc is written.
    #[arg(long)]
    pub bim: Option<PathBuf>,
    /// Storey name (or index) whose walls are matched; all storeys when absent.
    #[arg(long)]
    pub storey: Option<String>,
    /// Cloud-to-map transform: 16 numbers, row-major 4x4 (comma or space separated), or a
    /// file holding them.
    #[arg(long = "frame-transform")]
    pub frame_transform: Option<String>,
    /// Parameter `key=value` (repeatable), e.g. `-p tolerance_mm=3`.
    #[arg(short = 'p', value_name = "KEY=VALUE")]
    pub params: Vec<String>,
    /// Output directory.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
}

/// Parses a rigid 4x4 transform given inline or in a file.
pub fn parse_transform(text: &str) -> anyhow::Result<Isometry3<f64>> {
    let source = if std::path::Path::new(text).is_file() {
        std::fs::read_to_string(text)
            .with_context(|| format!("reading --frame-transform file {text}"))?
    } else {
        text.to_string()
    };
    let nums: Vec<f64> = source
        .split(|c: char| c == ',' || c.is_whitespace() || c == '[' || c == ']')
        .filter(|s| !s.is_empty())
        .map(|s| {
            s.parse::<f64>()
                .with_context(|| format!("--frame-transform: '{s}' is not a number"))
        })
        .collect::<anyhow::Result<_>>()?;
    frame_transform(&nums).context("--frame-transform")
}

/// Runs `bimscan walls`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let scan_to_map = match &args.frame_transform {
        Some(t) => parse_transform(t)?,
        None => Isometry3::identity(),
    };
    let out = run_inspection(&RunRequest {
        cloud: args.cloud.clone(),
        bim: args.bim.clone(),
        storey: args.storey.clone(),
        scan_to_map,
        params: args.params.clone(),
        out_dir: args.output.clone(),
    })?;
    for w in &out.warnings {
        eprintln!("bimscan walls: {w}");
    }
    for (id, why) in &out.asbuilt_skipped {
        eprintln!("bimscan walls: as-built: wall {id} not corrected: {why}");
    }
    let ins = &out.inspection;
    println!(
        "walls: {} inspected ({} matched), {} BIM walls unseen, {} other planes; floor {}, ceiling {}; {} points in {:.1} s",
        ins.walls.len(),
        ins.walls.iter().filter(|w| w.bim_id.is_some()).count(),
        ins.unseen_bim_walls.len(),
        ins.other_planes,
        if ins.floor.is_some() { "found" } else { "not found" },
        if ins.ceiling.is_some() { "found" } else { "not found" },
        out.points,
        started.elapsed().as_secs_f64()
    );
    for (i, w) in ins.walls.iter().enumerate() {
        println!(
            "  wall {i:2} {:24} flatness {:>6} mm  length {:.3} m  height {:>6} m  offset {:>7} mm  tilt {:>6.2} mm/m  {} points  {}",
            w.bim_id.as_deref().unwrap_or("(unmatched)"),
            w.flatness.flatness_mm.map_or("-".into(), |f| format!("{f:.2}")),
            w.dims.length_m,
            w.dims.height_m.map_or("-".into(), |h| format!("{h:.3}")),
            w.deviation_mm.map_or("-".into(), |d| format!("{d:.1}")),
            w.dims.tilt_mm_per_m,
            w.points,
            match (w.flatness.flatness_mm, w.flatness.pass) {
                (None, _) => "flatness not measured (no 2 m patch with 75 % coverage)",
                (_, true) => "pass",
                (_, false) => "FAIL",
            }
        );
    }
    println!(
        "wrote {} files{} into {}",
        out.written.len(),
        if out.asbuilt.is_some() {
            " and asbuilt.ifc"
        } else {
            ""
        },
        args.output.display()
    );
    Ok(())
}
