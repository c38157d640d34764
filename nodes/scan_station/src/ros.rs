//! ROS messages of the station workflow: the `bimscan_msgs/ScanStation` action goal to a
//! [`StationRequest`], workflow phases to feedback phases, and a persisted
//! [`StationRecord`] to the `bimscan_msgs/CloudRef` that announces it.

use bimscan_msgs::bimscan_msgs::{CloudRef, ScanStationFeedback, ScanStationGoal};
use bimscan_msgs::builtin_interfaces::Time;
use bimscan_msgs::geometry_msgs::{Point, Pose};
use bimscan_msgs::sensor_msgs::PointField;
use bimscan_msgs::std_msgs::Header;

use bimscan_formats::scan_store::{ScanSettings, StationRecord};

use crate::scanner_pose;
use crate::workflow::{Progress, ScanPhase, StationRequest};

/// A goal that cannot be run as asked.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GoalError {
    /// The pose is not usable.
    #[error("goal pose: {0}")]
    Pose(String),
    /// A setting the scanner model does not offer.
    #[error("goal settings: {0}")]
    Settings(String),
}

/// The scan request for `goal`: the scanner stands `mount_height_m` above the goal pose
/// (given in `expected_frame`, usually `map`); settings come from the goal over `base`.
pub fn request_from_goal(
    goal: &ScanStationGoal,
    base: &ScanSettings,
    mount_height_m: f64,
    expected_frame: &str,
) -> Result<StationRequest, GoalError> {
    let frame = &goal.pose.header.frame_id;
    if !frame.is_empty() && frame != expected_frame {
        return Err(GoalError::Pose(format!(
            "frame {frame:?}, but stations are given in {expected_frame:?}"
        )));
    }
    let p = &goal.pose.pose;
    if ![p.position.x, p.position.y, p.position.z]
        .iter()
        .all(|v| v.is_finite())
    {
        return Err(GoalError::Pose("position is not finite".into()));
    }
    let yaw = p
        .orientation
        .yaw()
        .ok_or_else(|| GoalError::Pose("orientation is not a unit quaternion".into()))?;
    let (h0, h1) = (goal.horizontal_start_deg, goal.horizontal_end_deg);
    if !(h0 == 0.0 && h1 == 360.0) {
        return Err(GoalError::Settings(format!(
            "horizontal range {h0}..{h1} deg: only full 0..360 deg scans are offered"
        )));
    }
    let settings = ScanSettings {
        resolution: u32::from(goal.resolution_divider),
        quality: u32::from(goal.quality),
        color: goal.color,
        ..base.clone()
    };
    settings
        .validate()
        .map_err(|e| GoalError::Settings(e.to_string()))?;
    Ok(StationRequest {
        station_id: goal.station_id.clone(),
        scanner_pose: scanner_pose(
            p.position.x,
            p.position.y,
            yaw,
            p.position.z + mount_height_m,
        ),
        settings,
    })
}

/// The action feedback for a workflow progress report (the action's PHASE_* constants).
pub fn feedback(p: Progress) -> ScanStationFeedback {
    let phase = match p.phase {
        ScanPhase::Configuring | ScanPhase::Levelling => ScanStationFeedback::PHASE_SETTLING,
        ScanPhase::Scanning => ScanStationFeedback::PHASE_SCANNING,
        ScanPhase::Imaging => ScanStationFeedback::PHASE_COLOR,
        ScanPhase::Transferring => ScanStationFeedback::PHASE_DOWNLOADING,
        ScanPhase::Saving | ScanPhase::Done => ScanStationFeedback::PHASE_CONVERTING,
    };
    ScanStationFeedback {
        phase,
        percent: p.percent,
    }
}

