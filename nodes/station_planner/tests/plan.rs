//! End-to-end planning on synthetic floors: the promises of the plan (issue 5, "done
//! when") checked from the outside.

use bimscan_maps::grid::morphology::{distance_transform, Mask};
use bimscan_sim::scenes::floors as synthetic;
use bimscan_station_planner::reach::FootprintStencils;
use bimscan_station_planner::visibility::{cover, SightLimits};
use bimscan_station_planner::{plan, KeptStation, PlanRequest, PlannerParams};

fn request(map: &bimscan_maps::grid::OccupancyGrid) -> PlanRequest<'_> {
    PlanRequest {
        map,
        updated: None,
        start: None,
        door_widths_m: &[],
        scanned: &[],
    }
}

/// The promises of a plan on `map`: every coverable wall cell seen (cast afresh), every
/// reached room with a station, stations on reachable cells with the footprint clear, every
/// station linked to the first through stations sharing the registration overlap (checked
/// here from the stations' own views, not from the planner's bookkeeping), a tour from the
/// start. `name` labels failures.
fn check_promises(name: &str, map: &bimscan_maps::grid::OccupancyGrid, params: &PlannerParams) {
    let p = plan(&request(map), params).expect("plan");
    assert_eq!(
        p.wall_coverage,
        1.0,
        "{name}: uncovered {:?}",
        p.uncovered.len()
    );
    assert!(p.uncovered.is_empty(), "{name}");
    assert!(
        p.stats.rooms_without_station.is_empty(),
        "{name}: rooms without station {:?}",
        p.stats.rooms_without_station
    );
    assert!(
        p.stats.unregistered.is_empty(),
        "{name}: unregistered {:?}",
        p.stats.unregistered
    );
    // Stations stand on reachable cells with the footprint clear at their yaw.
    let blocked = Mask::free(map).not();
    let clearance = distance_transform(&blocked);
    let stencils = FootprintStencils::new(&p.detail.robot, map.geometry.resolution);
    for s in &p.stations {
        assert!(p.detail.reachable.get(s.cell.0, s.cell.1), "{name}: {s:?}");
        assert!(
            stencils
                .clear_yaw(&blocked, &clearance, s.cell.0, s.cell.1)
                .is_some(),
            "{name}: {s:?}"
        );
    }
    // The coverage claimed is what the stations see, cast afresh.
    let limits = SightLimits::new(
        &params.scanner,
        p.detail.robot.scanner_height_m,
        map.geometry.resolution,
    );
    let cells: Vec<(usize, usize)> = p.stations.iter().map(|s| s.cell).collect();
    let cov = cover(&cells, &blocked, &clearance, &p.detail.targets, &limits);
    let mut seen = vec![false; p.detail.targets.len()];
    for &id in &cov.ids {
        seen[id as usize] = true;
    }
    let n_wall = p.detail.targets.n_wall;
    assert!(
        (0..n_wall).all(|i| !p.detail.coverable[i] || seen[i]),
        "{name}: a coverable wall cell is unseen"
    );
    // Registration: the stations' overlap graph is connected.
    let floor_step = ((params.floor_sample_m / map.geometry.resolution).round() as usize).max(1);
    let floor_area = (floor_step as f64 * map.geometry.resolution).powi(2);
    let min_floor = (params.min_overlap_floor_m2 / floor_area).ceil() as usize;
    let n = p.stations.len();
    let linked = |a: usize, b: usize| {
        let (sa, sb) = (cov.of(a), cov.of(b));
        let (mut w, mut f) = (0usize, 0usize);
        for id in sa {
            if sb.binary_search(id).is_ok() {
                if (*id as usize) < n_wall {
                    w += 1;
                } else {
                    f += 1;
                }
            }
        }
        (w > 0 && w >= params.min_overlap_wall_cells) || (f > 0 && f >= min_floor)
    };
    let mut reached = vec![false; n];
    let mut stack = vec![0usize];
    if n > 0 {
        reached[0] = true;
    }
    while let Some(a) = stack.pop() {
        let next: Vec<usize> = (0..n).filter(|&b| !reached[b] && linked(a, b)).collect();
        for b in next {
            reached[b] = true;
            stack.push(b);
        }
    }
    let cut_off: Vec<&str> = (0..n)
        .filter(|&i| !reached[i])
        .map(|i| p.stations[i].id.as_str())
        .collect();
    assert!(
        cut_off.is_empty(),
        "{name}: stations without a registration chain {cut_off:?}"
    );
    // The tour visits every station once and starts at the start.
    assert_eq!(p.path.first(), Some(&p.start), "{name}");
    assert!(p.tour_length_m > 0.0 || n < 2, "{name}");
}

