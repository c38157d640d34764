//! `builtin_interfaces` Time/Duration <-> nanoseconds and seconds.

use crate::builtin_interfaces::{Duration, Time};
use crate::std_msgs::Header;

const NS: i64 = 1_000_000_000;

/// Splits nanoseconds into (sec, nanosec) with `0 <= nanosec < 1e9` (ROS convention, also
/// for negative values). Saturates outside the `i32` seconds range.
fn split(ns: i64) -> (i32, u32) {
    let sec = ns
        .div_euclid(NS)
        .clamp(i64::from(i32::MIN), i64::from(i32::MAX));
    (sec as i32, ns.rem_euclid(NS) as u32)
}

impl Time {
    /// From nanoseconds since the epoch.
    pub fn from_nanos(ns: i64) -> Self {
        let (sec, nanosec) = split(ns);
        Self { sec, nanosec }
    }
    /// Nanoseconds since the epoch.
    pub fn to_nanos(&self) -> i64 {
        i64::from(self.sec) * NS + i64::from(self.nanosec)
    }
    /// From seconds since the epoch.
    pub fn from_secs_f64(s: f64) -> Self {
        Self::from_nanos((s * 1e9).round() as i64)
    }
    /// Seconds since the epoch.
    pub fn to_secs_f64(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
    /// The current wall-clock time.
    pub fn now() -> Self {
        let d = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .unwrap_or_default();
        Self::from_nanos(i64::try_from(d.as_nanos()).unwrap_or(i64::MAX))
    }
}

impl Duration {
    /// From nanoseconds.
    pub fn from_nanos(ns: i64) -> Self {
        let (sec, nanosec) = split(ns);
        Self { sec, nanosec }
    }
    /// Nanoseconds.
    pub fn to_nanos(&self) -> i64 {
        i64::from(self.sec) * NS + i64::from(self.nanosec)
    }
    /// From seconds.
    pub fn from_secs_f64(s: f64) -> Self {
        Self::from_nanos((s * 1e9).round() as i64)
    }
    /// Seconds.
    pub fn to_secs_f64(&self) -> f64 {
        f64::from(self.sec) + f64::from(self.nanosec) * 1e-9
    }
}

impl Header {
    /// A header in `frame_id` stamped `(sec, nanosec)`.
    pub fn stamped(frame_id: &str, (sec, nanosec): (i32, u32)) -> Self {
        Self {
            stamp: Time { sec, nanosec },
            frame_id: frame_id.to_string(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn negative_and_positive_nanos_round_trip() {
        for ns in [
            0,
            1,
            999_999_999,
            1_000_000_000,
            -1,
            -1_500_000_000,
            1_700_000_000_123_456_789,
        ] {
            let t = Time::from_nanos(ns);
            assert!(t.nanosec < 1_000_000_000);
            assert_eq!(t.to_nanos(), ns);
            assert_eq!(Duration::from_nanos(ns).to_nanos(), ns);
        }
        assert_eq!(
            Time::from_nanos(-1),
            Time {
                sec: -1,
                nanosec: 999_999_999
            }
        );
        assert_eq!(Time::from_secs_f64(1.5).to_nanos(), 1_500_000_000);
    }
}
