//! Flag parsing shared by the bench and evaluation binaries.

/// Calls `f(flag, value)` for each command-line argument (program name skipped); `value()`
/// takes the next argument as the flag's value (an error naming the flag when none is left).
/// `f` returns false for a flag it does not know, which becomes an error naming it.
pub fn for_each_flag(
    mut f: impl FnMut(&str, &mut dyn FnMut() -> anyhow::Result<String>) -> anyhow::Result<bool>,
) -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || {
            args.next()
                .ok_or_else(|| anyhow::anyhow!("{a} needs a value"))
        };
        if !f(&a, &mut val)? {
            anyhow::bail!("unknown argument {a}");
        }
    }
    Ok(())
}
