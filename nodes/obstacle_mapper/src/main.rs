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

use bimscan_maps::grid::ros::from_msg;
use bimscan_msgs::builtin_interfaces::Time;
use bimscan_msgs::nav_msgs::OccupancyGrid as GridMsg;
use bimscan_msgs::sensor_msgs::LaserScan;
use bimscan_msgs::std_msgs::Float64MultiArray;
use bimscan_msgs::std_srvs::{TriggerRequest, TriggerResponse};
use bimscan_msgs::tf2_msgs::TFMessage;
use bimscan_msgs::visualization_msgs::MarkerArray;
use bimscan_obstacle_mapper::params::{NodeParams, NodeSettings};
use bimscan_obstacle_mapper::ros::{
    gate_msg, map_updated_msgs, reset_response, scan_from_msg, transforms_from_msg, FrameTransform,
};
use bimscan_obstacle_mapper::{ObstacleMapper, Outcome, ScanPipeline};
use bimscan_runtime::{Node, Qos};

fn stamp_of(node: &Node) -> Time {
    let (sec, nanosec) = node.now_stamp();
    Time { sec, nanosec }
}

fn main() -> anyhow::Result<()> {
    let node = Node::from_args("obstacle_mapper")?;
    // One parameter set read into two structs: the mapper's fields and the node's own.
    let p = NodeParams {
        mapper: node.read_params()?,
        settings: node.read_params()?,
    };
    node.finish_params()?;
    p.validate()?;
    let NodeParams {
        mapper: params,
        settings,
    } = p;
    let NodeSettings {
        scan_topic,
        publish_period_s: period,
        tf_max_wait_s: max_wait,
        tf_extrapolation_s: extrapolation,
    } = settings;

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
        node.create_service::<TriggerRequest, TriggerResponse, _>("~/reset", move |_req| {
            let mut guard = pipe.lock().unwrap_or_else(|p| p.into_inner());
            let before = guard.as_mut().map(|p| {
                let before = p.mapper.stats();
                p.mapper.reset();
                tracing::info!("obstacle layer reset");
                before
            });
            reset_response(before)
        })?;
    }

    let mut statics: Vec<FrameTransform> = Vec::new();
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
                    for t in transforms_from_msg(msg) {
                        let (parent, child, stamp, iso) = match t {
                            Ok(t) => t,
                            Err(e) => {
                                tracing::warn!("{e}");
                                continue;
                            }
                        };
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
                    let (grid, markers) =
                        map_updated_msgs(&p.mapper, &map_frame_id, stamp_of(&node));
                    for e in [
                        updated_pub.publish(grid).err(),
                        markers_pub.publish(markers).err(),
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
