//! ScanToGeometry: a cylinder fit and its inliers become a finite pipe. The radius snaps to the
//! nearest catalogue size within a tolerance (then the axis is re-fitted with that radius
//! fixed), and the exact start and end come from the inliers' extent along the axis.

use crate::cylinder::{refine, CylinderFit, RansacParams};
use crate::model::Pipe;
use bimscan_bim::rules::Catalogue;
use nalgebra::{Point3, Vector3};
use serde::{Deserialize, Serialize};

/// ScanToGeometry parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GeometryParams {
    /// Catalogue: a file path, or a name in `bim/rules/` (`catalogue_<name>.yaml`); empty = none.
    pub catalogue: String,
    /// Snap when |r_fit - r_catalogue| <= max(snap_abs, snap_rel * r).
    pub snap_abs: f64,
    /// Relative snap tolerance.
    pub snap_rel: f64,
    /// Re-fit the axis with the catalogue radius fixed after snapping.
    pub refit_snapped: bool,
    /// Pipes shorter than this are dropped (m).
    pub min_length: f64,
    /// Pipes shorter than this many diameters are dropped (fittings, valves, flanges).
    pub min_length_diameters: f64,
    /// Fraction of inliers ignored at each end of the axial extent (stray points).
    pub end_trim: f64,
}

impl Default for GeometryParams {
    fn default() -> Self {
        Self {
            catalogue: "asme_b36_10".into(),
            snap_abs: 0.0025,
            snap_rel: 0.05,
            refit_snapped: true,
            min_length: 0.15,
            min_length_diameters: 1.5,
            end_trim: 0.002,
        }
    }
}

/// One pipe from a fit. `points`/`normals` are the arrays the fit's inlier indices refer to.
/// Returns None when the pipe is too short.
pub fn pipe_from_fit(
    fit: &CylinderFit,
    points: &[Point3<f64>],
    normals: &[Vector3<f64>],
    catalogue: Option<&Catalogue>,
    ransac: &RansacParams,
    p: &GeometryParams,
) -> Option<Pipe> {
    let mut fit = fit.clone();
    let mut nominal = None;
    if let Some(cat) = catalogue {
        if let Some((size, diff)) = cat.nearest(fit.cylinder.radius) {
            let r_cat = size.outside_diameter_mm / 2000.0;
            if diff.abs() <= p.snap_abs.max(p.snap_rel * r_cat) {
                nominal = Some(size.name.clone());
                if p.refit_snapped {
                    let rp = RansacParams {
                        fixed_radius: Some(r_cat),
                        min_inliers: 5,
                        ..ransac.clone()
                    };
                    let sub_pts: Vec<Point3<f64>> =
                        fit.inliers.iter().map(|&i| points[i]).collect();
                    let sub_nrm: Vec<Vector3<f64>> =
                        fit.inliers.iter().map(|&i| normals[i]).collect();
                    if let Some(re) = refine(
                        &sub_pts,
                        &sub_nrm,
                        crate::model::Cylinder {
                            radius: r_cat,
                            ..fit.cylinder
                        },
                        &rp,
                    ) {
                        fit = CylinderFit {
                            inliers: re.inliers.iter().map(|&k| fit.inliers[k]).collect(),
                            ..re
                        };
                    } else {
                        fit.cylinder.radius = r_cat;
                    }
                } else {
                    fit.cylinder.radius = r_cat;
                }
            }
        }
    }
    let cyl = fit.cylinder;
    let mut ts: Vec<f64> = fit.inliers.iter().map(|&i| cyl.axial(&points[i])).collect();
    if ts.is_empty() {
        return None;
    }
    ts.sort_by(f64::total_cmp);
    let trim = ((ts.len() as f64) * p.end_trim).floor() as usize;
    let (lo, hi) = (ts[trim], ts[ts.len() - 1 - trim]);
    let length = hi - lo;
    if length < p.min_length.max(p.min_length_diameters * 2.0 * cyl.radius) {
        return None;
    }
    let rms = (fit
        .inliers
        .iter()
        .map(|&i| cyl.surface_distance(&points[i]).powi(2))
        .sum::<f64>()
        / fit.inliers.len() as f64)
        .sqrt();
    Some(Pipe {
        id: 0,
        start: cyl.at(lo).coords.into(),
        end: cyl.at(hi).coords.into(),
        radius: cyl.radius,
        nominal,
        inliers: fit.inliers.len(),
        rms_mm: rms * 1000.0,
        bim_type: None,
    })
}
