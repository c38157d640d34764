//! One inspection from files to files, shared by the CLI (`bimscan walls`) and the node's
//! `~/inspect_walls` service: read the cloud and the design IFC, inspect, write `walls.json`,
//! the wireframe, heat maps, `report.html` and (with a model) `asbuilt.ifc`.

use std::path::{Path, PathBuf};

use bimscan_core::params::Assignment;
use bimscan_core::pose::rigid_from_row_major;
use nalgebra::{Isometry3, Translation3, Vector3};

use crate::matching::DesignFace;
use crate::{asbuilt_corrections, inspect, output, InspectParams, Inspection};

/// What can go wrong in a file-to-file inspection; every message names the file or the
/// parameter at fault.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The cloud file cannot be read.
    #[error("reading cloud {path}: {source}")]
    Cloud {
        /// The file.
        path: PathBuf,
        /// Why.
        source: bimscan_maps::cloud::CloudError,
    },
    /// The IFC file cannot be read.
    #[error("reading IFC {path}: {message}")]
    Bim {
        /// The file.
        path: PathBuf,
        /// Why.
        message: String,
    },
    /// The storey named does not exist.
    #[error("storey '{name}' not in {path} (storeys: {known})")]
    Storey {
        /// The name asked for.
        name: String,
        /// The model.
        path: PathBuf,
        /// Storey names of the model.
        known: String,
    },
    /// A `key=value` parameter or the frame transform is wrong.
    #[error("{0}")]
    Request(String),
    /// The inspection itself failed.
    #[error(transparent)]
    Inspect(#[from] crate::Error),
    /// Writing the results failed.
    #[error("writing into {path}: {message}")]
    Write {
        /// The directory or file.
        path: PathBuf,
        /// Why.
        message: String,
    },
}

/// A file-to-file inspection request.
#[derive(Debug, Clone)]
pub struct RunRequest {
    /// The room cloud (any format `bimscan_maps::cloud::io::read_cloud` reads).
    pub cloud: PathBuf,
    /// The design model; without one nothing is matched and no `asbuilt.ifc` is written.
    pub bim: Option<PathBuf>,
    /// Storey name or index whose walls are matched; all storeys when `None`.
    pub storey: Option<String>,
    /// Cloud file frame to map (BIM) frame.
    pub scan_to_map: Isometry3<f64>,
    /// `key=value` parameter overrides (see [`InspectParams::KEYS`]).
    pub params: Vec<String>,
    /// Output directory (created).
    pub out_dir: PathBuf,
}

/// What a run produced.
#[derive(Debug, Clone)]
pub struct RunOutput {
    /// The inspection (geometry in the cloud frame as loaded, see `origin_shift`).
    pub inspection: Inspection,
    /// The design faces matched against.
    pub faces: Vec<DesignFace>,
    /// Parameters used.
    pub params: InspectParams,
    /// Points in the cloud.
    pub points: usize,
    /// Offset the reader subtracted from the file coordinates (f32 precision); reported
    /// geometry is file coordinates minus this.
    pub origin_shift: [f64; 3],
    /// Files written (walls.json first).
    pub written: Vec<PathBuf>,
    /// `report.html`.
    pub report: PathBuf,
    /// `walls.json`.
    pub walls_json: PathBuf,
    /// `asbuilt.ifc`, when a model was given.
    pub asbuilt: Option<PathBuf>,
    /// Walls the as-built writer could not move, with the reason.
    pub asbuilt_skipped: Vec<(String, String)>,
    /// Warnings worth showing (IFC reader warnings, dropped points).
    pub warnings: Vec<String>,
}

/// Applies `key:=value` (or `key=value`) assignments, parsed by [`bimscan_core::params`],
/// onto the defaults.
pub fn parse_params(pairs: &[String]) -> Result<InspectParams, RunError> {
    let mut params = InspectParams::default();
    for a in Assignment::parse_all(pairs).map_err(|e| RunError::Request(e.to_string()))? {
        params
            .set(&a.name, &a.value)
            .map_err(|e| RunError::Request(e.to_string()))?;
    }
    Ok(params)
}

/// The request's frame transform from 16 row-major numbers of a 4x4 matrix
/// ([`bimscan_core::pose::rigid_from_row_major`]: scaling, mirroring and a projective last
/// row are refused).
pub fn frame_transform(m: &[f64]) -> Result<Isometry3<f64>, RunError> {
    rigid_from_row_major(m).map_err(|e| RunError::Request(format!("frame transform: {e}")))
}

