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

/// A small finished bag at `dir/good_<compression>.mcap` (chunks of `chunk_size` bytes,
/// `messages` sample messages round-robin over `types` on topics `/t0`, `/t1`, ...); its bytes.
pub fn sample_bag(
    dir: &std::path::Path,
    compression: bimscan_bag::Compression,
    chunk_size: u64,
    types: &[&str],
    messages: u64,
    depth: usize,
) -> Vec<u8> {
    use bimscan_msgs::sample::{sample_json, SampleRng};
    let path = dir.join(format!("good_{compression}.mcap"));
    let options = bimscan_bag::WriterOptions {
        compression,
        chunk_size,
        ..bimscan_bag::WriterOptions::default()
    };
    let mut w = bimscan_bag::BagWriter::create(&path, options).unwrap();
    for (i, t) in types.iter().enumerate() {
        w.add_topic(&format!("/t{i}"), t, "").unwrap();
    }
    let mut rng = SampleRng::new(5);
    for k in 0..messages {
        let i = (k % types.len() as u64) as usize;
        let cdr =
            bimscan_msgs::json_to_cdr(types[i], &sample_json(types[i], &mut rng, depth).unwrap())
                .unwrap();
        w.write(&format!("/t{i}"), k * 1000, k * 1000, &cdr)
            .unwrap();
    }
    w.finish().unwrap();
    std::fs::read(&path).unwrap()
}
