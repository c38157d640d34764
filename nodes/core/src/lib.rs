//! The DDS-free foundation of bimscan's node libraries: what they all share and that is not a
//! message (`bimscan-msgs`), a grid or a cloud (`bimscan-maps`) or IFC (`bimscan-bim`).
//!
//! * [`pose`]: [`Isometry3`](nalgebra::Isometry3) is the pose at every interface; [`Pose2`]
//!   only where the quantity is planar (a base on the floor); serde adapters keep the on-disk
//!   layouts (`[x, y, z, qx, qy, qz, qw]`, `{x, y, yaw}`).
//! * [`robot`]: the robot model from the URDF (footprint, floor, sensor mounts, static
//!   transforms).
//! * [`params`]: the one bridge from ROS 2 parameters (YAML files, `name:=value`) into a
//!   node's params struct through serde.
//! * [`tf`]: the one TF buffer (tf2 semantics: interpolation, cache time, frame cap).
//! * [`resources`]: peak resident memory and process CPU time, for benchmarks and reports.

pub mod params;
pub mod pose;
pub mod resources;
pub mod robot;
pub mod tf;

pub use pose::Pose2;
