//! The design IFC of a known-answer room: one IfcWall per polygon edge (extruded rectangle
//! profile on the outside of the inner face), floor and roof IfcSlab, doors filling
//! IfcOpeningElements that void their host walls. Written with `bimscan_bim::step`.

use bimscan_bim::step::{Id, IfcModel, ProjectInfo, StepError, Value};

use super::RoomSpec;

/// A design IFC and the GlobalId of each wall (index = polygon edge).
#[derive(Debug, Clone, PartialEq)]
pub struct DesignIfc {
    /// STEP text.
    pub text: String,
    /// GlobalId of wall `i`.
    pub wall_ids: Vec<String>,
}

fn guid(model: &mut IfcModel, kind: &str) -> (Value, String) {
    let v = model.next_guid(kind);
    let s = match &v {
        Value::Str(s) => s.clone(),
        _ => String::new(),
    };
    (v, s)
}

/// A box body: rectangle `x_dim` x `y_dim` centred at (`cx`, `cy`) in the placement's XY,
/// extruded `depth` up from z = `z0`.
fn box_body(
    model: &mut IfcModel,
    cx: f64,
    cy: f64,
    x_dim: f64,
    y_dim: f64,
    z0: f64,
    depth: f64,
) -> Result<Id, StepError> {
    let loc = model.point2([cx, cy])?;
    let pos2 = model
        .writer()
        .add("IFCAXIS2PLACEMENT2D", &[loc.into(), Value::Null])?;
    let profile = model.writer().add(
        "IFCRECTANGLEPROFILEDEF",
        &[
            Value::Enum("AREA"),
            Value::Null,
            pos2.into(),
            Value::Real(x_dim),
            Value::Real(y_dim),
        ],
    )?;
    extrude(model, profile, z0, depth)
}

fn extrude(model: &mut IfcModel, profile: Id, z0: f64, depth: f64) -> Result<Id, StepError> {
    let pos = model.axis2_placement([0.0, 0.0, z0], None, None)?;
    let up = model.direction([0.0, 0.0, 1.0])?;
    let solid = model.writer().add(
        "IFCEXTRUDEDAREASOLID",
        &[profile.into(), pos.into(), up.into(), Value::Real(depth)],
    )?;
    model.body_shape("SweptSolid", &[solid])
}

