//! A floor plan described as data, written as an IFC4 model.
//!
//! Straight walls (axis, thickness), doors in them (IfcOpeningElement voiding the wall,
//! IfcDoor filling it), columns, floor and ceiling slabs over the outline, and pipes and
//! elbows through [`crate::pipes_ifc`]. bimscan's bundled default site
//! (`bim/models/demo_site.yaml`) is one such plan; the same plan with per-wall as-built
//! offsets gives the "real building" the simulated scanner sees.

use serde::{Deserialize, Serialize};

use crate::pipes_ifc::{add_elbow, add_pipe_segment, ElbowObject, PipeSegmentObject};
use crate::step::{Id, IfcModel, ProjectInfo, StepError, Value};

/// One straight wall along its axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanWall {
    /// Axis start (x, y) in metres.
    pub a: [f64; 2],
    /// Axis end (x, y) in metres.
    pub b: [f64; 2],
    /// Thickness, centred on the axis.
    pub thickness: f64,
    /// As-built shift of the whole wall along its left normal (metres), for the simulated
    /// real building; the design model ignores it.
    #[serde(default)]
    pub asbuilt_offset: f64,
    /// As-built lean of the wall top along its left normal (metres over the height).
    #[serde(default)]
    pub asbuilt_lean: f64,
}

/// A door in a wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanDoor {
    /// Index of the host wall.
    pub wall: usize,
    /// Distance of the door's near edge from the wall's start point along the axis.
    pub offset: f64,
    /// Clear width.
    pub width: f64,
    /// Clear height.
    pub height: f64,
}

/// A rectangular column.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanColumn {
    /// Centre (x, y).
    pub center: [f64; 2],
    /// Size along x and y.
    pub size: [f64; 2],
}

/// A straight pipe run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanPipe {
    /// Axis start (x, y, z).
    pub start: [f64; 3],
    /// Axis end (x, y, z).
    pub end: [f64; 3],
    /// Outside radius.
    pub outer_radius: f64,
    /// Wall thickness of the tube.
    pub wall_thickness: f64,
}

/// An elbow joining two pipes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PlanElbow {
    /// Where the bend starts (end of the incoming pipe's axis).
    pub start: [f64; 3],
    /// Flow direction into the bend.
    pub direction_in: [f64; 3],
    /// Flow direction out of the bend.
    pub direction_out: [f64; 3],
    /// Bend radius of the axis.
    pub bend_radius: f64,
    /// Outside radius.
    pub outer_radius: f64,
    /// Wall thickness of the tube.
    pub wall_thickness: f64,
}

/// A floor plan: one storey.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FloorPlan {
    /// Project name.
    pub name: String,
    /// Storey name.
    pub storey: String,
    /// Floor-to-ceiling height of walls and columns.
    pub height: f64,
    /// Slab thickness under the floor and over the ceiling.
    pub slab_thickness: f64,
    /// Outline of the slabs (counter-clockwise x, y).
    pub outline: Vec<[f64; 2]>,
    /// Walls.
    pub walls: Vec<PlanWall>,
    /// Doors.
    #[serde(default)]
    pub doors: Vec<PlanDoor>,
    /// Columns.
    #[serde(default)]
    pub columns: Vec<PlanColumn>,
    /// Straight pipes (IfcPipeSegment).
    #[serde(default)]
    pub pipes: Vec<PlanPipe>,
    /// Elbows (IfcPipeFitting).
    #[serde(default)]
    pub elbows: Vec<PlanElbow>,
}

/// Which version of the building to write.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Variant {
    /// The design model, as the BIM says.
    Design,
    /// The building as built: walls shifted and leaning by their as-built values.
    AsBuilt,
}

