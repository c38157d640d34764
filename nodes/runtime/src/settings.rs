//! Deployment settings read from the environment: domain, discovery range, service mapping,
//! socket buffers.

use ros2_client::ServiceMapping;

use crate::error::{Result, RuntimeError};

/// Where discovery looks for peers (`ROS_AUTOMATIC_DISCOVERY_RANGE`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum DiscoveryRange {
    /// Only this host: DDS is bound to 127.0.0.1 (bimscan's default).
    Localhost,
    /// Every interface (`SUBNET`/`SYSTEM_DEFAULT`): the robot's network.
    Subnet,
}

/// Environment variable selecting the service mapping (`enhanced` or `cyclone`).
pub const SERVICE_MAPPING_ENV: &str = "BIMSCAN_SERVICE_MAPPING";
/// Environment variable with the requested UDP socket buffer size in bytes (`64M` works too).
pub const SOCKET_BUFFER_ENV: &str = "BIMSCAN_DDS_SOCKET_BUFFER";
/// Default socket buffer request: 64 MiB. The kernel caps it at `net.core.rmem_max`, so this
/// only helps where the host raised that limit (see the README), and costs nothing elsewhere.
pub const DEFAULT_SOCKET_BUFFER: usize = 64 * 1024 * 1024;

/// The DDS settings of a node process.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct DdsSettings {
    /// `ROS_DOMAIN_ID` (0 when unset).
    pub domain_id: u16,
    /// Discovery range.
    pub discovery: DiscoveryRange,
    /// Service mapping the peers' rmw expects.
    pub service_mapping: ServiceMapping,
    /// Requested SO_RCVBUF/SO_SNDBUF.
    pub socket_buffer_bytes: usize,
}

fn env(var: &'static str) -> Option<String> {
    std::env::var(var).ok().filter(|v| !v.trim().is_empty())
}

/// Parses a mapping name: `enhanced` (rmw_fastrtps, rmw_connextdds extended) or `cyclone`
/// (rmw_cyclonedds). `basic` is refused: it is broken in ros2-client 0.12.1.
pub fn parse_service_mapping(text: &str) -> Result<ServiceMapping, String> {
    match text.trim().to_ascii_lowercase().as_str() {
        "enhanced" | "fastrtps" | "fastdds" | "rmw_fastrtps_cpp" => Ok(ServiceMapping::Enhanced),
        "cyclone" | "cyclonedds" | "rmw_cyclonedds_cpp" => Ok(ServiceMapping::Cyclone),
        "basic" => Err(
            "the Basic mapping is broken in ros2-client 0.12.1 (it decodes the \
                        header as the payload); use enhanced or cyclone"
                .into(),
        ),
        other => Err(format!(
            "unknown service mapping `{other}` (use enhanced or cyclone)"
        )),
    }
}

/// The mapping that matches an `RMW_IMPLEMENTATION` value, if known.
pub fn mapping_for_rmw(rmw: &str) -> Option<ServiceMapping> {
    if rmw.starts_with("rmw_cyclonedds") {
        Some(ServiceMapping::Cyclone)
    } else if rmw.starts_with("rmw_fastrtps") || rmw.starts_with("rmw_connextdds") {
        Some(ServiceMapping::Enhanced)
    } else {
        None
    }
}

fn parse_bytes(text: &str) -> Option<usize> {
    let t = text.trim();
    let (num, mult) = match t.char_indices().find(|(_, c)| !c.is_ascii_digit()) {
        Some((i, _)) => {
            let mult = match t[i..].trim().to_ascii_uppercase().as_str() {
                "K" | "KB" | "KIB" => 1 << 10,
                "M" | "MB" | "MIB" => 1 << 20,
                "G" | "GB" | "GIB" => 1 << 30,
                _ => return None,
            };
            (&t[..i], mult)
        }
        None => (t, 1),
    };
    num.parse::<usize>().ok().and_then(|n| n.checked_mul(mult))
}

