//! Broken input never panics; warnings name the entity and its line; one bad element does
//! not lose the rest. Built on a tiny hand-written IFC4 model with a known answer.

use bimscan_bim::{BimError, ElementKind, Model, WarningKind};

/// One storey at z = 0; wall W1 is the box [1,5] x [2,2.2] x [0,3] (m); wall W2 is the
/// box [1,1.2] x [2.2,6] x [0,3] (its own extrusion).
const GOOD: &str = r#"ISO-10303-21;
HEADER;
FILE_DESCRIPTION((''),'2;1');
FILE_NAME('t.ifc','2024-01-01T00:00:00',(''),(''),'','','');
FILE_SCHEMA(('IFC4'));
ENDSEC;
DATA;
#1=IFCPROJECT('0YvctVUKr0kugbFTf53O9L',$,'P',$,$,$,$,(#10),#2);
#2=IFCUNITASSIGNMENT((#3));
#3=IFCSIUNIT(*,.LENGTHUNIT.,$,.METRE.);
#4=IFCCARTESIANPOINT((0.,0.,0.));
#5=IFCAXIS2PLACEMENT3D(#4,$,$);
#10=IFCGEOMETRICREPRESENTATIONCONTEXT($,'Model',3,1.E-05,#5,$);
#11=IFCGEOMETRICREPRESENTATIONSUBCONTEXT('Body','Model',*,*,*,*,#10,$,.MODEL_VIEW.,$);
#20=IFCLOCALPLACEMENT($,#5);
#21=IFCBUILDINGSTOREY('2YvctVUKr0kugbFTf53O9L',$,'Ground',$,$,#20,$,$,.ELEMENT.,0.);
#30=IFCLOCALPLACEMENT(#20,#31);
#31=IFCAXIS2PLACEMENT3D(#32,$,$);
#32=IFCCARTESIANPOINT((1.,2.,0.));
#40=IFCRECTANGLEPROFILEDEF(.AREA.,$,#41,4.,0.2);
#41=IFCAXIS2PLACEMENT2D(#42,$);
#42=IFCCARTESIANPOINT((2.,0.1));
#43=IFCDIRECTION((0.,0.,1.));
#44=IFCEXTRUDEDAREASOLID(#40,#5,#43,3.);
#45=IFCSHAPEREPRESENTATION(#11,'Body','SweptSolid',(#44));
#46=IFCPRODUCTDEFINITIONSHAPE($,$,(#45));
#50=IFCWALL('3YvctVUKr0kugbFTf53O9L',$,'W1',$,$,#30,#46,$,$);
#51=IFCRECTANGLEPROFILEDEF(.AREA.,$,#52,0.2,3.8);
#52=IFCAXIS2PLACEMENT2D(#53,$);
#53=IFCCARTESIANPOINT((0.1,2.1));
#54=IFCEXTRUDEDAREASOLID(#51,#5,#43,3.);
#55=IFCSHAPEREPRESENTATION(#11,'Body','SweptSolid',(#54));
#56=IFCPRODUCTDEFINITIONSHAPE($,$,(#55));
#57=IFCLOCALPLACEMENT(#20,#58);
#58=IFCAXIS2PLACEMENT3D(#59,$,$);
#59=IFCCARTESIANPOINT((1.,0.,0.));
#60=IFCWALL('5YvctVUKr0kugbFTf53O9L',$,'W2',$,$,#57,#56,$,$);
#70=IFCRELCONTAINEDINSPATIALSTRUCTURE('4YvctVUKr0kugbFTf53O9L',$,$,$,(#50,#60),#21);
ENDSEC;
END-ISO-10303-21;
"#;

fn line_of(text: &str, needle: &str) -> usize {
    text.lines()
        .position(|l| l.starts_with(needle))
        .expect("needle present")
        + 1
}

