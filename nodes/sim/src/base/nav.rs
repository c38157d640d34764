//! The simulated base's side of Nav2's `NavigateToPose`: what a goal asks for, what the
//! feedback says and how a drive ends, as messages (the `sim_base` node only wires them).

use bimscan_core::Pose2;
use bimscan_msgs::builtin_interfaces::Duration;
use bimscan_msgs::geometry_msgs::{Pose, PoseStamped};
use bimscan_msgs::nav2_msgs::{NavigateToPoseFeedback, NavigateToPoseGoal, NavigateToPoseResult};

use super::record::header;
use super::NavState;

/// Result code: the goal is not in the map frame or its orientation is not a rotation. The
/// Jazzy NavigateToPose.action defines only NONE = 0, so the simulated base numbers its own
/// failures (`error_msg` says what happened).
pub const ERR_BAD_GOAL: u16 = 1;
/// Result code: no path to the goal.
pub const ERR_FAILED_TO_PLAN: u16 = 2;
/// Result code: the drive stopped (wedged footprint, goal dropped, shutdown).
pub const ERR_ABORTED: u16 = 3;

/// A failed goal as its result message.
pub fn failure(code: u16, msg: impl Into<String>) -> NavigateToPoseResult {
    NavigateToPoseResult {
        error_code: code,
        error_msg: msg.into(),
    }
}

/// The planar target of a goal, refused (as a result) when it is not in `map_frame` (an empty
/// frame counts as the map frame) or its orientation is not a rotation.
pub fn goal_target(
    goal: &NavigateToPoseGoal,
    map_frame: &str,
) -> Result<Pose2, NavigateToPoseResult> {
    let frame = goal.pose.header.frame_id.trim_start_matches('/');
    if !frame.is_empty() && frame != map_frame {
        return Err(failure(
            ERR_BAD_GOAL,
            format!("goal frame '{frame}' is not the map frame '{map_frame}'"),
        ));
    }
    let Some(yaw) = goal.pose.pose.orientation.yaw() else {
        return Err(failure(ERR_BAD_GOAL, "goal orientation is not a rotation"));
    };
    let p = &goal.pose.pose.position;
    Ok(Pose2::new(p.x, p.y, yaw))
}

/// How a drive in `state` ends: `None` while it goes on, else the goal's result
/// (`Ok` = succeeded).
pub fn drive_outcome(state: NavState) -> Option<Result<(), NavigateToPoseResult>> {
    match state {
        NavState::Driving { .. } => None,
        NavState::Reached => Some(Ok(())),
        NavState::Failed => Some(Err(failure(ERR_ABORTED, "the footprint is wedged"))),
        NavState::Idle => Some(Err(failure(ERR_ABORTED, "the goal was dropped"))),
    }
}

/// What one feedback message of a drive says.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DriveProgress {
    /// The base's true pose in the map frame.
    pub pose: Pose2,
    /// Simulation time now (s).
    pub now_s: f64,
    /// Simulation time when the goal was accepted (s).
    pub started_s: f64,
    /// Path left (m).
    pub remaining_m: f64,
    /// Speed the remaining time is estimated with (m/s, > 0).
    pub speed_mps: f64,
}

/// The feedback message for `progress`, stamped `epoch_s + now_s` in `map_frame`.
pub fn feedback(progress: &DriveProgress, epoch_s: f64, map_frame: &str) -> NavigateToPoseFeedback {
    let d = |s: f64| Duration::from_secs_f64(s.max(0.0));
    let p = progress.pose;
    NavigateToPoseFeedback {
        current_pose: PoseStamped {
            header: header(epoch_s + progress.now_s, map_frame),
            pose: Pose::from_xy_yaw(p.x, p.y, p.yaw),
        },
        navigation_time: d(progress.now_s - progress.started_s),
        estimated_time_remaining: d(progress.remaining_m / progress.speed_mps),
        number_of_recoveries: 0,
        distance_remaining: progress.remaining_m as f32,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bimscan_msgs::geometry_msgs::Quaternion;

    fn goal(frame: &str, yaw: Option<f64>) -> NavigateToPoseGoal {
        let mut g = NavigateToPoseGoal::default();
        g.pose.header.frame_id = frame.into();
        g.pose.pose = Pose::from_xy_yaw(1.0, 2.0, yaw.unwrap_or(0.0));
        if yaw.is_none() {
            // The all-zero quaternion some publishers send is not a rotation.
            g.pose.pose.orientation = Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 0.0,
            };
        }
        g
    }

    #[test]
    fn goals_outside_the_map_frame_or_without_a_rotation_are_refused() {
        let t = goal_target(&goal("/map", Some(0.5)), "map").unwrap();
        assert!((t.x - 1.0).abs() < 1e-12 && (t.y - 2.0).abs() < 1e-12);
        assert!((t.yaw - 0.5).abs() < 1e-12);
        assert!(goal_target(&goal("", Some(0.0)), "map").is_ok());
        let e = goal_target(&goal("odom", Some(0.0)), "map").unwrap_err();
        assert_eq!(e.error_code, ERR_BAD_GOAL);
        assert!(e.error_msg.contains("'odom'"), "{}", e.error_msg);
        let e = goal_target(&goal("map", None), "map").unwrap_err();
        assert!(e.error_msg.contains("not a rotation"), "{}", e.error_msg);
    }

    #[test]
    fn drives_end_as_nav2_expects_and_feedback_counts_down() {
        assert!(drive_outcome(NavState::Driving { remaining_m: 1.0 }).is_none());
        assert!(matches!(drive_outcome(NavState::Reached), Some(Ok(()))));
        let e = drive_outcome(NavState::Failed).unwrap().unwrap_err();
        assert_eq!(e.error_code, ERR_ABORTED);
        let f = feedback(
            &DriveProgress {
                pose: Pose2::new(3.0, 4.0, 0.0),
                now_s: 12.5,
                started_s: 10.0,
                remaining_m: 3.0,
                speed_mps: 0.5,
            },
            100.0,
            "map",
        );
        assert_eq!(f.current_pose.header.frame_id, "map");
        assert_eq!(f.distance_remaining, 3.0);
        assert_eq!(f.navigation_time, Duration::from_secs_f64(2.5));
        assert_eq!(f.estimated_time_remaining, Duration::from_secs_f64(6.0));
    }
}
