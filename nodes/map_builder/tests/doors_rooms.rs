//! Doors open: the two sides of a door are one free region whenever they are one region in
//! the IfcOpenShell reference map (some models do not cut their doors out of the host wall:
//! Office_A's toilet-cubicle doors stand in uncut partitions, and IfcOpenShell shows them
//! closed too), and at least one door per model does connect. Doors closed: the spaces fall
//! apart into more regions (rooms separate).

use std::collections::HashSet;
use std::path::Path;

use bimscan_bim::Model;
use bimscan_map_builder::{build_maps, DoorMode, MapParams, StoreySelection};
use bimscan_maps::grid::nav2::read_map;
use bimscan_maps::grid::raster::label_components;
use bimscan_maps::grid::{OccupancyGrid, FREE};

fn model(name: &str) -> Model {
    let p = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/ifc")
        .join(name);
    Model::open(&p).unwrap().0
}

/// The free regions of a map and a lookup of the region at a world point.
struct Regions {
    grid: OccupancyGrid,
    labels: Vec<u32>,
}

impl Regions {
    fn of(grid: OccupancyGrid) -> Self {
        let free: Vec<bool> = grid.data.iter().map(|v| *v == FREE).collect();
        let (labels, _) = label_components(&grid.geometry, &free);
        Self { grid, labels }
    }
    fn at(&self, p: [f64; 2]) -> Option<u32> {
        let g = &self.grid.geometry;
        g.cell_of(p[0], p[1])
            .map(|(c, r)| self.labels[r * g.width + c])
            .filter(|l| *l > 0)
    }
}

fn check(name: &str) {
    let reference_dir = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/ifc/reference")
        .join(name.trim_end_matches(".ifc"));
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
    let mut doors_connected = 0;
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
        let reference = Regions::of(
            read_map(&reference_dir.join(format!("{}.yaml", o.dir_name)))
                .unwrap_or_else(|e| panic!("{name} {}: reference map: {e}", o.dir_name)),
        );
        for d in &o.bim.doors {
            let Some(geo) = &d.geometry else { continue };
            let reach = geo.depth.min(0.6) / 2.0 + 0.3;
            let side = |s: f64| {
                [
                    geo.center[0] + s * reach * geo.passage[0],
                    geo.center[1] + s * reach * geo.passage[1],
                ]
            };
            let (ra, rb) = (reference.at(side(1.0)), reference.at(side(-1.0)));
            let (a, b) = (label_at(&lo, side(1.0)), label_at(&lo, side(-1.0)));
            if let (Some(ra), Some(rb), Some(a), Some(b)) = (ra, rb, a, b) {
                assert_eq!(
                    a == b,
                    ra == rb,
                    "{name} {}: door {} ({}) connects its sides {} but in the IfcOpenShell reference {}",
                    o.dir_name,
                    d.global_id,
                    d.name,
                    a == b,
                    ra == rb
                );
                doors_connected += usize::from(a == b);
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
    assert!(
        doors_connected > 0,
        "{name}: no door connects its two sides"
    );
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