impl DdsSettings {
    /// Reads `ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE` / `ROS_LOCALHOST_ONLY`,
    /// `BIMSCAN_SERVICE_MAPPING` / `RMW_IMPLEMENTATION` and `BIMSCAN_DDS_SOCKET_BUFFER`.
    pub fn from_env() -> Result<Self> {
        let domain_id = match env("ROS_DOMAIN_ID") {
            None => 0,
            Some(v) => match v.trim().parse::<u16>() {
                Ok(d) if d <= 232 => d,
                _ => {
                    return Err(RuntimeError::Env {
                        var: "ROS_DOMAIN_ID",
                        value: v,
                        message: "must be an integer in 0..=232".into(),
                    })
                }
            },
        };
        let discovery = match env("ROS_AUTOMATIC_DISCOVERY_RANGE") {
            Some(v) => match v.trim().to_ascii_uppercase().as_str() {
                "LOCALHOST" => DiscoveryRange::Localhost,
                "SUBNET" | "SYSTEM_DEFAULT" => DiscoveryRange::Subnet,
                "OFF" => {
                    return Err(RuntimeError::Env {
                        var: "ROS_AUTOMATIC_DISCOVERY_RANGE",
                        value: v,
                        message: "OFF is not supported by RustDDS; use LOCALHOST".into(),
                    })
                }
                _ => {
                    return Err(RuntimeError::Env {
                        var: "ROS_AUTOMATIC_DISCOVERY_RANGE",
                        value: v,
                        message: "use LOCALHOST, SUBNET or SYSTEM_DEFAULT".into(),
                    })
                }
            },
            None => match env("ROS_LOCALHOST_ONLY").as_deref() {
                Some("0") => DiscoveryRange::Subnet,
                _ => DiscoveryRange::Localhost,
            },
        };
        let service_mapping = match (env(SERVICE_MAPPING_ENV), env("RMW_IMPLEMENTATION")) {
            (Some(v), _) => parse_service_mapping(&v).map_err(|message| RuntimeError::Env {
                var: SERVICE_MAPPING_ENV,
                value: v,
                message,
            })?,
            (None, Some(rmw)) => mapping_for_rmw(&rmw).ok_or_else(|| RuntimeError::Env {
                var: "RMW_IMPLEMENTATION",
                value: rmw.clone(),
                message: format!("no known service mapping; set {SERVICE_MAPPING_ENV}"),
            })?,
            (None, None) => ServiceMapping::Enhanced,
        };
        let socket_buffer_bytes = match env(SOCKET_BUFFER_ENV) {
            None => DEFAULT_SOCKET_BUFFER,
            Some(v) => {
                parse_bytes(&v)
                    .filter(|b| *b >= 65536)
                    .ok_or_else(|| RuntimeError::Env {
                        var: SOCKET_BUFFER_ENV,
                        value: v,
                        message: "must be a byte count of at least 64K, e.g. 67108864 or 64M"
                            .into(),
                    })?
            }
        };
        Ok(DdsSettings {
            domain_id,
            discovery,
            service_mapping,
            socket_buffer_bytes,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn mappings() {
        assert_eq!(
            parse_service_mapping("Cyclone").unwrap(),
            ServiceMapping::Cyclone
        );
        assert_eq!(
            parse_service_mapping("enhanced").unwrap(),
            ServiceMapping::Enhanced
        );
        assert!(parse_service_mapping("basic")
            .unwrap_err()
            .contains("broken"));
        assert_eq!(
            mapping_for_rmw("rmw_cyclonedds_cpp"),
            Some(ServiceMapping::Cyclone)
        );
        assert_eq!(
            mapping_for_rmw("rmw_fastrtps_cpp"),
            Some(ServiceMapping::Enhanced)
        );
        assert_eq!(mapping_for_rmw("rmw_zenoh_cpp"), None);
    }

    #[test]
    fn byte_sizes() {
        assert_eq!(parse_bytes("64M"), Some(64 << 20));
        assert_eq!(parse_bytes("4096"), Some(4096));
        assert_eq!(parse_bytes("1 GiB"), Some(1 << 30));
        assert_eq!(parse_bytes("lots"), None);
    }
}
