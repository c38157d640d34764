//! `bimscan pipes`.

/// Arguments of `bimscan pipes`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Remaining arguments.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs `bimscan pipes`.
pub fn run(args: Args) -> anyhow::Result<()> {
    anyhow::bail!("bimscan pipes is not built yet (args: {:?})", args.rest)
}
