//! The map_builder node's algorithm, usable without DDS: IFC model -> per-storey occupancy
//! maps (Nav2 YAML + PGM, PNG preview) and `bim.json`.
//!
//! Output layout of [`write_storey`]: `DIR/<NN>_<slug>/map.yaml`, `map.pgm`, `map.png`,
//! `bim.json`, where `NN` is the storey index in elevation order and `slug` the storey name
//! with every run of characters outside `[A-Za-z0-9_.-]` replaced by `_` (at most 40
//! characters; `unnamed` / `storey` when empty), exactly as the reference maps are named.

use std::path::{Path, PathBuf};
use std::time::Instant;

use bimscan_bim::export::{bim_json, BimJson};
use bimscan_bim::{ElementKind, Model};
use bimscan_maps::grid::raster::{
    grid_for_extent, rasterize_band, BandInput, BandRaster, RasterError, Triangle, DEFAULT_MARGIN_M,
};
use bimscan_maps::grid::{nav2, preview, GridGeometry, OccupancyGrid};
use serde::{Deserialize, Serialize};

/// Whether doors leave their passage free or block it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum DoorMode {
    /// Door passages are free (default).
    #[default]
    Open,
    /// Door footprints are occupied; rooms separate.
    Closed,
}

impl std::str::FromStr for DoorMode {
    type Err = MapBuildError;
    fn from_str(s: &str) -> Result<Self, Self::Err> {
        match s {
            "open" => Ok(DoorMode::Open),
            "closed" => Ok(DoorMode::Closed),
            other => Err(MapBuildError::Parameter {
                name: "doors",
                reason: format!("'{other}' is not open|closed"),
            }),
        }
    }
}

/// Map parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapParams {
    /// Cell size, metres (default 0.05).
    pub resolution: f64,
    /// Band above the storey elevation, metres (default [0.2, 1.8]).
    pub band: [f64; 2],
    /// Door treatment (default open).
    pub doors: DoorMode,
    /// Element kinds that occupy cells (default walls, curtain walls, columns and their parts).
    pub occupying: Vec<ElementKind>,
    /// Margin around the model extent, metres (default 1.0).
    pub margin: f64,
}

impl Default for MapParams {
    fn default() -> Self {
        Self {
            resolution: 0.05,
            band: [0.2, 1.8],
            doors: DoorMode::Open,
            occupying: ElementKind::DEFAULT_OCCUPYING.to_vec(),
            margin: DEFAULT_MARGIN_M,
        }
    }
}

impl MapParams {
    /// Checks the parameters.
    pub fn validate(&self) -> Result<(), MapBuildError> {
        let bad = |name, reason: String| Err(MapBuildError::Parameter { name, reason });
        if !(self.resolution.is_finite() && self.resolution >= 0.001 && self.resolution <= 10.0) {
            return bad(
                "resolution",
                format!("{} m is outside [0.001, 10]", self.resolution),
            );
        }
        if !(self.band.iter().all(|v| v.is_finite()) && self.band[0] < self.band[1]) {
            return bad(
                "band",
                format!("{:?} must be finite with lower < upper", self.band),
            );
        }
        if !(self.margin.is_finite() && self.margin >= 0.0) {
            return bad("margin", format!("{} must be finite and >= 0", self.margin));
        }
        Ok(())
    }
}

