//! Scans and transforms in, gate verdicts out: the part of the node and of
//! `bimscan obstacles` that does not depend on where the messages come from.
//!
//! Scans wait until TF covers their stamp (transforms often arrive after the scan), or until
//! messages `max_wait_s` newer than the scan have been seen; then they are placed by a lookup
//! `map_frame ← laser frame` at the scan stamp and gated.

use std::collections::VecDeque;

use bimscan_core::tf::{ns_from_secs, StampedTransform, TfBuffer, TfConfig};
use nalgebra::Isometry3;
use serde::{Deserialize, Serialize};

use crate::mapper::{GateResult, ObstacleMapper, Scan};
use crate::MapperError;

/// A scan that owns its ranges (what arrives from DDS or a bag).
#[derive(Debug, Clone, PartialEq)]
pub struct OwnedScan {
    /// Header stamp (s).
    pub stamp: f64,
    /// Header frame.
    pub frame_id: String,
    /// First beam angle (rad).
    pub angle_min: f32,
    /// Beam spacing (rad).
    pub angle_increment: f32,
    /// Shortest valid range (m).
    pub range_min: f32,
    /// Longest valid range (m).
    pub range_max: f32,
    /// Ranges (m).
    pub ranges: Vec<f32>,
}

impl OwnedScan {
    /// Borrowed view for [`ObstacleMapper::process`].
    pub fn view(&self) -> Scan<'_> {
        Scan {
            stamp: self.stamp,
            angle_min: self.angle_min,
            angle_increment: self.angle_increment,
            range_min: self.range_min,
            range_max: self.range_max,
            ranges: &self.ranges,
        }
    }
}

/// What happened to one scan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Outcome {
    /// Gated (and integrated when accepted).
    Gated(GateResult),
    /// Could not be gated: no laser pose at its stamp, or bad metadata.
    Skipped {
        /// Header stamp (s).
        stamp: f64,
        /// Why.
        reason: String,
    },
}

impl Outcome {
    /// The scan's stamp.
    pub fn stamp(&self) -> f64 {
        match self {
            Outcome::Gated(g) => g.stamp,
            Outcome::Skipped { stamp, .. } => *stamp,
        }
    }
}

/// The mapper fed by scans and TF in arrival order.
#[derive(Debug)]
pub struct ScanPipeline {
    /// The mapper.
    pub mapper: ObstacleMapper,
    /// The TF tree.
    pub tf: TfBuffer,
    pending: VecDeque<OwnedScan>,
    newest: f64,
    /// How long (s of message time) a scan waits for TF covering its stamp.
    pub max_wait_s: f64,
}

impl ScanPipeline {
    /// A pipeline around `mapper`; TF keeps `cache_s` of history and holds samples up to
    /// `extrapolation_s` beyond their range.
    pub fn new(
        mapper: ObstacleMapper,
        cache_s: f64,
        extrapolation_s: f64,
        max_wait_s: f64,
    ) -> Self {
        Self {
            mapper,
            tf: TfBuffer::new(TfConfig {
                cache_time_s: cache_s,
                extrapolation_limit_s: extrapolation_s,
                ..TfConfig::default()
            }),
            pending: VecDeque::new(),
            newest: f64::NEG_INFINITY,
            max_wait_s,
        }
    }

    /// Adds a transform; returns the scans that became ready.
    pub fn add_transform(
        &mut self,
        parent: &str,
        child: &str,
        stamp: f64,
        t: Isometry3<f64>,
        is_static: bool,
    ) -> Result<Vec<Outcome>, MapperError> {
        self.tf.insert(
            StampedTransform {
                parent: parent.into(),
                child: child.into(),
                stamp_ns: ns_from_secs(stamp),
                transform: t,
            },
            is_static,
        )?;
        if !is_static {
            self.newest = self.newest.max(stamp);
        }
        Ok(self.drain(false))
    }

    /// Adds a scan; returns the scans that became ready.
    pub fn add_scan(&mut self, scan: OwnedScan) -> Vec<Outcome> {
        self.newest = self.newest.max(scan.stamp);
        self.pending.push_back(scan);
        self.drain(false)
    }

    /// Gates everything still waiting (end of a bag).
    pub fn flush(&mut self) -> Vec<Outcome> {
        self.drain(true)
    }

    /// Scans waiting for TF.
    pub fn pending(&self) -> usize {
        self.pending.len()
    }

    fn laser_frame<'a>(&'a self, scan: &'a OwnedScan) -> &'a str {
        let p = &self.mapper.params().laser_frame;
        if p.is_empty() {
            scan.frame_id.trim_start_matches('/')
        } else {
            p
        }
    }

    fn drain(&mut self, all: bool) -> Vec<Outcome> {
        let mut out = Vec::new();
        while let Some(scan) = self.pending.front() {
            let map_frame = self.mapper.params().map_frame.clone();
            let laser = self.laser_frame(scan).to_string();
            let stamp_ns = ns_from_secs(scan.stamp);
            let covered = self
                .tf
                .latest_common_time(&map_frame, &laser)
                .is_some_and(|t| t >= stamp_ns);
            let timed_out = self.newest > scan.stamp + self.max_wait_s;
            if !(covered || timed_out || all) {
                break;
            }
            let scan = self.pending.pop_front().expect("front exists");
            out.push(match self.tf.lookup(&map_frame, &laser, stamp_ns) {
                Err(e) => Outcome::Skipped {
                    stamp: scan.stamp,
                    reason: e.to_string(),
                },
                Ok(pose) => match self.mapper.process(&scan.view(), &pose) {
                    Ok(g) => Outcome::Gated(g),
                    Err(e) => Outcome::Skipped {
                        stamp: scan.stamp,
                        reason: e.to_string(),
                    },
                },
            });
        }
        out
    }
}

/// `gate.csv`: header `stamp,ratio,accepted`, one row per scan; a scan that could not be
/// placed (no TF at its stamp) has ratio `nan` and accepted 0.
pub fn gate_csv(outcomes: &[Outcome]) -> String {
    let mut s = String::from("stamp,ratio,accepted\n");
    for o in outcomes {
        match o {
            Outcome::Gated(g) => s.push_str(&format!(
                "{:.9},{:.6},{}\n",
                g.stamp,
                g.ratio,
                u8::from(g.accepted)
            )),
            Outcome::Skipped { stamp, .. } => s.push_str(&format!("{stamp:.9},nan,0\n")),
        }
    }
    s
}
