//! The model of a building as the robot needs it: storeys, elements, doors, spaces, walls.

use std::path::Path;

use nalgebra::Matrix4;
use serde::{Deserialize, Serialize};

use crate::error::{BimError, Warning};
use crate::mesh::TriMesh;
use crate::walls::{self, WallGeometry};

/// What an element is for the robot; derived from its IFC class (subtypes included).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ElementKind {
    /// IfcWall and its subtypes.
    Wall,
    /// IfcCurtainWall.
    CurtainWall,
    /// IfcColumn.
    Column,
    /// IfcSlab (floors, roofs slabs).
    Slab,
    /// IfcDoor.
    Door,
    /// IfcWindow.
    Window,
    /// IfcSpace.
    Space,
    /// IfcStair, IfcStairFlight, IfcRamp, IfcRampFlight.
    Stair,
    /// IfcRailing.
    Railing,
    /// IfcPipeSegment, IfcFlowSegment, IfcDuctSegment.
    Pipe,
    /// IfcPipeFitting, IfcFlowFitting, IfcDuctFitting.
    PipeFitting,
    /// IfcOpeningElement filled by a door or window (kept as fallback door footprint).
    Opening,
    /// A part aggregated into a wall, curtain wall or column (plate, member, part).
    Part,
    /// Beams, roofs, coverings, proxies and the like.
    Other,
}

impl ElementKind {
    /// The kinds that obstruct the 2D map by default (the reference definition).
    pub const DEFAULT_OCCUPYING: [ElementKind; 4] = [
        ElementKind::Wall,
        ElementKind::CurtainWall,
        ElementKind::Column,
        ElementKind::Part,
    ];
}

/// A building storey.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Storey {
    /// STEP id.
    pub step_id: u32,
    /// IFC GlobalId.
    pub global_id: String,
    /// Name ("" when absent).
    pub name: String,
    /// The elevation used for maps: world z of the placement origin, else `Elevation` in
    /// metres, else 0 (metres).
    pub elevation: f64,
    /// World z of the storey's placement origin, if it has a resolvable placement.
    pub placement_z: Option<f64>,
    /// The `Elevation` attribute in metres, if present.
    pub elevation_attribute: Option<f64>,
}

/// A physical element with geometry.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Element {
    /// STEP id.
    pub step_id: u32,
    /// IFC GlobalId.
    pub global_id: String,
    /// IFC class in PascalCase, e.g. `IfcWallStandardCase`.
    pub class: String,
    /// What it is for the robot.
    pub kind: ElementKind,
    /// Name ("" when absent).
    pub name: String,
    /// Index into [`Model::storeys`] of the storey containing it (through containment or
    /// aggregation), if any.
    pub storey: Option<usize>,
    /// STEP id of the element it is aggregated into (parts of walls and curtain walls).
    pub parent: Option<u32>,
    /// World placement (metres) of its ObjectPlacement; identity when it has none.
    pub placement: Matrix4<f64>,
    /// Body geometry in world metres with openings subtracted; empty when it has no body or
    /// meshing failed (then a warning says why).
    pub mesh: TriMesh,
}

/// A door with what the planner needs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Door {
    /// Index into [`Model::elements`].
    pub element: usize,
    /// `OverallWidth` in metres, if given.
    pub overall_width: Option<f64>,
    /// `OverallHeight` in metres, if given.
    pub overall_height: Option<f64>,
    /// STEP id of the opening the door fills (IfcRelFillsElement).
    pub opening: Option<u32>,
    /// Index into [`Model::elements`] of the host wall (IfcRelFillsElement ->
    /// IfcRelVoidsElement).
    pub host_wall: Option<usize>,
}

/// A space (room) of the model.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Space {
    /// Index into [`Model::elements`].
    pub element: usize,
    /// `LongName`, if given.
    pub long_name: Option<String>,
}

/// Source file facts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelInfo {
    /// File name without directories.
    pub file_name: String,
    /// sha256 of the file bytes, lowercase hex.
    pub sha256: String,
    /// FILE_SCHEMA, e.g. `IFC2X3`.
    pub schema: String,
    /// Factor from file length units to metres.
    pub length_unit_to_m: f64,
    /// Number of entity records in the file.
    pub entity_count: usize,
}

