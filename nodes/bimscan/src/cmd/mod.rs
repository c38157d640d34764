//! One module per subcommand; each owns its `Args` and `run`.

pub mod bag;
pub mod bag_dds;
pub mod call;
pub mod demo;
pub mod launch;
pub mod map;
pub mod merge;
pub mod obstacles;
pub mod pipes;
pub mod plan;
pub mod scan;
pub mod walls;
