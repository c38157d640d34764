//! Merging station clouds into one site cloud, starting from the station poses.
//!
//! Stations are registered in scan order, each against everything already placed (the
//! first station stays at its pose: the robot's localization on the BIM map fixes the
//! frame), then one refinement round aligns every station against all the others so the
//! error of early stations is not frozen in. Registration runs on voxel-downsampled copies
//! with normals; the full clouds are then transformed and concatenated, optionally thinned
//! to one point per voxel where stations overlap.

use bimscan_formats::merge_report::StationAlignment;
use bimscan_maps::cloud::normals::{estimate_normals, NormalParams};
use bimscan_maps::cloud::voxel::{voxel_downsample, VoxelParams};
use bimscan_maps::cloud::{KnnIndex, PointCloud};
use nalgebra::{Isometry3, Point3, Vector3};
use serde::{Deserialize, Serialize};

use crate::icp::{align, IcpParams, IcpResult, TargetSurface};

/// Why a merge failed.
#[derive(Debug, thiserror::Error)]
pub enum MergeError {
    /// Nothing to merge.
    #[error("no station clouds to merge")]
    NoStations,
    /// A parameter outside its sensible range.
    #[error("merge parameter {name} = {value} is invalid: {reason}")]
    BadParameter {
        /// Parameter name.
        name: &'static str,
        /// Its value, printed.
        value: String,
        /// What is accepted.
        reason: &'static str,
    },
    /// A point-cloud stage failed.
    #[error("station {station}: {message}")]
    Cloud {
        /// Station id.
        station: String,
        /// What failed.
        message: String,
    },
}

/// One station to merge: its cloud in the scanner frame and its prior pose in `map`.
#[derive(Debug, Clone)]
pub struct StationCloud {
    /// Station id.
    pub id: String,
    /// Points in the scanner frame.
    pub cloud: PointCloud,
    /// Scanner frame → map, from the robot's localization.
    pub prior: Isometry3<f64>,
}

/// Parameters of [`merge_stations`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct MergeParams {
    /// Voxel size of the registration copies (metres).
    pub registration_voxel_m: f64,
    /// Neighbours for the registration normals.
    pub normal_k: usize,
    /// ICP correspondence distances, coarse to fine (metres).
    pub schedule: Vec<f64>,
    /// Refinement rounds after the sequential pass.
    pub refinement_rounds: usize,
    /// A station needs at least this share of its points near earlier stations to be moved.
    pub min_overlap: f64,
    /// A correction larger than this (metres) is refused and the prior kept.
    pub max_correction_m: f64,
    /// A correction larger than this (degrees) is refused and the prior kept.
    pub max_correction_deg: f64,
    /// Voxel size of the merged output (0 keeps every point).
    pub output_voxel_m: f64,
}

impl Default for MergeParams {
    fn default() -> Self {
        Self {
            registration_voxel_m: 0.05,
            normal_k: 16,
            schedule: vec![0.5, 0.2, 0.08, 0.03],
            refinement_rounds: 1,
            min_overlap: 0.1,
            // The prior is the robot's localization on the BIM map, good to a few cm and
            // tenths of a degree; a larger "correction" is ICP sliding along a corridor or
            // locking onto the wrong wall in a low-overlap station, not a better pose.
            max_correction_m: 0.15,
            max_correction_deg: 3.0,
            output_voxel_m: 0.0,
        }
    }
}

