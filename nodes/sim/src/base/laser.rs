//! The simulated Hokuyo UST-10LX.

use rand::Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use bimscan_core::Pose2;

use crate::base::world::World;

/// Scan geometry and noise (defaults: UST-10LX, hardware.md §1.3).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct LaserSpec {
    /// First beam angle (rad): −135°.
    pub angle_min: f64,
    /// Last beam angle (rad): +135°.
    pub angle_max: f64,
    /// Beam spacing (rad): 0.25°.
    pub angle_increment: f64,
    /// Shortest range (m).
    pub range_min: f64,
    /// Longest range (m).
    pub range_max: f64,
    /// Scans per second.
    pub rate_hz: f64,
    /// Standard deviation of the range noise (m); the sheet's ±40 mm read as 3σ.
    pub range_noise_std: f64,
}

impl Default for LaserSpec {
    fn default() -> Self {
        let half = 135f64.to_radians();
        Self {
            angle_min: -half,
            angle_max: half,
            angle_increment: 0.25f64.to_radians(),
            range_min: 0.06,
            range_max: 10.0,
            rate_hz: 40.0,
            range_noise_std: 0.013,
        }
    }
}

impl LaserSpec {
    /// Number of beams (1081 for the UST-10LX).
    pub fn beams(&self) -> usize {
        ((self.angle_max - self.angle_min) / self.angle_increment).round() as usize + 1
    }

    /// Casts every beam from the laser at `pose` in the world at time `t`. Beams
    /// without a return read `+inf` (REP-117); returns closer than `range_min` read `-inf`.
    pub fn scan(&self, world: &World, pose: Pose2, t: f64, rng: &mut impl Rng) -> Vec<f32> {
        let noise = Normal::new(0.0, self.range_noise_std.max(0.0))
            .unwrap_or_else(|_| Normal::new(0.0, 0.0).expect("zero std"));
        (0..self.beams())
            .map(|k| {
                let a = pose.yaw + self.angle_min + k as f64 * self.angle_increment;
                let d = [a.cos(), a.sin()];
                match world.ray_cast([pose.x, pose.y], d, self.range_max, t) {
                    None => f32::INFINITY,
                    Some(r) => {
                        let noisy = r + noise.sample(rng);
                        if noisy < self.range_min {
                            f32::NEG_INFINITY
                        } else if noisy > self.range_max {
                            f32::INFINITY
                        } else {
                            noisy as f32
                        }
                    }
                }
            })
            .collect()
    }
}
