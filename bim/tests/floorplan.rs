//! The bundled default site goes through bim's own IFC reader: walls, doors with their host
//! walls, columns, slabs and pipes come back; as-built offsets move only the truth model.

use bimscan_bim::floorplan::{write_floorplan, FloorPlan, Variant};
use bimscan_bim::{ElementKind, Model};

fn site() -> FloorPlan {
    let text = std::fs::read_to_string(concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/models/demo_site.yaml"
    ))
    .unwrap();
    serde_yaml::from_str(&text).unwrap()
}

#[test]
fn the_default_site_reads_back_through_the_ifc_path() {
    let plan = site();
    let (text, wall_ids) = write_floorplan(&plan, Variant::Design).unwrap();
    let (model, _warnings) = Model::from_bytes(text.as_bytes(), "demo_site.ifc").unwrap();
    assert_eq!(model.walls().count(), plan.walls.len());
    for id in &wall_ids {
        assert!(model.element_by_guid(id).is_some(), "wall {id} missing");
    }
    assert_eq!(model.doors().len(), plan.doors.len());
    assert!(
        model.doors().iter().all(|d| d.host_wall.is_some()),
        "every door knows its wall"
    );
    let count = |kind| {
        model
            .elements()
            .iter()
            .filter(|e| e.kind == kind && !e.mesh.is_empty())
            .count()
    };
    assert_eq!(count(ElementKind::Column), plan.columns.len());
    assert_eq!(count(ElementKind::Slab), 2);
    assert_eq!(
        count(ElementKind::Pipe),
        plan.pipes.len(),
        "pipes are meshed"
    );
    assert_eq!(
        count(ElementKind::PipeFitting),
        plan.elbows.len(),
        "elbows are meshed"
    );
}

#[test]
fn the_bundled_ifc_matches_its_description() {
    // bim/models/demo_site.ifc is generated from demo_site.yaml; this fails when they drift.
    let (text, _) = write_floorplan(&site(), Variant::Design).unwrap();
    let bundled =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/models/demo_site.ifc"))
            .unwrap();
    let body = |s: &str| {
        s.lines()
            .filter(|l| !l.starts_with("FILE_NAME"))
            .collect::<Vec<_>>()
            .join("\n")
    };
    assert!(
        body(&text) == body(&bundled),
        "regenerate with `bimscan demo --write-site bim/models/demo_site.ifc`"
    );
}

#[test]
fn asbuilt_offsets_move_the_truth_walls_only() {
    let plan = site();
    let (design, _) = write_floorplan(&plan, Variant::Design).unwrap();
    let (truth, _) = write_floorplan(&plan, Variant::AsBuilt).unwrap();
    let (d, _) = Model::from_bytes(design.as_bytes(), "d.ifc").unwrap();
    let (t, _) = Model::from_bytes(truth.as_bytes(), "t.ifc").unwrap();
    // Wall 4 (corridor south, along +x) is shifted by -18 mm along its left normal (+y).
    let ymax = |m: &Model| m.walls().nth(4).unwrap().element.mesh.bounds().unwrap().1[1];
    assert!(
        (ymax(&t) - ymax(&d) + 0.018).abs() < 1e-5,
        "{} vs {}",
        ymax(&t),
        ymax(&d)
    );
}

#[test]
fn a_door_outside_its_wall_is_refused() {
    let mut plan = site();
    plan.doors[0].offset = 100.0;
    let err = write_floorplan(&plan, Variant::Design).unwrap_err();
    assert!(err.to_string().contains("door 0"), "{err}");
}
