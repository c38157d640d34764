//! The scan_station node: the FARO station workflow as a ROS 2 action server.
//!
//! - action `/scan_station` (bimscan_msgs/action/ScanStation): goal = station id, pose in
//!   `map` and scan settings; feedback = phase and percent while the scan runs (minutes on
//!   a real S70); result = the CloudRef of the persisted station cloud;
//! - publishes every persisted station on `/scan_station/clouds` (bimscan_msgs/CloudRef)
//!   for the cloud merger and recorders.
//!
//! The scanner is the simulated S70 (the only driver without hardware): it ray casts the
//! `scene_ifc` model plus the hidden obstacles of `world` (a sim_base world file).
//!
//! Parameters: `scene_ifc` (required), `world` (""), `obstacle_height` (1.5 m),
//! `store_dir` ("scans"), `mount_height` (1.3 m above the goal pose), `time_scale`
//! (1 = real S70 timing, 0 = as fast as the machine can), `seed` (1), `frame_id` ("map").

use std::sync::atomic::AtomicBool;
use std::sync::Arc;

use anyhow::{bail, Context};

use bimscan_bim::Model;
use bimscan_formats::scan_store::{ScanSettings, ScanStore};
use bimscan_msgs::bimscan_msgs::{
    CloudRef, ScanStationFeedback, ScanStationGoal, ScanStationResult,
};
use bimscan_runtime::{GoalOutcome, Node, Qos};
use bimscan_scan_station::ros::{cloud_ref, feedback, request_from_goal};
use bimscan_scan_station::{run_station, SimulatedFaro, WorkflowOptions};
use bimscan_sim::scanner::{NoiseModel, Scene};
use bimscan_sim::scenes::site::{building_mesh, world_obstacles};

fn main() -> anyhow::Result<()> {
    let node = Node::from_args("scan_station")?;
    let scene_ifc: String = node.param("scene_ifc", String::new())?;
    let world: String = node.param("world", String::new())?;
    let obstacle_height: f64 = node.param_in_range("obstacle_height", 1.5, 0.01, 20.0)?;
    let store_dir: String = node.param("store_dir", "scans".to_string())?;
    let mount_height: f64 = node.param_in_range("mount_height", 1.3, 0.1, 5.0)?;
    let time_scale: f64 = node.param_in_range("time_scale", 1.0, 0.0, 100.0)?;
    let seed: i64 = node.param_in_range("seed", 1, 0, i64::MAX)?;
    let frame: String = node.param("frame_id", "map".to_string())?;
    node.finish_params()?;
    if scene_ifc.is_empty() {
        bail!("parameter `scene_ifc` (the IFC model the simulated S70 scans) is required");
    }

    let (model, warnings) = Model::open(std::path::Path::new(&scene_ifc))
        .with_context(|| format!("reading {scene_ifc}"))?;
    if !warnings.is_empty() {
        tracing::warn!("{} warnings reading {scene_ifc}", warnings.len());
    }
    let obstacles = if world.is_empty() {
        Vec::new()
    } else {
        world_obstacles(std::path::Path::new(&world), obstacle_height)?
    };
    let mesh = building_mesh(&model, obstacles)?;
    let triangles = mesh.triangle_count();
    let scene = Arc::new(Scene::with(mesh, 0));
    tracing::info!("simulated S70 over {scene_ifc}: {} triangles", triangles);
    let default_store = ScanStore::open(&store_dir)?;
    let clouds = node.create_publisher::<CloudRef>("/scan_station/clouds", Qos::DEFAULT)?;
    let mut faro = SimulatedFaro::new(scene, NoiseModel::default(), seed as u64, time_scale);
    let base = ScanSettings::default();

    node.create_action_server::<ScanStationGoal, ScanStationResult, ScanStationFeedback, _>(
        "/scan_station",
        move |goal, sink| {
            let fail = |message: String| {
                tracing::error!("station {:?}: {message}", goal.station_id);
                GoalOutcome::Aborted(ScanStationResult {
                    success: false,
                    message,
                    ..Default::default()
                })
            };
            let request = match request_from_goal(&goal, &base, mount_height, &frame) {
                Ok(r) => r,
                Err(e) => return fail(e.to_string()),
            };
            let store = if goal.output_dir.is_empty() {
                default_store.clone()
            } else {
                match ScanStore::open(&goal.output_dir) {
                    Ok(s) => s,
                    Err(e) => return fail(e.to_string()),
                }
            };
            tracing::info!(
                "station {}: scanning at 1/{} (S70 estimate {:.0} s)",
                request.station_id,
                request.settings.resolution,
                request.settings.estimated_seconds()
            );
            // Cancel is not wired to the action yet: the runtime's server has no cancel
            // callback; shutdown still stops the node.
            let cancel = AtomicBool::new(false);
            let outcome = run_station(
                &mut faro,
                &request,
                &store,
                WorkflowOptions::default(),
                &cancel,
                |p| sink.publish(feedback(p)),
            );
            match outcome {
                Ok(record) => {
                    let cloud = cloud_ref(&record, &frame);
                    if let Err(e) = clouds.publish(cloud.clone()) {
                        tracing::error!("announcing {}: {e}", record.uri);
                    }
                    tracing::info!(
                        "station {}: {} points persisted in {}",
                        record.station_id,
                        record.point_count,
                        record.uri
                    );
                    GoalOutcome::Succeeded(ScanStationResult {
                        success: true,
                        message: format!(
                            "{} points in {:.1} s",
                            record.point_count, record.duration_s
                        ),
                        cloud,
                    })
                }
                Err(e) => fail(e.to_string()),
            }
        },
    )?;
    tracing::info!("scan_station ready: action /scan_station, store {store_dir}");
    node.spin_until_shutdown();
    Ok(())
}
