//! Known-answer rooms end to end: design IFC (written with bim's STEP writer, read back with
//! bim's IFC reader), simulated multi-station scan with occlusion, inspection, and every
//! measured quantity against the room's specification.

use bimscan_wall_extractor::flatness::cells_in;
use bimscan_wall_extractor::matching::DesignFace;
use bimscan_wall_extractor::sim::{self, ifc::design_ifc, scan::scan, truth, RoomSpec, ScanSpec};
use bimscan_wall_extractor::{inspect, InspectParams, Inspection};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion, Vector3};

struct Run {
    room: RoomSpec,
    ids: Vec<String>,
    ins: Inspection,
    visible: Vec<bool>,
    design_text: String,
    faces: Vec<DesignFace>,
}

fn run(
    room: RoomSpec,
    stations: Vec<[f64; 3]>,
    points: usize,
    transform: Option<Isometry3<f64>>,
) -> Run {
    let design = design_ifc(&room).expect("design IFC");
    let (model, _warnings) = bimscan_bim::Model::from_bytes(design.text.as_bytes(), "design.ifc")
        .expect("bim reads the design IFC");
    let faces = DesignFace::from_model(&model, None);
    assert!(
        faces.len() >= 2 * room.wall_count(),
        "{} faces for {} walls",
        faces.len(),
        room.wall_count()
    );
    let step = ScanSpec::step_for_points(stations.len(), -60.0, points);
    let s = scan(&room, &ScanSpec::new(stations, step));
    let visible: Vec<bool> = (0..room.wall_count())
        .map(|i| s.labels.iter().filter(|&&l| l == i as u32).count() > 20_000)
        .collect();
    let mut cloud = s.cloud;
    let scan_to_map = match transform {
        Some(t) => {
            // Express the cloud in a scanner frame: points_scan = t^-1 * points_map.
            let inv = t.inverse();
            for p in &mut cloud.points {
                *p = (inv * p.cast::<f64>()).cast();
            }
            t
        }
        None => Isometry3::identity(),
    };
    let ins = inspect(&cloud, &faces, &scan_to_map, &InspectParams::default()).expect("inspection");
    Run {
        room,
        ids: design.wall_ids,
        ins,
        visible,
        design_text: design.text,
        faces,
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Checks every acceptance figure; returns per-wall flatness errors (mm).
fn check(r: &Run, to_map: &Isometry3<f64>) -> Vec<f64> {
    let room = &r.room;
    // Every visible wall matched to its own GlobalId, exactly once; nothing else is a wall.
    for (i, id) in r.ids.iter().enumerate() {
        let n = r
            .ins
            .walls
            .iter()
            .filter(|w| w.bim_id.as_deref() == Some(id))
            .count();
        if r.visible[i] {
            assert_eq!(n, 1, "{}: wall {i} ({id}) matched {n} times", room.name);
        }
    }
    for (k, w) in r.ins.walls.iter().enumerate() {
        assert!(
            w.bim_id.is_some(),
            "{}: inspected wall {k} has no BIM match: {:?}",
            room.name,
            w.plane
        );
    }
    let mut flat_err = Vec::new();
    for w in &r.ins.walls {
        let i = r
            .ids
            .iter()
            .position(|id| Some(id) == w.bim_id.as_ref())
            .unwrap();
        let tag = format!("{} wall {i}", room.name);
        // Offset from design, positive into the room.
        let dev = w.deviation_mm.unwrap();
        let want = truth::wall_offset(room, i) * 1e3;
        assert!(
            (dev - want).abs() <= 1.0,
            "{tag}: offset {dev:.2} mm, true {want:.2} mm"
        );
        // Length between neighbour intersections and height at mid length.
        let len_true = truth::wall_length(room, i);
        assert!(
            w.dims.ends.iter().all(|e| e.neighbour.is_some()),
            "{tag}: an end without neighbour"
        );
        assert!(
            (w.dims.length_m - len_true).abs() <= 0.003,
            "{tag}: length {:.4} vs {len_true:.4}",
            w.dims.length_m
        );
        let h = w.dims.height_m.unwrap();
        assert!(
            (h - truth::clear_height(room)).abs() <= 0.003,
            "{tag}: height {h:.4}"
        );
        let tilt = w.dims.tilt_mm_per_m;
        assert!(
            (tilt - room.walls[i].tilt_mm_per_m).abs() <= 0.5,
            "{tag}: tilt {tilt:.2} mm/m vs {}",
            room.walls[i].tilt_mm_per_m
        );
        // Flatness: the same straightedge positions evaluated on the true surface.
        let g = &w.flatness.grid;
        let mut true_worst: f64 = 0.0;
        for p in &w.flatness.patches {
            let cells: Vec<Point3<f64>> = cells_in(g, p.u0, p.v0, p.width, p.height)
                .filter(|&(iu, iv)| g.is_surface(iu, iv))
                .map(|(iu, iv)| {
                    let (u, v) = g.centre(iu, iv);
                    to_map * g.frame.world(u, v, 0.0)
                })
                .collect();
            let (f, _) = truth::patch_flatness(room, i, &cells).unwrap();
            true_worst = true_worst.max(f * 1e3);
        }
        let measured = w
            .flatness
            .flatness_mm
            .expect("a patch reached 75 % coverage");
        flat_err.push((measured - true_worst).abs());
        eprintln!(
            "{tag}: flatness {measured:.2} (true {true_worst:.2}) mm, offset {dev:.2} (true {want:.2}) mm, length {:.4} (true {len_true:.4}), height {h:.4}, {} patches, {} points",
            w.dims.length_m,
            w.flatness.patches.len(),
            w.points
        );
    }
    // Wireframe corners of visible walls.
    let n = room.wall_count();
    for i in 0..n {
        if !(r.visible[i] && r.visible[(i + n - 1) % n]) {
            continue;
        }
        for ceiling in [false, true] {
            let c = room.asbuilt_corner(i, ceiling);
            let best = r
                .ins
                .wireframe
                .vertices
                .iter()
                .map(|v| (to_map * Point3::from(*v) - c).norm())
                .fold(f64::INFINITY, f64::min);
            assert!(
                best <= 0.005,
                "{}: corner {i} (ceiling {ceiling}) {:.1} mm from the wireframe",
                room.name,
                best * 1e3
            );
        }
    }
    flat_err
}

#[test]
fn known_answer_rooms_meet_the_acceptance_figures() {
    let mut errors = Vec::new();
    let rect = run(
        sim::rectangular_room(),
        vec![[2.4, 2.1, 1.5]],
        1_200_000,
        None,
    );
    errors.extend(check(&rect, &Isometry3::identity()));
    let l = run(
        sim::l_shaped_room(),
        vec![[1.75, 1.75, 1.5], [5.3, 1.7, 1.5], [1.8, 4.8, 1.5]],
        1_800_000,
        None,
    );
    errors.extend(check(&l, &Isometry3::identity()));
    let t = Isometry3::from_parts(
        Translation3::new(12.0, -3.5, 0.4),
        UnitQuaternion::from_euler_angles(0.0, 0.0, 0.7),
    );
    let d = run(
        sim::diagonal_room(),
        vec![[2.0, 2.2, 1.5], [4.6, 1.4, 1.5]],
        1_400_000,
        Some(t),
    );
    errors.extend(check(&d, &t));
    let max = errors.iter().copied().fold(0.0, f64::max);
    let med = median(&mut errors.clone());
    eprintln!(
        "flatness error over {} walls: median {med:.3} mm, max {max:.3} mm",
        errors.len()
    );
    assert!(
        med <= 0.5 && max <= 1.5,
        "flatness error median {med:.3} max {max:.3}"
    );

    // The wall faces of the as-built IFC lie where the scan put them (IfcOpenShell).
    asbuilt_faces_in_ifcopenshell(&rect);
}

fn python() -> std::path::PathBuf {
    if let Ok(p) = std::env::var("BIMSCAN_PYTHON") {
        return p.into();
    }
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../.venv/bin/python")
}

fn asbuilt_faces_in_ifcopenshell(r: &Run) {
    let corrections = bimscan_wall_extractor::asbuilt_corrections(&r.ins, &r.faces);
    assert!(!corrections.is_empty());
    let (asbuilt, rep) = bimscan_bim::asbuilt::correct_walls(&r.design_text, &corrections).unwrap();
    assert!(rep.skipped.is_empty(), "{:?}", rep.skipped);
    let dir = tempfile::tempdir().unwrap();
    let (design_path, asbuilt_path) = (
        dir.path().join("design.ifc"),
        dir.path().join("asbuilt.ifc"),
    );
    std::fs::write(&design_path, &r.design_text).unwrap();
    std::fs::write(&asbuilt_path, &asbuilt).unwrap();
    // Expected: the matched face (design normal) passes through the measured mid point.
    let checks: Vec<serde_json::Value> = r
        .ins
        .walls
        .iter()
        .filter_map(|w| {
            let face = &r.faces[w.design_face?];
            let mid = w.dims.mid_point;
            Some(serde_json::json!({"guid": face.wall_id, "normal": [face.plane.normal.x, face.plane.normal.y, face.plane.normal.z], "point": [mid.x, mid.y, mid.z], "offset_mm": w.deviation_mm}))
        })
        .collect();
    let script = r#"
import json, sys
import numpy as np
import ifcopenshell, ifcopenshell.geom
checks = json.loads(sys.argv[3])
s = ifcopenshell.geom.settings()
try:
    s.set("use-world-coords", True)
except Exception:
    s.set(s.USE_WORLD_COORDS, True)
out = {}
for label, path in (("design", sys.argv[1]), ("asbuilt", sys.argv[2])):
    f = ifcopenshell.open(path)
    res = []
    for c in checks:
        shape = ifcopenshell.geom.create_shape(s, f.by_guid(c["guid"]))
        v = np.array(shape.geometry.verts, dtype=float).reshape(-1, 3)
        tris = np.array(shape.geometry.faces, dtype=int).reshape(-1, 3)
        n = np.array(c["normal"]); p = np.array(c["point"])
        best = None
        for t in tris:
            a, b, cc = v[t]
            nn = np.cross(b - a, cc - a); l = np.linalg.norm(nn)
            if l < 1e-12 or nn @ n / l < 0.9999:
                continue
            d = abs(n @ a - n @ p)
            best = d if best is None else min(best, d)
        res.append(best)
    out[label] = res
print(json.dumps(out))
"#;
    let py = python();
    let o = std::process::Command::new(&py)
        .args(["-c", script, design_path.to_str().unwrap(), asbuilt_path.to_str().unwrap(), &serde_json::to_string(&checks).unwrap()])
        .output()
        .unwrap_or_else(|e| panic!("IfcOpenShell peer {} not runnable ({e}); create the venv from tests/requirements.txt or set BIMSCAN_PYTHON", py.display()));
    assert!(
        o.status.success(),
        "IfcOpenShell check failed: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    for (k, c) in checks.iter().enumerate() {
        let after = v["asbuilt"][k].as_f64().expect("as-built face found");
        assert!(
            after <= 0.002,
            "as-built face of {} is {:.2} mm from the scan",
            c["guid"],
            after * 1e3
        );
        let before = v["design"][k].as_f64().expect("design face found");
        let offset = c["offset_mm"].as_f64().unwrap().abs();
        // The check can fail: the design face is off by the measured offset.
        assert!(
            (before * 1e3 - offset).abs() < 0.5,
            "design face {:.2} mm vs offset {offset:.2}",
            before * 1e3
        );
    }
    let _ = Vector3::<f64>::zeros();
}
