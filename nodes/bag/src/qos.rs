//! QoS profiles as rosbag2 stores them (`offered_qos_profiles`).
//!
//! rosbag2 writes a YAML sequence, one entry per publisher. Metadata version 9 (Jazzy) uses
//! string enums (`keep_last`, `reliable`, ...), older versions integers (`history: 3`); both
//! are read. "Infinite" durations are `sec: 9223372036, nsec: 854775807` (Jazzy) or
//! `2147483647/4294967295` (older rmw); both mean "not set".

use serde_yaml::Value;

/// History policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum History {
    /// rmw default.
    SystemDefault,
    /// Keep the last `depth` samples.
    KeepLast,
    /// Keep everything.
    KeepAll,
    /// Not known to rmw.
    Unknown,
}

/// Reliability policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Reliability {
    /// rmw default.
    SystemDefault,
    /// Reliable.
    Reliable,
    /// Best effort.
    BestEffort,
    /// Not known.
    Unknown,
}

/// Durability policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Durability {
    /// rmw default.
    SystemDefault,
    /// Transient local ("latched").
    TransientLocal,
    /// Volatile.
    Volatile,
    /// Not known.
    Unknown,
}

/// Liveliness policy.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Liveliness {
    /// rmw default.
    SystemDefault,
    /// Automatic.
    Automatic,
    /// Manual by topic.
    ManualByTopic,
    /// Not known.
    Unknown,
}

/// A duration of a QoS policy; `None` = infinite / unset.
pub type QosDuration = Option<(u64, u64)>;

/// One publisher's offered QoS.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct QosProfile {
    /// History.
    pub history: History,
    /// Depth (for keep_last).
    pub depth: u32,
    /// Reliability.
    pub reliability: Reliability,
    /// Durability.
    pub durability: Durability,
    /// Deadline (sec, nsec), `None` = infinite.
    pub deadline: QosDuration,
    /// Lifespan.
    pub lifespan: QosDuration,
    /// Liveliness.
    pub liveliness: Liveliness,
    /// Liveliness lease duration.
    pub liveliness_lease_duration: QosDuration,
    /// avoid_ros_namespace_conventions.
    pub avoid_ros_namespace_conventions: bool,
}

impl QosProfile {
    /// rclcpp's default publisher QoS with `depth`: keep_last, reliable, volatile.
    pub fn reliable(depth: u32) -> Self {
        Self {
            history: History::KeepLast,
            depth,
            reliability: Reliability::Reliable,
            durability: Durability::Volatile,
            deadline: None,
            lifespan: None,
            liveliness: Liveliness::Automatic,
            liveliness_lease_duration: None,
            avoid_ros_namespace_conventions: false,
        }
    }
    /// Latched topics (`/map`, `/tf_static`): reliable, transient local, depth 1.
    pub fn latched() -> Self {
        Self {
            durability: Durability::TransientLocal,
            ..Self::reliable(1)
        }
    }
    /// Sensor data: best effort, volatile, depth 5 (rclcpp `SensorDataQoS`).
    pub fn sensor_data() -> Self {
        Self {
            reliability: Reliability::BestEffort,
            ..Self::reliable(5)
        }
    }
}

const INFINITE_SEC: u64 = 9_223_372_036;
const INFINITE_NSEC: u64 = 854_775_807;

fn is_infinite(sec: u64, nsec: u64) -> bool {
    (sec == INFINITE_SEC && nsec == INFINITE_NSEC)
        || (sec == 2_147_483_647 && nsec == 4_294_967_295)
        || (sec == 0 && nsec == 0)
}

fn dur_yaml(d: QosDuration, indent: &str) -> String {
    let (s, n) = d.unwrap_or((INFINITE_SEC, INFINITE_NSEC));
    format!("\n{indent}  sec: {s}\n{indent}  nsec: {n}")
}

/// Writes profiles exactly as Jazzy's rosbag2 writes channel metadata (string enums).
pub fn to_yaml(profiles: &[QosProfile]) -> String {
    profiles
        .iter()
        .map(|p| {
            format!(
                "- history: {}\n  depth: {}\n  reliability: {}\n  durability: {}\n  deadline:{}\n  lifespan:{}\n  liveliness: {}\n  liveliness_lease_duration:{}\n  avoid_ros_namespace_conventions: {}",
                match p.history {
                    History::SystemDefault => "system_default",
                    History::KeepLast => "keep_last",
                    History::KeepAll => "keep_all",
                    History::Unknown => "unknown",
                },
                p.depth,
                match p.reliability {
                    Reliability::SystemDefault => "system_default",
                    Reliability::Reliable => "reliable",
                    Reliability::BestEffort => "best_effort",
                    Reliability::Unknown => "unknown",
                },
                match p.durability {
                    Durability::SystemDefault => "system_default",
                    Durability::TransientLocal => "transient_local",
                    Durability::Volatile => "volatile",
                    Durability::Unknown => "unknown",
                },
                dur_yaml(p.deadline, "  "),
                dur_yaml(p.lifespan, "  "),
                match p.liveliness {
                    Liveliness::SystemDefault => "system_default",
                    Liveliness::Automatic => "automatic",
                    Liveliness::ManualByTopic => "manual_by_topic",
                    Liveliness::Unknown => "unknown",
                },
                dur_yaml(p.liveliness_lease_duration, "  "),
                p.avoid_ros_namespace_conventions
            )
        })
        .collect::<Vec<_>>()
        .join("\n")
}

/// A QoS YAML that cannot be read.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("offered_qos_profiles: {0}")]
pub struct QosError(pub String);

