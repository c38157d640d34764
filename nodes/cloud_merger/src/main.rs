//! The cloud_merger node: merges the station clouds of a scan store into one site cloud.
//!
//! - listens to `/scan_station/clouds` (bimscan_msgs/CloudRef) and logs each station as the
//!   scan_station node persists it;
//! - service `~/merge` (std_srvs/Trigger): merges every station of `store_dir` starting from
//!   the recorded station poses, writes `site.ply` and `merge.json` into `output_dir`, and
//!   publishes the result on `/site_cloud` (bimscan_msgs/CloudRef, transient local, so a
//!   late extractor finds it).
//!
//! Parameters: `store_dir` ("scans"), `output_dir` ("site"), `params_file` (merge YAML,
//! "" = defaults), `voxel` (output voxel in metres, 0 keeps every point), `frame_id` ("map").

use std::path::PathBuf;
use std::sync::{Arc, Mutex};
use std::time::Duration;

use anyhow::Context;

use bimscan_cloud_merger::ros::site_cloud;
use bimscan_cloud_merger::store::merge_store;
use bimscan_cloud_merger::MergeParams;
use bimscan_msgs::bimscan_msgs::CloudRef;
use bimscan_msgs::std_srvs::{TriggerRequest, TriggerResponse};
use bimscan_runtime::{Node, Qos};

fn main() -> anyhow::Result<()> {
    let node = Node::from_args("cloud_merger")?;
    let store_dir: String = node.param("store_dir", "scans".to_string())?;
    let output_dir: String = node.param("output_dir", "site".to_string())?;
    let params_file: String = node.param("params_file", String::new())?;
    let voxel: f64 = node.param_in_range("voxel", 0.0, 0.0, 1.0)?;
    let frame: String = node.param("frame_id", "map".to_string())?;
    node.finish_params()?;
    let mut params = if params_file.is_empty() {
        MergeParams::default()
    } else {
        let text = std::fs::read_to_string(&params_file)
            .with_context(|| format!("reading {params_file}"))?;
        serde_yaml::from_str(&text).with_context(|| format!("{params_file}: merge parameters"))?
    };
    params.output_voxel_m = voxel;
    params.validate().context("merge parameters")?;

    let site_pub = Arc::new(node.create_publisher::<CloudRef>("/site_cloud", Qos::LATCHED)?);
    let announced = node.create_subscription::<CloudRef>("/scan_station/clouds", Qos::DEFAULT)?;
    let busy = Arc::new(Mutex::new(()));
    {
        let (site_pub, busy, frame) = (site_pub.clone(), busy.clone(), frame.clone());
        let (store_dir, output_dir) = (PathBuf::from(&store_dir), PathBuf::from(&output_dir));
        node.create_service::<TriggerRequest, TriggerResponse, _>("~/merge", move |_| {
            let _one_at_a_time = busy.lock().unwrap_or_else(|p| p.into_inner());
            match merge_store(&store_dir, &params, &output_dir) {
                Ok(m) => {
                    let c = &m.result.cloud;
                    let site = site_cloud(c, &m.ply, &frame, std::time::SystemTime::now());
                    if let Err(e) = site_pub.publish(site) {
                        tracing::error!("publishing /site_cloud: {e}");
                    }
                    let refused = m.result.stations.iter().filter(|s| !s.accepted).count();
                    let message = format!(
                        "{} stations, {} points in {:.1} s ({} corrections refused); {}",
                        m.result.stations.len(),
                        c.len(),
                        m.seconds,
                        refused,
                        m.ply.display()
                    );
                    tracing::info!("merged: {message}");
                    TriggerResponse {
                        success: true,
                        message,
                    }
                }
                Err(e) => {
                    tracing::error!("merge failed: {e:#}");
                    TriggerResponse {
                        success: false,
                        message: format!("{e:#}"),
                    }
                }
            }
        })?;
    }
    tracing::info!("cloud_merger ready: ~/merge merges {store_dir} into {output_dir}");
    while node.ok() {
        if let Some(c) = announced.recv_timeout(Duration::from_millis(200))? {
            tracing::info!(
                "station cloud announced: {} ({} points, frame {})",
                c.uri,
                c.point_count,
                c.frame_id
            );
        }
    }
    Ok(())
}
