//! A simulated drive as ROS messages: the same builders feed the `sim_base` node (DDS) and
//! the MCAP recorder ([`write_drive`]), so a recorded drive is what a robot would record:
//! `/scan`, `/tf`, `/tf_static`, `/odom`, plus the ground truth on `/sim/ground_truth`.

use std::path::Path;

use bimscan_bag::{qos, BagWriter, QosProfile, WriteSummary, WriterOptions};
use bimscan_core::robot::{RobotError, RobotModel};
use bimscan_core::Pose2;
use bimscan_msgs::builtin_interfaces::Time;
use bimscan_msgs::geometry_msgs::{
    Pose, PoseWithCovariance, Transform, TransformStamped, Twist, TwistWithCovariance, Vector3,
};
use bimscan_msgs::nav_msgs::Odometry;
use bimscan_msgs::sensor_msgs::LaserScan;
use bimscan_msgs::std_msgs::Header;
use bimscan_msgs::tf2_msgs::TFMessage;
use bimscan_msgs::RosMessage;
use nalgebra::Isometry3;

use crate::base::sim::{SimParams, Tick};

/// Topic of the ground-truth pose (`nav_msgs/Odometry` in the map frame).
pub const GROUND_TRUTH_TOPIC: &str = "/sim/ground_truth";

/// What can fail writing a drive.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// The bag writer failed.
    #[error("{0}")]
    Bag(#[from] bimscan_bag::BagError),
    /// Nothing to write.
    #[error("the drive has no ticks")]
    Empty,
    /// The robot model has no lidar to stamp scans in.
    #[error("{0}")]
    Robot(#[from] RobotError),
}

/// A header at `stamp_s` seconds in `frame`.
pub fn header(stamp_s: f64, frame: &str) -> Header {
    Header {
        stamp: Time::from_secs_f64(stamp_s),
        frame_id: frame.to_string(),
    }
}

/// `parent_T_child` at `stamp_s` as a TransformStamped.
pub fn stamped(stamp_s: f64, parent: &str, child: &str, t: &Isometry3<f64>) -> TransformStamped {
    TransformStamped {
        header: header(stamp_s, parent),
        child_frame_id: child.to_string(),
        transform: Transform::from(t),
    }
}

/// The URDF's fixed joints for `/tf_static`.
pub fn static_transforms(robot: &RobotModel, stamp_s: f64) -> TFMessage {
    TFMessage {
        transforms: robot
            .statics
            .iter()
            .map(|s| stamped(stamp_s, &s.parent, &s.child, &s.transform))
            .collect(),
    }
}

/// The `/tf` message of one tick: `odom → base_link`, and `map → odom` when the simulated
/// localizer published. `offset_s` is added to simulation time (wall-clock epoch on DDS).
pub fn tick_tf(t: &Tick, params: &SimParams, offset_s: f64) -> TFMessage {
    let s = t.t + offset_s;
    let mut transforms = vec![stamped(
        s,
        &params.odom_frame,
        &params.base_frame,
        &t.odom_pose.iso(),
    )];
    if let Some(m) = t.map_t_odom {
        transforms.push(stamped(s, &params.map_frame, &params.odom_frame, &m.iso()));
    }
    TFMessage { transforms }
}

fn odometry(stamp_s: f64, frame: &str, child: &str, pose: &Pose2, twist: [f64; 3]) -> Odometry {
    Odometry {
        header: header(stamp_s, frame),
        child_frame_id: child.to_string(),
        pose: PoseWithCovariance {
            pose: Pose::from(&pose.iso()),
            ..Default::default()
        },
        twist: TwistWithCovariance {
            twist: Twist {
                linear: Vector3 {
                    x: twist[0],
                    y: twist[1],
                    z: 0.0,
                },
                angular: Vector3 {
                    x: 0.0,
                    y: 0.0,
                    z: twist[2],
                },
            },
            ..Default::default()
        },
    }
}

/// `/odom` of one tick (odometry pose, body-frame twist).
pub fn tick_odom(t: &Tick, params: &SimParams, offset_s: f64) -> Odometry {
    odometry(
        t.t + offset_s,
        &params.odom_frame,
        &params.base_frame,
        &t.odom_pose,
        t.twist,
    )
}

/// The true pose of one tick in the map frame.
pub fn tick_truth(t: &Tick, params: &SimParams, offset_s: f64) -> Odometry {
    odometry(
        t.t + offset_s,
        &params.map_frame,
        &params.base_frame,
        &t.true_pose,
        t.twist,
    )
}

/// `/scan` of one tick.
pub fn tick_scan(t: &Tick, params: &SimParams, laser_frame: &str, offset_s: f64) -> LaserScan {
    let l = &params.laser;
    LaserScan {
        header: header(t.t + offset_s, laser_frame),
        angle_min: l.angle_min as f32,
        angle_max: l.angle_max as f32,
        angle_increment: l.angle_increment as f32,
        // Every beam is cast at the stamp: no sweep skew is simulated.
        time_increment: 0.0,
        scan_time: (1.0 / l.rate_hz) as f32,
        range_min: l.range_min as f32,
        range_max: l.range_max as f32,
        ranges: t.ranges.clone(),
        intensities: Vec::new(),
    }
}

/// Writes `ticks` (from [`crate::base::drive_route`]) to a bag at `path`: an `.mcap` file or a
/// rosbag2 folder, as [`BagWriter::create`] takes it. Stamps are simulation seconds plus
/// `offset_s`; each scan is logged 2 ms after its stamp, as a driver delivers it.
pub fn write_drive(
    path: &Path,
    ticks: &[Tick],
    robot: &RobotModel,
    params: &SimParams,
    offset_s: f64,
) -> Result<WriteSummary, RecordError> {
    let first = ticks.first().ok_or(RecordError::Empty)?;
    let laser_frame = &robot.laser()?.frame;
    let mut w = BagWriter::create(path, WriterOptions::default())?;
    let sensor = qos::to_yaml(&[QosProfile::sensor_data()]);
    let latched = qos::to_yaml(&[QosProfile::latched()]);
    let tf_qos = qos::to_yaml(&[QosProfile::reliable(100)]);
    let reliable = qos::to_yaml(&[QosProfile::reliable(10)]);
    w.add_topic("/scan", LaserScan::TYPE_NAME, &sensor)?;
    w.add_topic("/tf", TFMessage::TYPE_NAME, &tf_qos)?;
    w.add_topic("/tf_static", TFMessage::TYPE_NAME, &latched)?;
    w.add_topic("/odom", Odometry::TYPE_NAME, &reliable)?;
    w.add_topic(GROUND_TRUTH_TOPIC, Odometry::TYPE_NAME, &reliable)?;
    let ns = |s: f64| (s.max(0.0) * 1e9).round() as u64;
    let t0 = ns(first.t + offset_s).saturating_sub(1_000_000);
    w.write_message(
        "/tf_static",
        t0,
        t0,
        &static_transforms(robot, first.t + offset_s),
    )?;
    for t in ticks {
        let at = ns(t.t + offset_s);
        w.write_message("/tf", at, at, &tick_tf(t, params, offset_s))?;
        w.write_message("/odom", at, at, &tick_odom(t, params, offset_s))?;
        w.write_message(GROUND_TRUTH_TOPIC, at, at, &tick_truth(t, params, offset_s))?;
        let scan = tick_scan(t, params, laser_frame, offset_s);
        w.write_message("/scan", at + 2_000_000, at, &scan)?;
    }
    Ok(w.finish()?)
}
