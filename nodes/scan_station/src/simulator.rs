//! A simulated FARO Focus station scan: ray casting a triangle scene from the scanner.
//!
//! The scanner measures on a spherical grid: one column per head position over the full
//! turn and one row per mirror position between the elevation limits, first return only.
//! Points are returned in the scanner's own frame (x forward, z up), as a FARO export of a
//! single station is; the station pose maps them into `map`.

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use bimscan_maps::cloud::PointCloud;
use nalgebra::{Isometry3, Point3, Vector3};
use parry3d::query::{Ray, RayCast};
use parry3d::shape::TriMesh;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;

use crate::settings::ScanSettings;

/// Why a scene or a simulated scan failed.
#[derive(Debug, thiserror::Error)]
pub enum SimulationError {
    /// The scene has no triangles or only degenerate ones.
    #[error("scene is empty: {0}")]
    EmptyScene(String),
    /// A triangle vertex is NaN or infinite.
    #[error("scene triangle {index} has a non-finite vertex")]
    NonFiniteTriangle {
        /// Index of the triangle in the input.
        index: usize,
    },
    /// The scan was cancelled before it finished.
    #[error("scan cancelled at {done} of {total} columns")]
    Cancelled {
        /// Columns finished.
        done: usize,
        /// Columns in the scan.
        total: usize,
    },
    /// The noise model is not usable.
    #[error("invalid noise model: {0}")]
    InvalidNoise(String),
}

/// Everything the scanner can see, in the `map` frame.
pub struct Scene {
    mesh: TriMesh,
}

impl Scene {
    /// Builds a scene from triangles in map coordinates (metres). Degenerate triangles are
    /// dropped; non-finite vertices are an error naming the triangle.
    pub fn from_triangles(triangles: &[[Point3<f64>; 3]]) -> Result<Self, SimulationError> {
        let mut vertices = Vec::with_capacity(triangles.len() * 3);
        let mut indices = Vec::with_capacity(triangles.len());
        for (index, tri) in triangles.iter().enumerate() {
            if tri.iter().any(|p| !p.coords.iter().all(|c| c.is_finite())) {
                return Err(SimulationError::NonFiniteTriangle { index });
            }
            let area2 = (tri[1] - tri[0]).cross(&(tri[2] - tri[0])).norm();
            if area2 < 1e-12 {
                continue;
            }
            let base = vertices.len() as u32;
            vertices.extend(tri.iter().map(|p| p.cast::<f32>()));
            indices.push([base, base + 1, base + 2]);
        }
        if indices.is_empty() {
            return Err(SimulationError::EmptyScene(format!(
                "{} triangles given, none with area",
                triangles.len()
            )));
        }
        let mesh = TriMesh::new(vertices, indices)
            .map_err(|e| SimulationError::EmptyScene(format!("{e:?}")))?;
        Ok(Self { mesh })
    }

    /// Number of triangles in the scene.
    pub fn triangle_count(&self) -> usize {
        self.mesh.num_triangles()
    }

    /// First hit of a ray from `origin` along unit `dir` within `max_range`: distance and
    /// the surface normal at the hit.
    pub fn cast(
        &self,
        origin: &Point3<f64>,
        dir: &Vector3<f64>,
        max_range: f64,
    ) -> Option<(f64, Vector3<f64>)> {
        let ray = Ray::new(origin.cast::<f32>(), dir.cast::<f32>());
        self.mesh
            .cast_local_ray_and_get_normal(&ray, max_range as f32, false)
            .map(|hit| (f64::from(hit.time_of_impact), hit.normal.cast::<f64>()))
    }
}

/// Range noise of the simulated scanner.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    /// Constant range noise, one sigma, metres (the S70 sheet: ±1 mm).
    pub sigma_m: f64,
    /// Additional range noise per metre of range, one sigma.
    pub sigma_per_m: f64,
}

impl Default for NoiseModel {
    fn default() -> Self {
        Self {
            sigma_m: 0.001,
            sigma_per_m: 0.000_02,
        }
    }
}

