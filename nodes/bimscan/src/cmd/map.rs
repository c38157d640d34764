//! `bimscan map`.

/// Arguments of `bimscan map`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Remaining arguments.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs `bimscan map`.
pub fn run(args: Args) -> anyhow::Result<()> {
    anyhow::bail!("bimscan map is not built yet (args: {:?})", args.rest)
}
