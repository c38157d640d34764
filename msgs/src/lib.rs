//! ROS 2 interfaces of bimscan.
//!
//! The `.msg`/`.srv`/`.action` files under `msgs/idl/` (standard packages, **ROS 2 Jazzy**
//! layout, copied verbatim from the upstream `jazzy` branches, see `msgs/idl/README.md`) and
//! `msgs/bimscan_msgs/` (the project's own ROS 2 interface package) are the single source of
//! truth: `build.rs` generates the Rust types from them and the same text is what bags embed
//! as `ros2msg` schemas ([`RosMessage::schema_text`]). Adding a field to a `.msg` file is all it
//! takes; the generator picks it up on the next build.
//!
//! # Rust paths
//!
//! One module per ROS package, every message at its top level, named as in ROS:
//!
//! * `bimscan_msgs::nav_msgs::OccupancyGrid`, `bimscan_msgs::sensor_msgs::PointCloud2`,
//!   `bimscan_msgs::geometry_msgs::TransformStamped`, `bimscan_msgs::tf2_msgs::TFMessage`,
//!   `bimscan_msgs::std_msgs::Header`, `bimscan_msgs::builtin_interfaces::Time`,
//!   `bimscan_msgs::visualization_msgs::MarkerArray`, `bimscan_msgs::rcl_interfaces::Log`,
//!   `bimscan_msgs::rosgraph_msgs::Clock`, `bimscan_msgs::nav_msgs::Odometry`, ...
//! * the project's own package: `bimscan_msgs::bimscan_msgs::CloudRef`, `...::StationPlan`,
//!   `...::WallInspection`, `...::PipeNetwork`, ...
//! * service parts drop the underscore of the ROS name: `nav_msgs/srv/GetMap_Request` is
//!   `bimscan_msgs::nav_msgs::GetMapRequest`, the response `GetMapResponse`; the service
//!   itself is the marker type `bimscan_msgs::nav_msgs::srv::GetMap` ([`RosService`]).
//! * action parts likewise: `nav2_msgs::NavigateToPoseGoal`, `...Result`, `...Feedback` and the
//!   wrappers of the action protocol `...SendGoalRequest`, `...SendGoalResponse`,
//!   `...GetResultRequest`, `...GetResultResponse`, `...FeedbackMessage`; the marker type is
//!   `bimscan_msgs::nav2_msgs::action::NavigateToPose` ([`RosAction`]).
//! * constants are associated consts: `visualization_msgs::Marker::CUBE`.
//! * a field named like a Rust keyword uses a raw identifier: `marker.r#type`.
//!
//! Field types: `uint8[]`/`byte[]` are `Vec<u8>` (encoded through `serde_bytes`), `T[]` and
//! `T[<=N]` are `Vec<T>`, `T[N]` is `[T; N]`, `string` is `String`. Every type implements
//! `Default` (IDL default values applied), `Clone`, `PartialEq`, `Debug`, serde, and
//! [`RosMessage`]. With the `ros2-client` feature they also implement `ros2_client::Message`.
//!
//! # Encoding
//!
//! [`encode`]/[`decode`] (module [`cdr`]) give XCDR1 little-endian bytes with the
//! encapsulation header, as rmw puts them on the wire and rosbag2 stores them. Decoding
//! untrusted bytes never panics. [`cdr_to_json`]/[`json_to_cdr`] do the same by type name
//! for tools that only know the name at run time.
//!
//! # Helpers
//!
//! [`pointcloud`] (PointCloud2 builder/reader), [`grid`] (OccupancyGrid indexing),
//! [`geometry`] (nalgebra conversions), [`time`] (Time/Duration <-> nanoseconds).

pub mod cdr;
pub mod geometry;
pub mod grid;
pub mod hash;
pub mod pointcloud;
pub mod sample;
pub mod time;

mod generated {
    #![allow(clippy::all, clippy::pedantic, missing_docs)]
    include!(concat!(env!("OUT_DIR"), "/generated.rs"));
}
pub use generated::*;

use std::borrow::Cow;

