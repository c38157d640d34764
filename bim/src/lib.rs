//! IFC reading behind bimscan's own API, IFC writing, Scan-to-BIM rules.
pub mod pipes_ifc;
pub mod rules;
pub mod step;
