//! The terrestrial laser scanner: spherical rays from one or more stations against a
//! [`Scene`] of shapes, first return only, Gaussian range noise, return intensity.
//!
//! A scan sweeps *lines*: a [`Pattern::Grid`] line is one head position (a column, as the
//! FARO Focus S70 measures), a [`Pattern::EvenDensity`] line is one mirror position (a row
//! with fewer azimuth steps near the poles). Each line draws its noise from its own
//! generator, so a scan is deterministic for a seed whatever the thread count. The blind
//! cone below the scanner is the pattern's lowest elevation.

pub mod faro;
mod shapes;

use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use nalgebra::{Isometry3, Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;

pub use shapes::{BoxShape, Cylinder, MeshShape, TorusSection};

/// Why a scene or a simulated scan failed.
#[derive(Debug, thiserror::Error)]
pub enum ScanError {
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
        /// Lines finished.
        done: usize,
        /// Lines in the scan.
        total: usize,
    },
    /// The noise model is not usable.
    #[error("invalid noise model: {0}")]
    InvalidNoise(String),
}

/// The first hit of a ray on a surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayHit {
    /// Distance along the unit ray direction (m).
    pub range: f64,
    /// Surface normal at the hit (unit; its sign does not matter).
    pub normal: Vector3<f64>,
}

/// Something a ray can hit. `max_range` is a bound the caller already has (a nearer hit or
/// the scanner's range): a surface may return `None` for anything beyond it.
pub trait Surface: Send + Sync {
    /// First hit from `origin` along the unit `dir`, nearer than `max_range`.
    fn cast(&self, origin: &Point3<f64>, dir: &Vector3<f64>, max_range: f64) -> Option<RayHit>;
}

/// Everything the scanner can see: surfaces, each with a label the caller chooses (a wall
/// index, an element id) that every point hitting it carries.
#[derive(Default)]
pub struct Scene {
    surfaces: Vec<(Box<dyn Surface>, u32)>,
}

impl Scene {
    /// An empty scene.
    pub fn new() -> Self {
        Self::default()
    }

    /// A scene of one surface.
    pub fn with(surface: impl Surface + 'static, label: u32) -> Self {
        let mut scene = Self::new();
        scene.push(surface, label);
        scene
    }

    /// Adds a surface; points that hit it carry `label`.
    pub fn push(&mut self, surface: impl Surface + 'static, label: u32) {
        self.surfaces.push((Box::new(surface), label));
    }

    /// Number of surfaces.
    pub fn len(&self) -> usize {
        self.surfaces.len()
    }

    /// True when nothing can be hit.
    pub fn is_empty(&self) -> bool {
        self.surfaces.is_empty()
    }

    /// Nearest hit along a unit-direction ray nearer than `max_range`, with its label. On
    /// equal ranges the surface added first wins.
    pub fn cast(
        &self,
        origin: &Point3<f64>,
        dir: &Vector3<f64>,
        max_range: f64,
    ) -> Option<(RayHit, u32)> {
        let mut best: Option<(RayHit, u32)> = None;
        let mut limit = max_range;
        for (surface, label) in &self.surfaces {
            if let Some(hit) = surface.cast(origin, dir, limit) {
                if hit.range < limit {
                    limit = hit.range;
                    best = Some((hit, *label));
                }
            }
        }
        best
    }
}

/// Where the scanner points its rays.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Pattern {
    /// A regular grid, one line per head position: column `c` at azimuth `c * step`, row
    /// `r` at elevation `elevation_min + r * step` (the FARO Focus pattern).
    Grid {
        /// Head positions.
        columns: usize,
        /// Mirror positions per column.
        rows: usize,
        /// Angular step in azimuth and elevation (radians).
        step: f64,
        /// Lowest elevation (radians): below it is the blind cone.
        elevation_min: f64,
    },
    /// Rows of even surface density, one line per mirror position: row `r` at elevation
    /// `elevation_min + r * step` has `ceil(columns * cos(elevation))` azimuth steps over the
    /// turn, starting at a random phase drawn from the row's generator.
    EvenDensity {
        /// Azimuth steps of the equator row.
        columns: usize,
        /// Mirror positions.
        rows: usize,
        /// Angular step in elevation (radians).
        step: f64,
        /// Lowest elevation (radians): below it is the blind cone.
        elevation_min: f64,
    },
}

