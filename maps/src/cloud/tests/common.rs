//! Shared test helpers: synthetic scenes with a fixed seed, the shared data directory.

use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::path::PathBuf;

/// `../shared/data/pointclouds` next to the workspace root (the directory holding Cargo.lock).
pub fn pointcloud_dir() -> PathBuf {
    let mut dir = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    while !dir.join("Cargo.lock").exists() {
        assert!(
            dir.pop(),
            "workspace root (Cargo.lock) not found above {}",
            env!("CARGO_MANIFEST_DIR")
        );
    }
    let data = dir.join("../shared/data/pointclouds");
    assert!(
        data.is_dir(),
        "shared point-cloud data missing at {}",
        data.display()
    );
    data
}

pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// `n` points uniformly on the rectangle `origin + s u + t v`, `s, t` in `[0, 1)`, with
/// Gaussian noise of `sigma` along `u x v`.
pub fn noisy_plane(
    rng: &mut ChaCha8Rng,
    n: usize,
    origin: Point3<f32>,
    u: Vector3<f32>,
    v: Vector3<f32>,
    sigma: f32,
) -> Vec<Point3<f32>> {
    let normal = u.cross(&v).normalize();
    let noise = Normal::new(0.0f32, sigma.max(f32::MIN_POSITIVE)).expect("valid sigma");
    (0..n)
        .map(|_| {
            let (s, t): (f32, f32) = (rng.gen(), rng.gen());
            let e = if sigma > 0.0 { noise.sample(rng) } else { 0.0 };
            origin + u * s + v * t + normal * e
        })
        .collect()
}
