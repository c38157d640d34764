//! Known-answer evaluation from the command line (release builds, for tuning and figures):
//! `pipes_eval [--sigma 0.002] [--step 0.0025] [--pipeline default] [-p k=v ...] [--out DIR]`
//! prints the score as JSON.

use bimscan_pipe_extractor::config::load_pipeline;
use bimscan_pipe_extractor::eval::evaluate;
use bimscan_pipe_extractor::score::explain;
use bimscan_pipe_extractor::sim::{ScanSettings, Scene};

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let (mut sigma, mut step, mut pipeline, mut overrides, mut out) = (
        0.002,
        0.0025,
        "default".to_string(),
        Vec::new(),
        std::env::temp_dir().join("pipes_eval"),
    );
    while let Some(a) = args.next() {
        let mut val = || {
            args.next()
                .ok_or_else(|| anyhow::anyhow!("{a} needs a value"))
        };
        match a.as_str() {
            "--sigma" => sigma = val()?.parse()?,
            "--step" => step = val()?.parse()?,
            "--pipeline" => pipeline = val()?,
            "-p" => overrides.push(val()?),
            "--out" => out = val()?.into(),
            other => anyhow::bail!("unknown argument {other}"),
        }
    }
    let (_, p) = load_pipeline(&pipeline, &overrides)?;
    let scene = Scene::plant_room();
    let settings = ScanSettings {
        stations: Scene::plant_room_stations(),
        angular_step: step,
        sigma,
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
    for id in &ev.score.false_positives {
        if let Some(pipe) = ev.output.network.pipes.iter().find(|p| p.id == *id) {
            eprintln!("false positive: {}", explain(pipe, &scene));
        }
    }
    println!("{}", serde_json::to_string_pretty(&ev.score)?);
    Ok(())
}
