//! Every shared IFC model against the IfcOpenShell reference rasters
//! (`shared/data/ifc/reference/`, made by `shared/tools/ifc_reference.py`).
//!
//! Metrics as `shared/tools/compare_maps.py`: IoU of occupied cells over the union of both
//! extents, sampled at reference cell centres; precision / recall with a ±1-cell tolerance.
//! The same numbers are cross-checked against compare_maps.py itself.

use std::path::{Path, PathBuf};
use std::process::Command;

use bimscan_bim::Model;
use bimscan_map_builder::{build_maps, write_storey, MapParams, StoreySelection};
use bimscan_maps::grid::nav2::read_map;
use bimscan_maps::grid::OccupancyGrid;

fn data_dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/ifc")
}

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn python() -> PathBuf {
    std::env::var_os("BIMSCAN_PYTHON")
        .map(PathBuf::from)
        .unwrap_or_else(|| repo_root().join(".venv/bin/python"))
}

/// Metrics of a candidate against a reference, computed like compare_maps.py.
#[derive(Debug, Clone, Copy)]
struct Scores {
    iou: f64,
    precision: f64,
    recall: f64,
    ref_occupied: usize,
    cand_occupied: usize,
}

fn occupied_at(grid: &OccupancyGrid, x: f64, y: f64) -> bool {
    grid.geometry
        .cell_of(x, y)
        .is_some_and(|(c, r)| grid.is_occupied(c, r))
}

fn score(reference: &OccupancyGrid, candidate: &OccupancyGrid) -> Scores {
    let (r, c) = (reference.geometry, candidate.geometry);
    let res = r.resolution;
    let x0 = r.origin[0].min(c.origin[0]);
    let y0 = r.origin[1].min(c.origin[1]);
    let x1 = (r.origin[0] + r.width as f64 * res).max(c.origin[0] + c.width as f64 * c.resolution);
    let y1 =
        (r.origin[1] + r.height as f64 * res).max(c.origin[1] + c.height as f64 * c.resolution);
    let nx = ((x1 - x0) / res).round() as usize;
    let ny = ((y1 - y0) / res).round() as usize;
    let mut rg = vec![false; nx * ny];
    let mut cg = vec![false; nx * ny];
    for j in 0..ny {
        for i in 0..nx {
            let (x, y) = (x0 + (i as f64 + 0.5) * res, y0 + (j as f64 + 0.5) * res);
            rg[j * nx + i] = occupied_at(reference, x, y);
            cg[j * nx + i] = occupied_at(candidate, x, y);
        }
    }
    let near = |m: &[bool], i: usize, j: usize| {
        (j.saturating_sub(1)..=(j + 1).min(ny - 1))
            .any(|jj| (i.saturating_sub(1)..=(i + 1).min(nx - 1)).any(|ii| m[jj * nx + ii]))
    };
    let (mut inter, mut union, mut tp_c, mut tp_r) = (0, 0, 0, 0);
    for j in 0..ny {
        for i in 0..nx {
            let k = j * nx + i;
            inter += (rg[k] && cg[k]) as usize;
            union += (rg[k] || cg[k]) as usize;
            if cg[k] && near(&rg, i, j) {
                tp_c += 1;
            }
            if rg[k] && near(&cg, i, j) {
                tp_r += 1;
            }
        }
    }
    let rn = rg.iter().filter(|v| **v).count();
    let cn = cg.iter().filter(|v| **v).count();
    Scores {
        iou: if union > 0 {
            inter as f64 / union as f64
        } else {
            1.0
        },
        precision: tp_c as f64 / cn.max(1) as f64,
        recall: tp_r as f64 / rn.max(1) as f64,
        ref_occupied: rn,
        cand_occupied: cn,
    }
}

