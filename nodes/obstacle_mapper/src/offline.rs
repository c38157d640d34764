//! The mapper over a recorded drive (rosbag2 folder or `.mcap`): what `bimscan obstacles`
//! runs. Messages are fed in log-time order, exactly as the node receives them, through the
//! same [`ScanPipeline`].

use std::collections::BTreeSet;
use std::path::Path;

use bimscan_bag::{BagReader, MessageFilter};
use bimscan_maps::grid::OccupancyGrid;
use bimscan_msgs::sensor_msgs::LaserScan;
use bimscan_msgs::tf2_msgs::TFMessage;

use crate::blobs::Blob;
use crate::mapper::{GateStats, MapperParams, ObstacleMapper};
use crate::pipeline::{Outcome, ScanPipeline};
use crate::ros::scan_from_msg;

/// What went wrong reading a drive.
#[derive(Debug, thiserror::Error)]
pub enum OfflineError {
    /// The bag could not be read.
    #[error("{0}")]
    Bag(#[from] bimscan_bag::BagError),
    /// The mapper refused its input.
    #[error("{0}")]
    Mapper(#[from] crate::MapperError),
    /// The bag lacks what the mapper needs.
    #[error("{path}: {reason}")]
    Missing {
        /// The bag.
        path: String,
        /// What is missing.
        reason: String,
    },
}

/// The result of one offline run.
#[derive(Debug)]
pub struct OfflineRun {
    /// One outcome per scan, in the order they were gated.
    pub outcomes: Vec<Outcome>,
    /// BIM map + obstacles, same grid as the input map.
    pub map_updated: OccupancyGrid,
    /// Obstacle blobs.
    pub blobs: Vec<Blob>,
    /// Gate counters.
    pub stats: GateStats,
    /// Transforms that could not be used (not a rotation, self-parented), with the reason.
    pub bad_transforms: Vec<String>,
    /// The pipeline at the end (mapper state and TF), for inspection.
    pub pipeline: ScanPipeline,
}

/// TF history kept (s); a bag is read in order, so only lookups near the newest scan matter.
const CACHE_S: f64 = 30.0;
/// How far (s) a lookup may hold the newest sample: localizers publish `map → odom` at
/// 10-20 Hz, slower than the laser.
const EXTRAPOLATION_S: f64 = 0.1;
/// How long (s of message time) a scan waits for TF covering its stamp.
const MAX_WAIT_S: f64 = 0.5;

/// Runs the mapper over `/tf`, `/tf_static` and `scan_topic` of the bag at `bag_path`.
pub fn run(
    map: OccupancyGrid,
    bag_path: &Path,
    scan_topic: &str,
    params: MapperParams,
) -> Result<OfflineRun, OfflineError> {
    let reader = BagReader::open(bag_path)?;
    let topics = reader.topics();
    let missing = |reason: String| OfflineError::Missing {
        path: bag_path.display().to_string(),
        reason,
    };
    let names: Vec<&str> = topics.iter().map(|t| t.name.as_str()).collect();
    for need in [scan_topic, "/tf"] {
        if !names.contains(&need) {
            return Err(missing(format!(
                "no {need} topic (topics: {})",
                names.join(", ")
            )));
        }
    }
    let mapper = ObstacleMapper::new(map, params)?;
    let mut pipe = ScanPipeline::new(mapper, CACHE_S, EXTRAPOLATION_S, MAX_WAIT_S);
    let wanted: BTreeSet<String> = [scan_topic, "/tf", "/tf_static"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    let mut outcomes = Vec::new();
    let mut bad_transforms = Vec::new();
    let filter = MessageFilter {
        topics: Some(wanted),
        ..Default::default()
    };
    for msg in reader.messages(filter)? {
        let msg = msg?;
        let topic = msg.topic.name.as_str();
        if topic == scan_topic {
            let s: LaserScan = msg.decode()?;
            outcomes.extend(pipe.add_scan(scan_from_msg(s)));
        } else {
            let is_static = topic == "/tf_static";
            let tf: TFMessage = msg.decode()?;
            for t in tf.transforms {
                let Some(iso) = t.transform.to_isometry() else {
                    bad_transforms.push(format!(
                        "{} -> {}: rotation is not a quaternion",
                        t.header.frame_id, t.child_frame_id
                    ));
                    continue;
                };
                // Frames in bags often carry a leading slash from ROS 1 habits.
                let parent = t.header.frame_id.trim_start_matches('/');
                let child = t.child_frame_id.trim_start_matches('/');
                match pipe.add_transform(
                    parent,
                    child,
                    t.header.stamp.to_secs_f64(),
                    iso,
                    is_static,
                ) {
                    Ok(o) => outcomes.extend(o),
                    Err(e) => bad_transforms.push(e.to_string()),
                }
            }
        }
    }
    outcomes.extend(pipe.flush());
    if outcomes.is_empty() {
        return Err(missing(format!("{scan_topic} holds no scan")));
    }
    let (map_updated, blobs) = pipe.mapper.map_updated();
    Ok(OfflineRun {
        outcomes,
        map_updated,
        blobs,
        stats: pipe.mapper.stats(),
        bad_transforms,
        pipeline: pipe,
    })
}