/// Parses `offered_qos_profiles` YAML text (either enum style). Empty text = no profiles.
pub fn parse_yaml(text: &str) -> Result<Vec<QosProfile>, QosError> {
    if text.trim().is_empty() {
        return Ok(Vec::new());
    }
    let v: Value = serde_yaml::from_str(text).map_err(|e| QosError(e.to_string()))?;
    parse_value(&v)
}

/// Parses an already-loaded YAML sequence of profiles (metadata version 9 nests them).
pub fn parse_value(v: &Value) -> Result<Vec<QosProfile>, QosError> {
    match v {
        Value::Null => Ok(Vec::new()),
        Value::String(s) => parse_yaml(s),
        Value::Sequence(items) => items.iter().map(parse_one).collect(),
        _ => Err(QosError("expected a sequence of profiles".into())),
    }
}

fn parse_one(v: &Value) -> Result<QosProfile, QosError> {
    let get = |k: &str| v.get(k);
    let policy = |k: &str| -> Result<i64, QosError> {
        match get(k) {
            None => Ok(0),
            Some(Value::Number(n)) => n
                .as_i64()
                .ok_or_else(|| QosError(format!("{k}: bad number"))),
            Some(Value::String(s)) => Ok(match s.as_str() {
                "system_default" => 0,
                "keep_last" | "reliable" | "transient_local" | "automatic" => 1,
                "keep_all" | "best_effort" | "volatile" => 2,
                "manual_by_node" => 2,
                "manual_by_topic" => 3,
                "unknown" | "best_available" => 4,
                other => return Err(QosError(format!("{k}: unknown value `{other}`"))),
            }),
            Some(_) => Err(QosError(format!("{k}: expected a number or a name"))),
        }
    };
    let dur = |k: &str| -> QosDuration {
        let d = get(k)?;
        let s = d.get("sec").and_then(Value::as_u64).unwrap_or(0);
        let n = d.get("nsec").and_then(Value::as_u64).unwrap_or(0);
        (!is_infinite(s, n)).then_some((s, n))
    };
    // Integer enums are rmw's: history 1 keep_last 2 keep_all 3 unknown; reliability 1 reliable
    // 2 best_effort; durability 1 transient_local 2 volatile; liveliness 1 automatic 3 manual_by_topic.
    Ok(QosProfile {
        history: match policy("history")? {
            0 => History::SystemDefault,
            1 => History::KeepLast,
            2 => History::KeepAll,
            _ => History::Unknown,
        },
        depth: get("depth")
            .and_then(Value::as_u64)
            .unwrap_or(0)
            .min(u64::from(u32::MAX)) as u32,
        reliability: match policy("reliability")? {
            0 => Reliability::SystemDefault,
            1 => Reliability::Reliable,
            2 => Reliability::BestEffort,
            _ => Reliability::Unknown,
        },
        durability: match policy("durability")? {
            0 => Durability::SystemDefault,
            1 => Durability::TransientLocal,
            2 => Durability::Volatile,
            _ => Durability::Unknown,
        },
        deadline: dur("deadline"),
        lifespan: dur("lifespan"),
        liveliness: match policy("liveliness")? {
            0 => Liveliness::SystemDefault,
            1 => Liveliness::Automatic,
            3 => Liveliness::ManualByTopic,
            _ => Liveliness::Unknown,
        },
        liveliness_lease_duration: dur("liveliness_lease_duration"),
        avoid_ros_namespace_conventions: get("avoid_ros_namespace_conventions")
            .and_then(Value::as_bool)
            .unwrap_or(false),
    })
}

/// One-line summary, as `bag info` prints it: `reliable/transient_local/keep_last(1)`.
pub fn summary(p: &QosProfile) -> String {
    let r = match p.reliability {
        Reliability::Reliable => "reliable",
        Reliability::BestEffort => "best_effort",
        Reliability::SystemDefault => "default",
        Reliability::Unknown => "unknown",
    };
    let d = match p.durability {
        Durability::TransientLocal => "transient_local",
        Durability::Volatile => "volatile",
        Durability::SystemDefault => "default",
        Durability::Unknown => "unknown",
    };
    let h = match p.history {
        History::KeepLast => format!("keep_last({})", p.depth),
        History::KeepAll => "keep_all".to_string(),
        History::SystemDefault => format!("default({})", p.depth),
        History::Unknown => format!("unknown({})", p.depth),
    };
    format!("{r}/{d}/{h}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn both_enum_styles_read_and_jazzy_style_round_trips() {
        let old = "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n  deadline:\n    sec: 2147483647\n    nsec: 4294967295\n  lifespan:\n    sec: 10\n    nsec: 0\n  liveliness: 1\n  liveliness_lease_duration:\n    sec: 2147483647\n    nsec: 4294967295\n  avoid_ros_namespace_conventions: false";
        let p = parse_yaml(old).unwrap();
        assert_eq!(p.len(), 1);
        assert_eq!(p[0].reliability, Reliability::Reliable);
        assert_eq!(p[0].durability, Durability::Volatile);
        assert_eq!(p[0].lifespan, Some((10, 0)));
        assert_eq!(p[0].deadline, None);
        let profiles = vec![QosProfile::latched(), QosProfile::sensor_data()];
        let y = to_yaml(&profiles);
        assert!(y.starts_with("- history: keep_last\n  depth: 1\n  reliability: reliable\n  durability: transient_local"));
        assert_eq!(parse_yaml(&y).unwrap(), profiles);
        assert!(parse_yaml("- reliability: sometimes").is_err());
    }
}