#[test]
fn good_model_has_the_known_answer() {
    let (model, warnings) = Model::from_bytes(GOOD.as_bytes(), "good.ifc").unwrap();
    assert!(warnings.is_empty(), "{warnings:?}");
    assert_eq!(model.info().schema, "IFC4");
    assert_eq!(model.storeys().len(), 1);
    assert_eq!(model.storeys()[0].name, "Ground");
    let walls: Vec<_> = model.walls().collect();
    assert_eq!(walls.len(), 2);
    let w1 = model.element_by_guid("3YvctVUKr0kugbFTf53O9L").unwrap();
    assert_eq!(w1.kind, ElementKind::Wall);
    assert_eq!(w1.storey, Some(0));
    assert!(
        (w1.mesh.volume() - 2.4).abs() < 1e-4,
        "volume {}",
        w1.mesh.volume()
    );
    let (lo, hi) = w1.mesh.bounds().unwrap();
    for (a, b) in lo
        .iter()
        .zip([1.0, 2.0, 0.0])
        .chain(hi.iter().zip([5.0, 2.2, 3.0]))
    {
        assert!((a - b).abs() < 1e-5, "bounds {lo:?} {hi:?}");
    }
    let g = walls
        .iter()
        .find(|w| w.element.name == "W1")
        .unwrap()
        .geometry();
    assert!((g.thickness.unwrap() - 0.2).abs() < 1e-5);
    assert!((g.height.unwrap() - 3.0).abs() < 1e-5);
    assert_eq!(g.faces.len(), 4);
}

#[test]
fn not_step_is_an_error() {
    let err = Model::from_bytes(b"hello world", "x.ifc").unwrap_err();
    assert!(matches!(err, BimError::NotStep { .. }), "{err}");
    let err = Model::from_bytes(
        b"ISO-10303-21;\nHEADER;\nENDSEC;\nDATA;\nENDSEC;\nEND-ISO-10303-21;\n",
        "x.ifc",
    )
    .unwrap_err();
    assert!(matches!(err, BimError::Empty { .. }), "{err}");
    let missing = Model::open(std::path::Path::new("/nonexistent/none.ifc")).unwrap_err();
    assert!(matches!(missing, BimError::Io { .. }));
}

#[test]
fn truncated_file_keeps_what_is_complete() {
    let cut = GOOD.find("#56=").unwrap();
    let text = &GOOD[..cut + 10];
    let (model, warnings) = Model::from_bytes(text.as_bytes(), "cut.ifc").unwrap();
    assert!(
        warnings.iter().any(|w| w.kind == WarningKind::Truncated),
        "{warnings:?}"
    );
    // W1 is complete before the cut and must survive with its geometry.
    let w1 = model
        .element_by_guid("3YvctVUKr0kugbFTf53O9L")
        .expect("W1 kept");
    assert!(!w1.mesh.is_empty());
}

#[test]
fn dangling_reference_names_entity_and_line() {
    let text = GOOD.replace(
        "#50=IFCWALL('3YvctVUKr0kugbFTf53O9L',$,'W1',$,$,#30,#46",
        "#50=IFCWALL('3YvctVUKr0kugbFTf53O9L',$,'W1',$,$,#30,#999",
    );
    let (model, warnings) = Model::from_bytes(text.as_bytes(), "dangling.ifc").unwrap();
    let w = warnings
        .iter()
        .find(|w| w.entity == Some(50))
        .unwrap_or_else(|| panic!("no warning for #50: {warnings:?}"));
    assert_eq!(w.line, Some(line_of(&text, "#50=")));
    assert_eq!(w.class.as_deref(), Some("IFCWALL"));
    assert!(w.to_string().contains("#50"), "{w}");
    // the other wall is intact
    let w2 = model.element_by_guid("5YvctVUKr0kugbFTf53O9L").unwrap();
    assert!((w2.mesh.volume() - 0.2 * 3.8 * 3.0).abs() < 1e-4);
    // W1 is kept as an element without mesh
    assert!(model
        .element_by_guid("3YvctVUKr0kugbFTf53O9L")
        .unwrap()
        .mesh
        .is_empty());
}

