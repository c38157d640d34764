//! The station workflow end to end on a simulated scanner: progress, persistence, cancel.

use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

use bimscan_formats::scan_store::{ScanSettings, ScanStore};
use bimscan_maps::cloud::io::read_cloud;
use bimscan_scan_station::*;
use bimscan_sim::scanner::{MeshShape, NoiseModel, Scene};
use bimscan_sim::scenes::box_room;
use nalgebra::Point3;

fn room() -> Vec<[Point3<f64>; 3]> {
    box_room([0.0, 0.0, 0.0], [8.0, 5.0, 2.8])
}

fn request(id: &str) -> StationRequest {
    StationRequest {
        station_id: id.into(),
        scanner_pose: scanner_pose(3.0, 2.0, 0.4, 1.3),
        settings: ScanSettings {
            resolution: 32,
            ..Default::default()
        },
    }
}

#[test]
fn a_station_is_scanned_reported_and_persisted() {
    let dir = tempfile::tempdir().unwrap();
    let store = ScanStore::open(dir.path()).unwrap();
    let scene = Arc::new(Scene::with(MeshShape::from_triangles(&room()).unwrap(), 0));
    // A small time scale keeps the scanner's clock in play without taking minutes.
    let mut faro = SimulatedFaro::new(scene, NoiseModel::default(), 1, 0.02);
    let options = WorkflowOptions {
        poll_period: Duration::from_millis(20),
        ..Default::default()
    };
    let mut phases = Vec::new();
    let mut percents = Vec::new();
    let record = run_station(
        &mut faro,
        &request("s1"),
        &store,
        options,
        &AtomicBool::new(false),
        |p| {
            phases.push(p.phase);
            percents.push(p.percent);
        },
    )
    .unwrap();
    assert_eq!(phases.first(), Some(&ScanPhase::Configuring));
    assert_eq!(phases.last(), Some(&ScanPhase::Done));
    assert!(phases.contains(&ScanPhase::Scanning), "{phases:?}");
    assert!(
        percents.windows(2).all(|w| w[0] <= w[1]),
        "progress goes backwards: {percents:?}"
    );
    let (cloud, _) = read_cloud(&record.uri).unwrap();
    assert_eq!(cloud.len() as u64, record.point_count);
    assert_eq!(
        record.point_count as usize,
        request("s1").settings.measurements()
    );
    // Points land on the room's surfaces once mapped through the recorded pose.
    let pose = record.pose;
    for p in cloud.points.iter().step_by(97) {
        let w = pose * p.cast::<f64>();
        let d = [w.x, 8.0 - w.x, w.y, 5.0 - w.y, w.z, 2.8 - w.z]
            .into_iter()
            .fold(f64::INFINITY, f64::min);
        assert!(d.abs() < 0.01, "point {w} is {d} m from every surface");
    }
    let stored = store.records().unwrap();
    assert_eq!(stored.len(), 1);
    assert_eq!(
        (
            stored[0].station_id.as_str(),
            stored[0].point_count,
            &stored[0].uri
        ),
        ("s1", record.point_count, &record.uri)
    );
    // JSON keeps poses to the last bit or so.
    let (a, b) = (stored[0].pose, record.pose);
    assert!((a.translation.vector - b.translation.vector).norm() < 1e-12);
    assert!(a.rotation.angle_to(&b.rotation) < 1e-12);
}

#[test]
fn cancel_stops_the_scan_and_persists_nothing() {
    let dir = tempfile::tempdir().unwrap();
    let store = ScanStore::open(dir.path()).unwrap();
    let scene = Arc::new(Scene::with(MeshShape::from_triangles(&room()).unwrap(), 0));
    // Paced at real speed: this would take minutes without the cancel.
    let mut faro = SimulatedFaro::new(scene, NoiseModel::default(), 1, 1.0);
    let cancel = AtomicBool::new(false);
    let options = WorkflowOptions {
        poll_period: Duration::from_millis(10),
        ..Default::default()
    };
    let mut polls = 0;
    let err = run_station(&mut faro, &request("s2"), &store, options, &cancel, |_| {
        polls += 1;
        if polls >= 3 {
            cancel.store(true, std::sync::atomic::Ordering::Relaxed);
        }
    })
    .unwrap_err();
    assert!(matches!(err, ScanError::Cancelled(_)), "{err}");
    assert!(store.records().unwrap().is_empty());
    assert!(!dir.path().join("station_s2.ply").exists());
}

#[test]
fn bad_requests_are_refused_with_reasons() {
    let dir = tempfile::tempdir().unwrap();
    let store = ScanStore::open(dir.path()).unwrap();
    let scene = Arc::new(Scene::with(MeshShape::from_triangles(&room()).unwrap(), 0));
    let mut faro = SimulatedFaro::new(scene, NoiseModel::default(), 1, 0.0);
    let mut bad = request("s3");
    bad.settings.quality = 9;
    let err = run_station(
        &mut faro,
        &bad,
        &store,
        WorkflowOptions::default(),
        &AtomicBool::new(false),
        |_| {},
    )
    .unwrap_err();
    assert!(err.to_string().contains("quality"), "{err}");
    let err = run_station(
        &mut faro,
        &request("../../etc"),
        &store,
        WorkflowOptions::default(),
        &AtomicBool::new(false),
        |_| {},
    )
    .unwrap_err();
    assert!(err.to_string().contains("station id"), "{err}");
}

/// A scanner whose laser phase is over between two polls: Levelling, then Transferring.
struct QuickScanner(u32);

impl ScannerDriver for QuickScanner {
    fn name(&self) -> &str {
        "quick"
    }
    fn start(&mut self, _request: &StationRequest) -> Result<(), ScanError> {
        self.0 = 0;
        Ok(())
    }
    fn poll(&mut self) -> Result<DriverStatus, ScanError> {
        self.0 += 1;
        let progress = |phase, percent| DriverStatus::Running(Progress { phase, percent });
        Ok(match self.0 {
            1 => progress(ScanPhase::Levelling, 2.0),
            2 => progress(ScanPhase::Transferring, 95.0),
            _ => DriverStatus::Finished(bimscan_maps::cloud::PointCloud {
                points: vec![Point3::new(1.0, 0.0, 0.0); 10],
                ..Default::default()
            }),
        })
    }
    fn cancel(&mut self) {}
}

#[test]
fn phases_shorter_than_a_poll_are_still_reported_in_order() {
    let dir = tempfile::tempdir().unwrap();
    let store = ScanStore::open(dir.path()).unwrap();
    let options = WorkflowOptions {
        poll_period: Duration::from_millis(1),
        ..Default::default()
    };
    let mut seen = Vec::new();
    run_station(
        &mut QuickScanner(0),
        &request("s1"),
        &store,
        options,
        &AtomicBool::new(false),
        |p| seen.push((p.phase, p.percent)),
    )
    .unwrap();
    use ScanPhase::*;
    assert_eq!(
        seen,
        vec![
            (Configuring, 0.0),
            (Levelling, 2.0),
            (Scanning, 2.0),
            (Transferring, 95.0),
            (Saving, 99.0),
            (Done, 100.0)
        ]
    );
}
