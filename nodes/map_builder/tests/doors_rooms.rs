//! Doors open: the two sides of every door are one free region. Doors closed: the spaces
//! fall apart into more regions (rooms separate).

use std::collections::HashSet;
use std::path::Path;

use bimscan_bim::Model;
use bimscan_map_builder::{build_maps, DoorMode, MapParams, StoreySelection};
use bimscan_maps::grid::raster::label_components;
use bimscan_maps::grid::FREE;

fn model(name: &str) -> Model {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/ifc")
        .join(name);
    Model::open(&p).unwrap().0
}

fn check(name: &str) {
    let model = model(name);
    let open = build_maps(&model, &StoreySelection::All, &MapParams::default()).unwrap();
    let closed = build_maps(
        &model,
        &StoreySelection::All,
        &MapParams {
            doors: DoorMode::Closed,
            ..MapParams::default()
        },
    )
    .unwrap();
    let mut doors_checked = 0;
    let mut split_storeys = 0;
    for (o, c) in open.iter().zip(&closed) {
        let g = o.raster.grid.geometry;
        let free = |m: &bimscan_maps::grid::OccupancyGrid| {
            m.data.iter().map(|v| *v == FREE).collect::<Vec<bool>>()
        };
        let (lo, _) = label_components(&g, &free(&o.raster.grid));
        let (lc, _) = label_components(&g, &free(&c.raster.grid));
        let label_at = |labels: &[u32], p: [f64; 2]| {
            g.cell_of(p[0], p[1])
                .map(|(c, r)| labels[r * g.width + c])
                .filter(|l| *l > 0)
        };
        for d in &o.bim.doors {
            let Some(geo) = &d.geometry else { continue };
            let reach = geo.depth.min(0.6) / 2.0 + 0.3;
            let side = |s: f64| {
                [
                    geo.center[0] + s * reach * geo.passage[0],
                    geo.center[1] + s * reach * geo.passage[1],
                ]
            };
            let (a, b) = (label_at(&lo, side(1.0)), label_at(&lo, side(-1.0)));
            if let (Some(a), Some(b)) = (a, b) {
                assert_eq!(
                    a, b,
                    "{name} {}: door {} does not connect its two sides with doors open",
                    o.dir_name, d.global_id
                );
                doors_checked += 1;
            }
        }
        let spaces: Vec<[f64; 2]> = o
            .bim
            .spaces
            .iter()
            .filter_map(|s| s.interior_point)
            .collect();
        let regions = |labels: &[u32]| {
            spaces
                .iter()
                .filter_map(|p| label_at(labels, *p))
                .collect::<HashSet<u32>>()
                .len()
        };
        let (ro, rc) = (regions(&lo), regions(&lc));
        assert!(
            rc >= ro,
            "{name} {}: closing doors merged regions ({ro} -> {rc})",
            o.dir_name
        );
        if rc > ro {
            split_storeys += 1;
        }
    }
    assert!(doors_checked > 0, "{name}: no door checked");
    assert!(
        split_storeys > 0,
        "{name}: closing doors never separated spaces"
    );
}

#[test]
fn fzk_haus_doors() {
    check("AC20-FZK-Haus.ifc");
}

#[test]
fn office_a_doors() {
    check("Office_A_20110811.ifc");
}