/// A ROS 2 message type: its names and its schema text, serialisable as CDR through serde.
pub trait RosMessage: serde::Serialize + serde::de::DeserializeOwned {
    /// ROS type name, e.g. `nav_msgs/msg/OccupancyGrid`.
    const TYPE_NAME: &'static str;
    /// DDS type name as rmw uses it on the wire, e.g. `nav_msgs::msg::dds_::OccupancyGrid_`.
    const DDS_TYPE_NAME: &'static str;
    /// The `ros2msg` schema text: the type's own definition followed by its dependencies,
    /// each introduced by a `MSG: pkg/Name` separator line, as rosbag2 writes it.
    fn schema_text() -> &'static str;
}

/// A ROS 2 service: the marker type `pkg::srv::Name` ties request and response together.
pub trait RosService {
    /// e.g. `nav_msgs/srv/GetMap`.
    const TYPE_NAME: &'static str;
    /// `Name_Request`.
    type Request: RosMessage;
    /// `Name_Response`.
    type Response: RosMessage;
}

/// A ROS 2 action with the message types its protocol uses on the wire.
pub trait RosAction {
    /// e.g. `nav2_msgs/action/NavigateToPose`.
    const TYPE_NAME: &'static str;
    /// `Name_Goal`.
    type Goal: RosMessage;
    /// `Name_Result`.
    type Result: RosMessage;
    /// `Name_Feedback`.
    type Feedback: RosMessage;
    /// `Name_SendGoal_Request` {goal_id, goal}.
    type SendGoalRequest: RosMessage;
    /// `Name_SendGoal_Response` {accepted, stamp}.
    type SendGoalResponse: RosMessage;
    /// `Name_GetResult_Request` {goal_id}.
    type GetResultRequest: RosMessage;
    /// `Name_GetResult_Response` {status, result}.
    type GetResultResponse: RosMessage;
    /// `Name_FeedbackMessage` {goal_id, feedback} (published on `_action/feedback`).
    type FeedbackMessage: RosMessage;
}

/// Array shape of a field, as written in the IDL.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Shape {
    /// `T`.
    Scalar,
    /// `T[N]`.
    Fixed(usize),
    /// `T[]`.
    Unbounded,
    /// `T[<=N]`.
    Bounded(usize),
}

/// One field of a generated type (run-time reflection, for tools and tests).
#[derive(Debug, Clone, Copy)]
pub struct FieldInfo {
    /// Field name as in the IDL.
    pub name: &'static str,
    /// Primitive name (`float64`, `string`, ...) or the full type name (`geometry_msgs/msg/Pose`).
    pub base: &'static str,
    /// `N` of a `string<=N`.
    pub string_bound: Option<usize>,
    /// Array shape.
    pub shape: Shape,
}

/// A generated type, by name.
#[derive(Debug, Clone, Copy)]
pub struct TypeInfo {
    /// `pkg/msg/Name` (or `pkg/srv/Name_Request`, `pkg/action/Name_Goal`, ...).
    pub type_name: &'static str,
    /// `pkg::msg::dds_::Name_`.
    pub dds_type_name: &'static str,
    /// The `ros2msg` schema text.
    pub schema_text: fn() -> &'static str,
    /// Fields in wire order.
    pub fields: &'static [FieldInfo],
}

/// Looks a generated type up by `pkg/msg/Name`, `pkg/Name` or its DDS name.
pub fn type_info(type_name: &str) -> Option<&'static TypeInfo> {
    let n = normalize_type_name(type_name);
    ALL_TYPES
        .binary_search_by(|t| t.type_name.cmp(n.as_ref()))
        .ok()
        .map(|i| &ALL_TYPES[i])
}

/// `pkg/Name` -> `pkg/msg/Name`; `pkg::msg::dds_::Name_` -> `pkg/msg/Name`; else unchanged.
pub fn normalize_type_name(name: &str) -> Cow<'_, str> {
    if let Some((head, tail)) = name.split_once("::dds_::") {
        let ros = head.replace("::", "/");
        return Cow::Owned(format!("{ros}/{}", tail.strip_suffix('_').unwrap_or(tail)));
    }
    let parts: Vec<&str> = name.split('/').collect();
    if parts.len() == 2 {
        return Cow::Owned(format!("{}/msg/{}", parts[0], parts[1]));
    }
    Cow::Borrowed(name)
}

