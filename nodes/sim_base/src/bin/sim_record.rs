//! `sim_record SCENARIO.yaml -o DRIVE.mcap`: drives the scenario's route with the simulated
//! Ridgeback (no DDS) and records what the robot would: `/scan`, `/tf`, `/tf_static`,
//! `/odom`, plus the ground truth on `/sim/ground_truth`. Deterministic given the seed.

use std::path::PathBuf;

use anyhow::Context;
use bimscan_sim_base::record::write_drive;
use bimscan_sim_base::scenario::Scenario;
use clap::Parser;

/// Records a simulated drive to MCAP.
#[derive(Debug, Parser)]
#[command(name = "sim_record", version)]
struct Args {
    /// Scenario YAML (map, hidden obstacles, people, start, route, simulator parameters).
    scenario: PathBuf,
    /// Output: an .mcap file, or a rosbag2 folder for any other name.
    #[arg(short = 'o', long = "output")]
    output: PathBuf,
    /// Overrides the scenario's seed.
    #[arg(long)]
    seed: Option<u64>,
    /// Drops the scenario's localization faults.
    #[arg(long)]
    no_faults: bool,
    /// Drops the scenario's walking people.
    #[arg(long)]
    no_people: bool,
    /// Added to simulation time in every stamp (s), e.g. a wall-clock epoch.
    #[arg(long, default_value_t = 0.0)]
    time_offset: f64,
    /// Gives up on a goal after this much simulated time (s).
    #[arg(long, default_value_t = 120.0)]
    goal_timeout: f64,
}

fn main() -> anyhow::Result<()> {
    let args = Args::parse();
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
    let ticks = bimscan_sim_base::drive_route(&mut sim, &route, args.goal_timeout)
        .with_context(|| format!("driving the route of {}", args.scenario.display()))?;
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
