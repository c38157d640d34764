//! `bimscan obstacles`.

/// Arguments of `bimscan obstacles`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Remaining arguments.
    #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
    rest: Vec<String>,
}

/// Runs `bimscan obstacles`.
pub fn run(args: Args) -> anyhow::Result<()> {
    anyhow::bail!("bimscan obstacles is not built yet (args: {:?})", args.rest)
}
