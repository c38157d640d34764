//! The FARO station workflow of bimscan, usable without DDS.
//!
//! A station scan takes minutes: [`run_station`] triggers it on a [`ScannerDriver`], follows
//! its progress (phase and percent, as the `bimscan_msgs/ScanStation` action feedback reports
//! them), honours cancel and a deadline, and persists the cloud in a scan store
//! ([`bimscan_formats::scan_store::ScanStore`]) before the result is announced. [`SimulatedFaro`] ray casts a `bimscan_sim` scene (the IFC model plus
//! whatever the BIM does not know) with the S70's angular grid, range limits, blind cone and
//! range noise (`bimscan_sim::scanner::faro`), so the whole graph runs without hardware.

pub mod driver;
pub mod ros;
pub mod workflow;

pub use driver::SimulatedFaro;
pub use workflow::{
    run_station, DriverStatus, Progress, ScanError, ScanPhase, ScannerDriver, StationRequest,
    WorkflowOptions,
};

/// Pose of the scanner origin in `map` for a robot at (`x`, `y`, `yaw`) and a scanner whose
/// optical centre is `mount_height_m` above the floor (the S70 on the Ridgeback's mid mount).
pub fn scanner_pose(x: f64, y: f64, yaw: f64, mount_height_m: f64) -> nalgebra::Isometry3<f64> {
    let mut pose = bimscan_core::pose::planar(x, y, yaw);
    pose.translation.z = mount_height_m;
    pose
}
