//! The wall_extractor node: service `~/inspect_walls` (bimscan_msgs/InspectWalls) runs the
//! inspection library on a cloud file against a design IFC, publishes `/walls/inspection`
//! (WallInspectionArray, latched) and `~/markers` (MarkerArray: walls coloured by flatness,
//! wireframe lines), both in the cloud's frame (CloudRef.frame_id; `map` for a bare path,
//! `scan` for a bare path with a transform). Parameters: `output_dir` (each request's files go
//! into a fresh directory below it).

use std::path::PathBuf;
use std::sync::atomic::{AtomicU64, Ordering};
use std::sync::Arc;

use bimscan_msgs::bimscan_msgs::{InspectWallsRequest, InspectWallsResponse, WallInspectionArray};
use bimscan_msgs::geometry_msgs::Pose;
use bimscan_msgs::visualization_msgs::MarkerArray;
use bimscan_runtime::{Node, Qos};
use bimscan_wall_extractor::nalgebra::Isometry3;
use bimscan_wall_extractor::ros::{inspection_msg, markers, wall_msgs};
use bimscan_wall_extractor::run::{frame_transform, run, RunRequest};

#[derive(serde::Serialize, serde::Deserialize)]
#[serde(default)]
struct WallParams {
    output_dir: String,
}

impl Default for WallParams {
    fn default() -> Self {
        Self {
            output_dir: std::env::temp_dir()
                .join("bimscan_walls")
                .display()
                .to_string(),
        }
    }
}

fn cloud_path(req: &InspectWallsRequest) -> Option<PathBuf> {
    let uri = req.cloud.uri.trim();
    if !uri.is_empty() {
        return Some(PathBuf::from(uri.strip_prefix("file://").unwrap_or(uri)));
    }
    (!req.cloud_path.trim().is_empty()).then(|| PathBuf::from(req.cloud_path.trim()))
}

/// The CloudRef pose (frame_id in header.frame_id); an all-zero quaternion (an unset
/// message) counts as identity.
fn pose_isometry(p: &Pose) -> Result<Isometry3<f64>, String> {
    let o = &p.orientation;
    let unset = [o.x, o.y, o.z, o.w].iter().all(|&v| v == 0.0);
    let mut pose = p.clone();
    if unset {
        pose.orientation.w = 1.0;
    }
    match pose.to_isometry() {
        Some(t) if t.translation.vector.iter().all(|v| v.is_finite()) => Ok(t),
        _ => Err(format!("cloud.pose is not a rigid transform: {p:?}")),
    }
}

/// frame_transform when given (not all zero), else the CloudRef pose.
fn scan_to_map(req: &InspectWallsRequest) -> Result<Isometry3<f64>, String> {
    if req.frame_transform.iter().any(|&x| x != 0.0) {
        return frame_transform(&req.frame_transform).map_err(|e| e.to_string());
    }
    if req.cloud.uri.trim().is_empty() {
        return Ok(Isometry3::identity());
    }
    pose_isometry(&req.cloud.pose)
}

fn main() -> anyhow::Result<()> {
    let node = Arc::new(Node::from_args("wall_extractor")?);
    let params: WallParams = node.params()?;
    let inspection_pub =
        Arc::new(node.create_publisher::<WallInspectionArray>("/walls/inspection", Qos::LATCHED)?);
    let marker_pub = Arc::new(node.create_publisher::<MarkerArray>("~/markers", Qos::LATCHED)?);
    let counter = AtomicU64::new(0);
    let n2 = node.clone();
    node.create_service::<InspectWallsRequest, InspectWallsResponse, _>(
        "~/inspect_walls",
        move |req| {
            let fail = |message: String| {
                tracing::error!("inspect_walls: {message}");
                InspectWallsResponse {
                    success: false,
                    message,
                    ..Default::default()
                }
            };
            let Some(cloud) = cloud_path(&req) else {
                return fail("request names no cloud (cloud.uri and cloud_path are empty)".into());
            };
            let transform = match scan_to_map(&req) {
                Ok(t) => t,
                Err(e) => return fail(e),
            };
            let k = counter.fetch_add(1, Ordering::Relaxed);
            let request = RunRequest {
                cloud: cloud.clone(),
                bim: (!req.bim_path.trim().is_empty()).then(|| PathBuf::from(req.bim_path.trim())),
                storey: (!req.storey.trim().is_empty()).then(|| req.storey.trim().to_string()),
                scan_to_map: transform,
                params: req.parameters.clone(),
                out_dir: PathBuf::from(&params.output_dir)
                    .join(format!("request_{}_{k}", std::process::id())),
            };
            match run(&request) {
                Ok(out) => {
                    for w in &out.warnings {
                        tracing::warn!("inspect_walls: {w}");
                    }
                    let ins = &out.inspection;
                    // Results are in the cloud's frame: the CloudRef names it; a bare path
                    // is in the map frame unless a transform says otherwise.
                    let frame = match (
                        req.cloud.frame_id.is_empty(),
                        transform == Isometry3::identity(),
                    ) {
                        (false, _) => req.cloud.frame_id.clone(),
                        (true, true) => "map".to_string(),
                        (true, false) => "scan".to_string(),
                    };
                    let stamp = n2.now_stamp();
                    if let Err(e) = inspection_pub.publish(inspection_msg(ins, &frame, stamp)) {
                        tracing::warn!("cannot publish /walls/inspection: {e}");
                    }
                    let m = markers(ins, &frame, stamp, out.params.flatness.tolerance_mm);
                    if let Err(e) = marker_pub.publish(m) {
                        tracing::warn!("cannot publish markers: {e}");
                    }
                    let matched = ins.walls.iter().filter(|w| w.bim_id.is_some()).count();
                    let message = format!(
                        "{} walls ({matched} matched), {} BIM walls unseen, {} points",
                        ins.walls.len(),
                        ins.unseen_bim_walls.len(),
                        out.points
                    );
                    tracing::info!("{}: {message}", cloud.display());
                    InspectWallsResponse {
                        success: true,
                        message,
                        walls: wall_msgs(ins),
                        report_path: out.report.display().to_string(),
                        walls_json_path: out.walls_json.display().to_string(),
                    }
                }
                Err(e) => fail(e.to_string()),
            }
        },
    )?;
    tracing::info!("wall_extractor ready: ~/inspect_walls");
    node.spin_until_shutdown();
    Ok(())
}
