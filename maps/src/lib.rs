//! Occupancy grids and point clouds: the geometric data every bimscan node shares.
//!
//! - [`grid`]: 2D occupancy grids in ROS semantics, Nav2 map_server I/O, rasterization,
//!   morphology, rooms and visibility primitives.
//! - [`cloud`]: 3D point clouds: types, file I/O, voxel LoD, tiling, filters, k-NN, normals
//!   and segmentation primitives.

pub mod cloud;
pub mod grid;