fn compare_maps_py(reference: &Path, candidate: &Path) -> serde_json::Value {
    let py = python();
    let out = Command::new(&py)
        .arg(repo_root().join("../shared/tools/compare_maps.py"))
        .arg(reference)
        .arg(candidate)
        .output()
        .unwrap_or_else(|e| {
            panic!(
                "python peer missing: cannot run {} ({e}); set BIMSCAN_PYTHON or create .venv",
                py.display()
            )
        });
    assert!(
        out.status.success(),
        "compare_maps.py failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("compare_maps.py prints JSON")
}

/// Models with reference rasters: (file stem).
fn reference_models() -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(data_dir().join("reference"))
        .expect("shared reference data")
        .filter_map(|e| e.ok())
        .filter(|e| e.path().join("reference.json").exists())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn every_storey_with_walls_matches_the_reference() {
    let params = MapParams::default();
    let tmp = tempfile::tempdir().unwrap();
    let mut report = Vec::new();
    let mut failures = Vec::new();
    let mut checked = 0;
    for stem in reference_models() {
        let ref_dir = data_dir().join("reference").join(&stem);
        let reference: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(ref_dir.join("reference.json")).unwrap())
                .unwrap();
        let ref_storeys = reference["storeys"].as_array().cloned().unwrap_or_default();
        let (model, _warnings) = match Model::open(&data_dir().join(format!("{stem}.ifc"))) {
            Ok(m) => m,
            Err(e) => {
                failures.push(format!("{stem}: cannot open: {e}"));
                continue;
            }
        };
        if ref_storeys.is_empty() {
            assert!(
                model.storeys().is_empty(),
                "{stem}: reference has no storeys, we found some"
            );
            continue;
        }
        let any_walls = ref_storeys
            .iter()
            .any(|s| s["stats"]["occupied_cells"].as_u64().unwrap_or(0) > 0);
        let maps = match build_maps(&model, &StoreySelection::All, &params) {
            Ok(m) => m,
            Err(bimscan_map_builder::MapBuildError::NoGeometry) if !any_walls => continue, // e.g. a lone pipe fitting
            Err(e) => {
                failures.push(format!("{stem}: build failed: {e}"));
                continue;
            }
        };
        assert_eq!(maps.len(), ref_storeys.len(), "{stem}: storey count");
        for (m, rs) in maps.iter().zip(&ref_storeys) {
            let file_stem = rs["file_stem"].as_str().unwrap();
            assert_eq!(
                m.dir_name, file_stem,
                "{stem}: storey folder name follows the reference naming"
            );
            let occupied = rs["stats"]["occupied_cells"].as_u64().unwrap_or(0);
            if occupied == 0 {
                continue; // no walls in the band: nothing to compare
            }
            let ref_yaml = ref_dir.join(format!("{file_stem}.yaml"));
            let reference_grid = read_map(&ref_yaml).unwrap();
            let s = score(&reference_grid, &m.raster.grid);
            let line = format!(
                "{stem}/{file_stem}: IoU {:.4} P±1 {:.4} R±1 {:.4} (ref {} / ours {} cells)",
                s.iou, s.precision, s.recall, s.ref_occupied, s.cand_occupied
            );
            report.push(line.clone());
            if s.iou < 0.95 || s.precision < 0.99 || s.recall < 0.99 {
                failures.push(line);
            }
            // Cross-check the Rust metric with the scorer script on the written map.
            let out = tmp.path().join(&stem).join(&m.dir_name);
            write_storey(m, &model, &out).unwrap();
            let py = compare_maps_py(&ref_yaml, &out.join("map.yaml"));
            let py_iou = py["iou"].as_f64().unwrap();
            assert!(
                (py_iou - s.iou).abs() < 1e-3,
                "{stem}/{file_stem}: Rust IoU {} vs compare_maps.py {}",
                s.iou,
                py_iou
            );
            assert_eq!(
                py["ref_occupied"].as_u64().unwrap() as usize,
                s.ref_occupied
            );
            assert_eq!(
                py["cand_occupied"].as_u64().unwrap() as usize,
                s.cand_occupied
            );
            checked += 1;
        }
    }
    eprintln!("{}", report.join("\n"));
    assert!(checked >= 15, "only {checked} storeys compared");
    assert!(
        failures.is_empty(),
        "storeys below IoU 0.95 / P,R 0.99:\n{}",
        failures.join("\n")
    );
}
