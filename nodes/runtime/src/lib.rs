//! bimscan-runtime: ROS 2 nodes on ros2-client (pure Rust over RustDDS).
//!
//! # Usage guide
//!
//! ```no_run
//! use std::time::Duration;
//! use bimscan_runtime::{Node, Qos};
//! # #[derive(serde::Serialize, serde::Deserialize, Clone)] struct OccupancyGrid;
//! # impl bimscan_msgs::RosMessage for OccupancyGrid { const TYPE_NAME: &'static str = "nav_msgs/msg/OccupancyGrid"; const DDS_TYPE_NAME: &'static str = "nav_msgs::msg::dds_::OccupancyGrid_"; fn schema_text() -> &'static str { "" } }
//!
//! #[derive(serde::Serialize, serde::Deserialize)]
//! #[serde(default)]
//! struct MapperParams { resolution: f64, frame_id: String }
//! impl Default for MapperParams {
//!     fn default() -> Self { MapperParams { resolution: 0.05, frame_id: "map".into() } }
//! }
//!
//! fn main() -> anyhow::Result<()> {
//!     // --ros-args -p/-r/--params-file, ROS_DOMAIN_ID, discovery range, netns guard
//!     let node = Node::from_args("map_builder")?;
//!     let params: MapperParams = node.params()?; // unknown parameters are an error here
//!     let map_pub = node.create_publisher::<OccupancyGrid>("/map", Qos::MAP)?;
//!     map_pub.publish(OccupancyGrid)?;
//!     // services: node.create_service::<Req, Resp, _>("~/build", |req| resp)?;
//!     // clients:  node.create_client::<Req, Resp>("plan")?.call(req, timeout, retries)?
//!     // actions:  node.create_action_server::<G, R, F, _>("scan_station", |goal, fb| ...)?
//!     // TF:       TfBroadcaster / TfListener (module tf)
//!     tracing::info!("map published at {} m", params.resolution); // stdout + /rosout
//!     node.spin_until_shutdown(); // returns on SIGINT/SIGTERM
//!     Ok(())
//! }
//! ```
//!
//! * Names: `scan` resolves in the node's namespace, `~/x` under the node, `/x` is absolute;
//!   `-r from:=to` remaps, `-r __node:=` / `-r __ns:=` rename the node.
//! * Parameters: the bridge of [`bimscan_core::params`] (ROS 2 YAML with `/**` and
//!   `ros__parameters`, `-p name:=value`) reads them into the node's serde struct
//!   ([`Node::params`]) so unknown names fail; [`Params`] adds the values the parameter
//!   services report. `use_sim_time` and `service_mapping` are the runtime's own.
//! * QoS: only the presets in [`Qos`]; mismatches with remote endpoints are logged as errors.
//! * Deployment settings ([`DdsSettings`]): `ROS_DOMAIN_ID`, `ROS_AUTOMATIC_DISCOVERY_RANGE`
//!   (`LOCALHOST` is the default; `SUBNET` on the robot's network), `BIMSCAN_SERVICE_MAPPING`
//!   or `RMW_IMPLEMENTATION` (Enhanced for rmw_fastrtps, Cyclone for rmw_cyclonedds),
//!   `BIMSCAN_DDS_SOCKET_BUFFER`.
//! * Network safety: every participant is created after [`netns_guard`], which refuses unless
//!   `lo` is the only interface (tests run inside `unshare -n`); a deployed robot sets
//!   `BIMSCAN_ALLOW_HOST_NETWORK=1`.

pub mod action;
pub mod args;
pub mod error;
pub mod launch;
pub mod logging;
pub mod names;
pub mod netns;
pub mod node;
pub mod panic_guard;
pub mod params;
pub mod qos;
pub mod rawtopic;
pub mod reference;
pub mod service;
pub mod settings;
pub mod shutdown;
pub mod tf;
pub mod wire;

pub use action::{ActionClient, FeedbackSink, GoalOutcome, GoalStatus};
pub use args::RosArgs;
pub use error::{Result, RuntimeError};
pub use netns::{netns_guard, netns_guard_strict};
pub use node::{Node, NodeBuilder, Publisher, Subscription};
pub use params::Params;
pub use qos::Qos;
pub use ros2_client::ServiceMapping;
pub use service::{ServiceClient, MAX_SERVICE_REPLY_BYTES};
pub use settings::{DdsSettings, DiscoveryRange};
pub use shutdown::{request_shutdown, shutdown_requested};

/// ros2-client's QoS types, for code that builds profiles from recorded settings.
pub mod qos_types {
    pub use ros2_client::qos::{Durability, History, Reliability, WhenFull};
    pub use ros2_client::QosProfile;
}
