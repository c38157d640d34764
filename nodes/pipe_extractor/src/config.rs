//! Pipelines as data: a YAML file names the components in order with their parameters
//! (seed paper Table 3, requirements R1-R6). Any parameter can be overridden with
//! `component.key:=value` or `component.key=value` (nested keys with more dots; the
//! assignment syntax of [`bimscan_core::params`]); unknown components or keys are errors.

use crate::cylinder::RansacParams;
use crate::elbows::ElbowParams;
use crate::error::{PipeError, Result};
use crate::geometry::GeometryParams;
use crate::merge::MergeParams;
use crate::stages::{FilterParams, SegmentationParams};
use bimscan_core::params::Assignment;
use bimscan_maps::cloud::normals::NormalParams;
use bimscan_maps::cloud::tiles::TileParams;
use bimscan_maps::cloud::voxel::VoxelParams;
use serde::{Deserialize, Serialize};
use serde_yaml::Value;
use std::path::{Path, PathBuf};

/// The components in data-flow order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Component {
    /// C1: project name, description, units, frame.
    ProjectSetup,
    /// C2: reading the cloud.
    Input,
    /// C3: grid tiling.
    Tiling,
    /// C4: voxel LoD.
    Lod,
    /// C5: filtering.
    Filtering,
    /// Normals and curvature.
    Normals,
    /// C6 stage 1: region growing.
    Segmentation,
    /// C6 stage 2: cylinder RANSAC per segment.
    Cylinders,
    /// C7: ScanToGeometry.
    ScanToGeometry,
    /// MergeGeometry.
    MergeGeometry,
    /// Elbows from pipe ends.
    Elbows,
    /// C8: GeometryToBIM (rules, IFC).
    GeometryToBim,
}

impl Component {
    /// All components in order.
    pub const ALL: [Component; 12] = [
        Component::ProjectSetup,
        Component::Input,
        Component::Tiling,
        Component::Lod,
        Component::Filtering,
        Component::Normals,
        Component::Segmentation,
        Component::Cylinders,
        Component::ScanToGeometry,
        Component::MergeGeometry,
        Component::Elbows,
        Component::GeometryToBim,
    ];

    /// The snake_case name used in pipeline files and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Component::ProjectSetup => "project_setup",
            Component::Input => "input",
            Component::Tiling => "tiling",
            Component::Lod => "lod",
            Component::Filtering => "filtering",
            Component::Normals => "normals",
            Component::Segmentation => "segmentation",
            Component::Cylinders => "cylinders",
            Component::ScanToGeometry => "scan_to_geometry",
            Component::MergeGeometry => "merge_geometry",
            Component::Elbows => "elbows",
            Component::GeometryToBim => "geometry_to_bim",
        }
    }

    /// Parses a component name.
    pub fn parse(s: &str) -> Result<Self> {
        Self::ALL
            .into_iter()
            .find(|c| c.name() == s)
            .ok_or_else(|| {
                PipeError::param(
                    "component",
                    s,
                    &format!("unknown; one of {}", Self::ALL.map(|c| c.name()).join(", ")),
                )
            })
    }
}

/// C1 parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct ProjectSetup {
    /// Project name (IfcProject.Name).
    pub name: String,
    /// Description.
    pub description: String,
    /// Length unit of the cloud: `metre` or `millimetre` (scaled to metres on input).
    pub units: String,
    /// Frame id written into `pipes.json`.
    pub frame: String,
}

impl Default for ProjectSetup {
    fn default() -> Self {
        Self {
            name: "bimscan pipes".into(),
            description: String::new(),
            units: "metre".into(),
            frame: "map".into(),
        }
    }
}

/// C8 parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct BimParams {
    /// Rule file: a path, or a name in `bim/rules/` (`pipes_<name>.yaml`).
    pub rules: String,
    /// Wall thickness for pipes whose size has none in the catalogue, as a fraction of the
    /// outside radius.
    pub wall_fraction: f64,
    /// Bend radius used in IFC when it was not measured, in outside diameters.
    pub default_bend_diameters: f64,
}

impl Default for BimParams {
    fn default() -> Self {
        Self {
            rules: "default".into(),
            wall_fraction: 0.1,
            default_bend_diameters: 1.5,
        }
    }
}

