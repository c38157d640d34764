//! IFC reading behind bimscan's own API, IFC writing, Scan-to-BIM rules.
//!
//! [`Model::open`] reads an IFC STEP file (IFC2X3, IFC4, IFC4X3) into storeys, elements with
//! world-metre triangle meshes (openings subtracted), doors with host walls, spaces and walls
//! with their vertical face planes. ifc-lite does parsing and meshing; none of its types
//! leak out of this crate. [`export::BimJson`] is the `bim.json` layout other nodes read.

// `!(x > eps)` is how this crate rejects NaN together with small values: deliberate.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod asbuilt;
pub mod doors;
pub mod error;
pub mod export;
pub mod floorplan;
mod ifc;
pub mod mesh;
pub mod model;
pub mod section;
pub mod walls;

pub use error::{BimError, Warning, WarningKind};
pub use mesh::TriMesh;
pub use model::{Door, Element, ElementKind, Model, ModelInfo, Space, Storey, Wall};
pub mod pipes_ifc;
pub mod rules;
pub mod step;
