//! IFC4 pipe objects: IfcPipeSegment as a circle-hollow profile swept (extruded) along the
//! axis, IfcPipeFitting elbows as the same profile revolved about the bend axis, each with
//! property sets, under the project/site/building/storey frame of [`crate::step::IfcModel`].

use crate::step::{Id, IfcModel, ProjectInfo, PropertyValue, StepError, Value};

/// A property set to attach: name and `(property, value)` pairs.
#[derive(Debug, Clone, PartialEq)]
pub struct PropertySet {
    /// Property set name.
    pub name: String,
    /// Properties.
    pub properties: Vec<(String, PropertyValue)>,
}

/// A straight pipe segment to write.
#[derive(Debug, Clone, PartialEq)]
pub struct PipeSegmentObject {
    /// IfcRoot.Name.
    pub name: String,
    /// IfcObject.ObjectType (the BIM type of the mapping rule).
    pub object_type: String,
    /// IfcPipeSegmentTypeEnum literal (RIGIDSEGMENT, ...).
    pub predefined_type: String,
    /// Axis start (m).
    pub start: [f64; 3],
    /// Axis end (m).
    pub end: [f64; 3],
    /// Outside radius (m).
    pub outer_radius: f64,
    /// Wall thickness (m), below the radius.
    pub wall_thickness: f64,
    /// Property sets.
    pub property_sets: Vec<PropertySet>,
}

/// An elbow (bend) to write.
#[derive(Debug, Clone, PartialEq)]
pub struct ElbowObject {
    /// IfcRoot.Name.
    pub name: String,
    /// IfcObject.ObjectType.
    pub object_type: String,
    /// IfcPipeFittingTypeEnum literal (BEND, ...).
    pub predefined_type: String,
    /// Where the bend starts on the incoming axis (tangent point, m).
    pub start: [f64; 3],
    /// Unit flow direction at the start (incoming axis).
    pub direction_in: [f64; 3],
    /// Unit flow direction at the end (outgoing axis).
    pub direction_out: [f64; 3],
    /// Centre-line bend radius (m).
    pub bend_radius: f64,
    /// Outside radius (m).
    pub outer_radius: f64,
    /// Wall thickness (m).
    pub wall_thickness: f64,
    /// Property sets.
    pub property_sets: Vec<PropertySet>,
}