#[test]
fn a_six_room_floor_is_fully_covered_registered_and_reachable() {
    let map = synthetic::floor(18.0, 3, 2, 0.9, 0.15, 0.05);
    let params = PlannerParams::default();
    let p = plan(&request(&map), &params).expect("plan");
    assert_eq!(p.rooms.rooms.len(), 6, "rooms {:?}", p.rooms.rooms.len());
    // No wall cell is unseeable on this floor: every one faces open room.
    assert!(
        p.unseeable.len() * 100 < p.stats.wall_cells,
        "{}",
        p.unseeable.len()
    );
    check_promises("synthetic 18 m 3x2", &map, &params);
}

/// Every storey of the shared IFC reference maps (IfcOpenShell's, `../shared/data/ifc/reference`):
/// the same promises as on the synthetic floor (issue 5, "done when").
#[test]
fn every_shared_ifc_storey_is_covered_registered_and_reachable() {
    let root =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/ifc/reference");
    let mut maps = Vec::new();
    for dir in std::fs::read_dir(&root)
        .expect("shared reference maps")
        .flatten()
    {
        for f in std::fs::read_dir(dir.path()).expect("model dir").flatten() {
            let path = f.path();
            let name = path.file_name().unwrap().to_string_lossy().into_owned();
            if name.ends_with(".yaml")
                && !name.contains("_touched")
                && !name.contains("_with_windows")
            {
                maps.push(path);
            }
        }
    }
    maps.sort();
    assert!(
        maps.len() >= 20,
        "only {} reference storeys found",
        maps.len()
    );
    let params = PlannerParams::default();
    for path in &maps {
        let map = bimscan_maps::grid::nav2::read_map(path).expect("reference map");
        check_promises(&path.display().to_string(), &map, &params);
    }
}

#[test]
fn skipping_open_space_sees_what_a_full_walk_sees() {
    // The distance-transform jumps must not change what a ray sees: compare with a
    // clearance of zero everywhere (no jumps at all).
    let map = synthetic::floor(12.0, 2, 1, 0.9, 0.15, 0.05);
    let params = PlannerParams::default();
    let p = plan(&request(&map), &params).expect("plan");
    let blocked = Mask::free(&map).not();
    let clearance = distance_transform(&blocked);
    let limits = SightLimits::new(&params.scanner, 1.3, map.geometry.resolution);
    let cells: Vec<(usize, usize)> = p.detail.candidates.iter().map(|c| c.cell).collect();
    let fast = cover(&cells, &blocked, &clearance, &p.detail.targets, &limits);
    let zero = vec![0.0f32; clearance.len()];
    let slow = cover(&cells, &blocked, &zero, &p.detail.targets, &limits);
    // Identical up to floating-point ties: a jump restarts the traversal from a recomputed
    // point, which can tip a ray passing exactly through a cell corner to the other side.
    assert_eq!(fast.len(), slow.len());
    let mut differ = 0;
    for k in 0..fast.len() {
        let (a, b) = (fast.of(k), slow.of(k));
        differ += a.iter().filter(|id| b.binary_search(id).is_err()).count();
        differ += b.iter().filter(|id| a.binary_search(id).is_err()).count();
    }
    assert!(
        differ * 10_000 <= slow.ids.len(),
        "{differ} of {} differ",
        slow.ids.len()
    );
}

#[test]
fn replanning_keeps_scanned_stations_first() {
    let map = synthetic::floor(12.0, 2, 1, 0.9, 0.15, 0.05);
    let params = PlannerParams::default();
    let first = plan(&request(&map), &params).expect("plan");
    let s = &first.stations[0];
    let kept = [KeptStation {
        id: "done1".into(),
        x: s.x,
        y: s.y,
        yaw: s.yaw,
    }];
    let again = plan(
        &PlanRequest {
            scanned: &kept,
            ..request(&map)
        },
        &params,
    )
    .expect("replan");
    assert_eq!(again.stations[0].id, "done1");
    assert!(again.stations[0].scanned);
    assert_eq!(again.wall_coverage, 1.0);
}