/// Writes the design model of `room`.
pub fn design_ifc(room: &RoomSpec) -> Result<DesignIfc, StepError> {
    let mut model = IfcModel::new(ProjectInfo {
        name: format!("bimscan known-answer room {}", room.name),
        storey: "Storey 0".into(),
        ..ProjectInfo::default()
    })?;
    let n = room.wall_count();
    let th = room.wall_thickness;
    let storey = model.storey_placement;
    let oh = model.owner_history;
    let mut wall_ids = Vec::with_capacity(n);
    let mut wall_entities = Vec::with_capacity(n);
    let mut wall_placements = Vec::with_capacity(n);
    for i in 0..n {
        let (a, b) = room.design_edge(i);
        let (t, _) = room.wall_axes(i);
        // Extend past convex corners by the thickness so the corner is closed; at reflex
        // corners the neighbour's body already closes it (extending would enter the room).
        let convex = |k: usize| {
            let (tp, _) = room.wall_axes((k + n - 1) % n);
            let (tk, _) = room.wall_axes(k);
            tp.x * tk.y - tp.y * tk.x > 0.0
        };
        let ext_start = if convex(i) { th } else { 0.0 };
        let ext_end = if convex((i + 1) % n) { th } else { 0.0 };
        let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
        let origin = [a[0] - t.x * ext_start, a[1] - t.y * ext_start, room.floor_z];
        let pl = model.placement_in(storey, origin, [t.x, t.y, 0.0])?;
        // Local y is the inward normal (z x t), so the wall body lies at y in [-th, 0].
        let x_dim = len + ext_start + ext_end;
        let body = box_body(
            &mut model,
            x_dim / 2.0,
            -th / 2.0,
            x_dim,
            th,
            0.0,
            room.height,
        )?;
        let (gv, gs) = guid(&mut model, "wall");
        let wall = model.writer().add(
            "IFCWALL",
            &[
                gv,
                oh.into(),
                Value::str(format!("Wall {i}")),
                Value::Null,
                Value::Null,
                pl.into(),
                body.into(),
                Value::Null,
                Value::Enum("STANDARD"),
            ],
        )?;
        model.contain_in_storey(wall);
        wall_ids.push(gs);
        wall_entities.push((wall, ext_start));
        wall_placements.push(pl);
    }
    for (k, door) in room.doors.iter().enumerate() {
        let (wall, ext_start) = wall_entities[door.wall];
        let wall_pl = wall_placements[door.wall];
        let u = door.u + ext_start;
        // The opening box goes a little beyond both faces so the cut is clean.
        let op_pl = model.placement_in(wall_pl, [u, 0.0, 0.0], [1.0, 0.0, 0.0])?;
        let body = box_body(
            &mut model,
            door.width / 2.0,
            -th / 2.0,
            door.width,
            th + 0.1,
            0.0,
            door.height,
        )?;
        let (gv, _) = guid(&mut model, "opening");
        let opening = model.writer().add(
            "IFCOPENINGELEMENT",
            &[
                gv,
                oh.into(),
                Value::str(format!("Opening {k}")),
                Value::Null,
                Value::Null,
                op_pl.into(),
                body.into(),
                Value::Null,
                Value::Enum("OPENING"),
            ],
        )?;
        let (gv, _) = guid(&mut model, "voids");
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
        let leaf = box_body(
            &mut model,
            door.width / 2.0,
            -th - 0.02,
            door.width,
            0.04,
            0.0,
            door.height,
        )?;
        let (gv, _) = guid(&mut model, "door");
        let door_e = model.writer().add(
            "IFCDOOR",
            &[
                gv,
                oh.into(),
                Value::str(format!("Door {k}")),
                Value::Null,
                Value::Null,
                door_pl.into(),
                leaf.into(),
                Value::Null,
                Value::Real(door.height),
                Value::Real(door.width),
                Value::Enum("DOOR"),
                Value::Enum("SINGLE_SWING_LEFT"),
                Value::Null,
            ],
        )?;
        model.contain_in_storey(door_e);
        let (gv, _) = guid(&mut model, "fills");
        model.writer().add(
            "IFCRELFILLSELEMENT",
            &[
                gv,
                oh.into(),
                Value::Null,
                Value::Null,
                opening.into(),
                door_e.into(),
            ],
        )?;
    }
    for (name, z0, kind) in [
        ("Floor slab", room.floor_z - room.slab_thickness, "FLOOR"),
        ("Roof slab", room.floor_z + room.height, "ROOF"),
    ] {
        let mut pts = Vec::with_capacity(n + 1);
        for c in room.corners.iter().chain(std::iter::once(&room.corners[0])) {
            pts.push(model.point2(*c)?);
        }
        let poly = model.writer().add("IFCPOLYLINE", &[Value::refs(&pts)])?;
        let profile = model.writer().add(
            "IFCARBITRARYCLOSEDPROFILEDEF",
            &[Value::Enum("AREA"), Value::Null, poly.into()],
        )?;
        let body = extrude(&mut model, profile, z0, room.slab_thickness)?;
        let pl = model.placement_in(storey, [0.0, 0.0, 0.0], [1.0, 0.0, 0.0])?;
        let (gv, _) = guid(&mut model, "slab");
        let slab = model.writer().add(
            "IFCSLAB",
            &[
                gv,
                oh.into(),
                Value::str(name),
                Value::Null,
                Value::Null,
                pl.into(),
                body.into(),
                Value::Null,
                Value::Enum(kind),
            ],
        )?;
        model.contain_in_storey(slab);
    }
    let text = model.finish(&format!("{}_design.ifc", room.name))?;
    Ok(DesignIfc { text, wall_ids })
}
