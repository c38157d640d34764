//! The pipe_extractor node's algorithm, usable without DDS: a rule-based Scan-to-BIM pipeline
//! (seed paper components C1-C8) from a point cloud to straight pipes, elbows and IFC.
//!
//! Components (each with typed parameters and file input/output, chained by [`run::run`]):
//! project setup, input, tiling, LoD, filtering, normals, segmentation (region growing),
//! cylinders (RANSAC per segment, [`cylinder`]), ScanToGeometry ([`geometry`]),
//! MergeGeometry ([`merge`]), elbows ([`elbows`]), GeometryToBIM ([`to_bim`]). Pipelines are
//! YAML data ([`config`]). The known-answer plant room and its scoring live in `bimscan-sim`
//! (`scenes::pipes`), used by this crate's tests and benchmarks only.

pub mod cli;
pub mod config;
pub mod cylinder;
pub mod elbows;
pub mod error;
pub mod geometry;
pub mod merge;
pub mod model;
pub mod report;
pub mod ros;
pub mod run;
pub mod stages;
pub mod to_bim;

pub use error::{PipeError, Result};
pub use model::{Elbow, Pipe, PipeNetwork};