impl MergeParams {
    /// Checks the values.
    pub fn validate(&self) -> Result<(), MergeError> {
        let bad = |name, value: String, reason| {
            Err(MergeError::BadParameter {
                name,
                value,
                reason,
            })
        };
        if !(self.registration_voxel_m.is_finite()
            && (0.001..=1.0).contains(&self.registration_voxel_m))
        {
            return bad(
                "registration_voxel_m",
                self.registration_voxel_m.to_string(),
                "must be 0.001..=1 m",
            );
        }
        if !(3..=200).contains(&self.normal_k) {
            return bad("normal_k", self.normal_k.to_string(), "must be 3..=200");
        }
        if self.schedule.is_empty()
            || self
                .schedule
                .iter()
                .any(|d| !(d.is_finite() && *d > 0.0 && *d <= 10.0))
        {
            return bad(
                "schedule",
                format!("{:?}", self.schedule),
                "must be distances in (0, 10] m",
            );
        }
        if !(self.max_correction_m.is_finite() && (0.0..=10.0).contains(&self.max_correction_m)) {
            return bad(
                "max_correction_m",
                self.max_correction_m.to_string(),
                "must be 0..=10 m",
            );
        }
        if !(self.max_correction_deg.is_finite()
            && (0.0..=180.0).contains(&self.max_correction_deg))
        {
            return bad(
                "max_correction_deg",
                self.max_correction_deg.to_string(),
                "must be 0..=180 degrees",
            );
        }
        if !(0.0..=1.0).contains(&self.min_overlap) {
            return bad("min_overlap", self.min_overlap.to_string(), "must be 0..=1");
        }
        if !(self.output_voxel_m.is_finite() && self.output_voxel_m >= 0.0) {
            return bad(
                "output_voxel_m",
                self.output_voxel_m.to_string(),
                "must be >= 0",
            );
        }
        Ok(())
    }
}

/// The merged site cloud and how each station was placed.
#[derive(Debug, Clone)]
pub struct MergeResult {
    /// All stations in `map`.
    pub cloud: PointCloud,
    /// Per station, in input order.
    pub stations: Vec<StationAlignment>,
}

/// Registration copy of a station: downsampled points with normals, in the scanner frame.
struct RegCloud {
    points: Vec<Point3<f64>>,
    normals: Vec<Vector3<f64>>,
}

/// Target made of the registration copies of placed stations, in `map`.
struct PlacedTarget {
    index: KnnIndex,
    points: Vec<Point3<f64>>,
    normals: Vec<Vector3<f64>>,
}

impl TargetSurface for PlacedTarget {
    fn nearest(&self, p: &Point3<f64>, max_dist: f64) -> Option<(Point3<f64>, Vector3<f64>)> {
        let q = Point3::new(p.x as f32, p.y as f32, p.z as f32);
        let hit = self.index.nearest_one(&q)?;
        let i = hit.index as usize;
        ((self.points[i] - p).norm() <= max_dist).then(|| (self.points[i], self.normals[i]))
    }
}

fn registration_copy(station: &StationCloud, params: &MergeParams) -> Result<RegCloud, MergeError> {
    let err = |e: &dyn std::fmt::Display| MergeError::Cloud {
        station: station.id.clone(),
        message: e.to_string(),
    };
    let voxel = VoxelParams {
        size: Some(params.registration_voxel_m as f32),
        ..Default::default()
    };
    let down = voxel_downsample(&station.cloud, &voxel)
        .map_err(|e| err(&e))?
        .cloud;
    let index = KnnIndex::build(&down.points).map_err(|e| err(&e))?;
    let normals = estimate_normals(
        &down.points,
        &index,
        &NormalParams {
            k: params.normal_k,
            // Points are in the scanner's frame: orient every normal towards the scanner,
            // so that ICP can tell the two faces of a wall apart.
            viewpoint: Some(Point3::origin()),
            ..Default::default()
        },
    )
    .map_err(|e| err(&e))?;
    let mut points = Vec::with_capacity(down.len());
    let mut ns = Vec::with_capacity(down.len());
    for (p, n) in down.points.iter().zip(normals.normals.iter()) {
        if n.iter().all(|c| c.is_finite()) {
            points.push(p.cast::<f64>());
            ns.push(n.cast::<f64>());
        }
    }
    Ok(RegCloud {
        points,
        normals: ns,
    })
}

fn build_target(
    regs: &[RegCloud],
    poses: &[Isometry3<f64>],
    members: impl Iterator<Item = usize>,
) -> Result<PlacedTarget, MergeError> {
    let mut points = Vec::new();
    let mut normals = Vec::new();
    for i in members {
        for (p, n) in regs[i].points.iter().zip(&regs[i].normals) {
            points.push(poses[i] * p);
            normals.push(poses[i].rotation * n);
        }
    }
    let f32_points: Vec<Point3<f32>> = points.iter().map(|p| p.cast::<f32>()).collect();
    let index = KnnIndex::build(&f32_points).map_err(|e| MergeError::Cloud {
        station: "placed stations".into(),
        message: e.to_string(),
    })?;
    Ok(PlacedTarget {
        index,
        points,
        normals,
    })
}

