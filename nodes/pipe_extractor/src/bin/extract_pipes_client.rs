//! A client of the pipe_extractor node: calls `~/extract_pipes` once and writes the answer as
//! JSON (`{"success", "message", "ifc_path", "pipes": [...], "elbows": [...], "timings": [...]}`)
//! to the file `output` (stdout when empty; the runtime logs to stdout too), for scripts and the
//! multi-process check.
//!
//! `extract_pipes_client --ros-args -p cloud:=/abs/scan.ply [-p output:=answer.json]
//!  [-p service:=/pipe_extractor/extract_pipes] [-p pipeline:=default] [-p parameters:=[k=v,...]]
//!  [-p timeout_s:=60.0]`
//!
//! Exit status 0 when the service answered with success, 1 otherwise.

use bimscan_core::params::check_range;
use bimscan_msgs::bimscan_msgs::{ExtractPipesRequest, ExtractPipesResponse};
use bimscan_runtime::Node;
use std::time::Duration;

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(default)]
struct ClientParams {
    service: String,
    cloud: String,
    output: String,
    pipeline: String,
    parameters: Vec<String>,
    timeout_s: f64,
}

impl Default for ClientParams {
    fn default() -> Self {
        Self {
            service: "/pipe_extractor/extract_pipes".into(),
            cloud: String::new(),
            output: String::new(),
            pipeline: String::new(),
            parameters: Vec::new(),
            timeout_s: 60.0,
        }
    }
}

fn main() -> anyhow::Result<()> {
    let node = Node::from_args("extract_pipes_client")?;
    let p: ClientParams = node.params()?;
    check_range("timeout_s", p.timeout_s, 0.1, 3600.0)?;
    if p.cloud.trim().is_empty() {
        anyhow::bail!("parameter cloud is empty: give -p cloud:=/absolute/path.ply");
    }
    let client = node.create_client::<ExtractPipesRequest, ExtractPipesResponse>(&p.service)?;
    let timeout = Duration::from_secs_f64(p.timeout_s);
    if !node.wait_for_service(&client, timeout, Duration::from_millis(300)) {
        anyhow::bail!(
            "service {} not found within {:.0} s",
            p.service,
            p.timeout_s
        );
    }
    let req = ExtractPipesRequest {
        cloud_path: p.cloud.clone(),
        pipeline: p.pipeline.clone(),
        parameters: p.parameters.clone(),
        ..Default::default()
    };
    // One attempt with the whole timeout plus one resend (a first request can be lost right
    // after discovery); the service is idempotent (a fresh output directory per request).
    let resp = client.call(req, timeout, 1)?;
    let json = serde_json::json!({
        "success": resp.success,
        "message": resp.message,
        "ifc_path": resp.ifc_path,
        "pipes": resp.network.pipes.iter().map(|s| serde_json::json!({
            "id": s.id,
            "start": [s.start.x, s.start.y, s.start.z],
            "end": [s.end.x, s.end.y, s.end.z],
            "radius": s.radius,
            "nominal": s.nominal,
            "inliers": s.inliers,
            "rms_mm": s.rms_mm,
            "bim_type": s.bim_type,
        })).collect::<Vec<_>>(),
        "elbows": resp.network.elbows.iter().map(|e| serde_json::json!({
            "id": e.id,
            "pipes": e.pipe_ids,
            "corner": [e.corner.x, e.corner.y, e.corner.z],
            "angle_deg": e.angle_deg,
            "radius": e.radius,
            "bend_radius": e.bend_radius,
        })).collect::<Vec<_>>(),
        "timings": resp.timings.iter().map(|t| serde_json::json!({
            "stage": t.stage, "seconds": t.seconds,
        })).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&json)?;
    if p.output.is_empty() {
        println!("{text}");
    } else {
        std::fs::write(&p.output, text)
            .map_err(|e| anyhow::anyhow!("writing {}: {e}", p.output))?;
    }
    if !resp.success {
        std::process::exit(1);
    }
    Ok(())
}