/// A parsed pipeline: every component's typed parameters, `None` when the pipeline omits it.
#[derive(Debug, Clone, PartialEq)]
pub struct Pipeline {
    /// Pipeline name.
    pub name: String,
    /// What it is for.
    pub description: String,
    /// C1.
    pub project: ProjectSetup,
    /// C3.
    pub tiling: Option<TileParams>,
    /// C4.
    pub lod: Option<VoxelParams>,
    /// C5.
    pub filtering: Option<FilterParams>,
    /// Normals.
    pub normals: NormalParams,
    /// C6 stage 1.
    pub segmentation: SegmentationParams,
    /// C6 stage 2.
    pub cylinders: RansacParams,
    /// C7.
    pub geometry: GeometryParams,
    /// Merge (None: skipped).
    pub merge: Option<MergeParams>,
    /// Elbows (None: skipped).
    pub elbows: Option<ElbowParams>,
    /// C8.
    pub bim: BimParams,
}

/// The raw document: name, description and the ordered component list, kept as YAML so
/// overrides can be applied before typing.
#[derive(Debug, Clone, PartialEq)]
pub struct PipelineDoc {
    /// Name.
    pub name: String,
    /// Description.
    pub description: String,
    /// `(component, params)` in file order.
    pub components: Vec<(Component, Value)>,
    /// Where it came from.
    pub source: PathBuf,
}

fn bad(path: &Path, why: impl Into<String>) -> PipeError {
    PipeError::BadPipeline {
        path: path.to_owned(),
        why: why.into(),
    }
}

impl PipelineDoc {
    /// Parses pipeline YAML text; `source` labels errors.
    pub fn parse(text: &str, source: &Path) -> Result<Self> {
        let v: Value =
            serde_yaml::from_str(text).map_err(|e| bad(source, format!("not valid YAML: {e}")))?;
        let map = v.as_mapping().ok_or_else(|| {
            bad(
                source,
                "top level must be a mapping with name, description, components",
            )
        })?;
        for k in map.keys() {
            let k = k.as_str().unwrap_or("?");
            if !["name", "description", "components"].contains(&k) {
                return Err(bad(source, format!("unknown top-level key {k:?}")));
            }
        }
        let name = map
            .get("name")
            .and_then(Value::as_str)
            .ok_or_else(|| bad(source, "missing name"))?
            .to_string();
        let description = map
            .get("description")
            .and_then(Value::as_str)
            .unwrap_or("")
            .to_string();
        let list = map
            .get("components")
            .and_then(Value::as_sequence)
            .ok_or_else(|| bad(source, "missing components list"))?;
        let mut components: Vec<(Component, Value)> = Vec::new();
        for item in list {
            let (c, params) = match item {
                Value::String(s) => (s.clone(), Value::Mapping(Default::default())),
                Value::Mapping(m) if m.len() == 1 => {
                    let (k, v) = m.iter().next().expect("one entry");
                    let k = k
                        .as_str()
                        .ok_or_else(|| bad(source, "component names must be strings"))?
                        .to_string();
                    (
                        k,
                        if v.is_null() {
                            Value::Mapping(Default::default())
                        } else {
                            v.clone()
                        },
                    )
                }
                _ => return Err(bad(source, "each component is `name` or `name: {params}`")),
            };
            let comp = Component::parse(&c).map_err(|_| {
                bad(
                    source,
                    format!(
                        "unknown component {c:?}; known: {}",
                        Component::ALL.map(|c| c.name()).join(", ")
                    ),
                )
            })?;
            if let Some((last, _)) = components.last() {
                if *last >= comp {
                    return Err(bad(
                        source,
                        format!(
                            "component {} must come after {} (data flows {})",
                            last.name(),
                            comp.name(),
                            Component::ALL.map(|c| c.name()).join(" -> ")
                        ),
                    ));
                }
            }
            components.push((comp, params));
        }
        Ok(Self {
            name,
            description,
            components,
            source: source.to_owned(),
        })
    }

