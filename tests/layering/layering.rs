//! Reads the workspace with `cargo metadata` and `cargo tree` and fails when a crate breaks the
//! layering rules of `bimscan_layering` (a node crate depending on another node crate, a library
//! depending on a node, DDS in a node library without its `node` feature, ...).

use std::path::Path;
use std::process::Command;

use bimscan_layering::*;

const RUNTIME: &str = "bimscan-runtime";

fn cargo() -> Command {
    let mut c = Command::new(std::env::var("CARGO").unwrap_or_else(|_| "cargo".into()));
    c.current_dir(Path::new(env!("CARGO_MANIFEST_DIR")).join("../.."));
    c
}

fn run(c: &mut Command) -> String {
    let out = c.output().expect("cargo runs");
    assert!(
        out.status.success(),
        "{c:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).expect("utf-8 output")
}

fn metadata() -> Metadata {
    let json = run(cargo().args([
        "metadata",
        "--format-version",
        "1",
        "--no-deps",
        "--offline",
    ]));
    serde_json::from_str(&json).expect("cargo metadata JSON")
}

#[test]
fn every_crate_keeps_to_its_layer() {
    let m = metadata();
    assert!(
        m.packages.len() >= 10,
        "workspace read: {} packages",
        m.packages.len()
    );
    let mut v = dependency_violations(&m);
    v.extend(node_feature_violations(&m, RUNTIME));
    assert!(v.is_empty(), "layering violations:\n  {}", v.join("\n  "));
}

#[test]
fn libraries_and_node_libraries_without_the_node_feature_have_no_dds() {
    let m = metadata();
    let builds = dds_free_builds(&m, RUNTIME);
    assert!(
        builds.iter().filter(|(_, nodef)| *nodef).count() >= 6,
        "node crates found: {builds:?}"
    );
    let mut bad = Vec::new();
    for (name, no_default) in builds {
        let mut c = cargo();
        c.args([
            "tree",
            "--offline",
            "-e",
            "normal",
            "--prefix",
            "none",
            "-p",
            &name,
        ]);
        if no_default {
            c.arg("--no-default-features");
        }
        let found = dds_crates_in_tree(&run(&mut c));
        if !found.is_empty() {
            let how = if no_default {
                " --no-default-features"
            } else {
                ""
            };
            bad.push(format!("{name}{how} pulls in {}", found.join(", ")));
        }
    }
    assert!(
        bad.is_empty(),
        "DDS where there must be none:\n  {}",
        bad.join("\n  ")
    );
}
