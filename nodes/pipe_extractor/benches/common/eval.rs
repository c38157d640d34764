//! Known-answer evaluation (shared by the known-answer test and the `pipes_eval` benchmark):
//! simulate a scan of a scene, write it as PLY, run a pipeline on the file exactly as the CLI
//! does, and score the result against the simulator's own truth.

use bimscan_maps::cloud::io::ply::{write_ply, PlyWriteOptions};
use bimscan_maps::cloud::PointCloud;
use bimscan_pipe_extractor::config::Pipeline;
use bimscan_pipe_extractor::error::{PipeError, Result};
use bimscan_pipe_extractor::run::{run, RunOptions, RunOutput};
use bimscan_pipe_extractor::{Pipe, PipeNetwork};
use bimscan_sim::scenes::pipes::score::{
    explain, score, visibility, PredictedElbow, PredictedPipe, Prediction, Score,
};
use bimscan_sim::scenes::pipes::{PipeScene, ScanSettings};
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
    scene: &PipeScene,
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
        &prediction(&output.network),
        MIN_VISIBLE_POINTS,
        MIN_VISIBLE_LENGTH,
    );
    Ok(Evaluation {
        score,
        points: scan.points.len(),
        output,
    })
}

/// A predicted pipe as the scoring sees it.
pub fn predicted_pipe(p: &Pipe) -> PredictedPipe {
    PredictedPipe {
        id: p.id,
        start: p.start,
        end: p.end,
        radius: p.radius,
    }
}

/// The extractor's network as the scoring sees it.
pub fn prediction(net: &PipeNetwork) -> Prediction {
    Prediction {
        pipes: net.pipes.iter().map(predicted_pipe).collect(),
        elbows: net
            .elbows
            .iter()
            .map(|e| PredictedElbow {
                corner: e.corner,
                angle_deg: e.angle_deg,
            })
            .collect(),
    }
}

/// Why a predicted pipe matches no true pipe, with the extractor's evidence for it.
pub fn explain_pipe(p: &Pipe, scene: &PipeScene) -> String {
    format!(
        "{} (inliers={} rms={:.1}mm)",
        explain(&predicted_pipe(p), scene),
        p.inliers,
        p.rms_mm
    )
}