/// Why a plan cannot be written.
#[derive(Debug, thiserror::Error)]
pub enum FloorPlanError {
    /// A value that makes no geometry.
    #[error("floor plan {what}: {reason}")]
    Invalid {
        /// The element, e.g. `wall 3`.
        what: String,
        /// What is wrong.
        reason: String,
    },
    /// The STEP writer refused an entity.
    #[error(transparent)]
    Step(#[from] StepError),
}

fn invalid(what: impl Into<String>, reason: impl Into<String>) -> FloorPlanError {
    FloorPlanError::Invalid {
        what: what.into(),
        reason: reason.into(),
    }
}

impl FloorPlan {
    /// Checks the plan before anything is written.
    pub fn validate(&self) -> Result<(), FloorPlanError> {
        let pos = |v: f64| v.is_finite() && v > 0.0;
        if !pos(self.height) || !pos(self.slab_thickness) {
            return Err(invalid(
                "storey",
                "height and slab_thickness must be positive",
            ));
        }
        if self.outline.len() < 3 {
            return Err(invalid("outline", "needs at least 3 corners"));
        }
        for (i, w) in self.walls.iter().enumerate() {
            let len = ((w.b[0] - w.a[0]).powi(2) + (w.b[1] - w.a[1]).powi(2)).sqrt();
            if !pos(len)
                || !pos(w.thickness)
                || !w.asbuilt_offset.is_finite()
                || !w.asbuilt_lean.is_finite()
            {
                return Err(invalid(
                    format!("wall {i}"),
                    "needs a length, a positive thickness, finite offsets",
                ));
            }
        }
        for (i, d) in self.doors.iter().enumerate() {
            let Some(w) = self.walls.get(d.wall) else {
                return Err(invalid(
                    format!("door {i}"),
                    format!("host wall {} does not exist", d.wall),
                ));
            };
            let len = ((w.b[0] - w.a[0]).powi(2) + (w.b[1] - w.a[1]).powi(2)).sqrt();
            if !(d.offset >= 0.0
                && pos(d.width)
                && d.offset + d.width <= len
                && pos(d.height)
                && d.height < self.height)
            {
                return Err(invalid(
                    format!("door {i}"),
                    "must lie inside its wall and below the ceiling",
                ));
            }
        }
        Ok(())
    }
}

fn guid(model: &mut IfcModel, kind: &str) -> Value {
    model.next_guid(kind)
}

fn extrude(model: &mut IfcModel, profile: Id, z0: f64, depth: f64) -> Result<Id, StepError> {
    let pos = model.axis2_placement([0.0, 0.0, z0], None, None)?;
    let up = model.direction([0.0, 0.0, 1.0])?;
    model.writer().add(
        "IFCEXTRUDEDAREASOLID",
        &[profile.into(), pos.into(), up.into(), Value::Real(depth)],
    )
}

fn rectangle(
    model: &mut IfcModel,
    center: [f64; 2],
    x_dim: f64,
    y_dim: f64,
) -> Result<Id, StepError> {
    let loc = model.point2(center)?;
    let pos2 = model
        .writer()
        .add("IFCAXIS2PLACEMENT2D", &[loc.into(), Value::Null])?;
    model.writer().add(
        "IFCRECTANGLEPROFILEDEF",
        &[
            Value::Enum("AREA"),
            Value::Null,
            pos2.into(),
            Value::Real(x_dim),
            Value::Real(y_dim),
        ],
    )
}

/// Writes a rooted product; contained in the storey unless it is an opening (openings
/// belong to their wall through IfcRelVoidsElement).
fn product(
    model: &mut IfcModel,
    entity: &str,
    name: &str,
    placement: Id,
    shape: Id,
    tail: &[Value],
) -> Result<Id, StepError> {
    let mut args = vec![
        guid(model, entity),
        model.owner_history.into(),
        Value::str(name),
        Value::Null,
        Value::Null,
        placement.into(),
        shape.into(),
        Value::Null,
    ];
    args.extend_from_slice(tail);
    let id = model.writer().add(entity, &args)?;
    if entity != "IFCOPENINGELEMENT" {
        model.contain_in_storey(id);
    }
    Ok(id)
}

/// The body of a wall in its placement (x along the axis, y to the left): a box centred on
/// the axis, extended by half the thickness at both ends so corners close. A leaning wall is
/// an extrusion along a slanted direction.
fn wall_body(
    model: &mut IfcModel,
    len: f64,
    wall: &PlanWall,
    height: f64,
    variant: Variant,
) -> Result<Id, StepError> {
    let (offset, lean) = match variant {
        Variant::Design => (0.0, 0.0),
        Variant::AsBuilt => (wall.asbuilt_offset, wall.asbuilt_lean),
    };
    let profile = rectangle(
        model,
        [len / 2.0, offset],
        len + wall.thickness,
        wall.thickness,
    )?;
    let pos = model.axis2_placement([0.0, 0.0, 0.0], None, None)?;
    let dir = model.direction([0.0, lean / height, 1.0])?;
    // The extrusion depth is measured along the slanted direction.
    let depth = (height * height + lean * lean).sqrt();
    let solid = model.writer().add(
        "IFCEXTRUDEDAREASOLID",
        &[profile.into(), pos.into(), dir.into(), Value::Real(depth)],
    )?;
    model.body_shape("SweptSolid", &[solid])
}

/// Writes the plan as IFC4 STEP text. Returns the text and each wall's GlobalId.
pub fn write_floorplan(
    plan: &FloorPlan,
    variant: Variant,
) -> Result<(String, Vec<String>), FloorPlanError> {
    plan.validate()?;
    let mut model = IfcModel::new(ProjectInfo {
        name: plan.name.clone(),
        storey: plan.storey.clone(),
        ..ProjectInfo::default()
    })?;
    let storey = model.storey_placement;
    let mut walls = Vec::with_capacity(plan.walls.len());
    let mut wall_guids = Vec::with_capacity(plan.walls.len());
    for (i, w) in plan.walls.iter().enumerate() {
        let (dx, dy) = (w.b[0] - w.a[0], w.b[1] - w.a[1]);
        let len = (dx * dx + dy * dy).sqrt();
        let pl = model.placement_in(storey, [w.a[0], w.a[1], 0.0], [dx / len, dy / len, 0.0])?;
        let body = wall_body(&mut model, len, w, plan.height, variant)?;
        let gv = guid(&mut model, "wall");
        if let Value::Str(s) = &gv {
            wall_guids.push(s.clone());
        }
        let args = [
            gv,
            model.owner_history.into(),
            Value::str(format!("Wall {i}")),
            Value::Null,
            Value::Null,
            pl.into(),
            body.into(),
            Value::Null,
            Value::Enum("STANDARD"),
        ];
        let wall = model.writer().add("IFCWALL", &args)?;
        model.contain_in_storey(wall);
        walls.push((wall, pl));
    }
    for (k, d) in plan.doors.iter().enumerate() {
        let (wall, wall_pl) = walls[d.wall];
        let th = plan.walls[d.wall].thickness;
        let shift = match variant {
            Variant::Design => 0.0,
            Variant::AsBuilt => plan.walls[d.wall].asbuilt_offset,
        };
        let op_pl = model.placement_in(wall_pl, [d.offset, 0.0, 0.0], [1.0, 0.0, 0.0])?;
        // The opening reaches past both faces (and any lean) so the cut is clean.
        let profile = rectangle(&mut model, [d.width / 2.0, shift], d.width, th + 0.3)?;
        let solid = extrude(&mut model, profile, 0.0, d.height)?;
        let body = model.body_shape("SweptSolid", &[solid])?;
        let opening = product(
            &mut model,
            "IFCOPENINGELEMENT",
            &format!("Opening {k}"),
            op_pl,
            body,
            &[Value::Enum("OPENING")],
        )?;
        let gv = guid(&mut model, "voids");
        let oh = model.owner_history;
        model.writer().add(
            "IFCRELVOIDSELEMENT",
            &[
                gv,
                oh.into(),
                Value::Null,
                Value::Null,
                wall.into(),
                opening.into(),
            ],
        )?;
        let door_pl = model.placement_in(op_pl, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])?;
        let leaf_profile = rectangle(
            &mut model,
            [d.width / 2.0, shift + th / 2.0 + 0.02],
            d.width,
            0.04,
        )?;
        let leaf = extrude(&mut model, leaf_profile, 0.0, d.height)?;
        let leaf_shape = model.body_shape("SweptSolid", &[leaf])?;
        let tail = [
            Value::Real(d.height),
            Value::Real(d.width),
            Value::Enum("DOOR"),
            Value::Enum("SINGLE_SWING_LEFT"),
            Value::Null,
        ];
        let door = product(
            &mut model,
            "IFCDOOR",
            &format!("Door {k}"),
            door_pl,
            leaf_shape,
            &tail,
        )?;
        let gv = guid(&mut model, "fills");
        model.writer().add(
            "IFCRELFILLSELEMENT",
            &[
                gv,
                oh.into(),
                Value::Null,
                Value::Null,
                opening.into(),
                door.into(),
            ],
        )?;
    }
    for (k, c) in plan.columns.iter().enumerate() {
        let pl = model.placement_in(storey, [c.center[0], c.center[1], 0.0], [1.0, 0.0, 0.0])?;
        let profile = rectangle(&mut model, [0.0, 0.0], c.size[0], c.size[1])?;
        let solid = extrude(&mut model, profile, 0.0, plan.height)?;
        let body = model.body_shape("SweptSolid", &[solid])?;
        product(
            &mut model,
            "IFCCOLUMN",
            &format!("Column {k}"),
            pl,
            body,
            &[Value::Enum("COLUMN")],
        )?;
    }
    for (name, z0, kind) in [
        ("Floor slab", -plan.slab_thickness, "FLOOR"),
        ("Ceiling slab", plan.height, "ROOF"),
    ] {
        let mut pts = Vec::with_capacity(plan.outline.len() + 1);
        for c in plan.outline.iter().chain(std::iter::once(&plan.outline[0])) {
            pts.push(model.point2(*c)?);
        }
        let poly = model.writer().add("IFCPOLYLINE", &[Value::refs(&pts)])?;
        let profile = model.writer().add(
            "IFCARBITRARYCLOSEDPROFILEDEF",
            &[Value::Enum("AREA"), Value::Null, poly.into()],
        )?;
        let solid = extrude(&mut model, profile, z0, plan.slab_thickness)?;
        let body = model.body_shape("SweptSolid", &[solid])?;
        let pl = model.placement_in(storey, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])?;
        product(&mut model, "IFCSLAB", name, pl, body, &[Value::Enum(kind)])?;
    }
    for (k, p) in plan.pipes.iter().enumerate() {
        let segment = PipeSegmentObject {
            name: format!("Pipe {k}"),
            object_type: "Pipe".into(),
            predefined_type: "RIGIDSEGMENT".into(),
            start: p.start,
            end: p.end,
            outer_radius: p.outer_radius,
            wall_thickness: p.wall_thickness,
            property_sets: Vec::new(),
        };
        add_pipe_segment(&mut model, &segment)?;
    }
    for (k, e) in plan.elbows.iter().enumerate() {
        let elbow = ElbowObject {
            name: format!("Elbow {k}"),
            object_type: "Elbow".into(),
            predefined_type: "BEND".into(),
            start: e.start,
            direction_in: e.direction_in,
            direction_out: e.direction_out,
            bend_radius: e.bend_radius,
            outer_radius: e.outer_radius,
            wall_thickness: e.wall_thickness,
            property_sets: Vec::new(),
        };
        add_elbow(&mut model, &elbow)?;
    }
    let file = match variant {
        Variant::Design => format!("{}.ifc", plan.name),
        Variant::AsBuilt => format!("{}_asbuilt_truth.ifc", plan.name),
    };
    Ok((model.finish(&file)?, wall_guids))
}
