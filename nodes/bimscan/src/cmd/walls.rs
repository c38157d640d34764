//! `bimscan walls CLOUD --bim MODEL.ifc [--storey NAME] [--frame-transform 4x4] [-p key=value]
//! -o DIR`: wall inspection (planes, BIM matching, flatness, as-built dimensions, wireframe)
//! writing `walls.json`, `wireframe.obj`, `wireframe.png`, heat maps, `asbuilt.ifc` and
//! `report.html` into DIR.

use std::path::PathBuf;

use anyhow::{bail, Context};
use bimscan_wall_extractor::nalgebra::{
    Isometry3, Matrix3, Matrix4, Rotation3, Translation3, UnitQuaternion,
};
use bimscan_wall_extractor::{inspect, matching::DesignFace, output, InspectParams};

/// Arguments of `bimscan walls`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Room point cloud (PLY, XYZ, or any format the cloud reader knows).
    pub cloud: PathBuf,
    /// Design model (IFC).
    #[arg(long)]
    pub bim: PathBuf,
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
    if nums.len() != 16 || nums.iter().any(|x| !x.is_finite()) {
        bail!(
            "--frame-transform needs 16 finite numbers (row-major 4x4), got {}",
            nums.len()
        );
    }
    let m = Matrix4::from_row_slice(&nums);
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    if (r.transpose() * r - Matrix3::identity()).abs().max() > 1e-6 || r.determinant() < 0.0 {
        bail!("--frame-transform: the 3x3 part is not a rotation (scaling and mirroring are not allowed)");
    }
    if (m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]) != (0.0, 0.0, 0.0, 1.0) {
        bail!("--frame-transform: the last row must be 0 0 0 1");
    }
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Ok(Isometry3::from_parts(
        Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        rot,
    ))
}

/// Runs `bimscan walls`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let started = std::time::Instant::now();
    let mut params = InspectParams::default();
    for kv in &args.params {
        let (k, v) = kv
            .split_once('=')
            .with_context(|| format!("-p {kv}: expected key=value"))?;
        params.set(k.trim(), v)?;
    }
    let mut scan_to_map = match &args.frame_transform {
        Some(t) => parse_transform(t)?,
        None => Isometry3::identity(),
    };
    let (mut cloud, report) = bimscan_maps::cloud::io::read_cloud(&args.cloud)
        .with_context(|| format!("reading cloud {}", args.cloud.display()))?;
    if report.non_finite_dropped > 0 {
        eprintln!(
            "bimscan walls: dropped {} non-finite points",
            report.non_finite_dropped
        );
    }
    cloud.drop_non_finite();
    // The reader may shift large coordinates for f32; the transform applies to file coordinates.
    let shift = bimscan_wall_extractor::nalgebra::Vector3::from(report.origin_shift);
    if shift.norm() > 0.0 {
        scan_to_map *= Translation3::from(shift);
        eprintln!(
            "bimscan walls: cloud coordinates are relative to {shift:?} (file frame minus shift)"
        );
    }
    let (model, warnings) = bimscan_bim::Model::open(&args.bim)
        .with_context(|| format!("reading {}", args.bim.display()))?;
    for w in warnings.iter().take(5) {
        eprintln!("bimscan walls: IFC warning: {w}");
    }
    let storey = match &args.storey {
        Some(s) => Some(model.find_storey(s).with_context(|| {
            let names: Vec<&str> = model.storeys().iter().map(|s| s.name.as_str()).collect();
            format!(
                "--storey {s}: no such storey (storeys: {})",
                names.join(", ")
            )
        })?),
        None => None,
    };
    let faces = DesignFace::from_model(&model, storey);
    if faces.is_empty() {
        eprintln!(
            "bimscan walls: the model has no wall faces to match (every wall will be unmatched)"
        );
    }
    let ins = inspect(&cloud, &faces, &scan_to_map, &params)?;
    let written = output::write_all(
        &args.output,
        &ins,
        &args.cloud.display().to_string(),
        params.flatness.tolerance_mm,
    )
    .with_context(|| format!("writing into {}", args.output.display()))?;

    // As-built IFC: each matched wall moved along its design face normal by the offset.
    let text = std::fs::read_to_string(&args.bim)
        .with_context(|| format!("reading {}", args.bim.display()))?;
    let corrections = bimscan_wall_extractor::asbuilt_corrections(&ins, &faces);
    let (asbuilt, rep) = bimscan_bim::asbuilt::correct_walls(&text, &corrections)
        .context("writing the as-built IFC")?;
    let ifc_path = args.output.join("asbuilt.ifc");
    std::fs::write(&ifc_path, asbuilt)
        .with_context(|| format!("writing {}", ifc_path.display()))?;
    for (id, why) in &rep.skipped {
        eprintln!("bimscan walls: as-built: wall {id} not corrected: {why}");
    }

    println!(
        "walls: {} inspected ({} matched), {} BIM walls unseen, {} other planes; {} points in {:.1} s",
        ins.walls.len(),
        ins.walls.iter().filter(|w| w.bim_id.is_some()).count(),
        ins.unseen_bim_walls.len(),
        ins.other_planes,
        cloud.len(),
        started.elapsed().as_secs_f64()
    );
    for (i, w) in ins.walls.iter().enumerate() {
        println!(
            "  wall {i:2} {:24} flatness {:>6} mm  length {:.3} m  height {:>6} m  offset {:>7} mm  {}",
            w.bim_id.as_deref().unwrap_or("(unmatched)"),
            w.flatness.flatness_mm.map_or("-".into(), |f| format!("{f:.2}")),
            w.dims.length_m,
            w.dims.height_m.map_or("-".into(), |h| format!("{h:.3}")),
            w.deviation_mm.map_or("-".into(), |d| format!("{d:.1}")),
            if w.flatness.pass { "pass" } else { "FAIL" }
        );
    }
    println!(
        "wrote {} files and {} into {}",
        written.len(),
        ifc_path.display(),
        args.output.display()
    );
    Ok(())
}
