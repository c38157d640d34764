//! Known-answer rooms end to end: design IFC (written with bim's STEP writer, read back with
//! bim's IFC reader), simulated multi-station scan with occlusion, inspection, and every
//! measured quantity against the room's specification. The as-built IFC is checked by
//! IfcOpenShell in `asbuilt_ifcopenshell.rs`.

use bimscan_sim::scenes::walls::{
    self as sim, ifc::design_ifc, scan::scan, truth, RoomSpec, ScanSpec,
};
use bimscan_wall_extractor::flatness::cells_in;
use bimscan_wall_extractor::matching::DesignFace;
use bimscan_wall_extractor::{inspect, InspectParams, Inspection};
use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};

struct Run {
    room: RoomSpec,
    ids: Vec<String>,
    ins: Inspection,
    visible: Vec<bool>,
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
    }
}

fn median(v: &mut [f64]) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Checks every acceptance figure; returns per-wall flatness errors (mm).
fn check(r: &Run, to_map: &Isometry3<f64>) -> Vec<f64> {
    let room = &r.room;
    // What was found, so a failing figure below can be traced to its plane.
    for (k, w) in r.ins.walls.iter().enumerate() {
        let i = r.ids.iter().position(|id| Some(id) == w.bim_id.as_ref());
        let e = w.flatness.grid.surface_extent().unwrap_or([f64::NAN; 4]);
        eprintln!(
            "{} inspected {k}: wall {i:?}, n {:.4?} d {:.4}, {} points, u {:.2}..{:.2} v {:.2}..{:.2}, ends {:.3?} / {:.3?} (neighbours {:?}, {:?}), mid {:.3?}, deviation {:.2?} mm",
            room.name,
            w.plane.normal.as_slice(),
            w.plane.d,
            w.points,
            e[0],
            e[1],
            e[2],
            e[3],
            w.dims.ends[0].floor.coords.as_slice(),
            w.dims.ends[1].floor.coords.as_slice(),
            w.dims.ends[0].neighbour,
            w.dims.ends[1].neighbour,
            w.dims.mid_point.coords.as_slice(),
            w.deviation_mm
        );
    }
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
        let tilt_true = truth::wall_tilt_mm_per_m(room, i);
        assert!(
            (tilt - tilt_true).abs() <= 0.5,
            "{tag}: tilt {tilt:.2} mm/m vs {tilt_true:.2} (flat face {})",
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
}
