//! The obstacle_mapper node: wires topics, services and parameters to the library.
//!
//! - subscribes `/map` (nav_msgs/OccupancyGrid, transient local; a new map restarts the
//!   layer), the scan topic (`/scan`, sensor_msgs/LaserScan, sensor QoS), `/tf` and
//!   `/tf_static`, fed in arrival order to the same `ScanPipeline` `bimscan obstacles` uses;
//! - publishes `/map_updated` (BIM map + obstacles, transient local, same grid as `/map`) and
//!   `/obstacles` (visualization_msgs/MarkerArray: per blob its footprint outline and cells)
//!   at most every `publish_period_s` when something changed, and `~/gate`
//!   (std_msgs/Float64MultiArray `[stamp, ratio, valid, on_wall, accepted]`, one per scan);
//! - service `~/reset` (std_srvs/srv/Trigger): forgets the obstacle layer and the counters.
//!
//! Parameters: the fields of `MapperParams` under the same names (`map_frame`,
//! `odom_frame`, `base_frame`, `laser_frame`, `wall_band_m`, `gate_band`, `gate_threshold`,
//! `min_valid_returns`, `near_wall_m`, `min_constraint`, `direction_threshold`,
//! `max_integration_range_m`, `no_return_clear_m`, `clear_margin_m`,
//! `min_blob_cells`, `unseen_near_obstacle_m`, `evidence.hit`, `evidence.miss`, `evidence.min`, `evidence.max`,
//! `evidence.min_evidence`, `evidence.min_persistence_s`), `scan_topic`,
//! `publish_period_s` (1.0), `tf_max_wait_s` (0.2), `tf_extrapolation_s` (0.1).

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use bimscan_maps::grid::ros::{from_msg, to_msg};
use bimscan_msgs::builtin_interfaces::Time;
use bimscan_msgs::nav_msgs::OccupancyGrid as GridMsg;
use bimscan_msgs::sensor_msgs::LaserScan;
use bimscan_msgs::std_msgs::{Float64MultiArray, Header};
use bimscan_msgs::tf2_msgs::TFMessage;
use bimscan_msgs::visualization_msgs::MarkerArray;
use bimscan_obstacle_mapper::ros::{gate_msg, markers, scan_from_msg};
use bimscan_obstacle_mapper::{
    EvidenceParams, GateBand, MapperParams, ObstacleMapper, Outcome, ScanPipeline,
};
use bimscan_runtime::{Node, Qos};
use serde::{Deserialize, Serialize};

/// `std_srvs/srv/Trigger` request (an empty ROS struct carries one dummy byte).
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct TriggerRequest {
    structure_needs_at_least_one_member: u8,
}

/// `std_srvs/srv/Trigger` response.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
struct TriggerResponse {
    success: bool,
    message: String,
}

fn read_params(node: &Node) -> anyhow::Result<MapperParams> {
    let d = MapperParams::default();
    let e = d.evidence;
    let band: String = node.param("gate_band", "surface".to_string())?;
    let gate_band = match band.as_str() {
        "surface" => GateBand::Surface,
        "dilated" => GateBand::Dilated,
        other => anyhow::bail!("parameter gate_band: '{other}' is not 'surface' or 'dilated'"),
    };
    let p = MapperParams {
        map_frame: node.param("map_frame", d.map_frame)?,
        odom_frame: node.param("odom_frame", d.odom_frame)?,
        base_frame: node.param("base_frame", d.base_frame)?,
        laser_frame: node.param("laser_frame", d.laser_frame)?,
        wall_band_m: node.param("wall_band_m", d.wall_band_m)?,
        gate_band,
        gate_threshold: node.param("gate_threshold", d.gate_threshold)?,
        min_valid_returns: node.param("min_valid_returns", d.min_valid_returns)?,
        near_wall_m: node.param("near_wall_m", d.near_wall_m)?,
        min_constraint: node.param("min_constraint", d.min_constraint)?,
        direction_threshold: node.param("direction_threshold", d.direction_threshold)?,
        max_integration_range_m: node
            .param("max_integration_range_m", d.max_integration_range_m)?,
        no_return_clear_m: node.param("no_return_clear_m", d.no_return_clear_m)?,
        clear_margin_m: node.param("clear_margin_m", d.clear_margin_m)?,
        evidence: EvidenceParams {
            hit: node.param("evidence.hit", e.hit)?,
            miss: node.param("evidence.miss", e.miss)?,
            min: node.param("evidence.min", e.min)?,
            max: node.param("evidence.max", e.max)?,
            min_evidence: node.param("evidence.min_evidence", e.min_evidence)?,
            min_persistence_s: node.param("evidence.min_persistence_s", e.min_persistence_s)?,
        },
        min_blob_cells: node.param("min_blob_cells", d.min_blob_cells)?,
        unseen_near_obstacle_m: node.param("unseen_near_obstacle_m", d.unseen_near_obstacle_m)?,
    };
    p.validate()?;
    Ok(p)
}

