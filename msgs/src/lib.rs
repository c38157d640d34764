//! ROS 2 interfaces of bimscan.
//!
//! The `.msg`/`.srv`/`.action` files under `msgs/idl/` (standard packages, Jazzy layout) and
//! `msgs/bimscan_msgs/` (the project's own ROS 2 interface package) are the single source of
//! truth: the Rust types are generated from them and the same text is what bags embed as
//! `ros2msg` schemas.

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
