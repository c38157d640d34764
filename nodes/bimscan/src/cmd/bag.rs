//! `bimscan bag`: rosbag2-compatible MCAP tools. `info` and `convert` work offline;
//! `record` and `play` go over DDS (see `bag_dds`).

use super::bag_dds;
use anyhow::Context as _;
use bimscan_bag::{Compression, ConvertOptions, WriterOptions};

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
    /// Output .mcap file (a path without `.mcap` becomes a rosbag2 folder).
    #[arg(short = 'o', long = "output")]
    pub output: std::path::PathBuf,
    /// Keep only these topics.
    #[arg(long, num_args = 1..)]
    pub topics: Vec<String>,
    /// Chunk compression of the output.
    #[arg(long, default_value = "zstd", value_parser = ["none", "lz4", "zstd"])]
    pub compression: String,
}

/// Runs `bimscan bag`.
pub fn run(args: Args) -> anyhow::Result<()> {
    match args.command {
        BagCommand::Info(a) => info(&a),
        BagCommand::Convert(a) => convert(&a),
        BagCommand::Record(a) => bag_dds::record(a),
        BagCommand::Play(a) => bag_dds::play(a),
    }
}

/// `bag info`: prints the report; fails (non-zero exit) when the bag is damaged, not when it
/// is only truncated (then it says so and counts what is recoverable).
fn info(a: &InfoArgs) -> anyhow::Result<()> {
    let info = bimscan_bag::info(&a.path)?;
    print!("{info}");
    if info.is_truncated() {
        println!("Note: the bag is truncated (e.g. its writer was killed); everything before the cut is readable, `bimscan bag convert` rewrites it with a full index.");
    }
    if info.has_errors() {
        let first = info
            .problems
            .iter()
            .find(|p| p.is_error())
            .map(ToString::to_string)
            .unwrap_or_default();
        anyhow::bail!("{}: {first}", a.path.display());
    }
    Ok(())
}

fn convert(a: &ConvertArgs) -> anyhow::Result<()> {
    let compression: Compression = a.compression.parse()?;
    let opts = ConvertOptions {
        topics: (!a.topics.is_empty()).then(|| a.topics.iter().cloned().collect()),
        writer: WriterOptions {
            compression,
            ..WriterOptions::default()
        },
    };
    let report = bimscan_bag::convert(&a.input, &a.output, &opts)
        .with_context(|| format!("converting {} to {}", a.input.display(), a.output.display()))?;
    for p in &report.input_problems {
        eprintln!(
            "input {}: {p}",
            if p.is_error() { "error" } else { "warning" }
        );
    }
    if let Some(e) = &report.stopped_by {
        eprintln!("input ended early: {e}");
    }
    println!(
        "wrote {} messages on {} topics to {} ({compression})",
        report.message_count,
        report.topic_counts.len(),
        a.output.display()
    );
    for (t, n) in &report.topic_counts {
        println!("  {t}: {n}");
    }
    Ok(())
}
