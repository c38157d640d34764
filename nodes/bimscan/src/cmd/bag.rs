//! `bimscan bag`.

/// Arguments of `bimscan bag`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Remaining arguments.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs `bimscan bag`.
pub fn run(args: Args) -> anyhow::Result<()> {
    anyhow::bail!("bimscan bag is not built yet (args: {:?})", args.rest)
}
