//! Known-answer evaluation from the command line (for tuning and figures):
//! `cargo bench -p bimscan-pipe-extractor --bench pipes_eval -- [--sigma 0.002] [--step 0.0025]
//! [--seed 1] [--pipeline default] [-p k=v ...] [--out DIR]` prints the score as JSON.

mod common;

use bimscan_pipe_extractor::config::load_pipeline;
use bimscan_sim::scenes::pipes::{PipeScene, ScanSettings};
use common::eval::{evaluate, explain_pipe};

fn main() -> anyhow::Result<()> {
    let mut seed = 1u64;
    let (mut sigma, mut step, mut pipeline, mut overrides, mut out) = (
        0.002,
        0.0025,
        "default".to_string(),
        Vec::new(),
        std::env::temp_dir().join("pipes_eval"),
    );
    bimscan_pipe_extractor::cli::for_each_flag(|flag, val| {
        match flag {
            "--sigma" => sigma = val()?.parse()?,
            "--step" => step = val()?.parse()?,
            "--seed" => seed = val()?.parse()?,
            "--pipeline" => pipeline = val()?,
            "-p" => overrides.push(val()?),
            "--out" => out = val()?.into(),
            // `cargo bench` passes `--bench` to every benchmark binary.
            "--bench" => {}
            _ => return Ok(false),
        }
        Ok(true)
    })?;
    let (_, p) = load_pipeline(&pipeline, &overrides)?;
    let scene = PipeScene::plant_room();
    let settings = ScanSettings {
        stations: PipeScene::plant_room_stations(),
        angular_step: step,
        sigma,
        seed,
        ..Default::default()
    };
    let t = std::time::Instant::now();
    let ev = evaluate(&scene, &settings, &p, &out, true)?;
    eprintln!(
        "{} points, {:.1} s total (scan + pipeline)",
        ev.points,
        t.elapsed().as_secs_f64()
    );
    for s in &ev.output.timings {
        eprintln!("  {:<70} {:>8.3} s", s.stage, s.seconds);
    }
    let st = &ev.output.stats;
    eprintln!(
        "  inside the tiles (seconds summed over tiles): LoD {:.2}, filtering {:.2}, normals {:.2}, \
         region growing {:.2}, RANSAC + ScanToGeometry {:.2}; {} points after LoD, {} segments, \
         {} to RANSAC, {} cylinders",
        st.lod_s,
        st.filtering_s,
        st.normals_s,
        st.segmentation_s,
        st.cylinders_s,
        st.after_lod,
        st.segments,
        st.curved_segments,
        st.cylinders
    );
    for id in &ev.score.false_positives {
        if let Some(pipe) = ev.output.network.pipes.iter().find(|p| p.id == *id) {
            eprintln!("false positive: {}", explain_pipe(pipe, &scene));
        }
    }
    println!("{}", serde_json::to_string_pretty(&ev.score)?);
    Ok(())
}
