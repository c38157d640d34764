//! The station workflow: trigger, follow progress, fetch and persist the result.
//!
//! A FARO station scan takes minutes, so the workflow is a poll loop over a
//! [`ScannerDriver`] with a deadline and a cancel flag; the action server of the node and
//! the offline tools run the same [`run_station`]. Drivers: [`crate::SimulatedFaro`] here; a
//! real S70 driver talks to FARO's SCENE API / LS SDK (Windows COM) through a bridge and
//! implements the same trait.

use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use bimscan_maps::cloud::PointCloud;
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use bimscan_formats::scan_store::{
    validate_station_id, ScanSettings, ScanStore, SettingsError, StationRecord, StoreError,
};

/// Phase of a station scan, as reported in the action feedback.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ScanPhase {
    /// Settings sent to the scanner.
    Configuring,
    /// Compensator levelling and mirror spin-up.
    Levelling,
    /// Laser measurement.
    Scanning,
    /// Colour images.
    Imaging,
    /// Moving the scan off the scanner.
    Transferring,
    /// Writing the station cloud to the scan store.
    Saving,
    /// Finished and persisted.
    Done,
}

impl ScanPhase {
    /// The lower-case name used in feedback messages.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Configuring => "configuring",
            Self::Levelling => "levelling",
            Self::Scanning => "scanning",
            Self::Imaging => "imaging",
            Self::Transferring => "transferring",
            Self::Saving => "saving",
            Self::Done => "done",
        }
    }
}

/// One progress report: phase and overall percent (0..=100).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Progress {
    /// Current phase.
    pub phase: ScanPhase,
    /// Overall completion in percent.
    pub percent: f32,
}

/// What a driver says when polled.
#[derive(Debug)]
pub enum DriverStatus {
    /// Still working.
    Running(Progress),
    /// Finished: the station cloud in the scanner frame.
    Finished(PointCloud),
}

/// Why a station scan failed.
#[derive(Debug, thiserror::Error)]
pub enum ScanError {
    /// The settings were refused before anything started.
    #[error(transparent)]
    Settings(#[from] SettingsError),
    /// The scanner reported a failure.
    #[error("scanner {driver}: {message}")]
    Driver {
        /// Driver name.
        driver: String,
        /// What it said.
        message: String,
    },
    /// The scan did not finish in time.
    #[error("station {station} did not finish within {seconds:.0} s (last: {last:?})")]
    Timeout {
        /// Station id.
        station: String,
        /// The deadline.
        seconds: f64,
        /// Last progress seen.
        last: Option<Progress>,
    },
    /// Cancelled by the caller (action cancel, Ctrl-C).
    #[error("station {0} cancelled")]
    Cancelled(String),
    /// The result could not be persisted.
    #[error(transparent)]
    Store(#[from] StoreError),
}

/// The request for one station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct StationRequest {
    /// Station id from the plan (also the file name stem in the store).
    pub station_id: String,
    /// Scanner pose in `map` (scanner frame → map), from the robot's localization and the
    /// mount transform.
    pub scanner_pose: Isometry3<f64>,
    /// Scan settings.
    pub settings: ScanSettings,
}

/// A scanner the workflow can drive.
pub trait ScannerDriver: Send {
    /// A short name for logs and errors.
    fn name(&self) -> &str;
    /// Starts a scan; returns once the scanner has accepted it.
    fn start(&mut self, request: &StationRequest) -> Result<(), ScanError>;
    /// Reports progress, or the cloud once the scan is complete.
    fn poll(&mut self) -> Result<DriverStatus, ScanError>;
    /// Asks the scanner to stop the running scan.
    fn cancel(&mut self);
}

/// How [`run_station`] paces itself.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct WorkflowOptions {
    /// Time between polls.
    pub poll_period: Duration,
    /// Deadline as a multiple of the settings' estimated duration (plus one minute).
    pub timeout_factor: f64,
}

impl Default for WorkflowOptions {
    fn default() -> Self {
        Self {
            poll_period: Duration::from_millis(200),
            timeout_factor: 3.0,
        }
    }
}

/// A scan phase shorter than the poll period passes unseen by any poll; a client following
/// the feedback still gets each laser phase the scanner went through before `next`, once, at
/// the last percent reported.
fn report_skipped_phases(
    last: Option<Progress>,
    next: ScanPhase,
    on_progress: &mut impl FnMut(Progress),
) {
    let (seen, percent) = last.map_or((ScanPhase::Configuring, 0.0), |p| (p.phase, p.percent));
    for phase in [ScanPhase::Levelling, ScanPhase::Scanning] {
        if seen < phase && phase < next {
            on_progress(Progress { phase, percent });
        }
    }
}

/// Runs one station: validates, starts, polls until done (reporting progress), persists the
/// cloud in `store` before returning its record. A cancel or timeout stops the scanner.
pub fn run_station(
    driver: &mut dyn ScannerDriver,
    request: &StationRequest,
    store: &ScanStore,
    options: WorkflowOptions,
    cancel: &AtomicBool,
    mut on_progress: impl FnMut(Progress),
) -> Result<StationRecord, ScanError> {
    request.settings.validate()?;
    validate_station_id(&request.station_id)?;
    let deadline_s = request.settings.estimated_seconds() * options.timeout_factor + 60.0;
    let started = Instant::now();
    let started_wall = std::time::SystemTime::now();
    on_progress(Progress {
        phase: ScanPhase::Configuring,
        percent: 0.0,
    });
    driver.start(request)?;
    let mut last = None;
    let cloud = loop {
        if cancel.load(Ordering::Relaxed) {
            driver.cancel();
            return Err(ScanError::Cancelled(request.station_id.clone()));
        }
        if started.elapsed().as_secs_f64() > deadline_s {
            driver.cancel();
            return Err(ScanError::Timeout {
                station: request.station_id.clone(),
                seconds: deadline_s,
                last,
            });
        }
        match driver.poll()? {
            DriverStatus::Running(p) => {
                if last != Some(p) {
                    report_skipped_phases(last, p.phase, &mut on_progress);
                    on_progress(p);
                    last = Some(p);
                }
                std::thread::sleep(options.poll_period);
            }
            DriverStatus::Finished(cloud) => {
                report_skipped_phases(last, ScanPhase::Imaging, &mut on_progress);
                break cloud;
            }
        }
    };
    on_progress(Progress {
        phase: ScanPhase::Saving,
        percent: 99.0,
    });
    let record = store.save(
        &request.station_id,
        &request.scanner_pose,
        &request.settings,
        &cloud,
        started_wall,
        driver.name(),
    )?;
    on_progress(Progress {
        phase: ScanPhase::Done,
        percent: 100.0,
    });
    Ok(record)
}