/// Progress counters a simulated scan updates while it runs, and a cancel flag it obeys.
#[derive(Debug, Default)]
pub struct ScanProgress {
    /// Columns (head positions) finished.
    pub columns_done: AtomicUsize,
    /// Set to stop the scan early.
    pub cancel: AtomicBool,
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
) -> Result<PointCloud, SimulationError> {
    if !(noise.sigma_m.is_finite()
        && noise.sigma_m >= 0.0
        && noise.sigma_per_m.is_finite()
        && noise.sigma_per_m >= 0.0)
    {
        return Err(SimulationError::InvalidNoise(format!("{noise:?}")));
    }
    let columns = settings.columns();
    let rows = settings.rows();
    let step = settings.angular_step_deg().to_radians();
    let el0 = settings.elevation_min_deg.to_radians();
    let origin = Point3::from(scanner_pose.translation.vector);
    // One scanner column: points and intensities; None once the scan is cancelled.
    type Column = Vec<(Point3<f32>, f32)>;
    let per_column: Vec<Option<Column>> = (0..columns)
        .into_par_iter()
        .map(|col| {
            if progress.cancel.load(Ordering::Relaxed) {
                return None;
            }
            let mut rng =
                ChaCha8Rng::seed_from_u64(seed ^ (col as u64).wrapping_mul(0x9E37_79B9_7F4A_7C15));
            let unit = Normal::new(0.0, 1.0).expect("unit normal is valid");
            let azimuth = col as f64 * step;
            let (sa, ca) = azimuth.sin_cos();
            let mut out = Vec::with_capacity(rows / 2);
            for row in 0..rows {
                let elevation = el0 + row as f64 * step;
                let (se, ce) = elevation.sin_cos();
                let dir_local = Vector3::new(ce * ca, ce * sa, se);
                let dir = scanner_pose.rotation * dir_local;
                let Some((range, normal)) = scene.cast(&origin, &dir, settings.range_max_m) else {
                    continue;
                };
                if range < settings.range_min_m {
                    continue;
                }
                let sigma = noise.sigma_m + noise.sigma_per_m * range;
                let measured = range + sigma * unit.sample(&mut rng);
                let p = dir_local * measured;
                // Return strength falls with incidence and (weakly) with range.
                let cos_inc = normal.dot(&dir).abs();
                let intensity =
                    (cos_inc * (1.0 - range / (4.0 * settings.range_max_m))).clamp(0.02, 1.0);
                out.push((
                    Point3::new(p.x as f32, p.y as f32, p.z as f32),
                    intensity as f32,
                ));
            }
            progress.columns_done.fetch_add(1, Ordering::Relaxed);
            Some(out)
        })
        .collect();
    let total: usize = per_column
        .iter()
        .map(|c| c.as_ref().map_or(0, Vec::len))
        .sum();
    let mut points = Vec::with_capacity(total);
    let mut intensity = Vec::with_capacity(total);
    for column in per_column {
        let Some(column) = column else {
            return Err(SimulationError::Cancelled {
                done: progress.columns_done.load(Ordering::Relaxed),
                total: columns,
            });
        };
        for (p, i) in column {
            points.push(p);
            intensity.push(i);
        }
    }
    Ok(PointCloud {
        points,
        intensity: Some(intensity),
        rgb: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// An axis-aligned box room of `size` metres as inward-facing triangles.
    pub(crate) fn box_room(min: [f64; 3], max: [f64; 3]) -> Vec<[Point3<f64>; 3]> {
        let c = |x: usize, y: usize, z: usize| {
            Point3::new(
                [min[0], max[0]][x],
                [min[1], max[1]][y],
                [min[2], max[2]][z],
            )
        };
        let quads = [
            [c(0, 0, 0), c(1, 0, 0), c(1, 1, 0), c(0, 1, 0)],
            [c(0, 0, 1), c(1, 0, 1), c(1, 1, 1), c(0, 1, 1)],
            [c(0, 0, 0), c(1, 0, 0), c(1, 0, 1), c(0, 0, 1)],
            [c(0, 1, 0), c(1, 1, 0), c(1, 1, 1), c(0, 1, 1)],
            [c(0, 0, 0), c(0, 1, 0), c(0, 1, 1), c(0, 0, 1)],
            [c(1, 0, 0), c(1, 1, 0), c(1, 1, 1), c(1, 0, 1)],
        ];
        quads
            .iter()
            .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
            .collect()
    }

    #[test]
    fn points_lie_on_the_room_walls_within_noise() {
        let scene = Scene::from_triangles(&box_room([0.0, 0.0, 0.0], [6.0, 4.0, 3.0])).unwrap();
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
        let scene = Scene::from_triangles(&box_room([0.0, 0.0, 0.0], [5.0, 5.0, 3.0])).unwrap();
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
        assert!(matches!(err, SimulationError::Cancelled { .. }), "{err}");
    }

    #[test]
    fn bad_scenes_are_named() {
        assert!(matches!(
            Scene::from_triangles(&[]),
            Err(SimulationError::EmptyScene(_))
        ));
        let nan = [[
            Point3::new(f64::NAN, 0.0, 0.0),
            Point3::origin(),
            Point3::new(1.0, 0.0, 0.0),
        ]];
        assert!(matches!(
            Scene::from_triangles(&nan),
            Err(SimulationError::NonFiniteTriangle { index: 0 })
        ));
    }
}
