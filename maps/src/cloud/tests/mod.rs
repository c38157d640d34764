//! Tests of the cloud module: known-answer synthetic scenes, real files from
//! `../shared/data/pointclouds`, and malformed inputs.

mod common;
mod io_formats;
mod io_ply;
mod knn_normals;
mod segmentation;
mod shared_table;
