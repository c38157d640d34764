//! The one place that talks to the ifc-lite crates; everything it returns is bim's own types.
//!
//! ifc-lite (pure Rust, MPL-2.0, pinned =28.2.0) parses STEP and meshes the body
//! representations with openings subtracted. This module adds what bimscan needs around it:
//! per-record line numbers for warnings, storey/aggregate/containment walks with cycle
//! guards, door -> opening -> host wall, unit-scaled placements, and panic isolation so one
//! bad element never loses the model.

mod scan;

use std::collections::{HashMap, HashSet};
use std::panic::{catch_unwind, AssertUnwindSafe};

use ifc_lite_core::{DecodedEntity, EntityDecoder, EntityIndex, IfcType};
use ifc_lite_geometry::{GeometryRouter, Mesh};
use nalgebra::Matrix4;
use sha2::{Digest, Sha256};

use crate::error::{BimError, Warning, WarningKind};
use crate::mesh::TriMesh;
use crate::model::{Door, Element, ElementKind, Model, ModelInfo, Space, Storey};
use scan::{Record, Scan};

/// Maximum depth of containment/aggregation walks; deeper means a cycle or a broken file.
const MAX_SPATIAL_DEPTH: usize = 32;

/// Attribute slots (IfcRoot and friends) used here; the same in IFC2X3, IFC4 and IFC4X3.
mod slot {
    pub const GLOBAL_ID: usize = 0;
    pub const NAME: usize = 2;
    pub const STOREY_ELEVATION: usize = 9;
    pub const SPACE_LONG_NAME: usize = 7;
    pub const DOOR_OVERALL_HEIGHT: usize = 8;
    pub const DOOR_OVERALL_WIDTH: usize = 9;
    /// IfcRelContainedInSpatialStructure / IfcRelAggregates / IfcRelFillsElement /
    /// IfcRelVoidsElement: first and second relationship attribute.
    pub const REL_A: usize = 4;
    pub const REL_B: usize = 5;
}

/// Reads a model from file bytes.
pub(crate) fn read_model(bytes: &[u8], file_name: &str) -> Result<(Model, Vec<Warning>), BimError> {
    let mut warnings = Vec::new();
    let scan = Scan::new(bytes, file_name, &mut warnings)?;
    let sha256 = Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect::<String>();

    let mut index = EntityIndex::default();
    for r in &scan.records {
        index.insert(r.id, (r.start, r.end));
    }
    let mut decoder = EntityDecoder::with_index(bytes, index);
    let unit = guarded(|| decoder.length_unit_scale()).unwrap_or(1.0);
    let router = GeometryRouter::with_scale(unit);
    let void_index = guarded(|| ifc_lite_geometry::void_index_from_content(bytes, &mut decoder))
        .unwrap_or_default();

    let mut reader = Reader {
        scan: &scan,
        decoder,
        router,
        unit,
        warnings,
    };
    let rels = reader.relationships();
    let storeys = reader.storeys();
    let storey_index: HashMap<u32, usize> = storeys
        .iter()
        .enumerate()
        .map(|(i, s)| (s.step_id, i))
        .collect();

    // Elements to read: everything of a known kind, plus parts aggregated into occupying hosts,
    // plus openings filled by a door or window (fallback footprint of body-less doors).
    let mut wanted: Vec<(&Record, ElementKind)> = Vec::new();
    let mut wanted_ids = HashSet::new();
    let occupying_hosts: HashSet<u32> = scan
        .records
        .iter()
        .filter(|r| {
            matches!(
                kind_of(&r.ifc_type),
                Some(ElementKind::Wall | ElementKind::CurtainWall | ElementKind::Column)
            )
        })
        .map(|r| r.id)
        .collect();
    for r in &scan.records {
        let kind = match kind_of(&r.ifc_type) {
            Some(ElementKind::Opening) if !rels.opening_filled_by.contains_key(&r.id) => None,
            Some(k) => Some(k),
            None if is_element(&r.ifc_type) && aggregated_into(&rels, r.id, &occupying_hosts) => {
                Some(ElementKind::Part)
            }
            None => None,
        };
        if let Some(kind) = kind {
            if wanted_ids.insert(r.id) {
                wanted.push((r, kind));
            }
        }
    }

    let mut elements = Vec::with_capacity(wanted.len());
    for (record, kind) in wanted {
        if let Some(mut e) = reader.element(record, kind, &void_index) {
            e.storey = storey_of(&rels, record.id, &storey_index);
            e.parent = rels.aggregated_in.get(&record.id).copied();
            elements.push(e);
        }
    }
    let by_id: HashMap<u32, usize> = elements
        .iter()
        .enumerate()
        .map(|(i, e)| (e.step_id, i))
        .collect();

    let mut doors = Vec::new();
    let mut spaces = Vec::new();
    for (i, e) in elements.iter().enumerate() {
        match e.kind {
            ElementKind::Door => doors.push(reader.door(i, e, &rels, &by_id)),
            ElementKind::Space => spaces.push(Space {
                element: i,
                long_name: reader.string_attr(e.step_id, slot::SPACE_LONG_NAME),
            }),
            _ => {}
        }
    }

    let info = ModelInfo {
        file_name: file_name.to_string(),
        sha256,
        schema: scan.schema.clone(),
        length_unit_to_m: unit,
        entity_count: scan.records.len(),
    };
    let Reader { warnings, .. } = reader;
    Ok((
        Model {
            info,
            storeys,
            elements,
            doors,
            spaces,
        },
        warnings,
    ))
}

