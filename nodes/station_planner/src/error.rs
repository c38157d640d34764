//! What can go wrong while planning.

/// Errors of the station planner library.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// A parameter is missing, unknown or out of range.
    #[error("invalid planner parameters: {0}")]
    Params(String),
    /// The robot description could not be used.
    #[error("robot description: {0}")]
    Urdf(#[from] bimscan_core::robot::RobotError),
    /// The map cannot be planned on.
    #[error("map: {0}")]
    Map(String),
    /// The start pose is unusable.
    #[error("start ({x:.2}, {y:.2}): {reason}")]
    Start {
        /// Start x, m.
        x: f64,
        /// Start y, m.
        y: f64,
        /// Why it is unusable.
        reason: String,
    },
    /// The BIM side file could not be used.
    #[error("bim.json {path}: {reason}")]
    Bim {
        /// The file.
        path: String,
        /// What is wrong.
        reason: String,
    },
}
