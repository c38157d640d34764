//! `bimscan launch`.

/// Arguments of `bimscan launch`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Remaining arguments.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs `bimscan launch`.
pub fn run(args: Args) -> anyhow::Result<()> {
    anyhow::bail!("bimscan launch is not built yet (args: {:?})", args.rest)
}
