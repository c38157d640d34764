//! The as-built IFC checked by an independent reader: IfcOpenShell opens `asbuilt.ifc`
//! written by `bimscan_wall_extractor::run` (the CLI and node path), triangulates every
//! corrected wall with `ifcopenshell.geom` in world coordinates, and the wall face the scan
//! saw must pass within 2 mm of where the scan put it (at 1/4, 1/2 and 3/4 of the wall's
//! length, mid height), while the design face is off by the measured offset.
//!
//! The interpreter is `$BIMSCAN_PYTHON`, default `<repo>/.venv/bin/python` (ifcopenshell
//! 0.9.0.post1 from tests/requirements.txt). Without it the test prints a loud SKIPPED
//! message and returns; any other failure of the peer fails the test.

use std::path::PathBuf;

use bimscan_maps::cloud::io::ply::{write_ply, PlyWriteOptions};
use bimscan_sim::scenes::walls::{self as sim, ifc::design_ifc, scan::scan, ScanSpec};
use bimscan_wall_extractor::nalgebra::{Isometry3, Translation3, UnitQuaternion};
use bimscan_wall_extractor::run::{run, RunRequest};

fn python() -> PathBuf {
    match std::env::var("BIMSCAN_PYTHON") {
        Ok(p) => p.into(),
        Err(_) => PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../../.venv/bin/python"),
    }
}

const SCRIPT: &str = r#"
import json, sys
import numpy as np
import ifcopenshell, ifcopenshell.geom
checks = json.load(open(sys.argv[3]))
s = ifcopenshell.geom.settings()
s.set("use-world-coords", True)
out = {}
for label, path in (("design", sys.argv[1]), ("asbuilt", sys.argv[2])):
    f = ifcopenshell.open(path)
    res = []
    for c in checks:
        shape = ifcopenshell.geom.create_shape(s, f.by_guid(c["guid"]))
        v = np.array(shape.geometry.verts, dtype=float).reshape(-1, 3)
        tris = np.array(shape.geometry.faces, dtype=int).reshape(-1, 3)
        n = np.array(c["normal"])
        # The wall's triangles facing the room side the scan saw (same outward normal).
        planes = []
        for t in tris:
            a, b, cc = v[t]
            nn = np.cross(b - a, cc - a); l = np.linalg.norm(nn)
            if l > 1e-12 and nn @ n / l > 0.9999:
                planes.append(n @ a)
        if not planes:
            res.append(None); continue
        # Signed distance of each scanned point from the face (positive into the room).
        res.append([min((float(n @ np.array(p) - d) for d in planes), key=abs) for p in c["points"]])
    out[label] = res
print(json.dumps(out))
"#;

