//! `sim_record SCENARIO.yaml -o DRIVE.mcap`: see [`bimscan_sim::base::drive_cli`].

use clap::Parser;

fn main() -> anyhow::Result<()> {
    bimscan_sim::base::drive_cli::run(bimscan_sim::base::drive_cli::DriveArgs::parse())
}
