//! Malformed clouds and absurd parameters give clear errors naming what is wrong.

use bimscan_pipe_extractor::config::load_pipeline;
use bimscan_pipe_extractor::run::{run, RunOptions};
use std::path::Path;

fn opts(input: &Path, out: &Path) -> RunOptions {
    RunOptions {
        input: input.to_owned(),
        out_dir: out.to_owned(),
        from: None,
        to: None,
        progress: false,
        report: false,
    }
}

#[test]
fn broken_and_empty_clouds() {
    let dir = tempfile::tempdir().unwrap();
    let (_, p) = load_pipeline("default", &[]).unwrap();
    let bad = dir.path().join("bad.ply");
    std::fs::write(&bad, b"ply\nformat binary_little_endian 1.0\nelement vertex 10\nproperty float x\nend_header\n\x00\x00").unwrap();
    let e = run(&p, &opts(&bad, &dir.path().join("o1")))
        .unwrap_err()
        .to_string();
    assert!(e.contains("bad.ply"), "{e}");
    let nan = dir.path().join("nan.xyz");
    std::fs::write(&nan, "nan 0 0\n0 inf 0\n").unwrap();
    let e = run(&p, &opts(&nan, &dir.path().join("o2")))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no") && e.contains("points"), "{e}");
    let e = run(
        &p,
        &opts(&dir.path().join("missing.ply"), &dir.path().join("o3")),
    )
    .unwrap_err()
    .to_string();
    assert!(e.contains("missing.ply"), "{e}");
}

#[test]
fn absurd_parameters_are_refused_by_name() {
    for (o, word) in [
        ("cylinders.tolerance=-1", "tolerance"),
        ("cylinders.min_radius=0.5", "min_radius"),
        ("segmentation.theta_th=400", "theta_th"),
        ("lod.size=-0.01", "size"),
        ("merge_geometry.max_gap=.nan", "max_gap"),
        ("scan_to_geometry.end_trim=0.7", "end_trim"),
        ("tiling.size=[0, 1, 1]", "tiling.size"),
        ("project_setup.units=furlong", "units"),
        ("cylinders.radius=3", "radius"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        let cloud = dir.path().join("c.xyz");
        std::fs::write(
            &cloud,
            (0..200)
                .map(|i| format!("{} {} 0\n", i % 20, i / 20))
                .collect::<String>(),
        )
        .unwrap();
        let err = match load_pipeline("default", &[o.to_string()]) {
            Err(e) => e.to_string(),
            Ok((_, p)) => run(&p, &opts(&cloud, &dir.path().join("o")))
                .map(|_| String::new())
                .unwrap_or_else(|e| e.to_string()),
        };
        assert!(
            err.contains(word),
            "{o}: error {err:?} does not name {word}"
        );
    }
}