/// Encodes a message as CDR (XCDR1 LE, with the 4-byte encapsulation header).
pub fn encode<T: RosMessage>(msg: &T) -> Result<Vec<u8>, cdr::CdrError> {
    cdr::to_vec(msg)
}

/// Decodes a message from CDR bytes (with the encapsulation header). Never panics.
pub fn decode<T: RosMessage>(bytes: &[u8]) -> Result<T, cdr::CdrError> {
    cdr::from_slice(bytes)
}

/// Errors of the by-name codec.
#[derive(Debug, thiserror::Error)]
pub enum DynamicError {
    /// The type is not among the generated ones.
    #[error("unknown message type `{0}` (not in msgs/idl or msgs/bimscan_msgs)")]
    UnknownType(String),
    /// The CDR bytes do not decode as that type.
    #[error("CDR of {type_name}: {source}")]
    Cdr {
        /// The type.
        type_name: String,
        /// Why.
        source: cdr::CdrError,
    },
    /// The JSON value does not have that type's shape.
    #[error("JSON for {type_name}: {source}")]
    Json {
        /// The type.
        type_name: String,
        /// Why.
        source: serde_json::Error,
    },
}

/// Visits the Rust type registered for a type name (used by the by-name codec).
pub(crate) trait TypeVisitor {
    type Output;
    fn visit<T: RosMessage>(self) -> Self::Output;
}

/// Decodes CDR bytes of the named type into JSON (fields by name, `uint8[]` as numbers).
pub fn cdr_to_json(type_name: &str, bytes: &[u8]) -> Result<serde_json::Value, DynamicError> {
    struct V<'a>(&'a str, &'a [u8]);
    impl TypeVisitor for V<'_> {
        type Output = Result<serde_json::Value, DynamicError>;
        fn visit<T: RosMessage>(self) -> Self::Output {
            let msg: T = decode(self.1).map_err(|source| DynamicError::Cdr {
                type_name: self.0.into(),
                source,
            })?;
            serde_json::to_value(&msg).map_err(|source| DynamicError::Json {
                type_name: self.0.into(),
                source,
            })
        }
    }
    with_type(type_name, V(type_name, bytes))
        .ok_or_else(|| DynamicError::UnknownType(type_name.into()))?
}

/// Encodes a JSON value (as [`cdr_to_json`] gives) as CDR bytes of the named type.
pub fn json_to_cdr(type_name: &str, value: &serde_json::Value) -> Result<Vec<u8>, DynamicError> {
    struct V<'a>(&'a str, &'a serde_json::Value);
    impl TypeVisitor for V<'_> {
        type Output = Result<Vec<u8>, DynamicError>;
        fn visit<T: RosMessage>(self) -> Self::Output {
            let msg: T =
                serde_json::from_value(self.1.clone()).map_err(|source| DynamicError::Json {
                    type_name: self.0.into(),
                    source,
                })?;
            encode(&msg).map_err(|source| DynamicError::Cdr {
                type_name: self.0.into(),
                source,
            })
        }
    }
    with_type(type_name, V(type_name, value))
        .ok_or_else(|| DynamicError::UnknownType(type_name.into()))?
}

/// Decodes CDR bytes of the named type strictly: fails on any decode error and when more than
/// 7 bytes are left over (more than rmw padding). `None` for a type bimscan does not know.
pub fn check_cdr(type_name: &str, bytes: &[u8]) -> Option<Result<(), DynamicError>> {
    struct V<'a>(&'a str, &'a [u8]);
    impl TypeVisitor for V<'_> {
        type Output = Result<(), DynamicError>;
        fn visit<T: RosMessage>(self) -> Self::Output {
            let err = |source| DynamicError::Cdr {
                type_name: self.0.into(),
                source,
            };
            let (_, used): (T, usize) = cdr::from_slice_consumed(self.1).map_err(err)?;
            let left = self.1.len() - 4 - used;
            if left > 7 {
                return Err(err(cdr::CdrError::TrailingBytes(left)));
            }
            Ok(())
        }
    }
    with_type(type_name, V(type_name, bytes))
}
