//! GeometryToBIM (C8): mapping rules (eq. 11) give each pipe and elbow a BIM type and property
//! set; the result is written as IFC4 (IfcPipeSegment / IfcPipeFitting).

use crate::config::BimParams;
use crate::elbows::bend_frame;
use crate::error::{PipeError, Result};
use crate::model::{Elbow, Pipe, PipeNetwork};
use bimscan_bim::pipes_ifc::{pipes_ifc, ElbowObject, PipeSegmentObject, PropertySet};
use bimscan_bim::rules::{Catalogue, ParamValue, Params, RuleSet};
use bimscan_bim::step::{ProjectInfo, PropertyValue};
use nalgebra::Point3;
use serde::Serialize;

/// One mapped BIM object (written to `bim.json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BimObject {
    /// `pipe` or `elbow`.
    pub kind: String,
    /// Pipe or elbow id.
    pub id: u32,
    /// Rule that matched.
    pub rule: String,
    /// BIM object type.
    pub bim_type: String,
    /// IFC class.
    pub ifc_class: String,
    /// IFC predefined type literal.
    pub predefined_type: String,
    /// Property set name.
    pub property_set: String,
    /// Properties from the rule.
    pub properties: std::collections::BTreeMap<String, ParamValue>,
}

/// The rule parameters of a pipe.
pub fn pipe_params(p: &Pipe) -> Params {
    let d = p.direction();
    let vertical = d.z.abs() >= 10f64.to_radians().cos();
    let horizontal = d.z.abs() <= 10f64.to_radians().sin();
    let orientation = if vertical {
        "vertical"
    } else if horizontal {
        "horizontal"
    } else {
        "inclined"
    };
    let n = |x: f64| ParamValue::Number(x);
    [
        ("kind", ParamValue::Text("pipe".into())),
        ("radius", n(p.radius)),
        ("diameter", n(2.0 * p.radius)),
        ("length", n(p.length())),
        (
            "nominal",
            ParamValue::Text(p.nominal.clone().unwrap_or_default()),
        ),
        ("orientation", ParamValue::Text(orientation.into())),
        ("z_min", n(p.start[2].min(p.end[2]))),
        ("z_max", n(p.start[2].max(p.end[2]))),
        ("inliers", n(p.inliers as f64)),
        ("rms_mm", n(p.rms_mm)),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect()
}

/// The rule parameters of an elbow.
pub fn elbow_params(e: &Elbow) -> Params {
    let n = |x: f64| ParamValue::Number(x);
    let mut m: Params = [
        ("kind", ParamValue::Text("elbow".into())),
        ("radius", n(e.radius)),
        ("diameter", n(2.0 * e.radius)),
        ("angle_deg", n(e.angle_deg)),
        ("z", n(e.corner[2])),
    ]
    .into_iter()
    .map(|(k, v)| (k.to_string(), v))
    .collect();
    if let Some(b) = e.bend_radius {
        m.insert("bend_radius".into(), n(b));
    }
    m
}

/// Applies the rules: fills `bim_type` of every pipe and returns the mapped objects. Objects no
/// rule matches keep `bim_type: null` and are not written to IFC.
pub fn apply_rules(net: &mut PipeNetwork, rules: &RuleSet) -> Vec<BimObject> {
    let mut out = Vec::new();
    for p in net.pipes.iter_mut() {
        p.bim_type = None;
        if let Some(r) = rules.apply("IfcPipeSegment", &pipe_params(p)) {
            p.bim_type = Some(r.bim_type.clone());
            out.push(obj("pipe", p.id, r));
        }
    }
    for e in &net.elbows {
        if let Some(r) = rules.apply("IfcPipeFitting", &elbow_params(e)) {
            out.push(obj("elbow", e.id, r));
        }
    }
    out
}

fn obj(kind: &str, id: u32, r: &bimscan_bim::rules::Rule) -> BimObject {
    BimObject {
        kind: kind.into(),
        id,
        rule: r.name.clone(),
        bim_type: r.bim_type.clone(),
        ifc_class: r.ifc_class.clone(),
        predefined_type: r.predefined_type.clone(),
        property_set: r.property_set.clone(),
        properties: r.properties.clone(),
    }
}

fn props(
    rule_props: &std::collections::BTreeMap<String, ParamValue>,
) -> Vec<(String, PropertyValue)> {
    rule_props
        .iter()
        .map(|(k, v)| {
            let pv = match v {
                ParamValue::Number(x) => PropertyValue::Real(*x),
                ParamValue::Text(s) => PropertyValue::Label(s.clone()),
                ParamValue::Bool(b) => PropertyValue::Boolean(*b),
            };
            (k.clone(), pv)
        })
        .collect()
}

/// Writes the mapped network as IFC4 STEP text.
pub fn network_ifc(
    net: &PipeNetwork,
    objects: &[BimObject],
    catalogue: Option<&Catalogue>,
    project: ProjectInfo,
    file_name: &str,
    p: &BimParams,
) -> Result<String> {
    let wall = |radius: f64, nominal: Option<&str>| -> f64 {
        nominal
            .and_then(|n| catalogue.and_then(|c| c.by_name(n)))
            .and_then(|s| s.wall_mm)
            .map(|w| w / 1000.0)
            .unwrap_or(p.wall_fraction * radius)
    };
    let mut segments = Vec::new();
    for o in objects.iter().filter(|o| o.kind == "pipe") {
        let Some(pipe) = net.pipes.iter().find(|x| x.id == o.id) else {
            continue;
        };
        let evidence = PropertySet {
            name: "Pset_BimscanScanEvidence".into(),
            properties: vec![
                (
                    "Inliers".into(),
                    PropertyValue::Integer(pipe.inliers as i64),
                ),
                ("RmsResidualMm".into(), PropertyValue::Real(pipe.rms_mm)),
                ("MappingRule".into(), PropertyValue::Label(o.rule.clone())),
            ],
        };
        let mut dims = vec![
            (
                "OuterDiameter".into(),
                PropertyValue::Length(2.0 * pipe.radius),
            ),
            ("Length".into(), PropertyValue::Length(pipe.length())),
        ];
        if let Some(n) = &pipe.nominal {
            dims.push(("NominalSize".into(), PropertyValue::Label(n.clone())));
        }
        dims.extend(props(&o.properties));
        segments.push(PipeSegmentObject {
            name: format!("Pipe {}", pipe.id),
            object_type: o.bim_type.clone(),
            predefined_type: o.predefined_type.clone(),
            start: pipe.start,
            end: pipe.end,
            outer_radius: pipe.radius,
            wall_thickness: wall(pipe.radius, pipe.nominal.as_deref()),
            property_sets: vec![
                PropertySet {
                    name: o.property_set.clone(),
                    properties: dims,
                },
                evidence,
            ],
        });
    }
    let mut elbows = Vec::new();
    for o in objects.iter().filter(|o| o.kind == "elbow") {
        let Some(e) = net.elbows.iter().find(|x| x.id == o.id) else {
            continue;
        };
        let (Some(a), Some(b)) = (
            net.pipes.iter().find(|p| p.id == e.pipes[0]),
            net.pipes.iter().find(|p| p.id == e.pipes[1]),
        ) else {
            continue;
        };
        let corner = Point3::from(e.corner);
        let far = |p: &Pipe| {
            if (p.start_point() - corner).norm() > (p.end_point() - corner).norm() {
                p.start_point()
            } else {
                p.end_point()
            }
        };
        let d_in = (corner - far(a)).normalize();
        let d_out = (far(b) - corner).normalize();
        let bend = e
            .bend_radius
            .unwrap_or(p.default_bend_diameters * 2.0 * e.radius)
            .max(e.radius * 1.01);
        let Some((centre, u, _, _)) = bend_frame(&corner, &d_in, &d_out, bend) else {
            continue;
        };
        let start = centre + u * bend;
        let mut dims = vec![
            (
                "OuterDiameter".into(),
                PropertyValue::Length(2.0 * e.radius),
            ),
            (
                "Angle".into(),
                PropertyValue::Angle(e.angle_deg.to_radians()),
            ),
            ("BendRadius".into(), PropertyValue::Length(bend)),
            (
                "BendRadiusMeasured".into(),
                PropertyValue::Boolean(e.bend_radius.is_some()),
            ),
        ];
        dims.extend(props(&o.properties));
        elbows.push(ElbowObject {
            name: format!("Elbow {}", e.id),
            object_type: o.bim_type.clone(),
            predefined_type: o.predefined_type.clone(),
            start: start.coords.into(),
            direction_in: d_in.into(),
            direction_out: d_out.into(),
            bend_radius: bend,
            outer_radius: e.radius,
            wall_thickness: wall(e.radius, a.nominal.as_deref()),
            property_sets: vec![PropertySet {
                name: o.property_set.clone(),
                properties: dims,
            }],
        });
    }
    pipes_ifc(project, file_name, &segments, &elbows).map_err(|e| PipeError::Ifc(e.to_string()))
}
