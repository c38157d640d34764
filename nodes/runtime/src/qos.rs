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
    use ros2_client::ros2::policy;
    use ros2_client::ros2::{QosPolicies, QosPolicyBuilder};

    /// A profile as ROS 2 documents it (rmw `qos_profiles.h`, Nav2, tf2, rclcpp), in DDS
    /// policies built here, independently of the presets.
    fn documented(reliable: bool, transient_local: bool, depth: i32) -> QosPolicies {
        QosPolicyBuilder::new()
            .reliability(if reliable {
                policy::Reliability::Reliable {
                    max_blocking_time: ros2_client::ros2::Duration::ZERO,
                }
            } else {
                policy::Reliability::BestEffort
            })
            .durability(if transient_local {
                policy::Durability::TransientLocal
            } else {
                policy::Durability::Volatile
            })
            .history(policy::History::KeepLast { depth })
            .build()
    }

    /// What RustDDS puts on the wire for a preset.
    fn wire(q: QosProfile) -> QosPolicies {
        QosPolicies::from(&q)
    }

    fn same_policies(name: &str, got: &QosPolicies, want: &QosPolicies) {
        // Only the kind matters for matching, not the writer's max_blocking_time.
        let reliable = |q: &QosPolicies| {
            q.reliability()
                .map(|r| matches!(r, policy::Reliability::Reliable { .. }))
        };
        assert_eq!(reliable(got), reliable(want), "{name}: reliability");
        assert_eq!(got.durability(), want.durability(), "{name}: durability");
        assert_eq!(got.history(), want.history(), "{name}: history");
    }

    fn presets() -> [(&'static str, QosProfile); 10] {
        [
            ("LATCHED", Qos::LATCHED),
            ("MAP", Qos::MAP),
            ("TF_STATIC", Qos::TF_STATIC),
            ("TF", Qos::TF),
            ("SENSOR", Qos::SENSOR),
            ("DEFAULT", Qos::DEFAULT),
            ("SERVICES", Qos::SERVICES),
            ("CLOUD_TILES", Qos::CLOUD_TILES),
            ("CLOCK", Qos::CLOCK),
            ("ROSOUT", Qos::ROSOUT),
        ]
    }

    #[test]
    fn presets_reach_the_wire_as_the_documented_ros2_profiles() {
        let table = [
            // Nav2 map_server / tf2 StaticBroadcasterQoS: latched.
            ("MAP", documented(true, true, 1)),
            ("TF_STATIC", documented(true, true, 1)),
            // tf2 TransformBroadcaster: reliable, volatile, 100.
            ("TF", documented(true, false, 100)),
            // rmw_qos_profile_sensor_data.
            ("SENSOR", documented(false, false, 5)),
            // rmw_qos_profile_default and rmw_qos_profile_services_default.
            ("DEFAULT", documented(true, false, 10)),
            ("SERVICES", documented(true, false, 10)),
            // rclcpp ClockQoS.
            ("CLOCK", documented(false, false, 1)),
            // rcl rosout (without lifespan).
            ("ROSOUT", documented(true, true, 1000)),
        ];
        for (name, want) in &table {
            let (_, q) = presets().into_iter().find(|(n, _)| n == name).unwrap();
            same_policies(name, &wire(q), want);
        }
    }

    #[test]
    fn matching_follows_the_dds_request_offer_rules() {
        // RustDDS's own matching decides; `incompatibility` must explain exactly those pairs.
        for (wn, w) in presets() {
            for (rn, r) in presets() {
                let dds = wire(w.clone()).compliance_failure_wrt(&wire(r.clone()));
                let ours = incompatibility(&w, &r);
                assert_eq!(
                    dds.is_some(),
                    ours.is_some(),
                    "writer {wn}, reader {rn}: RustDDS {dds:?}, ours {ours:?}"
                );
            }
        }
        // What the ROS tools see: a latched map reaches a late transient-local reader and a
        // plain `ros2 topic echo` (reliable, volatile); a best-effort scan stream does not
        // reach a reliable reader, a volatile stream not a transient-local one.
        let echo = documented(true, false, 10);
        let rviz_map = documented(true, true, 1);
        let nav2_scan = documented(false, false, 5);
        assert!(wire(Qos::MAP).compliance_failure_wrt(&rviz_map).is_none());
        assert!(wire(Qos::MAP).compliance_failure_wrt(&echo).is_none());
        assert!(wire(Qos::SENSOR)
            .compliance_failure_wrt(&nav2_scan)
            .is_none());
        assert!(wire(Qos::SENSOR).compliance_failure_wrt(&echo).is_some());
        assert!(wire(Qos::DEFAULT)
            .compliance_failure_wrt(&rviz_map)
            .is_some());
        let why = incompatibility(&Qos::SENSOR, &Qos::MAP).unwrap();
        assert!(
            why.contains("RELIABLE") && why.contains("TRANSIENT_LOCAL"),
            "{why}"
        );
    }

    #[test]
    fn descriptions_name_the_policies() {
        assert_eq!(describe(&Qos::MAP), "reliable/transient_local/last(1)");
        assert_eq!(describe(&Qos::SENSOR), "best_effort/volatile/last(5)");
    }
}
