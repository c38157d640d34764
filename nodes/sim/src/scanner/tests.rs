use super::*;
use crate::scenes::box_room;

fn grid_scanner(step_deg: f64, frame: Frame) -> Scanner {
    let step = step_deg.to_radians();
    let elevation_min = (-60f64).to_radians();
    Scanner {
        pattern: Pattern::Grid {
            columns: (std::f64::consts::TAU / step).round() as usize,
            rows: ((std::f64::consts::FRAC_PI_2 - elevation_min) / step).floor() as usize + 1,
            step,
            elevation_min,
        },
        noise: NoiseModel::constant(0.0),
        range_min: 0.0,
        range_max: 50.0,
        frame,
        intensity: true,
        line_stride: GOLDEN_STRIDE,
    }
}

#[test]
fn a_closed_room_returns_every_ray_on_its_walls() {
    let mut scene = Scene::new();
    scene.push(
        MeshShape::from_triangles(&box_room([0.0, 0.0, 0.0], [6.0, 4.0, 3.0])).unwrap(),
        3,
    );
    let scanner = grid_scanner(2.0, Frame::Scanner);
    let pose = Isometry3::new(Vector3::new(2.0, 1.5, 1.3), Vector3::z() * 0.4);
    let progress = ScanProgress::default();
    let scan = scanner.scan(&scene, &[pose], 7, Some(&progress)).unwrap();
    let Pattern::Grid { columns, rows, .. } = scanner.pattern else {
        unreachable!()
    };
    assert_eq!(scan.points.len(), columns * rows);
    assert_eq!(progress.columns_done.load(Ordering::Relaxed), columns);
    assert!(scan.labels.iter().all(|&l| l == 3));
    let intensity = scan.intensity.as_ref().unwrap();
    assert!(intensity.iter().all(|i| (0.02..=1.0).contains(i)));
    for p in &scan.points {
        let w = pose * p.cast::<f64>();
        let d = [w.x, 6.0 - w.x, w.y, 4.0 - w.y, w.z, 3.0 - w.z]
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        assert!(d.abs() < 1e-4, "point {w} is {d} m off the walls");
    }
}

#[test]
fn same_seed_same_scan_and_cancel_stops() {
    let mut scene = Scene::new();
    scene.push(
        MeshShape::from_triangles(&box_room([0.0, 0.0, 0.0], [5.0, 5.0, 3.0])).unwrap(),
        0,
    );
    let scanner = Scanner {
        noise: NoiseModel::default(),
        ..grid_scanner(3.0, Frame::Scene)
    };
    let stations = [
        Isometry3::translation(2.5, 2.5, 1.3),
        Isometry3::translation(1.0, 1.0, 1.3),
    ];
    let a = scanner.scan(&scene, &stations, 3, None).unwrap();
    let b = scanner.scan(&scene, &stations, 3, None).unwrap();
    assert_eq!(a, b);
    assert!(a.stations.contains(&1));
    let c = scanner.scan(&scene, &stations, 4, None).unwrap();
    assert_ne!(a.points, c.points);
    let cancelled = ScanProgress::default();
    cancelled.cancel.store(true, Ordering::Relaxed);
    let err = scanner
        .scan(&scene, &stations, 3, Some(&cancelled))
        .unwrap_err();
    assert!(matches!(err, ScanError::Cancelled { .. }), "{err}");
    let bad = Scanner {
        noise: NoiseModel::constant(-1.0),
        ..scanner
    };
    assert!(matches!(
        bad.scan(&scene, &stations, 3, None),
        Err(ScanError::InvalidNoise(_))
    ));
}

#[test]
fn bad_meshes_are_named() {
    assert!(matches!(
        MeshShape::from_triangles(&[]),
        Err(ScanError::EmptyScene(_))
    ));
    let nan = [[
        Point3::new(f64::NAN, 0.0, 0.0),
        Point3::origin(),
        Point3::new(1.0, 0.0, 0.0),
    ]];
    assert!(matches!(
        MeshShape::from_triangles(&nan),
        Err(ScanError::NonFiniteTriangle { index: 0 })
    ));
}

#[test]
fn a_ray_hits_the_near_side_of_a_cylinder_and_a_box_occludes_it() {
    let mut scene = Scene::new();
    scene.push(Cylinder::new([2.0, -1.0, 0.0], [2.0, 1.0, 0.0], 0.1), 1);
    let (hit, label) = scene.cast(&Point3::origin(), &Vector3::x(), 10.0).unwrap();
    assert_eq!(label, 1);
    assert!((hit.range - 1.9).abs() < 1e-9);
    assert!((hit.normal + Vector3::x()).norm() < 1e-9);
    // Beyond the range nothing is seen.
    assert!(scene.cast(&Point3::origin(), &Vector3::x(), 1.5).is_none());
    scene.push(BoxShape::aabb([1.0, -2.0, -2.0], [1.2, 2.0, 2.0]), 2);
    let (hit, label) = scene.cast(&Point3::origin(), &Vector3::x(), 10.0).unwrap();
    assert_eq!(label, 2);
    assert!((hit.range - 1.0).abs() < 1e-5);
}

#[test]
fn a_torus_section_is_hit_where_the_tube_is() {
    // Quarter arc of bend radius 0.15 about the origin in the xy plane, tube radius 0.05.
    let torus = TorusSection::new(
        [0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [0.0, 1.0, 0.0],
        std::f64::consts::FRAC_PI_2,
        0.15,
        0.05,
    );
    let mid = Point3::new(0.15, 0.15, 0.0) / 2f64.sqrt();
    let hit = torus
        .cast(&(mid + Vector3::z() * 2.0), &(-Vector3::z()), 10.0)
        .unwrap();
    assert!((hit.range - 1.95).abs() < 1e-5, "{}", hit.range);
    assert!((hit.normal - Vector3::z()).norm() < 1e-3);
    // Outside the arc's angle the tube is absent.
    let outside = Point3::new(-0.15, 0.0, 2.0);
    assert!(torus.cast(&outside, &(-Vector3::z()), 10.0).is_none());
}

#[test]
fn even_density_rows_thin_out_towards_the_pole() {
    let mut scene = Scene::new();
    scene.push(
        MeshShape::from_triangles(&box_room([-5.0, -5.0, -1.0], [5.0, 5.0, 3.0])).unwrap(),
        0,
    );
    let step = 2f64.to_radians();
    let scanner = Scanner {
        pattern: Pattern::EvenDensity {
            columns: 180,
            rows: 76,
            step,
            elevation_min: (-60f64).to_radians(),
        },
        ..grid_scanner(2.0, Frame::Scene)
    };
    let scan = scanner
        .scan(&scene, &[Isometry3::translation(0.0, 0.0, 1.0)], 1, None)
        .unwrap();
    // Fewer than the full grid: sum of ceil(180 cos el) over the rows.
    let expected: usize = (0..76)
        .map(|r| {
            let el = (-60f64).to_radians() + r as f64 * step;
            ((180.0 * el.cos()).ceil() as usize).max(1)
        })
        .sum();
    assert_eq!(scan.points.len(), expected);
    assert!(expected < 180 * 76);
}
