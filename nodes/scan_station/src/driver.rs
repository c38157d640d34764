//! [`SimulatedFaro`]: a FARO Focus S70 stand-in that ray casts a scene and keeps the
//! scanner's timing, so the whole station workflow runs without hardware.

use std::sync::atomic::Ordering;
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;

use bimscan_maps::cloud::PointCloud;
use bimscan_sim::scanner::faro::simulate_scan;
use bimscan_sim::scanner::{NoiseModel, ScanError as SimulationError, ScanProgress, Scene};

use crate::workflow::{
    DriverStatus, Progress, ScanError, ScanPhase, ScannerDriver, StationRequest,
};

/// Share of the paced duration spent levelling before the laser starts.
const LEVELLING_SHARE: f64 = 0.05;
/// Share spent transferring after the laser (and colour) finished.
const TRANSFER_SHARE: f64 = 0.05;

struct Running {
    started: Instant,
    paced_s: f64,
    color: bool,
    progress: Arc<ScanProgress>,
    columns: usize,
    worker: Option<JoinHandle<Result<PointCloud, SimulationError>>>,
    result: Option<PointCloud>,
}

/// A simulated scanner over a [`Scene`].
pub struct SimulatedFaro {
    scene: Arc<Scene>,
    noise: NoiseModel,
    seed: u64,
    time_scale: f64,
    running: Option<Running>,
}

impl SimulatedFaro {
    /// A scanner over `scene`. `time_scale` paces the scan: 1.0 takes as long as the real
    /// S70 would (minutes), 0.0 returns as soon as the ray casting is done.
    pub fn new(scene: Arc<Scene>, noise: NoiseModel, seed: u64, time_scale: f64) -> Self {
        Self {
            scene,
            noise,
            seed,
            time_scale: time_scale.max(0.0),
            running: None,
        }
    }

    fn driver_error(&self, message: impl Into<String>) -> ScanError {
        ScanError::Driver {
            driver: self.name().to_string(),
            message: message.into(),
        }
    }
}

impl ScannerDriver for SimulatedFaro {
    fn name(&self) -> &str {
        "simulated-faro-s70"
    }

    fn start(&mut self, request: &StationRequest) -> Result<(), ScanError> {
        if self.running.is_some() {
            return Err(self.driver_error("a scan is already running"));
        }
        request.settings.validate()?;
        let progress = Arc::new(ScanProgress::default());
        let scene = Arc::clone(&self.scene);
        let (pose, settings, noise) = (request.scanner_pose, request.settings.clone(), self.noise);
        // Each station gets its own noise stream.
        let seed = self.seed
            ^ request
                .station_id
                .bytes()
                .fold(0u64, |h, b| h.wrapping_mul(131).wrapping_add(b.into()));
        let worker_progress = Arc::clone(&progress);
        let worker = std::thread::Builder::new()
            .name(format!("scan-{}", request.station_id))
            .spawn(move || simulate_scan(&scene, &pose, &settings, noise, seed, &worker_progress))
            .map_err(|e| self.driver_error(format!("cannot start scan thread: {e}")))?;
        self.running = Some(Running {
            started: Instant::now(),
            paced_s: request.settings.estimated_seconds() * self.time_scale,
            color: request.settings.color,
            progress,
            columns: request.settings.columns(),
            worker: Some(worker),
            result: None,
        });
        Ok(())
    }

    fn poll(&mut self) -> Result<DriverStatus, ScanError> {
        let Some(run) = self.running.as_mut() else {
            return Err(self.driver_error("poll without a running scan"));
        };
        if run.worker.as_ref().is_some_and(|w| w.is_finished()) {
            let worker = run.worker.take().expect("checked above");
            match worker.join() {
                Ok(Ok(cloud)) => run.result = Some(cloud),
                Ok(Err(e)) => {
                    self.running = None;
                    return Err(self.driver_error(e.to_string()));
                }
                Err(_) => {
                    self.running = None;
                    return Err(self.driver_error("scan thread panicked"));
                }
            }
        }
        let computed =
            run.progress.columns_done.load(Ordering::Relaxed) as f64 / run.columns.max(1) as f64;
        let paced = if run.paced_s > 0.0 {
            run.started.elapsed().as_secs_f64() / run.paced_s
        } else {
            1.0
        };
        // The scan is as far as the slower of the ray caster and the scanner's clock.
        let fraction = computed.min(paced).clamp(0.0, 1.0);
        if run.result.is_some() && paced >= 1.0 {
            let cloud = run.result.take().expect("checked above");
            self.running = None;
            return Ok(DriverStatus::Finished(cloud));
        }
        let laser_end = if run.color {
            0.75
        } else {
            1.0 - TRANSFER_SHARE
        };
        let phase = if fraction < LEVELLING_SHARE {
            ScanPhase::Levelling
        } else if fraction < laser_end {
            ScanPhase::Scanning
        } else if run.color && fraction < 1.0 - TRANSFER_SHARE {
            ScanPhase::Imaging
        } else {
            ScanPhase::Transferring
        };
        Ok(DriverStatus::Running(Progress {
            phase,
            percent: (fraction * 98.0) as f32,
        }))
    }

    fn cancel(&mut self) {
        if let Some(run) = self.running.take() {
            run.progress.cancel.store(true, Ordering::Relaxed);
            if let Some(worker) = run.worker {
                let _ = worker.join();
            }
        }
    }
}
