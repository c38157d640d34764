//! Known-answer evaluation: simulate a scan of a scene, write it as PLY, run a pipeline on the
//! file exactly as the CLI does, and score the result against the truth.

use crate::config::Pipeline;
use crate::error::{PipeError, Result};
use crate::run::{run, RunOptions, RunOutput};
use crate::score::{score, visibility, Score};
use crate::sim::{ScanSettings, Scene};
use bimscan_maps::cloud::io::ply::{write_ply, PlyWriteOptions};
use bimscan_maps::cloud::PointCloud;
use std::path::Path;

/// Minimum points and seen axis length for a true pipe to count as reasonably visible.
pub const MIN_VISIBLE_POINTS: usize = 150;
/// Minimum seen axis length (m).
pub const MIN_VISIBLE_LENGTH: f64 = 0.4;

/// Result of one evaluation.
#[derive(Debug, Clone)]
pub struct Evaluation {
    /// Scores.
    pub score: Score,
    /// Points simulated.
    pub points: usize,
    /// Pipeline output.
    pub output: RunOutput,
}

/// Scans `scene`, writes `dir/scan.ply`, runs `pipeline` into `dir/out`, scores.
pub fn evaluate(
    scene: &Scene,
    settings: &ScanSettings,
    pipeline: &Pipeline,
    dir: &Path,
    report: bool,
) -> Result<Evaluation> {
    let scan = scene.scan(settings);
    let vis = visibility(scene, &scan);
    std::fs::create_dir_all(dir).map_err(|e| PipeError::io(dir, e))?;
    let ply = dir.join("scan.ply");
    let cloud = PointCloud::from_points(scan.points.clone());
    write_ply(&ply, &cloud, &PlyWriteOptions::default())
        .map_err(|e| PipeError::Cloud(e.to_string()))?;
    let opts = RunOptions {
        input: ply,
        out_dir: dir.join("out"),
        from: None,
        to: None,
        progress: false,
        report,
    };
    let output = run(pipeline, &opts)?;
    let score = score(
        scene,
        &vis,
        &output.network,
        MIN_VISIBLE_POINTS,
        MIN_VISIBLE_LENGTH,
    );
    Ok(Evaluation {
        score,
        points: scan.points.len(),
        output,
    })
}
