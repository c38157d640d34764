//! Known-answer merge: a simulated L-shaped floor scanned from three stations whose prior
//! poses are off by a few centimetres and a degree, as a robot's localization would be.

use bimscan_cloud_merger::{merge_stations, MergeParams, StationCloud};
use bimscan_formats::scan_store::ScanSettings;
use bimscan_maps::cloud::PointCloud;
use bimscan_sim::scanner::faro::simulate_scan;
use bimscan_sim::scanner::{MeshShape, NoiseModel, ScanProgress, Scene};
use nalgebra::{Isometry3, Point3, Vector3};

/// The scanner 1.3 m above a floor pose, as the S70 stands on the Ridgeback.
fn scanner_pose(x: f64, y: f64, yaw: f64, height: f64) -> Isometry3<f64> {
    let mut pose = bimscan_core::pose::planar(x, y, yaw);
    pose.translation.z = height;
    pose
}

/// One station cloud in the scanner frame, scanned by the simulated S70 (the scanner the
/// scan_station node's simulated driver uses).
fn station_scan(
    scene: &Scene,
    pose: &Isometry3<f64>,
    settings: &ScanSettings,
    seed: u64,
) -> PointCloud {
    simulate_scan(
        scene,
        pose,
        settings,
        NoiseModel::default(),
        seed,
        &ScanProgress::default(),
    )
    .unwrap()
}

/// Floor, ceiling and walls of an L-shaped room with a pillar, as triangles.
fn l_room() -> Vec<[Point3<f64>; 3]> {
    let mut tris = Vec::new();
    let mut quad = |a: [f64; 3], b: [f64; 3], c: [f64; 3], d: [f64; 3]| {
        let p = |v: [f64; 3]| Point3::new(v[0], v[1], v[2]);
        tris.push([p(a), p(b), p(c)]);
        tris.push([p(a), p(c), p(d)]);
    };
    let h = 2.8;
    let outline = [
        [0.0, 0.0],
        [12.0, 0.0],
        [12.0, 5.0],
        [5.0, 5.0],
        [5.0, 10.0],
        [0.0, 10.0],
    ];
    for k in 0..outline.len() {
        let (a, b) = (outline[k], outline[(k + 1) % outline.len()]);
        quad(
            [a[0], a[1], 0.0],
            [b[0], b[1], 0.0],
            [b[0], b[1], h],
            [a[0], a[1], h],
        );
    }
    for z in [0.0, h] {
        quad([0.0, 0.0, z], [12.0, 0.0, z], [12.0, 5.0, z], [0.0, 5.0, z]);
        quad([0.0, 5.0, z], [5.0, 5.0, z], [5.0, 10.0, z], [0.0, 10.0, z]);
    }
    // A 0.4 m pillar and a box on the floor give the corridor-like arms features.
    let boxes = [
        ([7.8, 2.3, 0.0], [8.2, 2.7, h]),
        ([1.0, 7.0, 0.0], [1.8, 7.6, 1.1]),
    ];
    for (lo, hi) in boxes {
        quad(
            [lo[0], lo[1], 0.0],
            [hi[0], lo[1], 0.0],
            [hi[0], lo[1], hi[2]],
            [lo[0], lo[1], hi[2]],
        );
        quad(
            [lo[0], hi[1], 0.0],
            [hi[0], hi[1], 0.0],
            [hi[0], hi[1], hi[2]],
            [lo[0], hi[1], hi[2]],
        );
        quad(
            [lo[0], lo[1], 0.0],
            [lo[0], hi[1], 0.0],
            [lo[0], hi[1], hi[2]],
            [lo[0], lo[1], hi[2]],
        );
        quad(
            [hi[0], lo[1], 0.0],
            [hi[0], hi[1], 0.0],
            [hi[0], hi[1], hi[2]],
            [hi[0], lo[1], hi[2]],
        );
        quad(
            [lo[0], lo[1], hi[2]],
            [hi[0], lo[1], hi[2]],
            [hi[0], hi[1], hi[2]],
            [lo[0], hi[1], hi[2]],
        );
    }
    tris
}

#[test]
fn perturbed_station_poses_are_corrected() {
    let scene = Scene::with(MeshShape::from_triangles(&l_room()).unwrap(), 0);
    let settings = ScanSettings {
        resolution: 32,
        ..Default::default()
    };
    let truths = [
        scanner_pose(2.5, 2.5, 0.0, 1.3),
        scanner_pose(9.5, 2.5, 1.0, 1.3),
        scanner_pose(2.5, 8.0, -0.7, 1.3),
    ];
    let errors = [
        Isometry3::identity(),
        Isometry3::new(
            Vector3::new(0.06, -0.04, 0.01),
            Vector3::new(0.0, 0.0, 0.017),
        ),
        Isometry3::new(
            Vector3::new(-0.05, 0.07, -0.01),
            Vector3::new(0.003, -0.002, -0.02),
        ),
    ];
    let stations: Vec<StationCloud> = truths
        .iter()
        .zip(&errors)
        .enumerate()
        .map(|(i, (truth, err))| StationCloud {
            id: format!("s{i}"),
            cloud: station_scan(&scene, truth, &settings, i as u64),
            prior: err * truth,
        })
        .collect();
    let result = merge_stations(&stations, &MergeParams::default()).unwrap();
    assert_eq!(
        result.cloud.len(),
        stations.iter().map(|s| s.cloud.len()).sum::<usize>()
    );
    for (alignment, truth) in result.stations.iter().zip(&truths) {
        let residual = alignment.pose.inverse() * truth;
        assert!(alignment.accepted, "{alignment:?}");
        assert!(
            residual.translation.vector.norm() < 0.005,
            "{} off by {:?}",
            alignment.id,
            residual.translation
        );
        assert!(
            residual.rotation.angle().to_degrees() < 0.05,
            "{} rotated by {}",
            alignment.id,
            residual.rotation.angle()
        );
    }
}

#[test]
fn absurd_parameters_and_empty_input_are_refused() {
    let err = merge_stations(&[], &MergeParams::default()).unwrap_err();
    assert!(err.to_string().contains("no station"), "{err}");
    let bad = MergeParams {
        registration_voxel_m: -1.0,
        ..Default::default()
    };
    let station = StationCloud {
        id: "a".into(),
        cloud: Default::default(),
        prior: Isometry3::identity(),
    };
    let err = merge_stations(&[station], &bad).unwrap_err();
    assert!(err.to_string().contains("registration_voxel_m"), "{err}");
}
