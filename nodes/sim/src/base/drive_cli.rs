//! `sim_record SCENARIO.yaml -o DRIVE.mcap` (also `bimscan drive`): drives the scenario's route with the simulated
//! Ridgeback (no DDS) and records what the robot would: `/scan`, `/tf`, `/tf_static`,
//! `/odom`, plus the ground truth on `/sim/ground_truth`. Deterministic given the seed.

use std::path::PathBuf;

use crate::base::record::write_drive;
use crate::base::scenario::Scenario;
use anyhow::Context;
use clap::Parser;

/// Records a simulated drive to MCAP (the arguments of `sim_record` and `bimscan drive`).
#[derive(Debug, Clone, Parser)]
#[command(name = "sim_record", version)]
pub struct DriveArgs {
    /// Scenario YAML (map, hidden obstacles, people, start, route, simulator parameters).
    pub scenario: PathBuf,
    /// Output: an .mcap file, or a rosbag2 folder for any other name.
    #[arg(short = 'o', long = "output")]
    pub output: PathBuf,
    /// Overrides the scenario's seed.
    #[arg(long)]
    pub seed: Option<u64>,
    /// Drops the scenario's localization faults.
    #[arg(long)]
    pub no_faults: bool,
    /// Drops the scenario's walking people.
    #[arg(long)]
    pub no_people: bool,
    /// Added to simulation time in every stamp (s), e.g. a wall-clock epoch.
    #[arg(long, default_value_t = 0.0)]
    pub time_offset: f64,
    /// Skips a goal the robot cannot reach (wedged on something the map does not show, or
    /// out of time) and drives on, instead of failing.
    #[arg(long)]
    pub skip_failed: bool,
    /// Gives up on a goal after this much simulated time (s).
    #[arg(long, default_value_t = 120.0)]
    pub goal_timeout: f64,
}

/// Drives the scenario and writes the recording; prints a summary to stdout.
pub fn run(args: DriveArgs) -> anyhow::Result<()> {
    if !(args.time_offset.is_finite() && args.time_offset >= 0.0) {
        anyhow::bail!("--time-offset must be a non-negative number of seconds");
    }
    let mut scenario = Scenario::load(&args.scenario)?;
    if let Some(s) = args.seed {
        scenario.file.sim.seed = s;
    }
    if args.no_faults {
        scenario.file.sim.faults.clear();
    }
    if args.no_people {
        scenario.file.world.people.clear();
    }
    let route = scenario.route();
    if route.is_empty() {
        anyhow::bail!("{}: the route is empty", args.scenario.display());
    }
    let mut sim = scenario.simulator()?;
    let (ticks, skipped) =
        crate::base::drive_route_with(&mut sim, &route, args.goal_timeout, args.skip_failed)
            .with_context(|| format!("driving the route of {}", args.scenario.display()))?;
    for (_, why) in &skipped {
        println!("skipped: {why}");
    }
    let summary = write_drive(
        &args.output,
        &ticks,
        sim.robot(),
        sim.params(),
        args.time_offset,
    )
    .with_context(|| format!("writing {}", args.output.display()))?;
    let faulty = ticks.iter().filter(|t| t.fault_active).count();
    let last = ticks.last().map_or(0.0, |t| t.t);
    println!(
        "{} goals, {:.1} s, {} scans ({faulty} during a localization fault) -> {}",
        route.len(),
        last,
        ticks.len(),
        summary.mcap_path.display()
    );
    for (t, n) in &summary.topic_counts {
        println!("  {t}: {n}");
    }
    Ok(())
}