fn sub(a: [f64; 3], b: [f64; 3]) -> [f64; 3] {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
fn dot(a: [f64; 3], b: [f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
fn norm(a: [f64; 3]) -> f64 {
    dot(a, a).sqrt()
}
fn scale(a: [f64; 3], s: f64) -> [f64; 3] {
    [a[0] * s, a[1] * s, a[2] * s]
}
fn any_perpendicular(d: [f64; 3]) -> [f64; 3] {
    let h = if d[0].abs() < 0.6 {
        [1.0, 0.0, 0.0]
    } else {
        [0.0, 1.0, 0.0]
    };
    let c = [
        d[1] * h[2] - d[2] * h[1],
        d[2] * h[0] - d[0] * h[2],
        d[0] * h[1] - d[1] * h[0],
    ];
    scale(c, 1.0 / norm(c))
}

fn hollow_profile(m: &mut IfcModel, name: &str, r: f64, wall: f64) -> Result<Id, StepError> {
    let o = m.point2([0.0, 0.0])?;
    let pos = m
        .writer()
        .add("IFCAXIS2PLACEMENT2D", &[o.into(), Value::Null])?;
    // A wall at or beyond the radius would be an invalid hollow profile: clamp to a solid-ish tube.
    let wall = wall.clamp(r * 0.01, r * 0.99);
    m.writer().add(
        "IFCCIRCLEHOLLOWPROFILEDEF",
        &[
            Value::Enum("AREA"),
            Value::str(name),
            pos.into(),
            Value::Real(r),
            Value::Real(wall),
        ],
    )
}

fn product(
    m: &mut IfcModel,
    entity: &str,
    name: &str,
    object_type: &str,
    placement: Id,
    shape: Id,
    literal: &'static str,
) -> Result<Id, StepError> {
    let guid = m.next_guid(entity);
    let oh = m.owner_history;
    let id = m.writer().add(
        entity,
        &[
            guid,
            oh.into(),
            Value::str(name),
            Value::Null,
            Value::str(object_type),
            placement.into(),
            shape.into(),
            Value::Null,
            Value::Enum(literal),
        ],
    )?;
    m.contain_in_storey(id);
    Ok(id)
}

const SEGMENT_TYPES: &[&str] = &[
    "CULVERT",
    "FLEXIBLESEGMENT",
    "RIGIDSEGMENT",
    "GUTTER",
    "SPOOL",
    "USERDEFINED",
    "NOTDEFINED",
];
const FITTING_TYPES: &[&str] = &[
    "BEND",
    "CONNECTOR",
    "ENTRY",
    "EXIT",
    "JUNCTION",
    "OBSTRUCTION",
    "TRANSITION",
    "USERDEFINED",
    "NOTDEFINED",
];

/// The enumeration literal matching `value` (case-insensitive), USERDEFINED otherwise (the
/// rule's type name then goes to ObjectType, as IFC prescribes).
fn checked_literal(value: &str, allowed: &[&'static str]) -> &'static str {
    allowed
        .iter()
        .copied()
        .find(|a| a.eq_ignore_ascii_case(value))
        .unwrap_or("USERDEFINED")
}

/// Adds one IfcPipeSegment; returns its id.
pub fn add_pipe_segment(m: &mut IfcModel, p: &PipeSegmentObject) -> Result<Id, StepError> {
    let axis = sub(p.end, p.start);
    let len = norm(axis);
    if !(len > 1e-9) {
        return Err(StepError::ZeroDirection("IfcPipeSegment axis"));
    }
    let dir = scale(axis, 1.0 / len);
    let placement = m.local_placement(p.start, Some(dir), Some(any_perpendicular(dir)))?;
    let profile = hollow_profile(m, &p.name, p.outer_radius, p.wall_thickness)?;
    let solid_pos = m.axis2_placement([0.0; 3], None, None)?;
    let up = m.direction([0.0, 0.0, 1.0])?;
    let solid = m.writer().add(
        "IFCEXTRUDEDAREASOLID",
        &[
            profile.into(),
            solid_pos.into(),
            up.into(),
            Value::Real(len),
        ],
    )?;
    let shape = m.body_shape("SweptSolid", &[solid])?;
    let id = product(
        m,
        "IFCPIPESEGMENT",
        &p.name,
        &p.object_type,
        placement,
        shape,
        checked_literal(&p.predefined_type, SEGMENT_TYPES),
    )?;
    for ps in &p.property_sets {
        m.add_property_set(&[id], &ps.name, &ps.properties)?;
    }
    Ok(id)
}

/// Adds one IfcPipeFitting elbow (revolved hollow profile); returns its id.
pub fn add_elbow(m: &mut IfcModel, e: &ElbowObject) -> Result<Id, StepError> {
    let (din, dout) = (e.direction_in, e.direction_out);
    let (nin, nout) = (norm(din), norm(dout));
    if !(nin > 1e-9 && nout > 1e-9) {
        return Err(StepError::ZeroDirection("IfcPipeFitting directions"));
    }
    let (din, dout) = (scale(din, 1.0 / nin), scale(dout, 1.0 / nout));
    let c = dot(din, dout).clamp(-1.0, 1.0);
    let theta = c.acos();
    let inward = sub(dout, scale(din, c));
    if !(norm(inward) > 1e-9) || !(e.bend_radius > e.outer_radius * 0.5) {
        return Err(StepError::ZeroDirection(
            "IfcPipeFitting bend (straight or too tight)",
        ));
    }
    // Local frame: Z along the incoming flow, X towards the bend centre. The profile lies in
    // local XY at the origin and revolves about the line x = R parallel to local Y; a right-
    // handed rotation by θ carries it to the outgoing tangent point with tangent `dout`.
    let placement = m.local_placement(e.start, Some(din), Some(inward))?;
    let profile = hollow_profile(m, &e.name, e.outer_radius, e.wall_thickness)?;
    let solid_pos = m.axis2_placement([0.0; 3], None, None)?;
    let axis_pt = m.point([e.bend_radius, 0.0, 0.0])?;
    let axis_dir = m.direction([0.0, 1.0, 0.0])?;
    let axis = m
        .writer()
        .add("IFCAXIS1PLACEMENT", &[axis_pt.into(), axis_dir.into()])?;
    let solid = m.writer().add(
        "IFCREVOLVEDAREASOLID",
        &[
            profile.into(),
            solid_pos.into(),
            axis.into(),
            Value::Real(theta),
        ],
    )?;
    let shape = m.body_shape("SweptSolid", &[solid])?;
    let id = product(
        m,
        "IFCPIPEFITTING",
        &e.name,
        &e.object_type,
        placement,
        shape,
        checked_literal(&e.predefined_type, FITTING_TYPES),
    )?;
    for ps in &e.property_sets {
        m.add_property_set(&[id], &ps.name, &ps.properties)?;
    }
    Ok(id)
}

/// A whole pipes IFC file: the frame, every segment and elbow, returned as STEP text.
pub fn pipes_ifc(
    info: ProjectInfo,
    file_name: &str,
    segments: &[PipeSegmentObject],
    elbows: &[ElbowObject],
) -> Result<String, StepError> {
    let mut m = IfcModel::new(info)?;
    for s in segments {
        add_pipe_segment(&mut m, s)?;
    }
    for e in elbows {
        add_elbow(&mut m, e)?;
    }
    m.finish(file_name)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn segment_and_elbow_entities() {
        let seg = PipeSegmentObject {
            name: "P0".into(),
            object_type: "ColdWater".into(),
            predefined_type: "RIGIDSEGMENT".into(),
            start: [0.0, 0.0, 0.0],
            end: [2.0, 0.0, 0.0],
            outer_radius: 0.05,
            wall_thickness: 0.004,
            property_sets: vec![PropertySet {
                name: "Pset_A".into(),
                properties: vec![("OuterDiameter".into(), PropertyValue::Length(0.1))],
            }],
        };
        let elbow = ElbowObject {
            name: "E0".into(),
            object_type: "Bend90".into(),
            predefined_type: "bend".into(),
            start: [2.0, 0.0, 0.0],
            direction_in: [1.0, 0.0, 0.0],
            direction_out: [0.0, 1.0, 0.0],
            bend_radius: 0.15,
            outer_radius: 0.05,
            wall_thickness: 0.004,
            property_sets: vec![],
        };
        let text = pipes_ifc(ProjectInfo::default(), "p.ifc", &[seg], &[elbow]).unwrap();
        assert_eq!(text.matches("IFCPIPESEGMENT(").count(), 1);
        assert_eq!(text.matches("IFCPIPEFITTING(").count(), 1);
        assert!(text.contains(".BEND.") && text.contains(".RIGIDSEGMENT."));
        assert!(text.contains("IFCREVOLVEDAREASOLID(") && text.contains("IFCEXTRUDEDAREASOLID("));
        assert!(text.contains("IFCCIRCLEHOLLOWPROFILEDEF(.AREA.,'P0'"));
    }

    #[test]
    fn unknown_predefined_type_becomes_userdefined_and_degenerate_axes_fail() {
        assert_eq!(checked_literal("PLASTIC", SEGMENT_TYPES), "USERDEFINED");
        let mut m = IfcModel::new(ProjectInfo::default()).unwrap();
        let seg = PipeSegmentObject {
            name: "P".into(),
            object_type: "T".into(),
            predefined_type: "RIGIDSEGMENT".into(),
            start: [1.0; 3],
            end: [1.0; 3],
            outer_radius: 0.05,
            wall_thickness: 0.004,
            property_sets: vec![],
        };
        assert!(add_pipe_segment(&mut m, &seg).is_err());
    }
}
