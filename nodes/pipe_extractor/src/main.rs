//! The pipe_extractor node: service `~/extract_pipes` (bimscan_msgs/ExtractPipes) runs the
//! pipeline library on a cloud file, publishes `/pipes` (PipeNetwork, latched) and
//! `~/markers` (MarkerArray). Parameters: `output_dir` (where each request's files go),
//! `default_pipeline`.

use bimscan_msgs::bimscan_msgs::{
    ExtractPipesRequest, ExtractPipesResponse, PipeNetwork as PipeNetworkMsg,
};
use bimscan_msgs::visualization_msgs::MarkerArray;
use bimscan_pipe_extractor::config::load_pipeline;
use bimscan_pipe_extractor::ros::{markers, network_msg, timings_msg};
use bimscan_pipe_extractor::run::{run, RunOptions};
use bimscan_runtime::{Node, Qos};
use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(default)]
struct ExtractorParams {
    output_dir: String,
    default_pipeline: String,
}

impl Default for ExtractorParams {
    fn default() -> Self {
        Self {
            output_dir: std::env::temp_dir()
                .join("bimscan_pipes")
                .display()
                .to_string(),
            default_pipeline: "default".into(),
        }
    }
}

fn cloud_path(req: &ExtractPipesRequest) -> Option<PathBuf> {
    let uri = req.cloud.uri.trim();
    if !uri.is_empty() {
        return Some(PathBuf::from(uri.strip_prefix("file://").unwrap_or(uri)));
    }
    (!req.cloud_path.trim().is_empty()).then(|| PathBuf::from(req.cloud_path.trim()))
}

fn main() -> anyhow::Result<()> {
    let node = Arc::new(Node::from_args("pipe_extractor")?);
    let params: ExtractorParams = node.params()?;
    let pipes_pub = Arc::new(node.create_publisher::<PipeNetworkMsg>("/pipes", Qos::LATCHED)?);
    let marker_pub = Arc::new(node.create_publisher::<MarkerArray>("~/markers", Qos::LATCHED)?);
    let counter = AtomicU64::new(0);
    let n2 = node.clone();
    node.create_service::<ExtractPipesRequest, ExtractPipesResponse, _>(
        "~/extract_pipes",
        move |req| {
            let fail = |message: String| {
                tracing::error!("extract_pipes: {message}");
                ExtractPipesResponse {
                    success: false,
                    message,
                    ..Default::default()
                }
            };
            let Some(input) = cloud_path(&req) else {
                return fail("request names no cloud (cloud.uri and cloud_path are empty)".into());
            };
            let name = if req.pipeline.is_empty() {
                params.default_pipeline.clone()
            } else {
                req.pipeline.clone()
            };
            let pipeline = match load_pipeline(&name, &req.parameters) {
                Ok((_, p)) => p,
                Err(e) => return fail(format!("pipeline {name}: {e}")),
            };
            let k = counter.fetch_add(1, Ordering::Relaxed);
            let out_dir = PathBuf::from(&params.output_dir)
                .join(format!("request_{}_{k}", std::process::id()));
            let opts = RunOptions {
                input: input.clone(),
                out_dir,
                from: None,
                to: None,
                progress: false,
                report: true,
            };
            match run(&pipeline, &opts) {
                Ok(out) => {
                    let stamp = n2.now_stamp();
                    let msg = network_msg(&out.network, stamp);
                    if let Err(e) = pipes_pub.publish(msg.clone()) {
                        tracing::warn!("cannot publish /pipes: {e}");
                    }
                    if let Err(e) = marker_pub.publish(markers(&out.network, stamp)) {
                        tracing::warn!("cannot publish markers: {e}");
                    }
                    tracing::info!(
                        "{}: {} pipes, {} elbows",
                        input.display(),
                        msg.pipes.len(),
                        msg.elbows.len()
                    );
                    ExtractPipesResponse {
                        success: true,
                        message: format!("{} pipes, {} elbows", msg.pipes.len(), msg.elbows.len()),
                        network: msg,
                        ifc_path: out.ifc.map(|p| p.display().to_string()).unwrap_or_default(),
                        timings: timings_msg(&out.timings),
                    }
                }
                Err(e) => fail(format!("{}: {e}", input.display())),
            }
        },
    )?;
    tracing::info!("pipe_extractor ready: ~/extract_pipes");
    node.spin_until_shutdown();
    Ok(())
}