/// An IFC model read into what bimscan needs. Build with [`Model::open`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Model {
    pub(crate) info: ModelInfo,
    pub(crate) storeys: Vec<Storey>,
    pub(crate) elements: Vec<Element>,
    pub(crate) doors: Vec<Door>,
    pub(crate) spaces: Vec<Space>,
}

/// A wall of the model with its derived geometry.
#[derive(Debug, Clone, Copy)]
pub struct Wall<'a> {
    /// Index into [`Model::elements`].
    pub index: usize,
    /// The wall element.
    pub element: &'a Element,
}

impl Wall<'_> {
    /// Vertical faces, axis, thickness and height derived from the wall's mesh.
    pub fn geometry(&self) -> WallGeometry {
        walls::wall_geometry(&self.element.mesh)
    }

    /// Vertical face planes (normal, offset, extent), largest first.
    pub fn faces(&self) -> Vec<walls::WallFace> {
        walls::vertical_faces(&self.element.mesh, walls::MIN_FACE_AREA_M2)
    }
}

impl Model {
    /// Reads an IFC (STEP) file. Problems that lose only part of the model come back as
    /// warnings naming entity and line; an error only when nothing usable can be read.
    pub fn open(path: &Path) -> Result<(Model, Vec<Warning>), BimError> {
        let bytes = std::fs::read(path).map_err(|source| BimError::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let name = path
            .file_name()
            .map(|n| n.to_string_lossy().into_owned())
            .unwrap_or_default();
        Self::from_bytes(&bytes, &name).map_err(|e| e.with_path(path))
    }

    /// Reads an IFC model from memory; `file_name` is recorded in [`ModelInfo`].
    pub fn from_bytes(bytes: &[u8], file_name: &str) -> Result<(Model, Vec<Warning>), BimError> {
        crate::ifc::read_model(bytes, file_name)
    }

    /// Source file facts.
    pub fn info(&self) -> &ModelInfo {
        &self.info
    }

    /// Storeys sorted by elevation (lowest first).
    pub fn storeys(&self) -> &[Storey] {
        &self.storeys
    }

    /// Every element read (walls, columns, slabs, doors, windows, spaces, stairs, railings,
    /// pipes, fittings, openings filled by doors/windows, parts).
    pub fn elements(&self) -> &[Element] {
        &self.elements
    }

    /// The element with STEP id `step_id`.
    pub fn element_by_step_id(&self, step_id: u32) -> Option<&Element> {
        self.elements.iter().find(|e| e.step_id == step_id)
    }

    /// The element with GlobalId `guid`.
    pub fn element_by_guid(&self, guid: &str) -> Option<&Element> {
        self.elements.iter().find(|e| e.global_id == guid)
    }

    /// Walls and curtain walls.
    pub fn walls(&self) -> impl Iterator<Item = Wall<'_>> + '_ {
        self.elements
            .iter()
            .enumerate()
            .filter(|(_, e)| matches!(e.kind, ElementKind::Wall | ElementKind::CurtainWall))
            .map(|(index, element)| Wall { index, element })
    }

    /// Doors.
    pub fn doors(&self) -> &[Door] {
        &self.doors
    }

    /// Spaces.
    pub fn spaces(&self) -> &[Space] {
        &self.spaces
    }

    /// Elements of the given kinds that have a mesh.
    pub fn meshes<'a>(
        &'a self,
        kinds: &'a [ElementKind],
    ) -> impl Iterator<Item = &'a Element> + 'a {
        self.elements
            .iter()
            .filter(move |e| kinds.contains(&e.kind) && !e.mesh.is_empty())
    }

    /// Storey index by exact name, else by index number written as text.
    pub fn find_storey(&self, name_or_index: &str) -> Option<usize> {
        self.storeys
            .iter()
            .position(|s| s.name == name_or_index)
            .or_else(|| {
                name_or_index
                    .parse::<usize>()
                    .ok()
                    .filter(|&i| i < self.storeys.len())
            })
    }
}

impl BimError {
    fn with_path(self, path: &Path) -> BimError {
        match self {
            BimError::NotStep { reason, .. } => BimError::NotStep {
                path: path.to_path_buf(),
                reason,
            },
            BimError::Empty { reason, .. } => BimError::Empty {
                path: path.to_path_buf(),
                reason,
            },
            other => other,
        }
    }
}
