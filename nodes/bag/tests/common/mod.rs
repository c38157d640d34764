//! Shared helpers of the bag tests.
#![allow(dead_code)]

use std::path::PathBuf;

/// The workspace root.
pub fn workspace_root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../..")
        .canonicalize()
        .expect("workspace root")
}

/// `../shared/data/mcap` next to the workspace.
pub fn mcap_data() -> PathBuf {
    workspace_root().join("../shared/data/mcap")
}

/// The Python with the pinned peers (`$BIMSCAN_PYTHON` or `<repo>/.venv/bin/python`); a
/// missing interpreter fails the test.
pub fn python() -> PathBuf {
    let p = std::env::var_os("BIMSCAN_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| workspace_root().join(".venv/bin/python"));
    assert!(p.exists(), "Python test peer not found at {} (set BIMSCAN_PYTHON or create .venv from tests/requirements.txt)", p.display());
    p
}

/// Runs a Python script; returns (exit code, stdout, stderr).
pub fn run_python(script: &std::path::Path, args: &[&std::ffi::OsStr]) -> (i32, String, String) {
    let out = std::process::Command::new(python())
        .arg(script)
        .args(args)
        .output()
        .expect("cannot start Python");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// Every file with extension `ext` under `dir` (recursively), sorted.
pub fn files_with_ext(dir: &std::path::Path, ext: &str) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display())) {
            let p = e.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|x| x == ext) {
                out.push(p);
            }
        }
    }
    out.sort();
    out
}
