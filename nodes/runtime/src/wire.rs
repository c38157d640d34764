//! Glue between bimscan-msgs types and ros2-client.

use serde::{de::DeserializeOwned, Deserialize, Serialize};

use crate::error::{Result, RuntimeError};

/// A message as ros2-client's service and action machinery wants it (`ros2_client::Message`).
///
/// Serialises exactly like the inner value (serde transparent), so the bytes on the wire are
/// the plain CDR of `T`. It exists because the orphan rule forbids implementing ros2-client's
/// trait for bimscan-msgs types here.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(transparent)]
pub struct Wire<T>(pub T);

impl<T: Serialize + DeserializeOwned> ros2_client::Message for Wire<T> {}

/// `pkg/msg/Name` from a ROS type name such as `nav_msgs/msg/OccupancyGrid`.
pub fn message_type_name(type_name: &str) -> Result<ros2_client::MessageTypeName> {
    let parts: Vec<&str> = type_name.split('/').collect();
    match parts.as_slice() {
        [pkg, "msg", name] if !pkg.is_empty() && !name.is_empty() => {
            Ok(ros2_client::MessageTypeName::new(pkg, name))
        }
        _ => Err(RuntimeError::TypeName {
            type_name: type_name.into(),
            message: "expected `package/msg/Name`".into(),
        }),
    }
}

/// Splits a DDS type name `pkg::kind::dds_::Name_Suffix_` into `(pkg, Name)` after checking
/// `kind` and removing `_Suffix_`.
fn split_dds(dds: &str, kind: &str, suffix: &str) -> Result<(String, String)> {
    let bad = |m: String| RuntimeError::TypeName {
        type_name: dds.into(),
        message: m,
    };
    let parts: Vec<&str> = dds.split("::").collect();
    let [pkg, k, "dds_", name] = parts.as_slice() else {
        return Err(bad(format!(
            "expected `package::{kind}::dds_::Name{suffix}`"
        )));
    };
    if *k != kind {
        return Err(bad(format!(
            "is a `{k}` type, a `{kind}` type is needed here"
        )));
    }
    let base = name
        .strip_suffix(suffix)
        .ok_or_else(|| bad(format!("does not end with `{suffix}`")))?;
    Ok((pkg.to_string(), base.to_string()))
}

/// The service type of a request type, from its DDS name `pkg::srv::dds_::X_Request_`.
pub fn service_type_name(request_dds_name: &str) -> Result<ros2_client::ServiceTypeName> {
    let (pkg, name) = split_dds(request_dds_name, "srv", "_Request_")?;
    Ok(ros2_client::ServiceTypeName::new(&pkg, &name))
}

/// The action type of a goal type, from its DDS name `pkg::action::dds_::X_Goal_`.
pub fn action_type_name(goal_dds_name: &str) -> Result<ros2_client::ActionTypeName> {
    let (pkg, name) = split_dds(goal_dds_name, "action", "_Goal_")?;
    Ok(ros2_client::ActionTypeName::new(&pkg, &name))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_names() {
        let m = message_type_name("nav_msgs/msg/OccupancyGrid").unwrap();
        assert_eq!(m.dds_msg_type(), "nav_msgs::msg::dds_::OccupancyGrid_");
        assert!(message_type_name("nav_msgs/OccupancyGrid").is_err());
        let s = service_type_name("bimscan_msgs::srv::dds_::PlanStations_Request_").unwrap();
        assert_eq!(
            (s.package_name(), s.type_name()),
            ("bimscan_msgs", "PlanStations")
        );
        let e = service_type_name("bimscan_msgs::msg::dds_::CloudRef_")
            .unwrap_err()
            .to_string();
        assert!(e.contains("`srv`"), "{e}");
        let a = action_type_name("nav2_msgs::action::dds_::NavigateToPose_Goal_").unwrap();
        assert_eq!(
            (a.package_name(), a.type_name()),
            ("nav2_msgs", "NavigateToPose")
        );
    }
}
