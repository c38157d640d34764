//! `bimscan bag record` and `bimscan bag play`: bags over DDS.

/// Arguments of `bimscan bag record`.
#[derive(Debug, clap::Args)]
pub struct RecordArgs {
    /// Remaining arguments.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Arguments of `bimscan bag play`.
#[derive(Debug, clap::Args)]
pub struct PlayArgs {
    /// Remaining arguments.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs `bimscan bag record`.
pub fn record(args: RecordArgs) -> anyhow::Result<()> {
    anyhow::bail!("bag record is not built yet: {:?}", args.rest)
}

/// Runs `bimscan bag play`.
pub fn play(args: PlayArgs) -> anyhow::Result<()> {
    anyhow::bail!("bag play is not built yet: {:?}", args.rest)
}