fn check_room(name: &str, points: usize, to_map: Option<Isometry3<f64>>) {
    let py = python();
    if !py.exists() {
        // tests/run_all.sh names the interpreter: there a missing peer is a failure, not a skip.
        assert!(
            std::env::var_os("BIMSCAN_PYTHON").is_none(),
            "BIMSCAN_PYTHON={} does not exist: the IfcOpenShell cross-check cannot run",
            py.display()
        );
        eprintln!(
            "\n*** SKIPPED asbuilt IfcOpenShell check: no Python interpreter at {} \
             (set BIMSCAN_PYTHON or create the venv from tests/requirements.txt) ***\n",
            py.display()
        );
        return;
    }
    let (room, stations) = sim::named_room(name).unwrap();
    let design = design_ifc(&room).unwrap();
    let step = ScanSpec::step_for_points(stations.len(), -60.0, points);
    let mut cloud = scan(&room, &ScanSpec::new(stations, step)).cloud;
    let t = to_map.unwrap_or_else(Isometry3::identity);
    let inv = t.inverse();
    for p in &mut cloud.points {
        *p = (inv * p.cast::<f64>()).cast();
    }
    let dir = tempfile::tempdir().unwrap();
    let (cloud_path, design_path) = (dir.path().join("cloud.ply"), dir.path().join("design.ifc"));
    write_ply(&cloud_path, &cloud, &PlyWriteOptions::default()).unwrap();
    std::fs::write(&design_path, &design.text).unwrap();
    let out = run(&RunRequest {
        cloud: cloud_path,
        bim: Some(design_path.clone()),
        storey: None,
        scan_to_map: t,
        params: Vec::new(),
        out_dir: dir.path().join("out"),
    })
    .unwrap();
    assert!(out.asbuilt_skipped.is_empty(), "{:?}", out.asbuilt_skipped);
    let asbuilt = out.asbuilt.clone().expect("asbuilt.ifc written");
    // Per matched wall: the design face normal and three points on the scanned plane (map
    // frame) at 1/4, 1/2, 3/4 of the length, mid height.
    let mut checks = Vec::new();
    for w in &out.inspection.walls {
        let Some(j) = w.design_face else { continue };
        let face = &out.faces[j];
        let [a, b] = [w.dims.ends[0].floor, w.dims.ends[1].floor];
        let mid = w.dims.mid_point;
        let pts: Vec<[f64; 3]> = [0.25, 0.5, 0.75]
            .iter()
            .map(|&f| {
                let along = a + (b - a) * f;
                // The same height as the mid point, on the scanned plane.
                let q = along + (mid - (a + (b - a) * 0.5));
                let q = w.plane.project(&q);
                let m = t * q;
                [m.x, m.y, m.z]
            })
            .collect();
        let n = face.plane.normal;
        checks.push(serde_json::json!({
            "guid": face.wall_id, "normal": [n.x, n.y, n.z], "points": pts,
            "offset_mm": w.deviation_mm,
        }));
    }
    assert!(
        checks.len() >= room.wall_count(),
        "{name}: {} matched walls",
        checks.len()
    );
    let checks_path = dir.path().join("checks.json");
    std::fs::write(&checks_path, serde_json::to_string(&checks).unwrap()).unwrap();
    let o = std::process::Command::new(&py)
        .args(["-c", SCRIPT])
        .arg(&design_path)
        .arg(&asbuilt)
        .arg(&checks_path)
        .output()
        .unwrap_or_else(|e| panic!("{} cannot run: {e}", py.display()));
    assert!(
        o.status.success(),
        "IfcOpenShell peer failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (k, c) in checks.iter().enumerate() {
        let after: Vec<f64> = v["asbuilt"][k]
            .as_array()
            .unwrap_or_else(|| panic!("{name}: as-built face of {} not found", c["guid"]))
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let before: Vec<f64> = v["design"][k]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let offset = c["offset_mm"].as_f64().unwrap();
        eprintln!(
            "{name} {}: as-built face to scan {:?} mm, design face {:?} mm, measured offset {offset:.2} mm",
            c["guid"],
            after.iter().map(|x| (x * 1e4).round() / 10.0).collect::<Vec<_>>(),
            before.iter().map(|x| (x * 1e4).round() / 10.0).collect::<Vec<_>>()
        );
        for x in &after {
            assert!(
                x.abs() <= 0.002,
                "{name}: as-built face of {} is {:.2} mm from the scan",
                c["guid"],
                x * 1e3
            );
        }
        // The check can fail: before correction the face is off by the measured offset.
        assert!(
            (before[1] * 1e3 - offset).abs() < 0.5,
            "{name}: design face {:.2} mm from the scan, measured offset {offset:.2} mm",
            before[1] * 1e3
        );
    }
}

#[test]
fn asbuilt_walls_lie_where_the_scan_put_them_in_ifcopenshell() {
    check_room("rect", 600_000, None);
    // Through a scan-to-map transform: the corrections are applied in the map frame.
    let t = Isometry3::from_parts(
        Translation3::new(12.0, -3.5, 0.4),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.7),
    );
    check_room("diagonal", 700_000, Some(t));
}