/// The CloudRef announcing a persisted station: the file, its frame and its pose in
/// `parent_frame`, counts, bounds and fields.
pub fn cloud_ref(record: &StationRecord, parent_frame: &str) -> CloudRef {
    let secs = record.started_unix_s.max(0.0);
    let fields = record
        .fields
        .iter()
        .enumerate()
        .map(|(k, name)| PointField {
            name: name.clone(),
            offset: 4 * k as u32,
            datatype: 7, // FLOAT32, as the PLY stores them
            count: 1,
        })
        .collect();
    let b = |v: [f32; 3]| Point {
        x: f64::from(v[0]),
        y: f64::from(v[1]),
        z: f64::from(v[2]),
    };
    CloudRef {
        header: Header {
            stamp: Time {
                sec: secs.trunc() as i32,
                nanosec: (secs.fract() * 1e9) as u32,
            },
            frame_id: parent_frame.to_string(),
        },
        uri: format!("file://{}", record.uri),
        format: "ply".into(),
        frame_id: record.frame_id.clone(),
        pose: Pose::from(&record.pose),
        point_count: record.point_count,
        bounds_min: b(record.bounds_min),
        bounds_max: b(record.bounds_max),
        fields,
        sha256: String::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bimscan_msgs::geometry_msgs::{PoseStamped, Quaternion};

    fn goal() -> ScanStationGoal {
        ScanStationGoal {
            station_id: "s01".into(),
            pose: PoseStamped {
                header: Header {
                    frame_id: "map".into(),
                    ..Default::default()
                },
                pose: Pose {
                    position: Point {
                        x: 2.0,
                        y: 3.0,
                        z: 0.0,
                    },
                    orientation: Quaternion::from_yaw(0.5),
                },
            },
            resolution_divider: 16,
            quality: 2,
            horizontal_end_deg: 360.0,
            ..Default::default()
        }
    }

    #[test]
    fn goals_become_requests_or_named_refusals() {
        let r = request_from_goal(&goal(), &ScanSettings::default(), 1.3, "map").unwrap();
        assert_eq!(r.settings.resolution, 16);
        assert_eq!(r.settings.quality, 2);
        let t = r.scanner_pose.translation;
        assert_eq!([t.x, t.y, t.z], [2.0, 3.0, 1.3]);
        assert!((r.scanner_pose.rotation.angle() - 0.5).abs() < 1e-12);

        let mut g = goal();
        g.pose.header.frame_id = "odom".into();
        assert!(matches!(
            request_from_goal(&g, &ScanSettings::default(), 1.3, "map"),
            Err(GoalError::Pose(m)) if m.contains("odom")
        ));
        let mut g = goal();
        g.resolution_divider = 3;
        assert!(matches!(
            request_from_goal(&g, &ScanSettings::default(), 1.3, "map"),
            Err(GoalError::Settings(_))
        ));
        let mut g = goal();
        g.horizontal_end_deg = 180.0;
        assert!(request_from_goal(&g, &ScanSettings::default(), 1.3, "map").is_err());
        let mut g = goal();
        g.pose.pose.position.x = f64::NAN;
        assert!(request_from_goal(&g, &ScanSettings::default(), 1.3, "map").is_err());
    }

    #[test]
    fn phases_map_to_the_action_constants() {
        let f = |phase| {
            feedback(Progress {
                phase,
                percent: 10.0,
            })
            .phase
        };
        // The generated constants of `ScanStation.action`: renaming or dropping one, or
        // mapping a phase to another, fails here.
        type F = ScanStationFeedback;
        let expected = [
            (ScanPhase::Configuring, F::PHASE_SETTLING),
            (ScanPhase::Levelling, F::PHASE_SETTLING),
            (ScanPhase::Scanning, F::PHASE_SCANNING),
            (ScanPhase::Imaging, F::PHASE_COLOR),
            (ScanPhase::Transferring, F::PHASE_DOWNLOADING),
            (ScanPhase::Saving, F::PHASE_CONVERTING),
            (ScanPhase::Done, F::PHASE_CONVERTING),
        ];
        for (phase, constant) in expected {
            assert_eq!(f(phase), constant, "{phase:?}");
        }
        // The workflow never reports driving: that phase belongs to the mission, not the
        // scanner, and must stay distinct from every scanner phase.
        assert!(expected.iter().all(|(_, c)| *c != F::PHASE_DRIVING));
        let mut values: Vec<u8> = expected.iter().map(|(_, c)| *c).collect();
        values.dedup();
        assert_eq!(values.len(), 5, "five distinct scanner phases: {values:?}");
    }
}
