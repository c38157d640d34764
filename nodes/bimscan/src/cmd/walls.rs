//! `bimscan walls`.

/// Arguments of `bimscan walls`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Remaining arguments.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs `bimscan walls`.
pub fn run(args: Args) -> anyhow::Result<()> {
    anyhow::bail!("bimscan walls is not built yet (args: {:?})", args.rest)
}
