//! The simulated Ridgeback (no DDS): a Clearpath Ridgeback with its front Hokuyo UST-10LX in
//! a world made of the BIM map plus hidden obstacles. The `sim_base` node serves it over DDS.
//!
//! - [`world`]: map + hidden boxes/cylinders (YAML) or a PGM layer + walking people.
//! - [`plan`]: clearance and A* paths for the footprint.
//! - [`sim`]: motion at Ridgeback limits, odometry drift, localization faults, scans.
//! - [`laser`]: the UST-10LX model.
//! - [`scenario`]: one YAML file with map, hidden obstacles, people, start, route and parameters.
//! - [`record`]: ticks as ROS messages, and a whole drive written to MCAP.
//! - [`drive_cli`]: the `sim_record` / `bimscan drive` command line.
//!
//! Deterministic: the same seed, world and goals give the same ticks.

pub mod drive_cli;
pub mod laser;
pub mod nav;
pub mod plan;
pub mod record;
pub mod scenario;
pub mod sim;
pub mod world;

use bimscan_core::Pose2;

pub use laser::LaserSpec;
pub use sim::{LocalizationFault, NavState, OdomDrift, SimParams, Simulator, Tick};
pub use world::World;

/// What the simulator rejects.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimError {
    /// The world file or its parts are invalid.
    #[error("world: {0}")]
    World(String),
    /// The robot description is unusable.
    #[error("robot description: {0}")]
    Robot(String),
    /// No path to a goal, or a pose in collision.
    #[error("navigation: {0}")]
    Plan(String),
    /// A parameter is out of range.
    #[error("parameter {0}")]
    Param(String),
}

impl From<bimscan_core::robot::RobotError> for SimError {
    fn from(e: bimscan_core::robot::RobotError) -> Self {
        SimError::Robot(e.to_string())
    }
}

/// Drives to each goal in turn, collecting every tick, until all are reached or
/// `timeout_s` of simulated time passes on one goal.
pub fn drive_route(
    sim: &mut Simulator,
    goals: &[Pose2],
    timeout_s: f64,
) -> Result<Vec<Tick>, SimError> {
    drive_route_with(sim, goals, timeout_s, false).map(|(ticks, _)| ticks)
}

/// A goal given up by [`drive_route_with`]: its index in the route and why.
pub type SkippedGoal = (usize, String);

/// Like [`drive_route`]; with `skip_failed`, a goal the robot cannot reach (wedged against
/// something the BIM map does not show, or out of time) is given up and the drive goes on to
/// the next one, as an operator would. Returns the ticks and the skipped goals (index, why).
pub fn drive_route_with(
    sim: &mut Simulator,
    goals: &[Pose2],
    timeout_s: f64,
    skip_failed: bool,
) -> Result<(Vec<Tick>, Vec<SkippedGoal>), SimError> {
    let mut ticks = Vec::new();
    let mut skipped = Vec::new();
    for (k, g) in goals.iter().enumerate() {
        sim.set_goal(*g)?;
        let t0 = sim.time();
        loop {
            let tick = sim.step();
            let reached = tick.nav == NavState::Reached;
            let failed = tick.nav == NavState::Failed;
            ticks.push(tick);
            let problem = if failed {
                Some(format!("goal {k} {g:?} aborted: the footprint is wedged"))
            } else if sim.time() - t0 > timeout_s {
                Some(format!("goal {k} {g:?} not reached within {timeout_s} s"))
            } else {
                None
            };
            if let Some(p) = problem {
                if !skip_failed {
                    return Err(SimError::Plan(p));
                }
                tracing::warn!("{p}; skipping it");
                skipped.push((k, p));
                break;
            }
            if reached {
                break;
            }
        }
    }
    Ok((ticks, skipped))
}