/// Runs ifc-lite code, turning a panic inside it into `None` (ifc-lite is large; a bug in
/// it must not take bimscan down).
fn guarded<T>(f: impl FnOnce() -> T) -> Option<T> {
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let out = catch_unwind(AssertUnwindSafe(f)).ok();
    std::panic::set_hook(hook);
    out
}

/// The element kind of an IFC class, `None` for classes bimscan does not read.
fn kind_of(t: &IfcType) -> Option<ElementKind> {
    use ElementKind as K;
    let table: [(IfcType, K); 21] = [
        (IfcType::IfcWall, K::Wall),
        (IfcType::IfcCurtainWall, K::CurtainWall),
        (IfcType::IfcColumn, K::Column),
        (IfcType::IfcSlab, K::Slab),
        (IfcType::IfcDoor, K::Door),
        (IfcType::IfcWindow, K::Window),
        (IfcType::IfcSpace, K::Space),
        (IfcType::IfcStair, K::Stair),
        (IfcType::IfcStairFlight, K::Stair),
        (IfcType::IfcRamp, K::Stair),
        (IfcType::IfcRampFlight, K::Stair),
        (IfcType::IfcRailing, K::Railing),
        (IfcType::IfcPipeSegment, K::Pipe),
        (IfcType::IfcDuctSegment, K::Pipe),
        (IfcType::IfcFlowSegment, K::Pipe),
        (IfcType::IfcPipeFitting, K::PipeFitting),
        (IfcType::IfcDuctFitting, K::PipeFitting),
        (IfcType::IfcFlowFitting, K::PipeFitting),
        (IfcType::IfcOpeningElement, K::Opening),
        (IfcType::IfcBeam, K::Other),
        (IfcType::IfcBuildingElementProxy, K::Other),
    ];
    table
        .iter()
        .find(|(root, _)| t.is_subtype_of(root.clone()))
        .map(|(_, k)| *k)
}

fn is_element(t: &IfcType) -> bool {
    t.is_subtype_of(IfcType::IfcElement)
}

/// True when `id` is (transitively) aggregated into one of `hosts`.
fn aggregated_into(rels: &Relationships, id: u32, hosts: &HashSet<u32>) -> bool {
    let mut cur = id;
    for _ in 0..MAX_SPATIAL_DEPTH {
        match rels.aggregated_in.get(&cur) {
            Some(&p) if hosts.contains(&p) => return true,
            Some(&p) => cur = p,
            None => return false,
        }
    }
    false
}