impl Pattern {
    /// Lines (parallel work units, each with its own noise stream) per station.
    pub fn lines(&self) -> usize {
        match *self {
            Pattern::Grid { columns, .. } => columns,
            Pattern::EvenDensity { rows, .. } => rows,
        }
    }
}

/// Range noise: one sigma of `sigma_m + sigma_per_m * range`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NoiseModel {
    /// Constant range noise, one sigma, metres (the S70 sheet: ±1 mm).
    pub sigma_m: f64,
    /// Additional range noise per metre of range, one sigma.
    pub sigma_per_m: f64,
}

impl NoiseModel {
    /// Range-independent noise of `sigma_m`.
    pub fn constant(sigma_m: f64) -> Self {
        Self {
            sigma_m,
            sigma_per_m: 0.0,
        }
    }
}

impl Default for NoiseModel {
    /// The FARO Focus S70.
    fn default() -> Self {
        Self {
            sigma_m: 0.001,
            sigma_per_m: 0.000_02,
        }
    }
}

/// The frame the measured points are given in.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Frame {
    /// The scanner's own frame (x forward, z up), as a FARO export of one station is.
    Scanner,
    /// The scene's frame.
    Scene,
}

/// How a scanner measures.
#[derive(Debug, Clone, PartialEq)]
pub struct Scanner {
    /// Where the rays go.
    pub pattern: Pattern,
    /// Range noise.
    pub noise: NoiseModel,
    /// Returns nearer than this are dropped (m).
    pub range_min: f64,
    /// Nothing beyond this is seen (m; may be infinite).
    pub range_max: f64,
    /// Frame of the output points.
    pub frame: Frame,
    /// Keep the return intensity of every point.
    pub intensity: bool,
    /// Seeds the generator of line `l` of station `s` with `seed ^ s << 40 ^ l * line_stride`
    /// ([`GOLDEN_STRIDE`] decorrelates neighbouring lines best). Each known-answer scene keeps
    /// the stride its acceptance figures were measured with, so its noise is unchanged.
    pub line_stride: u64,
}

/// The 64-bit golden-ratio stride for [`Scanner::line_stride`] (the S70 driver's).
pub const GOLDEN_STRIDE: u64 = 0x9E37_79B9_7F4A_7C15;

/// Progress counters a scan updates while it runs, and a cancel flag it obeys.
#[derive(Debug, Default)]
pub struct ScanProgress {
    /// Lines finished (columns of a grid scan).
    pub columns_done: AtomicUsize,
    /// Set to stop the scan early.
    pub cancel: AtomicBool,
}

/// A simulated scan: per point its position, what it hit and which station saw it.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Scan {
    /// Measured points in the scanner's [`Frame`].
    pub points: Vec<Point3<f32>>,
    /// Return intensity in 0.02..=1 per point, when the scanner keeps it.
    pub intensity: Option<Vec<f32>>,
    /// Label of the surface each point hit.
    pub labels: Vec<u32>,
    /// Station index per point.
    pub stations: Vec<u8>,
}

/// Seed of one line: stations and lines get their own generators.
fn line_seed(seed: u64, station: usize, line: usize, stride: u64) -> u64 {
    seed ^ ((station as u64) << 40) ^ (line as u64).wrapping_mul(stride)
}

/// One measured point before collection.
struct Return {
    point: Point3<f32>,
    intensity: f32,
    label: u32,
}

