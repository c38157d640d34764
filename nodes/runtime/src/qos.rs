//! The QoS presets of bimscan, in ONE place. Every publisher and subscription picks one.
//!
//! They follow what the ROS 2 tools expect (`../shared/reference/ros2-conventions.md`):
//! `/map` and `/tf_static` are latched (reliable + transient local + depth 1, Nav2's
//! `LatchedPublisherQoS` and tf2's `StaticBroadcasterQoS`), `/tf` is reliable depth 100,
//! sensor streams are best effort (`rmw_qos_profile_sensor_data`), services reliable
//! (`rmw_qos_profile_services_default`). A subscription must ask for the same durability as
//! the latched publisher, otherwise late joiners get nothing: use the same preset both sides.

use ros2_client::qos::{Durability, History, Reliability, WhenFull};
use ros2_client::QosProfile;

/// Namespace for the presets.
pub struct Qos;

const fn reliable(depth: usize, durability: Durability, when_full: WhenFull) -> QosProfile {
    QosProfile::subscription_default()
        .reliability(Reliability::Reliable { when_full })
        .durability(durability)
        .history(History::KeepLast { depth })
}

impl Qos {
    /// Latched state: reliable, transient local, keep last 1 (maps, station plans, CloudRefs).
    pub const LATCHED: QosProfile = reliable(1, Durability::TransientLocal, WhenFull::DEFAULT);
    /// `/map`, `/map_updated`: [`Qos::LATCHED`].
    pub const MAP: QosProfile = Self::LATCHED;
    /// `/tf_static`: [`Qos::LATCHED`] (one accumulated TFMessage).
    pub const TF_STATIC: QosProfile = Self::LATCHED;
    /// `/tf`: reliable, volatile, keep last 100.
    pub const TF: QosProfile = reliable(100, Durability::Volatile, WhenFull::DEFAULT);
    /// Sensor streams (`/scan`, live clouds): best effort, volatile, keep last 5.
    pub const SENSOR: QosProfile = QosProfile::subscription_default()
        .reliability(Reliability::BestEffort)
        .history(History::KeepLast { depth: 5 });
    /// Ordinary topics: reliable, volatile, keep last 10 (rclcpp's default).
    pub const DEFAULT: QosProfile = reliable(10, Durability::Volatile, WhenFull::DEFAULT);
    /// Service request and reply topics: reliable, volatile, keep last 10.
    pub const SERVICES: QosProfile = reliable(10, Durability::Volatile, WhenFull::DEFAULT);
    /// PointCloud2 tiles of a big cloud: reliable, keep last 16, publish blocks while the
    /// window is full so no tile is dropped.
    pub const CLOUD_TILES: QosProfile = reliable(16, Durability::Volatile, WhenFull::Block);
    /// `/clock`: best effort, keep last 1 (rclcpp's ClockQoS).
    pub const CLOCK: QosProfile = QosProfile::subscription_default()
        .reliability(Reliability::BestEffort)
        .history(History::KeepLast { depth: 1 });
    /// `/rosout`: reliable, transient local, keep last 1000 (rcl's rosout QoS, without the
    /// 10 s lifespan).
    pub const ROSOUT: QosProfile = reliable(1000, Durability::TransientLocal, WhenFull::DEFAULT);
}

/// Why a reader and a writer will not match (DDS request/offer rules), if they will not.
pub fn incompatibility(offered: &QosProfile, requested: &QosProfile) -> Option<String> {
    let mut why = Vec::new();
    if matches!(offered.reliability, Reliability::BestEffort)
        && matches!(requested.reliability, Reliability::Reliable { .. })
    {
        why.push("reader wants RELIABLE, writer offers BEST_EFFORT");
    }
    if matches!(offered.durability, Durability::Volatile)
        && matches!(requested.durability, Durability::TransientLocal)
    {
        why.push("reader wants TRANSIENT_LOCAL, writer offers VOLATILE");
    }
    (!why.is_empty()).then(|| why.join("; "))
}

/// Short text of a profile for logs: `reliable/transient_local/last(1)`.
pub fn describe(q: &QosProfile) -> String {
    let r = match q.reliability {
        Reliability::BestEffort => "best_effort",
        Reliability::Reliable { .. } => "reliable",
    };
    let d = match q.durability {
        Durability::Volatile => "volatile",
        Durability::TransientLocal => "transient_local",
    };
    let h = match q.history {
        History::KeepLast { depth } => format!("last({depth})"),
        History::KeepAll => "all".into(),
    };
    format!("{r}/{d}/{h}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn latched_and_sensor_presets_are_what_ros_tools_expect() {
        assert!(matches!(Qos::MAP.reliability, Reliability::Reliable { .. }));
        assert_eq!(Qos::MAP.durability, Durability::TransientLocal);
        assert_eq!(Qos::MAP.history, History::KeepLast { depth: 1 });
        assert_eq!(Qos::TF_STATIC, Qos::MAP);
        assert_eq!(Qos::TF.history, History::KeepLast { depth: 100 });
        assert_eq!(Qos::SENSOR.reliability, Reliability::BestEffort);
        assert!(matches!(
            Qos::SERVICES.reliability,
            Reliability::Reliable { .. }
        ));
    }

    #[test]
    fn incompatibilities_are_explained() {
        assert!(incompatibility(&Qos::MAP, &Qos::MAP).is_none());
        assert!(incompatibility(&Qos::MAP, &Qos::SENSOR).is_none());
        let why = incompatibility(&Qos::SENSOR, &Qos::MAP).unwrap();
        assert!(
            why.contains("RELIABLE") && why.contains("TRANSIENT_LOCAL"),
            "{why}"
        );
    }
}
