//! `bimscan launch launch_configs/FILE.yaml`: starts the nodes of a launch file, prefixes
//! their output, respawns, stops the graph when a required node exits, forwards Ctrl-C and
//! stops every child. The file format and the supervisor are `bimscan_runtime::launch`.

use std::time::Duration;

use bimscan_runtime::launch::{run as run_graph, LaunchFile};

/// Arguments of `bimscan launch`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The launch file (bimscan YAML, see launch_configs/).
    pub file: std::path::PathBuf,
    /// Seconds each node gets to exit after SIGINT before SIGTERM, then SIGKILL.
    #[arg(long, default_value_t = 10.0)]
    pub grace: f64,
    /// Print the command lines and exit without starting anything.
    #[arg(long)]
    pub dry_run: bool,
}

/// Runs `bimscan launch`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !(args.grace.is_finite() && (0.0..=600.0).contains(&args.grace)) {
        anyhow::bail!("--grace must be seconds in [0, 600], got {}", args.grace);
    }
    let file = LaunchFile::load(&args.file)?;
    if args.dry_run {
        for n in &file.nodes {
            println!("{} {}", n.exec, n.command_line().join(" "));
        }
        return Ok(());
    }
    let outcome = run_graph(&file, Duration::from_secs_f64(args.grace))?;
    if outcome.failures.is_empty() {
        Ok(())
    } else {
        anyhow::bail!(
            "launch ended ({}) with failed nodes: {:?}",
            outcome.reason,
            outcome.failures
        )
    }
}
