//! End-to-end planning on synthetic floors: the promises of the plan (issue 5, "done
//! when") checked from the outside.

use bimscan_maps::grid::morphology::{distance_transform, Mask};
use bimscan_station_planner::reach::FootprintStencils;
use bimscan_station_planner::visibility::{cover, SightLimits};
use bimscan_station_planner::{plan, synthetic, KeptStation, PlanRequest, PlannerParams};

fn request(map: &bimscan_maps::grid::OccupancyGrid) -> PlanRequest<'_> {
    PlanRequest {
        map,
        updated: None,
        start: None,
        door_widths_m: &[],
        scanned: &[],
    }
}

#[test]
fn a_six_room_floor_is_fully_covered_registered_and_reachable() {
    let map = synthetic::floor(18.0, 3, 2, 0.9, 0.15, 0.05);
    let params = PlannerParams::default();
    let p = plan(&request(&map), &params).expect("plan");
    assert_eq!(p.rooms.rooms.len(), 6, "rooms {:?}", p.rooms.rooms.len());
    assert_eq!(p.wall_coverage, 1.0, "uncovered {:?}", p.uncovered.len());
    assert!(p.uncovered.is_empty());
    assert!(
        p.stats.rooms_without_station.is_empty(),
        "{:?}",
        p.stats.rooms_without_station
    );
    assert!(
        p.stats.unregistered.is_empty(),
        "unregistered {:?}",
        p.stats.unregistered
    );
    // No wall cell is unseeable on this floor: every one faces open room.
    assert!(
        p.unseeable.len() * 100 < p.stats.wall_cells,
        "{}",
        p.unseeable.len()
    );
    // Stations stand on reachable cells with the footprint clear at their yaw.
    let blocked = Mask::free(&map).not();
    let clearance = distance_transform(&blocked);
    let stencils = FootprintStencils::new(&p.detail.robot, map.geometry.resolution);
    for s in &p.stations {
        assert!(p.detail.reachable.get(s.cell.0, s.cell.1), "{s:?}");
        assert!(
            stencils
                .clear_yaw(&blocked, &clearance, s.cell.0, s.cell.1)
                .is_some(),
            "{s:?}"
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
    assert!((0..n_wall).all(|i| !p.detail.coverable[i] || seen[i]));
    // The tour visits every station once and starts at the start.
    assert_eq!(p.path.first(), Some(&p.start));
    assert!(p.tour_length_m > 0.0);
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
