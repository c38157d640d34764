//! `bimscan bag`: rosbag2-compatible MCAP tools. `info` and `convert` work offline;
//! `record` and `play` go over DDS (see `bag_dds`).

use super::bag_dds;

/// Arguments of `bimscan bag`.
#[derive(Debug, clap::Args)]
pub struct Args {
    #[command(subcommand)]
    command: BagCommand,
}

#[derive(Debug, clap::Subcommand)]
enum BagCommand {
    /// Topics, types, counts, time span, QoS and compression of a bag.
    Info(InfoArgs),
    /// Rewrite a bag into a rosbag2-compatible MCAP written by bimscan.
    Convert(ConvertArgs),
    /// Record topics from the ROS graph.
    Record(bag_dds::RecordArgs),
    /// Republish a bag over DDS.
    Play(bag_dds::PlayArgs),
}

/// Arguments of `bimscan bag info`.
#[derive(Debug, clap::Args)]
pub struct InfoArgs {
    /// An .mcap file or a rosbag2 folder.
    pub path: std::path::PathBuf,
}

/// Arguments of `bimscan bag convert`.
#[derive(Debug, clap::Args)]
pub struct ConvertArgs {
    /// Input: an .mcap file or a rosbag2 folder.
    pub input: std::path::PathBuf,
    /// Output .mcap file.
    #[arg(short = 'o', long = "output")]
    pub output: std::path::PathBuf,
}

/// Runs `bimscan bag`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        BagCommand::Info(a) => anyhow::bail!("bag info is not built yet: {a:?}"),
        BagCommand::Convert(a) => anyhow::bail!("bag convert is not built yet: {a:?}"),
        BagCommand::Record(a) => bag_dds::record(a),
        BagCommand::Play(a) => bag_dds::play(a),
    }
}