fn stamp_of(node: &Node) -> Time {
    let (sec, nanosec) = node.now_stamp();
    Time { sec, nanosec }
}

fn main() -> anyhow::Result<()> {
    let node = Node::from_args("obstacle_mapper")?;
    let params = read_params(&node)?;
    let scan_topic: String = node.param("scan_topic", "/scan".to_string())?;
    let period = node.param_in_range("publish_period_s", 1.0, 0.05, 60.0)?;
    let max_wait = node.param_in_range("tf_max_wait_s", 0.2, 0.0, 5.0)?;
    let extrapolation = node.param_in_range("tf_extrapolation_s", 0.1, 0.0, 1.0)?;
    node.finish_params()?;

    let map_sub = node.create_subscription::<GridMsg>("/map", Qos::MAP)?;
    let scan_sub = node.create_subscription::<LaserScan>(&scan_topic, Qos::SENSOR)?;
    let tf_sub = node.create_subscription::<TFMessage>("/tf", Qos::TF)?;
    let tf_static_sub = node.create_subscription::<TFMessage>("/tf_static", Qos::TF_STATIC)?;
    let updated_pub = node.create_publisher::<GridMsg>("/map_updated", Qos::MAP)?;
    let markers_pub = node.create_publisher::<MarkerArray>("/obstacles", Qos::DEFAULT)?;
    let gate_pub = node.create_publisher::<Float64MultiArray>("~/gate", Qos::DEFAULT)?;

    // The pipeline exists once a map arrived; static transforms seen before are replayed.
    let pipe: Arc<Mutex<Option<ScanPipeline>>> = Arc::new(Mutex::new(None));
    {
        let pipe = pipe.clone();
        node.create_service_typed::<TriggerRequest, TriggerResponse, _>(
            "~/reset",
            "std_srvs/srv/Trigger",
            move |_req| {
                let mut guard = pipe.lock().unwrap_or_else(|p| p.into_inner());
                match guard.as_mut() {
                    Some(p) => {
                        let before = p.mapper.stats();
                        p.mapper.reset();
                        tracing::info!("obstacle layer reset");
                        TriggerResponse {
                            success: true,
                            message: format!(
                                "obstacle layer reset after {} scans ({} accepted)",
                                before.scans, before.accepted
                            ),
                        }
                    }
                    None => TriggerResponse {
                        success: false,
                        message: "no /map received yet: nothing to reset".into(),
                    },
                }
            },
        )?;
    }

    let mut statics: Vec<(String, String, f64, nalgebra::Isometry3<f64>)> = Vec::new();
    let mut map_frame_id = params.map_frame.clone();
    let mut dropped_before_map = 0u64;
    let mut dirty = false;
    let mut last_publish = Instant::now() - Duration::from_secs(3600);
    let mut last_report = Instant::now();
    tracing::info!("obstacle_mapper ready: waiting for /map, {scan_topic} and TF");
    while node.ok() {
        let mut outcomes: Vec<Outcome> = Vec::new();
        {
            let mut guard = pipe.lock().unwrap_or_else(|p| p.into_inner());
            while let Some(m) = map_sub.take()? {
                match from_msg(&m)
                    .map_err(|e| e.to_string())
                    .and_then(|g| ObstacleMapper::new(g, params.clone()).map_err(|e| e.to_string()))
                {
                    Ok(mapper) => {
                        let frame = m.header.frame_id.trim_start_matches('/');
                        if !frame.is_empty() && frame != params.map_frame {
                            tracing::warn!(
                                "/map is in frame '{frame}', the mapper places scans in '{}'",
                                params.map_frame
                            );
                        }
                        map_frame_id = params.map_frame.clone();
                        match guard.as_mut() {
                            Some(p) => p.mapper = mapper,
                            None => {
                                let mut p =
                                    ScanPipeline::new(mapper, 10.0, extrapolation, max_wait);
                                for (parent, child, stamp, t) in &statics {
                                    if let Err(e) = p.add_transform(parent, child, *stamp, *t, true)
                                    {
                                        tracing::warn!("/tf_static: {e}");
                                    }
                                }
                                *guard = Some(p);
                            }
                        }
                        dirty = true;
                        tracing::info!(
                            "new /map {}x{}: obstacle layer started",
                            m.info.width,
                            m.info.height
                        );
                    }
                    Err(e) => tracing::error!("/map rejected: {e}"),
                }
            }
            for (sub, is_static) in [(&tf_static_sub, true), (&tf_sub, false)] {
                while let Some(msg) = sub.take()? {
                    for t in msg.transforms {
                        let Some(iso) = t.transform.to_isometry() else {
                            tracing::warn!(
                                "TF {} -> {}: rotation is not a quaternion",
                                t.header.frame_id,
                                t.child_frame_id
                            );
                            continue;
                        };
                        let parent = t.header.frame_id.trim_start_matches('/').to_string();
                        let child = t.child_frame_id.trim_start_matches('/').to_string();
                        let stamp = t.header.stamp.to_secs_f64();
                        if is_static {
                            statics.retain(|s| s.1 != child);
                            statics.push((parent.clone(), child.clone(), stamp, iso));
                        }
                        if let Some(p) = guard.as_mut() {
                            match p.add_transform(&parent, &child, stamp, iso, is_static) {
                                Ok(o) => outcomes.extend(o),
                                Err(e) => tracing::warn!("TF: {e}"),
                            }
                        }
                    }
                }
            }
            while let Some(s) = scan_sub.take()? {
                match guard.as_mut() {
                    Some(p) => outcomes.extend(p.add_scan(scan_from_msg(s))),
                    None => dropped_before_map += 1,
                }
            }
            if let Some(p) = guard.as_ref() {
                dirty |= outcomes
                    .iter()
                    .any(|o| matches!(o, Outcome::Gated(g) if g.accepted));
                if dirty && last_publish.elapsed().as_secs_f64() >= period {
                    let (grid, blobs) = p.mapper.map_updated();
                    let stamp = stamp_of(&node);
                    let header = Header {
                        stamp: stamp.clone(),
                        frame_id: map_frame_id.clone(),
                    };
                    for e in [
                        updated_pub.publish(to_msg(&grid, header)).err(),
                        markers_pub
                            .publish(markers(&blobs, &grid.geometry, &map_frame_id, stamp))
                            .err(),
                    ]
                    .into_iter()
                    .flatten()
                    {
                        tracing::error!("publishing /map_updated: {e}");
                    }
                    dirty = false;
                    last_publish = Instant::now();
                }
                if last_report.elapsed() >= Duration::from_secs(10) {
                    let s = p.mapper.stats();
                    tracing::info!(
                        "{} scans: {} accepted, {} rejected; {} waiting for TF; {} blobs",
                        s.scans,
                        s.accepted,
                        s.rejected,
                        p.pending(),
                        p.mapper.blobs().len()
                    );
                    last_report = Instant::now();
                }
            } else if dropped_before_map > 0 && last_report.elapsed() >= Duration::from_secs(10) {
                tracing::warn!("{dropped_before_map} scans dropped: no /map yet");
                last_report = Instant::now();
            }
        }
        for o in &outcomes {
            if let Outcome::Skipped { stamp, reason } = o {
                tracing::debug!("scan {stamp:.3} not placed: {reason}");
            }
            if let Err(e) = gate_pub.publish(gate_msg(o)) {
                tracing::warn!("publishing ~/gate: {e}");
            }
        }
        if outcomes.is_empty() {
            // Wait for the next scan without holding the lock (the reset service needs it).
            std::thread::sleep(Duration::from_millis(5));
        }
    }
    Ok(())
}