impl Scanner {
    /// Scans `scene` from each station pose (scanner frame → scene frame).
    ///
    /// Deterministic for a given `seed`, whatever the thread count. `progress`, when given,
    /// counts finished lines and stops the scan when its cancel flag is set.
    pub fn scan(
        &self,
        scene: &Scene,
        stations: &[Isometry3<f64>],
        seed: u64,
        progress: Option<&ScanProgress>,
    ) -> Result<Scan, ScanError> {
        let noise = self.noise;
        if !(noise.sigma_m.is_finite()
            && noise.sigma_m >= 0.0
            && noise.sigma_per_m.is_finite()
            && noise.sigma_per_m >= 0.0)
        {
            return Err(ScanError::InvalidNoise(format!("{noise:?}")));
        }
        assert!(stations.len() <= 256, "station indices are u8");
        let lines = self.pattern.lines();
        let jobs: Vec<(usize, usize)> = (0..stations.len())
            .flat_map(|s| (0..lines).map(move |l| (s, l)))
            .collect();
        let parts: Vec<Option<Vec<Return>>> = jobs
            .par_iter()
            .map(|&(s, line)| {
                if progress.is_some_and(|p| p.cancel.load(Ordering::Relaxed)) {
                    return None;
                }
                let out = self.scan_line(
                    scene,
                    &stations[s],
                    line_seed(seed, s, line, self.line_stride),
                    line,
                );
                if let Some(p) = progress {
                    p.columns_done.fetch_add(1, Ordering::Relaxed);
                }
                Some(out)
            })
            .collect();
        let total = parts.iter().map(|p| p.as_ref().map_or(0, Vec::len)).sum();
        let mut scan = Scan {
            points: Vec::with_capacity(total),
            intensity: self.intensity.then(|| Vec::with_capacity(total)),
            labels: Vec::with_capacity(total),
            stations: Vec::with_capacity(total),
        };
        for (part, &(s, _)) in parts.into_iter().zip(&jobs) {
            let Some(part) = part else {
                return Err(ScanError::Cancelled {
                    done: progress.map_or(0, |p| p.columns_done.load(Ordering::Relaxed)),
                    total: jobs.len(),
                });
            };
            for r in part {
                scan.points.push(r.point);
                if let Some(i) = scan.intensity.as_mut() {
                    i.push(r.intensity);
                }
                scan.labels.push(r.label);
                scan.stations.push(s as u8);
            }
        }
        Ok(scan)
    }

    /// The returns of one line of one station.
    fn scan_line(
        &self,
        scene: &Scene,
        pose: &Isometry3<f64>,
        seed: u64,
        line: usize,
    ) -> Vec<Return> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let unit = Normal::new(0.0, 1.0).expect("unit normal is valid");
        let origin = Point3::from(pose.translation.vector);
        let mut out = Vec::new();
        let mut measure = |rng: &mut ChaCha8Rng, azimuth: f64, elevation: f64| {
            let (sa, ca) = azimuth.sin_cos();
            let (se, ce) = elevation.sin_cos();
            let dir_local = Vector3::new(ce * ca, ce * sa, se);
            let dir = pose.rotation * dir_local;
            let Some((hit, label)) = scene.cast(&origin, &dir, self.range_max) else {
                return;
            };
            let range = hit.range;
            if range < self.range_min {
                return;
            }
            let sigma = self.noise.sigma_m + self.noise.sigma_per_m * range;
            let measured = range + sigma * unit.sample(rng);
            let p = match self.frame {
                Frame::Scanner => Point3::from(dir_local * measured),
                Frame::Scene => origin + dir * measured,
            };
            // Return strength falls with incidence and (weakly) with range.
            let cos_inc = hit.normal.dot(&dir).abs();
            let intensity = (cos_inc * (1.0 - range / (4.0 * self.range_max))).clamp(0.02, 1.0);
            out.push(Return {
                point: Point3::new(p.x as f32, p.y as f32, p.z as f32),
                intensity: intensity as f32,
                label,
            });
        };
        match self.pattern {
            Pattern::Grid {
                rows,
                step,
                elevation_min,
                ..
            } => {
                let azimuth = line as f64 * step;
                for row in 0..rows {
                    measure(&mut rng, azimuth, elevation_min + row as f64 * step);
                }
            }
            Pattern::EvenDensity {
                columns,
                step,
                elevation_min,
                ..
            } => {
                let elevation = elevation_min + line as f64 * step;
                let n_row = ((columns as f64 * elevation.cos()).ceil() as usize).max(1);
                let phase: f64 = rng.gen_range(0.0..1.0);
                for k in 0..n_row {
                    let azimuth = (k as f64 + phase) * std::f64::consts::TAU / n_row as f64;
                    measure(&mut rng, azimuth, elevation);
                }
            }
        }
        out
    }
}

#[cfg(test)]
mod tests;
