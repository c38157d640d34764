//! FARO Focus S70 scan settings (part of every [`StationRecord`](super::StationRecord)) and
//! what they cost.
//!
//! The LS SDK exposes `Resolution` as a divisor of the full 40960 steps per turn and
//! `MeasurementRate` (the "quality" of the FARO UI) as the observation time per point.
//! The estimates below follow `shared/reference/hardware.md`: a scan sweeps 180° of head
//! rotation while the mirror covers the vertical field, and quality k measures at
//! roughly 976 k / 2^(k-1) points per second (an assumption documented there).

use serde::{Deserialize, Serialize};

/// Steps per full turn at resolution 1/1.
pub const FULL_RESOLUTION_STEPS: u32 = 40_960;
/// Resolution divisors the scanner accepts.
pub const RESOLUTION_DIVISORS: [u32; 9] = [1, 2, 4, 5, 8, 10, 16, 20, 32];

/// Why a settings value was refused.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SettingsError {
    /// A value outside what the scanner accepts.
    #[error("scan setting {name} = {value} is invalid: {reason}")]
    Invalid {
        /// The setting.
        name: &'static str,
        /// The offending value, printed.
        value: String,
        /// What is accepted.
        reason: &'static str,
    },
}

/// What the operator chooses for one station scan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ScanSettings {
    /// Resolution divisor n of "1/n" (one of [`RESOLUTION_DIVISORS`]).
    pub resolution: u32,
    /// Quality 1..=4 (the SDK's MeasurementRate 1, 2, 4, 8).
    pub quality: u32,
    /// Take colour images after the laser scan (adds camera time).
    pub color: bool,
    /// Lowest elevation angle in degrees (the S70 reaches −62.5°: a blind cone below).
    pub elevation_min_deg: f64,
    /// Highest elevation angle in degrees (≤ 90).
    pub elevation_max_deg: f64,
    /// Shortest useful range in metres.
    pub range_min_m: f64,
    /// Longest useful range in metres.
    pub range_max_m: f64,
}

impl Default for ScanSettings {
    fn default() -> Self {
        Self {
            resolution: 8,
            quality: 3,
            color: false,
            elevation_min_deg: -62.5,
            elevation_max_deg: 90.0,
            range_min_m: 0.6,
            range_max_m: 70.0,
        }
    }
}

impl ScanSettings {
    /// Checks every value against what the scanner accepts.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let invalid = |name, value: String, reason| {
            Err(SettingsError::Invalid {
                name,
                value,
                reason,
            })
        };
        if !RESOLUTION_DIVISORS.contains(&self.resolution) {
            return invalid(
                "resolution",
                self.resolution.to_string(),
                "must be one of 1, 2, 4, 5, 8, 10, 16, 20, 32",
            );
        }
        if !(1..=4).contains(&self.quality) {
            return invalid("quality", self.quality.to_string(), "must be 1..=4");
        }
        let el_ok = |v: f64| v.is_finite() && (-62.5..=90.0).contains(&v);
        if !el_ok(self.elevation_min_deg) || !el_ok(self.elevation_max_deg) {
            return invalid(
                "elevation_min_deg/elevation_max_deg",
                format!("{}..{}", self.elevation_min_deg, self.elevation_max_deg),
                "must lie within -62.5..=90 degrees",
            );
        }
        if self.elevation_min_deg >= self.elevation_max_deg {
            return invalid(
                "elevation_min_deg",
                self.elevation_min_deg.to_string(),
                "must be below elevation_max_deg",
            );
        }
        if !(self.range_min_m.is_finite() && self.range_min_m >= 0.0) {
            return invalid("range_min_m", self.range_min_m.to_string(), "must be >= 0");
        }
        if !(self.range_max_m.is_finite()
            && self.range_max_m > self.range_min_m
            && self.range_max_m <= 350.0)
        {
            return invalid(
                "range_max_m",
                self.range_max_m.to_string(),
                "must exceed range_min_m and be at most 350 m",
            );
        }
        Ok(())
    }

    /// Angular step between neighbouring measurements, in degrees.
    pub fn angular_step_deg(&self) -> f64 {
        360.0 * self.resolution as f64 / FULL_RESOLUTION_STEPS as f64
    }

    /// Number of head positions (columns) over the full turn of the field of view.
    pub fn columns(&self) -> usize {
        (FULL_RESOLUTION_STEPS / self.resolution) as usize
    }

    /// Number of mirror positions (rows) between the elevation limits.
    pub fn rows(&self) -> usize {
        ((self.elevation_max_deg - self.elevation_min_deg) / self.angular_step_deg()).floor()
            as usize
            + 1
    }

    /// Measurements the scanner takes (before dropping rays that hit nothing).
    pub fn measurements(&self) -> usize {
        self.columns() * self.rows()
    }

    /// Point spacing on a surface at `range_m`, perpendicular to the beam, in metres.
    pub fn spacing_at(&self, range_m: f64) -> f64 {
        range_m * self.angular_step_deg().to_radians()
    }

    /// Measurement rate in points per second for the chosen quality.
    pub fn points_per_second(&self) -> f64 {
        976_000.0 / f64::from(1u32 << (self.quality - 1))
    }

    /// Estimated duration of the station scan in seconds (laser, then colour when asked).
    pub fn estimated_seconds(&self) -> f64 {
        let laser = self.measurements() as f64 / self.points_per_second();
        // Levelling and mirror spin-up, then roughly 80 photos for colour.
        let overhead = 15.0;
        let color = if self.color { 90.0 } else { 0.0 };
        laser + overhead + color
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn defaults_are_valid_and_match_the_reference_table() {
        let s = ScanSettings {
            resolution: 4,
            quality: 4,
            ..Default::default()
        };
        s.validate().unwrap();
        // hardware.md: 1/4 gives 10240 points per turn and 6.1 mm at 10 m.
        assert_eq!(s.columns(), 10_240);
        assert!((s.spacing_at(10.0) * 1000.0 - 6.1).abs() < 0.1);
    }

    #[test]
    fn absurd_values_are_refused_by_name() {
        let err = ScanSettings {
            resolution: 3,
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert!(err.to_string().contains("resolution"), "{err}");
        let err = ScanSettings {
            range_max_m: f64::NAN,
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert!(err.to_string().contains("range_max_m"), "{err}");
        let err = ScanSettings {
            elevation_min_deg: -80.0,
            ..Default::default()
        }
        .validate()
        .unwrap_err();
        assert!(err.to_string().contains("elevation"), "{err}");
    }
}