    /// Reads a pipeline file.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| PipeError::io(path, e))?;
        Self::parse(&text, path)
    }

    /// Applies `component.key[.key...]:=value` (or `=value`), the one override syntax of
    /// [`bimscan_core::params`]: the value is read as YAML (numbers, booleans, strings, lists
    /// `[1,2,3]`; a mapping `{k: 8}` sets each of its keys). A component not in the pipeline is
    /// added at its place in the flow.
    pub fn apply_override(&mut self, assignment: &str) -> Result<()> {
        let assignments = Assignment::parse(assignment)
            .map_err(|e| PipeError::param(assignment, "", &e.to_string()))?;
        for a in assignments {
            self.assign(&a.name, a.value.to_yaml())?;
        }
        Ok(())
    }

    /// Sets `component.key[.key...]` to `value`.
    fn assign(&mut self, name: &str, value: Value) -> Result<()> {
        let mut parts = name.split('.');
        let comp = Component::parse(parts.next().unwrap_or(""))?;
        let keys: Vec<&str> = parts.collect();
        if keys.is_empty() || keys.iter().any(|k| k.is_empty()) {
            return Err(PipeError::param(
                name,
                format!("{value:?}"),
                "name a parameter: component.key=value",
            ));
        }
        let pos = match self.components.iter().position(|(c, _)| *c == comp) {
            Some(p) => p,
            None => {
                let at = self
                    .components
                    .iter()
                    .position(|(c, _)| *c > comp)
                    .unwrap_or(self.components.len());
                self.components
                    .insert(at, (comp, Value::Mapping(Default::default())));
                at
            }
        };
        let mut node = &mut self.components[pos].1;
        for (i, k) in keys.iter().enumerate() {
            if !node.is_mapping() {
                *node = Value::Mapping(Default::default());
            }
            let m = node.as_mapping_mut().expect("mapping");
            if i + 1 == keys.len() {
                m.insert(Value::String((*k).into()), value);
                break;
            }
            node = m
                .entry(Value::String((*k).into()))
                .or_insert(Value::Mapping(Default::default()));
        }
        Ok(())
    }

    fn params<T: serde::de::DeserializeOwned + Default>(&self, c: Component) -> Result<Option<T>> {
        match self.components.iter().find(|(k, _)| *k == c) {
            None => Ok(None),
            Some((_, v)) => serde_yaml::from_value(v.clone())
                .map(Some)
                .map_err(|e| PipeError::param(c.name(), "", &format!("{e}"))),
        }
    }

    /// Types every component's parameters (unknown keys are errors naming the component).
    pub fn build(&self) -> Result<Pipeline> {
        #[derive(Deserialize)]
        #[serde(deny_unknown_fields)]
        struct TilingDoc {
            size: Option<[f32; 3]>,
            divisions: Option<[u32; 3]>,
            #[serde(default)]
            overlap: f32,
        }
        let tiling = match self
            .components
            .iter()
            .find(|(k, _)| *k == Component::Tiling)
        {
            None => None,
            Some((_, v)) => {
                let t: TilingDoc = serde_yaml::from_value(v.clone())
                    .map_err(|e| PipeError::param("tiling", "", &e.to_string()))?;
                use bimscan_maps::cloud::tiles::TileSize;
                let size = match (t.size, t.divisions) {
                    (Some(s), None) => {
                        if !s.iter().all(|x| x.is_finite() && *x > 0.0) {
                            return Err(PipeError::param(
                                "tiling.size",
                                format!("{s:?}"),
                                "tile edges must be positive",
                            ));
                        }
                        TileSize::Metres(s)
                    }
                    (None, Some(d)) => {
                        if d.contains(&0) {
                            return Err(PipeError::param(
                                "tiling.divisions",
                                format!("{d:?}"),
                                "must be >= 1",
                            ));
                        }
                        TileSize::Divisions(d)
                    }
                    _ => {
                        return Err(PipeError::param(
                            "tiling",
                            "",
                            "give exactly one of size: [x, y, z] or divisions: [nx, ny, nz]",
                        ))
                    }
                };
                if !(t.overlap >= 0.0 && t.overlap.is_finite()) {
                    return Err(PipeError::param(
                        "tiling.overlap",
                        t.overlap,
                        "must be a non-negative margin",
                    ));
                }
                Some(TileParams {
                    size,
                    overlap: t.overlap,
                })
            }
        };
        #[derive(Deserialize, Default)]
        #[serde(deny_unknown_fields, default)]
        struct NormalsDoc {
            k: Option<usize>,
            radius: Option<f32>,
            viewpoint: Option<[f32; 3]>,
        }
        let normals = self
            .params::<NormalsDoc>(Component::Normals)?
            .unwrap_or_default();
        let normals = NormalParams {
            k: normals.k.unwrap_or(16),
            radius: normals.radius,
            viewpoint: normals.viewpoint.map(nalgebra::Point3::from),
        };
        #[derive(Deserialize, Default)]
        #[serde(deny_unknown_fields, default)]
        struct LodDoc {
            size: Option<f32>,
            point_count: Option<usize>,
        }
        let lod = self.params::<LodDoc>(Component::Lod)?.map(|l| VoxelParams {
            size: l.size,
            point_count: l.point_count,
        });
        let project: ProjectSetup = self.params(Component::ProjectSetup)?.unwrap_or_default();
        if !["metre", "millimetre"].contains(&project.units.as_str()) {
            return Err(PipeError::param(
                "project_setup.units",
                &project.units,
                "must be metre or millimetre",
            ));
        }
        let p = Pipeline {
            name: self.name.clone(),
            description: self.description.clone(),
            project,
            tiling,
            lod,
            filtering: self.params(Component::Filtering)?,
            normals,
            segmentation: self.params(Component::Segmentation)?.unwrap_or_default(),
            cylinders: self.params(Component::Cylinders)?.unwrap_or_default(),
            geometry: self.params(Component::ScanToGeometry)?.unwrap_or_default(),
            merge: self.params(Component::MergeGeometry)?,
            elbows: self.params(Component::Elbows)?,
            bim: self.params(Component::GeometryToBim)?.unwrap_or_default(),
        };
        Ok(p)
    }
}

