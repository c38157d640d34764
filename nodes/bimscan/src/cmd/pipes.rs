//! `bimscan pipes CLOUD [--pipeline NAME|FILE] [-p key=value ...] -o DIR`: the rule-based
//! Scan-to-BIM pipe pipeline (pipe_extractor library) from a point cloud to `pipes.json`,
//! `pipes.ifc`, `segments.ply` and `report.html`.

use anyhow::Context as _;
use bimscan_pipe_extractor::config::{load_pipeline, Component};
use bimscan_pipe_extractor::run::{run as run_pipeline, RunOptions};
use std::io::IsTerminal as _;
use std::path::PathBuf;

/// Arguments of `bimscan pipes`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Input cloud (PLY, XYZ, ... as the cloud library reads); `segments.ply` with --from
    /// scan_to_geometry; `geometry.json` with --from merge_geometry|elbows|geometry_to_bim.
    pub cloud: PathBuf,
    /// Pipeline name in launch_configs/pipelines/ (default, indoor_plumbing, plant_piping,
    /// photogrammetry) or a pipeline YAML file.
    #[arg(long, default_value = "default")]
    pub pipeline: String,
    /// Parameter override `component.key=value`, repeatable (e.g. -p segmentation.theta_th=4).
    #[arg(short = 'p', long = "param", value_name = "KEY=VALUE")]
    pub params: Vec<String>,
    /// Output directory.
    #[arg(short = 'o', long = "out")]
    pub out: PathBuf,
    /// First component to run (reuses an intermediate file as input).
    #[arg(long)]
    pub from: Option<String>,
    /// Last component to run (its output is written, later ones are skipped).
    #[arg(long)]
    pub to: Option<String>,
    /// No progress bars.
    #[arg(long)]
    pub quiet: bool,
    /// Skip report.html and its pictures.
    #[arg(long)]
    pub no_report: bool,
}

/// Runs `bimscan pipes`.
pub fn run(args: Args) -> anyhow::Result<()> {
    let (_, pipeline) = load_pipeline(&args.pipeline, &args.params)
        .with_context(|| format!("pipeline {}", args.pipeline))?;
    let from = args.from.as_deref().map(Component::parse).transpose()?;
    let to = args.to.as_deref().map(Component::parse).transpose()?;
    let opts = RunOptions {
        input: args.cloud.clone(),
        out_dir: args.out.clone(),
        from,
        to,
        progress: !args.quiet && std::io::stderr().is_terminal(),
        report: !args.no_report,
    };
    let out = run_pipeline(&pipeline, &opts)
        .with_context(|| format!("pipes on {}", args.cloud.display()))?;
    let total: f64 = out.timings.iter().map(|t| t.seconds).sum();
    eprintln!(
        "bimscan pipes: {} points, {} pipes, {} elbows in {:.2} s -> {}",
        out.points_read,
        out.network.pipes.len(),
        out.network.elbows.len(),
        total,
        args.out.display()
    );
    for t in &out.timings {
        eprintln!("  {:<70} {:>8.3} s", t.stage, t.seconds);
    }
    Ok(())
}
