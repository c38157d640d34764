//! `bimscan plan`.

/// Arguments of `bimscan plan`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Remaining arguments.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs `bimscan plan`.
pub fn run(args: Args) -> anyhow::Result<()> {
    anyhow::bail!("bimscan plan is not built yet (args: {:?})", args.rest)
}