fn judge(
    result: &IcpResult,
    prior: &Isometry3<f64>,
    params: &MergeParams,
) -> (bool, Option<String>) {
    let delta = result.pose * prior.inverse();
    let (dt, dr) = (
        delta.translation.vector.norm(),
        delta.rotation.angle().to_degrees(),
    );
    if result.overlap < params.min_overlap {
        return (
            false,
            Some(format!(
                "overlap {:.1} % below min_overlap",
                result.overlap * 100.0
            )),
        );
    }
    if dt > params.max_correction_m || dr > params.max_correction_deg {
        return (
            false,
            Some(format!(
                "correction {dt:.3} m / {dr:.2} deg exceeds the limits"
            )),
        );
    }
    (true, None)
}

/// Merges station clouds: register in order against the placed ones, refine, concatenate.
pub fn merge_stations(
    stations: &[StationCloud],
    params: &MergeParams,
) -> Result<MergeResult, MergeError> {
    params.validate()?;
    if stations.is_empty() {
        return Err(MergeError::NoStations);
    }
    let regs: Vec<RegCloud> = stations
        .iter()
        .map(|s| registration_copy(s, params))
        .collect::<Result<_, _>>()?;
    let priors: Vec<Isometry3<f64>> = stations.iter().map(|s| s.prior).collect();
    let mut poses = priors.clone();
    let mut outcome: Vec<(IcpResult, bool, Option<String>)> = Vec::with_capacity(stations.len());
    let icp = IcpParams {
        schedule: params.schedule.clone(),
        ..Default::default()
    };
    outcome.push((
        IcpResult {
            pose: poses[0],
            inliers: 0,
            overlap: 1.0,
            rms: 0.0,
            iterations: 0,
            conditioning: 1.0,
        },
        true,
        Some("reference station".into()),
    ));
    for i in 1..stations.len() {
        let target = build_target(&regs, &poses, 0..i)?;
        let r = align(&regs[i].points, &regs[i].normals, &target, &poses[i], &icp);
        let (ok, note) = judge(&r, &priors[i], params);
        if ok {
            poses[i] = r.pose;
        }
        outcome.push((r, ok, note));
    }
    for _ in 0..params.refinement_rounds {
        for i in 1..stations.len() {
            let target = build_target(&regs, &poses, (0..stations.len()).filter(|&j| j != i))?;
            let r = align(&regs[i].points, &regs[i].normals, &target, &poses[i], &icp);
            // A refused refinement keeps the sequential pass's pose and its verdict.
            let (ok, _) = judge(&r, &priors[i], params);
            if ok {
                poses[i] = r.pose;
                outcome[i] = (r, true, None);
            }
        }
    }
    let total: usize = stations.iter().map(|s| s.cloud.len()).sum();
    let keep_intensity = stations.iter().all(|s| s.cloud.intensity.is_some());
    let mut merged = PointCloud {
        points: Vec::with_capacity(total),
        intensity: keep_intensity.then(|| Vec::with_capacity(total)),
        rgb: None,
    };
    for (s, pose) in stations.iter().zip(&poses) {
        let pose32: Isometry3<f32> = pose.cast();
        merged
            .points
            .extend(s.cloud.points.iter().map(|p| pose32 * p));
        if let (Some(dst), Some(src)) = (merged.intensity.as_mut(), s.cloud.intensity.as_ref()) {
            dst.extend_from_slice(src);
        }
    }
    if params.output_voxel_m > 0.0 {
        let voxel = VoxelParams {
            size: Some(params.output_voxel_m as f32),
            ..Default::default()
        };
        merged = voxel_downsample(&merged, &voxel)
            .map_err(|e| MergeError::Cloud {
                station: "merged".into(),
                message: e.to_string(),
            })?
            .cloud;
    }
    let stations_out = stations
        .iter()
        .zip(poses.iter().zip(&priors))
        .zip(outcome)
        .map(|((s, (pose, prior)), (r, accepted, note))| {
            let delta = pose * prior.inverse();
            StationAlignment {
                id: s.id.clone(),
                pose: *pose,
                correction_m: delta.translation.vector.norm(),
                correction_deg: delta.rotation.angle().to_degrees(),
                overlap: r.overlap,
                rms_mm: r.rms * 1000.0,
                accepted,
                note,
            }
        })
        .collect();
    Ok(MergeResult {
        cloud: merged,
        stations: stations_out,
    })
}