/// Storey of an element: containment, walking up aggregation (cycle-guarded).
fn storey_of(rels: &Relationships, id: u32, storeys: &HashMap<u32, usize>) -> Option<usize> {
    let mut cur = id;
    for _ in 0..MAX_SPATIAL_DEPTH {
        if let Some(&s) = storeys.get(&cur) {
            return Some(s);
        }
        cur = *rels
            .contained_in
            .get(&cur)
            .or_else(|| rels.aggregated_in.get(&cur))?;
    }
    None
}

/// The relationships bimscan follows.
#[derive(Default)]
struct Relationships {
    /// element -> spatial structure containing it.
    contained_in: HashMap<u32, u32>,
    /// part -> whole (IfcRelAggregates).
    aggregated_in: HashMap<u32, u32>,
    /// opening -> door/window filling it.
    opening_filled_by: HashMap<u32, u32>,
    /// door/window -> opening it fills.
    fills_opening: HashMap<u32, u32>,
    /// opening -> element it voids.
    opening_voids: HashMap<u32, u32>,
}

struct Reader<'a> {
    scan: &'a Scan,
    decoder: EntityDecoder<'a>,
    router: GeometryRouter,
    unit: f64,
    warnings: Vec<Warning>,
}

impl Reader<'_> {
    fn warn(&mut self, kind: WarningKind, id: u32, message: String) {
        let (line, class) = match self.scan.record(id) {
            Some(r) => (Some(r.line), Some(r.keyword.clone())),
            None => (None, None),
        };
        self.warnings.push(Warning {
            kind,
            entity: Some(id),
            line,
            class,
            message,
        });
    }

    fn decode(&mut self, id: u32) -> Option<DecodedEntity> {
        let decoder = &mut self.decoder;
        match guarded(|| decoder.decode_by_id(id)) {
            Some(Ok(e)) => Some(e),
            Some(Err(err)) => {
                self.warn(
                    WarningKind::Malformed,
                    id,
                    format!("cannot decode record: {err}"),
                );
                None
            }
            None => {
                self.warn(
                    WarningKind::Malformed,
                    id,
                    "decoder failed on this record".into(),
                );
                None
            }
        }
    }

    fn string_attr(&mut self, id: u32, slot: usize) -> Option<String> {
        let e = self.decode(id)?;
        e.get_string(slot).map(decode_step_string)
    }

    fn relationships(&mut self) -> Relationships {
        let mut rels = Relationships::default();
        let scan = self.scan;
        for r in &scan.records {
            let which = if r.ifc_type == IfcType::IfcRelContainedInSpatialStructure {
                0
            } else if r.ifc_type == IfcType::IfcRelAggregates {
                1
            } else if r.ifc_type == IfcType::IfcRelFillsElement {
                2
            } else if r.ifc_type == IfcType::IfcRelVoidsElement {
                3
            } else {
                continue;
            };
            let Some(e) = self.decode(r.id) else { continue };
            let a_ref = e.get_ref(slot::REL_A);
            let a_refs = e.get_refs(slot::REL_A).unwrap_or_default();
            let b_ref = e.get_ref(slot::REL_B);
            let b_refs = e.get_refs(slot::REL_B).unwrap_or_default();
            let ok = match which {
                0 => b_ref.map(|s| {
                    a_refs.iter().for_each(|&el| {
                        rels.contained_in.entry(el).or_insert(s);
                    })
                }),
                1 => a_ref.map(|whole| {
                    b_refs.iter().for_each(|&part| {
                        rels.aggregated_in.entry(part).or_insert(whole);
                    })
                }),
                2 => a_ref.zip(b_ref).map(|(op, el)| {
                    rels.opening_filled_by.insert(op, el);
                    rels.fills_opening.insert(el, op);
                }),
                _ => a_ref.zip(b_ref).map(|(host, op)| {
                    rels.opening_voids.insert(op, host);
                }),
            };
            if ok.is_none() {
                self.warn(
                    WarningKind::Relationship,
                    r.id,
                    "relationship lacks one of its ends; ignored".into(),
                );
            }
            for id in a_refs.iter().chain(b_refs.iter()) {
                if scan.record(*id).is_none() {
                    self.warn(
                        WarningKind::DanglingReference,
                        r.id,
                        format!("refers to #{id}, which does not exist"),
                    );
                }
            }
        }
        rels
    }

    /// World placement of a product in metres, identity when absent; a warning when broken.
    fn placement(&mut self, entity: &DecodedEntity) -> Option<Matrix4<f64>> {
        let router = &self.router;
        let decoder = &mut self.decoder;
        match guarded(|| router.resolve_scaled_placement(entity, decoder)) {
            Some(Ok(m)) => {
                let m = Matrix4::from_column_slice(&m);
                if m.iter().all(|v| v.is_finite()) {
                    Some(m)
                } else {
                    self.warn(
                        WarningKind::Placement,
                        entity.id,
                        "placement is not finite".into(),
                    );
                    None
                }
            }
            Some(Err(err)) => {
                self.warn(
                    WarningKind::Placement,
                    entity.id,
                    format!("placement unresolved: {err}"),
                );
                None
            }
            None => {
                self.warn(
                    WarningKind::Placement,
                    entity.id,
                    "placement resolver failed".into(),
                );
                None
            }
        }
    }

    fn storeys(&mut self) -> Vec<Storey> {
        let scan = self.scan;
        let mut out = Vec::new();
        for r in scan
            .records
            .iter()
            .filter(|r| r.ifc_type == IfcType::IfcBuildingStorey)
        {
            let Some(e) = self.decode(r.id) else { continue };
            let placement_z = e
                .get_ref(5)
                .is_some()
                .then(|| self.placement(&e))
                .flatten()
                .map(|m| m[(2, 3)]);
            let elevation_attribute = e.get_float(slot::STOREY_ELEVATION).map(|z| z * self.unit);
            if placement_z.is_none() && elevation_attribute.is_none() {
                self.warn(
                    WarningKind::Storey,
                    r.id,
                    "storey has neither placement nor Elevation; using z = 0".into(),
                );
            }
            if let (Some(p), Some(a)) = (placement_z, elevation_attribute) {
                if (p - a).abs() > 0.01 {
                    self.warn(
                        WarningKind::Storey,
                        r.id,
                        format!("Elevation {a:.3} m differs from placement z {p:.3} m; using placement z"),
                    );
                }
            }
            out.push(Storey {
                step_id: r.id,
                global_id: e
                    .get_string(slot::GLOBAL_ID)
                    .unwrap_or_default()
                    .to_string(),
                name: e
                    .get_string(slot::NAME)
                    .map(decode_step_string)
                    .unwrap_or_default(),
                elevation: placement_z.or(elevation_attribute).unwrap_or(0.0),
                placement_z,
                elevation_attribute,
            });
        }
        out.sort_by(|a, b| a.elevation.total_cmp(&b.elevation));
        out
    }

    fn element(
        &mut self,
        record: &Record,
        kind: ElementKind,
        void_index: &VoidIndex,
    ) -> Option<Element> {
        let entity = self.decode(record.id)?;
        let global_id = entity
            .get_string(slot::GLOBAL_ID)
            .unwrap_or_default()
            .to_string();
        if global_id.is_empty() && kind != ElementKind::Opening {
            self.warn(
                WarningKind::Malformed,
                record.id,
                "element has no GlobalId".into(),
            );
        }
        let placement = if entity.get_ref(5).is_some() {
            self.placement(&entity).unwrap_or_else(Matrix4::identity)
        } else {
            Matrix4::identity()
        };
        let has_body = entity.get_ref(6).is_some();
        let mesh = if has_body {
            self.mesh(&entity, kind, void_index)
        } else {
            TriMesh::default()
        };
        Some(Element {
            step_id: record.id,
            global_id,
            class: record.ifc_type.name().to_string(),
            kind,
            name: entity
                .get_string(slot::NAME)
                .map(decode_step_string)
                .unwrap_or_default(),
            storey: None,
            parent: None,
            placement,
            mesh,
        })
    }

    fn mesh(
        &mut self,
        entity: &DecodedEntity,
        kind: ElementKind,
        void_index: &VoidIndex,
    ) -> TriMesh {
        let router = &self.router;
        let decoder = &mut self.decoder;
        let result = guarded(|| {
            if kind == ElementKind::Opening {
                router.process_element(entity, decoder)
            } else {
                router.process_element_with_voids(entity, decoder, void_index)
            }
        });
        let failures = self.router.take_csg_failures();
        if let Some(f) = failures.get(&entity.id) {
            self.warn(
                WarningKind::Geometry,
                entity.id,
                format!(
                    "{} opening subtraction(s) failed; the mesh may keep those openings filled",
                    f.len()
                ),
            );
        }
        match result {
            Some(Ok(mesh)) => {
                let tri = to_trimesh(&mesh);
                if tri.is_empty() {
                    self.warn(
                        WarningKind::Geometry,
                        entity.id,
                        "body produced no triangles".into(),
                    );
                }
                tri
            }
            Some(Err(err)) => {
                self.warn(
                    WarningKind::Geometry,
                    entity.id,
                    format!("body not meshed: {err}"),
                );
                TriMesh::default()
            }
            None => {
                self.warn(
                    WarningKind::Geometry,
                    entity.id,
                    "geometry kernel failed on this body".into(),
                );
                TriMesh::default()
            }
        }
    }

    fn door(
        &mut self,
        index: usize,
        e: &Element,
        rels: &Relationships,
        by_id: &HashMap<u32, usize>,
    ) -> Door {
        let entity = self.decode(e.step_id);
        let dim = |slot: usize| {
            entity
                .as_ref()
                .and_then(|x| x.get_float(slot))
                .filter(|v| v.is_finite() && *v > 0.0)
        };
        let overall_height = dim(slot::DOOR_OVERALL_HEIGHT).map(|v| v * self.unit);
        let overall_width = dim(slot::DOOR_OVERALL_WIDTH).map(|v| v * self.unit);
        let opening = rels.fills_opening.get(&e.step_id).copied();
        let host_id = opening.and_then(|o| rels.opening_voids.get(&o).copied());
        let host_wall = host_id.and_then(|h| by_id.get(&h).copied());
        if opening.is_none() {
            self.warn(
                WarningKind::Relationship,
                e.step_id,
                "door fills no opening (no IfcRelFillsElement); host wall unknown".into(),
            );
        } else if host_id.is_none() {
            self.warn(
                WarningKind::Relationship,
                e.step_id,
                "door's opening voids no element; host wall unknown".into(),
            );
        }
        Door {
            element: index,
            overall_width,
            overall_height,
            opening,
            host_wall,
        }
    }
}

/// host element id -> opening ids, as ifc-lite builds it.
type VoidIndex = rustc_hash::FxHashMap<u32, Vec<u32>>;

/// Decodes STEP string escapes (`\X2\...\X0\` and friends).
fn decode_step_string(s: &str) -> String {
    ifc_lite_core::decode_ifc_string(s).into_owned()
}

/// ifc-lite meshes store f32 positions relative to an f64 origin; bimscan wants f64 world.
fn to_trimesh(mesh: &Mesh) -> TriMesh {
    let o = mesh.origin;
    let vertices: Vec<[f64; 3]> = mesh
        .positions
        .chunks_exact(3)
        .map(|p| [p[0] as f64 + o[0], p[1] as f64 + o[1], p[2] as f64 + o[2]])
        .collect();
    let n = vertices.len() as u32;
    let triangles = mesh
        .indices
        .chunks_exact(3)
        .map(|t| [t[0], t[1], t[2]])
        .filter(|t| t.iter().all(|&i| i < n))
        .collect();
    TriMesh {
        vertices,
        triangles,
    }
}