/// Runs one inspection from files to files.
pub fn run(req: &RunRequest) -> Result<RunOutput, RunError> {
    let params = parse_params(&req.params)?;
    let mut warnings = Vec::new();
    let (mut cloud, report) =
        bimscan_maps::cloud::io::read_cloud(&req.cloud).map_err(|source| RunError::Cloud {
            path: req.cloud.clone(),
            source,
        })?;
    if report.non_finite_dropped > 0 {
        warnings.push(format!(
            "dropped {} non-finite points",
            report.non_finite_dropped
        ));
    }
    cloud.drop_non_finite();
    // The reader may shift large coordinates for f32; the transform applies to file
    // coordinates = loaded + shift.
    let shift = Vector3::from(report.origin_shift);
    let scan_to_map = if shift.norm() > 0.0 {
        warnings.push(format!(
            "cloud coordinates are file coordinates minus {:?}",
            report.origin_shift
        ));
        req.scan_to_map * Translation3::from(shift)
    } else {
        req.scan_to_map
    };

    let (faces, design_text) = match &req.bim {
        Some(path) => {
            let bim_err = |message: String| RunError::Bim {
                path: path.clone(),
                message,
            };
            let text = std::fs::read_to_string(path).map_err(|e| bim_err(e.to_string()))?;
            let name = path.file_name().map_or_else(
                || "model.ifc".to_string(),
                |n| n.to_string_lossy().into_owned(),
            );
            let (model, w) = bimscan_bim::Model::from_bytes(text.as_bytes(), &name)
                .map_err(|e| bim_err(e.to_string()))?;
            warnings.extend(w.iter().take(5).map(|w| format!("IFC: {w}")));
            let storey = match &req.storey {
                Some(s) => Some(model.find_storey(s).ok_or_else(|| {
                    RunError::Storey {
                        name: s.clone(),
                        path: path.clone(),
                        known: model
                            .storeys()
                            .iter()
                            .map(|s| s.name.as_str())
                            .collect::<Vec<_>>()
                            .join(", "),
                    }
                })?),
                None => None,
            };
            let faces = DesignFace::from_model(&model, storey);
            if faces.is_empty() {
                warnings.push(format!(
                    "{} has no wall faces to match: every wall stays unmatched",
                    path.display()
                ));
            }
            (faces, Some(text))
        }
        None => (Vec::new(), None),
    };

    let inspection = inspect(&cloud, &faces, &scan_to_map, &params)?;
    let write_err = |path: &Path, e: &dyn std::fmt::Display| RunError::Write {
        path: path.to_path_buf(),
        message: e.to_string(),
    };
    let written = output::write_all(
        &req.out_dir,
        &inspection,
        &req.cloud.display().to_string(),
        params.flatness.tolerance_mm,
    )
    .map_err(|e| write_err(&req.out_dir, &e))?;
    let (mut asbuilt, mut asbuilt_skipped) = (None, Vec::new());
    if let Some(text) = design_text {
        let corrections = asbuilt_corrections(&inspection, &faces);
        let (out, rep) = bimscan_bim::asbuilt::correct_walls(&text, &corrections)
            .map_err(|e| write_err(Path::new("asbuilt.ifc"), &e))?;
        let p = req.out_dir.join("asbuilt.ifc");
        std::fs::write(&p, out).map_err(|e| write_err(&p, &e))?;
        asbuilt = Some(p);
        asbuilt_skipped = rep.skipped;
    }
    Ok(RunOutput {
        faces,
        params,
        points: cloud.len(),
        origin_shift: report.origin_shift,
        report: req.out_dir.join("report.html"),
        walls_json: req.out_dir.join("walls.json"),
        written,
        asbuilt,
        asbuilt_skipped,
        warnings,
        inspection,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn transforms_and_parameters_are_checked() {
        let mut m = [0.0; 16];
        for i in 0..4 {
            m[i * 5] = 1.0;
        }
        m[3] = 2.5;
        let t = frame_transform(&m).unwrap();
        assert!((t.translation.vector.x - 2.5).abs() < 1e-12);
        m[0] = 2.0;
        assert!(frame_transform(&m)
            .unwrap_err()
            .to_string()
            .contains("not a rotation"));
        assert!(frame_transform(&m[..12]).is_err());
        let e = parse_params(&["voxle=0.02".into()])
            .unwrap_err()
            .to_string();
        assert!(e.contains("voxle") && e.contains("known parameters"), "{e}");
        assert!(parse_params(&["tolerance_mm".into()]).is_err());
        let p = parse_params(&["tolerance_mm=3".into()]).unwrap();
        assert_eq!(p.flatness.tolerance_mm, 3.0);
    }
}