/// The workspace's `launch_configs/pipelines` and `bim/rules` directories, found from the
/// executable's or the crate's location, or `BIMSCAN_SHARE` (a directory holding both).
pub fn share_dirs() -> Vec<PathBuf> {
    let mut roots = Vec::new();
    if let Ok(s) = std::env::var("BIMSCAN_SHARE") {
        roots.push(PathBuf::from(s));
    }
    roots.push(PathBuf::from(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")));
    if let Ok(exe) = std::env::current_exe() {
        roots.extend(exe.ancestors().skip(1).take(4).map(Path::to_path_buf));
    }
    if let Ok(cwd) = std::env::current_dir() {
        roots.push(cwd);
    }
    roots
}

/// Resolves `name_or_path` as a file, else `<root>/<dir>/<prefix><name>.yaml` in a share dir.
pub fn resolve(name_or_path: &str, dir: &str, prefix: &str) -> Result<PathBuf> {
    let p = PathBuf::from(name_or_path);
    if p.is_file() {
        return Ok(p);
    }
    for root in share_dirs() {
        let c = root.join(dir).join(format!("{prefix}{name_or_path}.yaml"));
        if c.is_file() {
            return Ok(c);
        }
    }
    Err(PipeError::BadFile { path: p, why: format!("no such file, and no {dir}/{prefix}{name_or_path}.yaml in the bimscan share directories") })
}

/// Loads a pipeline by name (from `launch_configs/pipelines/`) or path, applies overrides and
/// types it.
pub fn load_pipeline(name_or_path: &str, overrides: &[String]) -> Result<(PipelineDoc, Pipeline)> {
    let path = resolve(name_or_path, "launch_configs/pipelines", "")?;
    let mut doc = PipelineDoc::load(&path)?;
    for o in overrides {
        doc.apply_override(o)?;
    }
    let p = doc.build()?;
    Ok((doc, p))
}

#[cfg(test)]
mod tests {
    use super::*;

    const DOC: &str = "name: t\ndescription: test\ncomponents:\n  - project_setup: { frame: site }\n  - lod: { size: 0.01 }\n  - normals\n  - segmentation: { theta_th: 6 }\n  - cylinders: { tolerance: 0.005 }\n  - scan_to_geometry\n  - merge_geometry\n  - elbows\n  - geometry_to_bim\n";

    #[test]
    fn parse_override_and_type() {
        let mut d = PipelineDoc::parse(DOC, Path::new("t.yaml")).unwrap();
        d.apply_override("segmentation.theta_th=4").unwrap();
        d.apply_override("filtering.statistical={k: 8, std_mul: 2.0}")
            .unwrap();
        d.apply_override("cylinders.fixed_radius=0.05").unwrap();
        let p = d.build().unwrap();
        assert_eq!(p.segmentation.theta_th, 4.0);
        assert_eq!(p.cylinders.tolerance, 0.005);
        assert_eq!(p.cylinders.fixed_radius, Some(0.05));
        assert_eq!(p.filtering.unwrap().statistical.unwrap().k, 8);
        assert_eq!(p.project.frame, "site");
        assert!(p.tiling.is_none());
        assert_eq!(
            d.components[2].0,
            Component::Filtering,
            "inserted in flow order"
        );
    }

    #[test]
    fn errors_name_the_problem() {
        let mut d = PipelineDoc::parse(DOC, Path::new("t.yaml")).unwrap();
        d.apply_override("segmentation.theta=4").unwrap();
        let e = d.build().unwrap_err().to_string();
        assert!(e.contains("segmentation") && e.contains("theta"), "{e}");
        assert!(
            PipelineDoc::parse("name: x\ncomponents: [normals, lod]\n", Path::new("x"))
                .unwrap_err()
                .to_string()
                .contains("must come after")
        );
        assert!(
            PipelineDoc::parse("name: x\ncomponents: [voxels]\n", Path::new("x"))
                .unwrap_err()
                .to_string()
                .contains("unknown component")
        );
        let mut d = PipelineDoc::parse(DOC, Path::new("t.yaml")).unwrap();
        assert!(d.apply_override("segmentation").is_err());
        assert!(d.apply_override("nothing.x=1").is_err());
        // rcl's spelling is the same assignment
        d.apply_override("segmentation.theta_th:=5").unwrap();
        assert_eq!(d.build().unwrap().segmentation.theta_th, 5.0);
    }
}
