//! `bimscan demo`.

/// Arguments of `bimscan demo`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Remaining arguments.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs `bimscan demo`.
pub fn run(args: Args) -> anyhow::Result<()> {
    anyhow::bail!("bimscan demo is not built yet (args: {:?})", args.rest)
}
