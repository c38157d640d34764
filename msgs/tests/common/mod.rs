//! Shared test helpers: locating the workspace and the pinned Python peers.
#![allow(dead_code)]

use std::path::PathBuf;

/// The workspace root (the directory holding the root `Cargo.toml`).
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("msgs/ has a parent")
        .to_path_buf()
}

/// The Python with the pinned peers: `$BIMSCAN_PYTHON` or `<repo>/.venv/bin/python`.
/// A missing interpreter is a test failure, never a skip.
pub fn python() -> PathBuf {
    let p = std::env::var_os("BIMSCAN_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join(".venv/bin/python"));
    assert!(
        p.exists(),
        "Python test peer not found at {} (set BIMSCAN_PYTHON or create .venv with tests/requirements.txt)",
        p.display()
    );
    p
}

/// Runs a Python script with arguments; panics with its stderr when it fails.
pub fn run_python(script: &std::path::Path, args: &[&std::ffi::OsStr]) -> String {
    let out = std::process::Command::new(python())
        .arg(script)
        .args(args)
        .output()
        .expect("cannot start the Python test peer");
    assert!(
        out.status.success(),
        "{} failed:\n{}",
        script.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

pub fn hex(b: &[u8]) -> String {
    b.iter().map(|x| format!("{x:02x}")).collect()
}

pub fn unhex(s: &str) -> Vec<u8> {
    (0..s.len())
        .step_by(2)
        .map(|i| u8::from_str_radix(&s[i..i + 2], 16).expect("hex"))
        .collect()
}