/// Errors building maps.
#[derive(Debug, thiserror::Error)]
pub enum MapBuildError {
    /// A parameter is out of range.
    #[error("invalid parameter {name}: {reason}")]
    Parameter {
        /// Parameter name.
        name: &'static str,
        /// Why.
        reason: String,
    },
    /// The storey selector matches nothing.
    #[error("no storey '{0}' (storeys: {1})")]
    NoSuchStorey(String, String),
    /// The model has no geometry to map.
    #[error("model has no meshed walls, columns, doors, windows or spaces to map")]
    NoGeometry,
    /// Rasterization failed.
    #[error(transparent)]
    Raster(#[from] RasterError),
    /// Writing failed.
    #[error("cannot write {path}: {reason}")]
    Write {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
}

/// Which storeys to map.
#[derive(Debug, Clone, PartialEq, Eq)]
pub enum StoreySelection {
    /// Every storey.
    All,
    /// By exact name, or index in elevation order.
    One(String),
}

/// One storey's map with its companions.
#[derive(Debug, Clone)]
pub struct StoreyMap {
    /// Storey index in elevation order.
    pub index: usize,
    /// Folder name `<NN>_<slug>`.
    pub dir_name: String,
    /// The raster (grid plus layers).
    pub raster: BandRaster,
    /// The storey's bim.json.
    pub bim: BimJson,
    /// Parameters used.
    pub params: MapParams,
}

/// The triangle soups of a model, grouped for rasterization (built once per model).
pub struct ModelSoups {
    occupying: Vec<Vec<Triangle>>,
    doors: Vec<Vec<Triangle>>,
    windows: Vec<Vec<Triangle>>,
    /// The grid shared by every storey.
    pub geometry: GridGeometry,
}

impl ModelSoups {
    /// Groups the model's meshes and computes the common grid (extent over occupying
    /// elements, doors, windows and spaces, as the reference).
    pub fn new(model: &Model, params: &MapParams) -> Result<Self, MapBuildError> {
        params.validate()?;
        let soup = |m: &bimscan_bim::TriMesh| m.triangle_soup().collect::<Vec<Triangle>>();
        let occupying: Vec<Vec<Triangle>> = model
            .meshes(&params.occupying)
            .map(|e| soup(&e.mesh))
            .collect();
        let mut doors = Vec::new();
        for d in model.doors() {
            let e = &model.elements()[d.element];
            let opening = d
                .opening
                .and_then(|o| model.element_by_step_id(o))
                .filter(|o| !o.mesh.is_empty());
            if !e.mesh.is_empty() {
                doors.push(soup(&e.mesh));
            } else if let Some(o) = opening {
                doors.push(soup(&o.mesh));
            }
        }
        let windows: Vec<Vec<Triangle>> = model
            .meshes(&[ElementKind::Window])
            .map(|e| soup(&e.mesh))
            .collect();
        let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
        let extent_kinds: Vec<ElementKind> = params
            .occupying
            .iter()
            .copied()
            .chain([ElementKind::Door, ElementKind::Window, ElementKind::Space])
            .collect();
        for e in model.meshes(&extent_kinds) {
            if let Some((a, b)) = e.mesh.bounds() {
                for k in 0..2 {
                    lo[k] = lo[k].min(a[k]);
                    hi[k] = hi[k].max(b[k]);
                }
            }
        }
        if !(lo[0].is_finite() && hi[0].is_finite()) {
            return Err(MapBuildError::NoGeometry);
        }
        let geometry = grid_for_extent(lo, hi, params.resolution, params.margin)?;
        Ok(Self {
            occupying,
            doors,
            windows,
            geometry,
        })
    }
}

/// Folder name of a storey: `<NN>_<slug>`.
pub fn storey_dir_name(index: usize, name: &str) -> String {
    let name = if name.is_empty() { "unnamed" } else { name };
    let mut slug = String::new();
    let mut in_run = false;
    for ch in name.chars() {
        if ch.is_ascii_alphanumeric() || matches!(ch, '_' | '.' | '-') {
            slug.push(ch);
            in_run = false;
        } else if !in_run {
            slug.push('_');
            in_run = true;
        }
    }
    let slug: String = slug.trim_matches('_').chars().take(40).collect();
    format!(
        "{index:02}_{}",
        if slug.is_empty() { "storey" } else { &slug }
    )
}

/// Maps one storey.
pub fn build_storey(
    model: &Model,
    soups: &ModelSoups,
    index: usize,
    params: &MapParams,
) -> Result<StoreyMap, MapBuildError> {
    let storey = &model.storeys()[index];
    let input = BandInput {
        geometry: soups.geometry,
        band: [
            storey.elevation + params.band[0],
            storey.elevation + params.band[1],
        ],
        occupying: soups.occupying.iter().map(|v| v.as_slice()).collect(),
        doors: soups.doors.iter().map(|v| v.as_slice()).collect(),
        windows: soups.windows.iter().map(|v| v.as_slice()).collect(),
        doors_closed: params.doors == DoorMode::Closed,
    };
    let raster = rasterize_band(&input)?;
    Ok(StoreyMap {
        index,
        dir_name: storey_dir_name(index, &storey.name),
        raster,
        bim: bim_json(model, index, params.band),
        params: params.clone(),
    })
}

/// Resolves a storey selection to indices.
pub fn select_storeys(
    model: &Model,
    selection: &StoreySelection,
) -> Result<Vec<usize>, MapBuildError> {
    match selection {
        StoreySelection::All => Ok((0..model.storeys().len()).collect()),
        StoreySelection::One(s) => model.find_storey(s).map(|i| vec![i]).ok_or_else(|| {
            let names: Vec<String> = model
                .storeys()
                .iter()
                .enumerate()
                .map(|(i, s)| format!("{i}:{}", s.name))
                .collect();
            MapBuildError::NoSuchStorey(s.clone(), names.join(", "))
        }),
    }
}

/// Maps the selected storeys (in parallel).
pub fn build_maps(
    model: &Model,
    selection: &StoreySelection,
    params: &MapParams,
) -> Result<Vec<StoreyMap>, MapBuildError> {
    use rayon::prelude::*;
    let soups = ModelSoups::new(model, params)?;
    let indices = select_storeys(model, selection)?;
    indices
        .par_iter()
        .map(|&i| build_storey(model, &soups, i, params))
        .collect()
}

/// Writes `map.yaml` (+ metadata comments), `map.pgm`, `map.png` and `bim.json` into `dir`.
pub fn write_storey(map: &StoreyMap, model: &Model, dir: &Path) -> Result<(), MapBuildError> {
    let werr = |path: &Path, e: &dyn std::fmt::Display| MapBuildError::Write {
        path: path.to_path_buf(),
        reason: e.to_string(),
    };
    std::fs::create_dir_all(dir).map_err(|e| werr(dir, &e))?;
    let yaml = dir.join("map.yaml");
    nav2::write_map(&map.raster.grid, &yaml).map_err(|e| werr(&yaml, &e))?;
    let s = &model.storeys()[map.index];
    let info = model.info();
    let meta = format!(
        "# storey: {}\n# storey_index: {}\n# storey_global_id: {}\n# storey_elevation_m: {}\n# band_above_storey_m: [{}, {}]\n# band_world_z_m: [{}, {}]\n# doors: {}\n# enclosure_leak: {}\n# source_model: {}\n# source_sha256: {}\n# generator: bimscan map (centre rule, origin floor((min - margin)/res)*res)\n",
        s.name.replace('\n', " "),
        map.index,
        s.global_id,
        s.elevation,
        map.params.band[0],
        map.params.band[1],
        map.bim.storey.band_world_z[0],
        map.bim.storey.band_world_z[1],
        if map.params.doors == DoorMode::Closed { "closed" } else { "open" },
        map.raster.enclosure_leak,
        info.file_name,
        info.sha256,
    );
    let mut text = std::fs::read_to_string(&yaml).map_err(|e| werr(&yaml, &e))?;
    text.push_str(&meta);
    std::fs::write(&yaml, text).map_err(|e| werr(&yaml, &e))?;
    let png = dir.join("map.png");
    preview::write_png(&map.raster.grid, &png).map_err(|e| werr(&png, &e))?;
    let json = dir.join("bim.json");
    let body = serde_json::to_string_pretty(&map.bim).map_err(|e| werr(&json, &e))?;
    std::fs::write(&json, body).map_err(|e| werr(&json, &e))?;
    Ok(())
}

/// Summary of a build for printing.
#[derive(Debug, Clone, Serialize)]
pub struct BuildSummary {
    /// Elements read.
    pub elements: usize,
    /// Elements with a mesh.
    pub meshed: usize,
    /// Warnings by kind.
    pub warnings: usize,
    /// Seconds reading the model.
    pub read_s: f64,
    /// Seconds rasterizing.
    pub raster_s: f64,
}

/// Opens a model and maps it; returns the model, maps, warnings and timings.
pub fn open_and_build(
    path: &Path,
    selection: &StoreySelection,
    params: &MapParams,
) -> anyhow::Result<(
    Model,
    Vec<StoreyMap>,
    Vec<bimscan_bim::Warning>,
    BuildSummary,
)> {
    let t0 = Instant::now();
    let (model, warnings) = Model::open(path)?;
    let read_s = t0.elapsed().as_secs_f64();
    let t1 = Instant::now();
    let maps = build_maps(&model, selection, params)?;
    let summary = BuildSummary {
        elements: model.elements().len(),
        meshed: model
            .elements()
            .iter()
            .filter(|e| !e.mesh.is_empty())
            .count(),
        warnings: warnings.len(),
        read_s,
        raster_s: t1.elapsed().as_secs_f64(),
    };
    Ok((model, maps, warnings, summary))
}

/// The storey mapped when none is named: the lowest one with walls (else the first).
pub fn default_storey(maps: &[StoreyMap]) -> Option<usize> {
    maps.iter()
        .position(|m| !m.bim.walls.is_empty())
        .or((!maps.is_empty()).then_some(0))
}

/// Reads `path` and maps one storey: `storey` names it (name or index in elevation order),
/// "" picks the [`default_storey`]. Returns the map and the reader's warnings.
pub fn map_one_storey(
    path: &Path,
    storey: &str,
    params: &MapParams,
) -> anyhow::Result<(StoreyMap, Vec<bimscan_bim::Warning>)> {
    use anyhow::Context;
    let (model, warnings) =
        Model::open(path).with_context(|| format!("reading {}", path.display()))?;
    let selection = if storey.is_empty() {
        StoreySelection::All
    } else {
        StoreySelection::One(storey.to_string())
    };
    let mut maps = build_maps(&model, &selection, params)?;
    let pick = if storey.is_empty() {
        default_storey(&maps)
    } else {
        Some(0)
    };
    match pick {
        Some(i) => Ok((maps.swap_remove(i), warnings)),
        None => anyhow::bail!("{}: the model has no storey", path.display()),
    }
}

pub mod params;
pub mod ros;

/// Converts a grid to the row-major i8 cells of nav_msgs/OccupancyGrid (same layout).
pub fn occupancy_cells(grid: &OccupancyGrid) -> &[i8] {
    &grid.data
}
