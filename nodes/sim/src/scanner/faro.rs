//! The FARO Focus S70: its scan settings as a pattern of the scanner (one column per head position over the full turn, one row per mirror
//! position between the elevation limits, first return only, S70 range noise and intensity).
//! Points are returned in the scanner's own frame (x forward, z up), as a FARO export of a
//! single station is; the station pose maps them into `map`.

use bimscan_formats::scan_store::ScanSettings;
use bimscan_maps::cloud::PointCloud;
use nalgebra::Isometry3;

use super::{Frame, NoiseModel, Pattern, ScanError, ScanProgress, Scanner, Scene, GOLDEN_STRIDE};

/// The scanner that measures as the S70 does with `settings` and `noise`.
pub fn s70(settings: &ScanSettings, noise: NoiseModel) -> Scanner {
    Scanner {
        pattern: Pattern::Grid {
            columns: settings.columns(),
            rows: settings.rows(),
            step: settings.angular_step_deg().to_radians(),
            elevation_min: settings.elevation_min_deg.to_radians(),
        },
        noise,
        range_min: settings.range_min_m,
        range_max: settings.range_max_m,
        frame: Frame::Scanner,
        intensity: true,
        line_stride: GOLDEN_STRIDE,
    }
}

/// Simulates one station scan from `scanner_pose` (scanner frame → map frame).
///
/// Deterministic for a given `seed`, whatever the thread count: each column draws its noise
/// from its own generator.
pub fn simulate_scan(
    scene: &Scene,
    scanner_pose: &Isometry3<f64>,
    settings: &ScanSettings,
    noise: NoiseModel,
    seed: u64,
    progress: &ScanProgress,
) -> Result<PointCloud, ScanError> {
    let scan = s70(settings, noise).scan(scene, &[*scanner_pose], seed, Some(progress))?;
    Ok(PointCloud {
        points: scan.points,
        intensity: scan.intensity,
        rgb: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scanner::MeshShape;
    use crate::scenes::box_room;
    use nalgebra::Point3;
    use std::sync::atomic::Ordering;

    fn scene(triangles: &[[Point3<f64>; 3]]) -> Scene {
        let mut scene = Scene::new();
        scene.push(MeshShape::from_triangles(triangles).unwrap(), 0);
        scene
    }

    #[test]
    fn points_lie_on_the_room_walls_within_noise() {
        let scene = scene(&box_room([0.0, 0.0, 0.0], [6.0, 4.0, 3.0]));
        let pose = Isometry3::translation(2.0, 1.5, 1.3);
        let settings = ScanSettings {
            resolution: 32,
            ..Default::default()
        };
        let progress = ScanProgress::default();
        let noise = NoiseModel {
            sigma_m: 0.0,
            sigma_per_m: 0.0,
        };
        let cloud = simulate_scan(&scene, &pose, &settings, noise, 7, &progress).unwrap();
        // A closed room returns every ray.
        assert_eq!(cloud.len(), settings.measurements());
        assert_eq!(
            progress.columns_done.load(Ordering::Relaxed),
            settings.columns()
        );
        for p in &cloud.points {
            let w = pose * p.cast::<f64>();
            let d = [w.x, 6.0 - w.x, w.y, 4.0 - w.y, w.z, 3.0 - w.z]
                .into_iter()
                .fold(f64::INFINITY, f64::min);
            assert!(d.abs() < 1e-3, "point {w} is {d} m off the walls");
        }
    }

    #[test]
    fn same_seed_same_cloud_and_cancel_stops() {
        let scene = scene(&box_room([0.0, 0.0, 0.0], [5.0, 5.0, 3.0]));
        let pose = Isometry3::translation(2.5, 2.5, 1.3);
        let settings = ScanSettings {
            resolution: 32,
            ..Default::default()
        };
        let a = simulate_scan(
            &scene,
            &pose,
            &settings,
            NoiseModel::default(),
            3,
            &ScanProgress::default(),
        )
        .unwrap();
        let b = simulate_scan(
            &scene,
            &pose,
            &settings,
            NoiseModel::default(),
            3,
            &ScanProgress::default(),
        )
        .unwrap();
        assert_eq!(a, b);
        let cancelled = ScanProgress::default();
        cancelled.cancel.store(true, Ordering::Relaxed);
        let err = simulate_scan(
            &scene,
            &pose,
            &settings,
            NoiseModel::default(),
            3,
            &cancelled,
        )
        .unwrap_err();
        assert!(matches!(err, ScanError::Cancelled { .. }), "{err}");
    }
}
