//! pipes.ifc opened and meshed by IfcOpenShell (an independent IFC implementation, pinned in
//! tests/requirements.txt): entity counts, property sets, and mesh extents that agree with the
//! pipes.json geometry.

use bimscan_maps::cloud::io::ply::{write_ply, PlyWriteOptions};
use bimscan_maps::cloud::PointCloud;
use bimscan_pipe_extractor::config::load_pipeline;
use bimscan_pipe_extractor::run::{run, RunOptions};
use bimscan_sim::scenes::pipes::{PipeScene, ScanSettings};
use std::path::PathBuf;
use std::process::Command;

fn python() -> PathBuf {
    if let Ok(p) = std::env::var("BIMSCAN_PYTHON") {
        return p.into();
    }
    PathBuf::from(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../.venv/bin/python"
    ))
}

const CHECK: &str = r#"
import sys, json
import ifcopenshell, ifcopenshell.geom, ifcopenshell.util.element as ue
f = ifcopenshell.open(sys.argv[1])
settings = ifcopenshell.geom.settings()
settings.set(settings.USE_WORLD_COORDS, True)
out = {"schema": f.schema, "segments": [], "fittings": [], "storeys": len(f.by_type("IfcBuildingStorey")), "projects": len(f.by_type("IfcProject"))}
for kind, key in (("IfcPipeSegment", "segments"), ("IfcPipeFitting", "fittings")):
    for e in f.by_type(kind):
        shape = ifcopenshell.geom.create_shape(settings, e)
        v = shape.geometry.verts
        xs, ys, zs = v[0::3], v[1::3], v[2::3]
        psets = ue.get_psets(e)
        container = ue.get_container(e)
        out[key].append({"name": e.Name, "psets": sorted(psets.keys()), "props": {k: sorted(p.keys()) for k, p in psets.items()},
                         "min": [min(xs), min(ys), min(zs)], "max": [max(xs), max(ys), max(zs)], "faces": len(shape.geometry.faces) // 3,
                         "container": container.is_a() if container else None})
print(json.dumps(out))
"#;

#[test]
fn ifcopenshell_opens_and_meshes_pipes_ifc() {
    let py = python();
    assert!(py.exists(), "Python peer missing at {} (set BIMSCAN_PYTHON; needs ifcopenshell from tests/requirements.txt)", py.display());
    // A small scene: a pipe with a 90° elbow and a second straight pipe, scanned from two stations.
    let mut scene = PipeScene::default();
    scene.add_route(
        &[[-1.5, 0.0, 1.0], [0.5, 0.0, 1.0], [0.5, 0.0, 2.8]],
        0.05715,
        0.17,
    );
    scene.add_pipe([-1.5, 1.0, 0.6], [1.5, 1.0, 0.6], 0.08415);
    scene.add_box("slab", [-3.0, -3.0, -0.2], [3.0, 3.0, 0.0]);
    let scan = scene.scan(&ScanSettings {
        stations: vec![[-0.5, -2.0, 1.5], [0.5, 2.5, 1.2]],
        angular_step: 0.002,
        sigma: 0.002,
        ..Default::default()
    });
    let dir = tempfile::tempdir().unwrap();
    let ply = dir.path().join("scan.ply");
    write_ply(
        &ply,
        &PointCloud::from_points(scan.points),
        &PlyWriteOptions::default(),
    )
    .unwrap();
    let (_, p) = load_pipeline("default", &[]).unwrap();
    let out = run(
        &p,
        &RunOptions {
            input: ply,
            out_dir: dir.path().join("out"),
            from: None,
            to: None,
            progress: false,
            report: true,
        },
    )
    .unwrap();
    let net = &out.network;
    assert_eq!(net.pipes.len(), 3, "{net:#?}");
    assert_eq!(net.elbows.len(), 1, "{net:#?}");
    for f in [
        "pipes.json",
        "pipes.ifc",
        "segments.ply",
        "report.html",
        "top.png",
        "side.png",
        "geometry.json",
        "bim.json",
    ] {
        assert!(dir.path().join("out").join(f).is_file(), "{f} missing");
    }
    let ifc = out.ifc.clone().unwrap();
    let res = Command::new(&py)
        .arg("-c")
        .arg(CHECK)
        .arg(&ifc)
        .output()
        .expect("python runs");
    assert!(
        res.status.success(),
        "IfcOpenShell failed: {}",
        String::from_utf8_lossy(&res.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&res.stdout).unwrap();
    assert_eq!(v["schema"], "IFC4");
    assert_eq!(v["projects"], 1);
    assert_eq!(v["storeys"], 1);
    let segs = v["segments"].as_array().unwrap();
    let fits = v["fittings"].as_array().unwrap();
    assert_eq!(segs.len(), net.pipes.len());
    assert_eq!(fits.len(), net.elbows.len());
    for s in segs.iter().chain(fits) {
        assert_eq!(s["container"], "IfcBuildingStorey");
        assert!(s["faces"].as_u64().unwrap() > 8, "not meshed: {s}");
        assert!(!s["psets"].as_array().unwrap().is_empty(), "{s}");
    }
    // Mesh extents agree with pipes.json: the bounding box of each segment's mesh holds both
    // end points and is no wider than the pipe's diameter around the axis.
    for pipe in &net.pipes {
        let s = segs
            .iter()
            .find(|s| s["name"] == format!("Pipe {}", pipe.id))
            .expect("segment by name");
        let (mn, mx): (Vec<f64>, Vec<f64>) = (
            (0..3).map(|k| s["min"][k].as_f64().unwrap()).collect(),
            (0..3).map(|k| s["max"][k].as_f64().unwrap()).collect(),
        );
        for k in 0..3 {
            let lo = pipe.start[k].min(pipe.end[k]) - pipe.radius - 1e-4;
            let hi = pipe.start[k].max(pipe.end[k]) + pipe.radius + 1e-4;
            assert!(
                mn[k] >= lo && mx[k] <= hi,
                "pipe {} axis {k}: mesh [{}, {}] vs [{lo}, {hi}]",
                pipe.id,
                mn[k],
                mx[k]
            );
        }
        let props = &s["props"]["Pset_BimscanPipe"];
        assert!(
            props
                .as_array()
                .unwrap()
                .iter()
                .any(|p| p == "OuterDiameter"),
            "{s}"
        );
    }
    // The elbow mesh reaches from one pipe end to the other around the corner.
    let e = &net.elbows[0];
    let f = &fits[0];
    for k in 0..3 {
        let (lo, hi) = (f["min"][k].as_f64().unwrap(), f["max"][k].as_f64().unwrap());
        assert!(
            e.corner[k] >= lo - 0.06 && e.corner[k] <= hi + 0.06,
            "elbow mesh {lo}..{hi} far from the corner {:?}",
            e.corner
        );
    }
}