#[test]
fn cyclic_placement_is_a_warning_not_a_hang() {
    // #30 relative to #57, #57 relative to #30: a cycle.
    let text = GOOD
        .replace(
            "#30=IFCLOCALPLACEMENT(#20,#31);",
            "#30=IFCLOCALPLACEMENT(#57,#31);",
        )
        .replace(
            "#57=IFCLOCALPLACEMENT(#20,#58);",
            "#57=IFCLOCALPLACEMENT(#30,#58);",
        );
    let (model, warnings) = Model::from_bytes(text.as_bytes(), "cyclic.ifc").unwrap();
    assert!(
        warnings.iter().any(
            |w| matches!(w.entity, Some(50) | Some(60) | Some(30) | Some(57)) && w.line.is_some()
        ),
        "{warnings:?}"
    );
    assert_eq!(model.storeys().len(), 1);
}

#[test]
fn unknown_and_abstract_entities_are_reported() {
    let text = GOOD.replace(
        "ENDSEC;\nEND-ISO",
        "#80=IFCFOOBAR(1,2);\n#81=IFCBUILDINGELEMENT('6YvctVUKr0kugbFTf53O9L',$,$,$,$,$,$,$);\nENDSEC;\nEND-ISO",
    );
    let (model, warnings) = Model::from_bytes(text.as_bytes(), "odd.ifc").unwrap();
    let unknown = warnings
        .iter()
        .find(|w| w.kind == WarningKind::UnknownEntity)
        .expect("unknown reported");
    assert_eq!(
        (unknown.entity, unknown.line),
        (Some(80), Some(line_of(&text, "#80=")))
    );
    let abs = warnings
        .iter()
        .find(|w| w.kind == WarningKind::AbstractEntity)
        .expect("abstract reported");
    assert_eq!(
        (abs.entity, abs.line),
        (Some(81), Some(line_of(&text, "#81=")))
    );
    assert_eq!(model.walls().count(), 2);
}

#[test]
fn millimetre_units_scale_to_metres() {
    let text = GOOD
        .replace(
            "#3=IFCSIUNIT(*,.LENGTHUNIT.,$,.METRE.);",
            "#3=IFCSIUNIT(*,.LENGTHUNIT.,.MILLI.,.METRE.);",
        )
        .replace(
            "#32=IFCCARTESIANPOINT((1.,2.,0.));",
            "#32=IFCCARTESIANPOINT((1000.,2000.,0.));",
        )
        .replace(
            "#40=IFCRECTANGLEPROFILEDEF(.AREA.,$,#41,4.,0.2);",
            "#40=IFCRECTANGLEPROFILEDEF(.AREA.,$,#41,4000.,200.);",
        )
        .replace(
            "#42=IFCCARTESIANPOINT((2.,0.1));",
            "#42=IFCCARTESIANPOINT((2000.,100.));",
        )
        .replace(
            "#44=IFCEXTRUDEDAREASOLID(#40,#5,#43,3.);",
            "#44=IFCEXTRUDEDAREASOLID(#40,#5,#43,3000.);",
        );
    let (model, _) = Model::from_bytes(text.as_bytes(), "mm.ifc").unwrap();
    assert!((model.info().length_unit_to_m - 0.001).abs() < 1e-12);
    let w1 = model.element_by_guid("3YvctVUKr0kugbFTf53O9L").unwrap();
    assert!(
        (w1.mesh.volume() - 2.4).abs() < 1e-3,
        "{}",
        w1.mesh.volume()
    );
    let (_, hi) = w1.mesh.bounds().unwrap();
    assert!(
        (hi[0] - 5.0).abs() < 1e-4 && (hi[2] - 3.0).abs() < 1e-4,
        "{hi:?}"
    );
}
