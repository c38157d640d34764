//! The station_planner node's algorithm, usable without DDS: where a FARO scanner on a
//! Ridgeback must stand so that every reachable wall surface of a storey is scanned, with
//! as few stations as possible, each registrable to an earlier one, in a short drive.
//!
//! Pipeline ([`plan`]): rooms ([`bimscan_maps::grid::rooms`]) → robot geometry (from the
//! URDF through [`bimscan_core::robot`]) and reachability ([`reach`]) → candidates and their
//! visibility ([`visibility`]) → greedy per room, verification, redundancy removal
//! ([`select`]) → tour ([`tour`]). [`render`] draws `rooms.png` and `plan.png`; [`output`]
//! writes `stations.json`; [`bim`] reads door widths.
//! Re-planning after an obstacle update is the same call with `updated` and `scanned` set.

pub mod bim;
pub mod error;
pub mod output;
pub mod params;
pub mod reach;
pub mod render;
pub mod ros;
pub mod select;
pub mod tour;
pub mod visibility;

use std::collections::VecDeque;

use rayon::prelude::*;
use std::time::Instant;

use bimscan_maps::grid::morphology::Mask;
use bimscan_maps::grid::rooms::{
    label_components, segment_rooms, Connectivity, RoomMap, RoomParams,
};
use bimscan_maps::grid::OccupancyGrid;

pub use error::PlanError;
pub use params::PlannerParams;

use reach::{
    candidates, reachability, robot_geometry, route_candidates, Candidate, FootprintStencils,
    RobotGeometry,
};
use select::{bridge, select, SelectParams, Selection};
use tour::TourGrid;
use visibility::{cover, targets, Coverage, SightLimits, Targets};

/// Above this many tour-grid blocks the distance matrix runs on a coarser grid.
const MATRIX_BLOCKS: usize = 100_000;
/// Largest block edge of the distance matrix's grid, m.
const MATRIX_BLOCK_MAX_M: f64 = 0.5;

/// A station that was already scanned and must stay in the plan.
#[derive(Debug, Clone, PartialEq)]
pub struct KeptStation {
    /// Its id.
    pub id: String,
    /// Position, m.
    pub x: f64,
    /// Position, m.
    pub y: f64,
    /// Heading, rad.
    pub yaw: f64,
}

/// What to plan on.
#[derive(Debug, Clone, Copy)]
pub struct PlanRequest<'a> {
    /// The BIM map: its occupied cells are the walls to scan.
    pub map: &'a OccupancyGrid,
    /// The map with obstacles (same grid), when the obstacle mapper has updated it:
    /// obstacles block sight and stations but are not surfaces to scan.
    pub updated: Option<&'a OccupancyGrid>,
    /// Start of the robot, m; `None`: the middle of the largest drivable region.
    pub start: Option<[f64; 2]>,
    /// Door widths from the BIM (m); empty: `rooms.door_width_m`.
    pub door_widths_m: &'a [f64],
    /// Stations already scanned, kept first.
    pub scanned: &'a [KeptStation],
}

/// One planned station.
#[derive(Debug, Clone, PartialEq)]
pub struct Station {
    /// Id, `s01`, `s02`, ... in tour order (kept stations keep theirs).
    pub id: String,
    /// Position, m (cell centre).
    pub x: f64,
    /// Position, m.
    pub y: f64,
    /// Heading at which the footprint is clear, rad.
    pub yaw: f64,
    /// Room label (0 = none).
    pub room: u32,
    /// Position in the tour, 0-based (kept stations first).
    pub order: usize,
    /// True for a kept (already scanned) station.
    pub scanned: bool,
    /// Grid cell (col, row).
    pub cell: (usize, usize),
}

/// Counts and timings of one plan.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PlanStats {
    /// Candidates evaluated.
    pub candidates: usize,
    /// Wall surface cells in the reachable area.
    pub wall_cells: usize,
    /// Wall cells some candidate sees.
    pub coverable_wall_cells: usize,
    /// Floor samples in the reachable area.
    pub floor_samples: usize,
    /// Stations from the per-room greedy / the verification / removed as redundant.
    pub from_rooms: usize,
    /// Added by the verification pass.
    pub from_verification: usize,
    /// Removed as redundant.
    pub removed: usize,
    /// Inserted as registration bridges.
    pub bridges: usize,
    /// Candidates added along the drive between unregistered and registered stations.
    pub route_candidates: usize,
    /// Selection-order indices of stations without a registration partner.
    pub unregistered: Vec<usize>,
    /// Rooms without a reachable station position.
    pub rooms_without_station: Vec<u32>,
    /// Rooms holding a cell the robot reaches.
    pub rooms_reached: usize,
    /// Widest door closed for the room split, m.
    pub door_width_m: f64,
    /// Seconds per stage: rooms, reach, candidates, visibility, selection, tour.
    pub seconds: [f64; 6],
    /// Process CPU seconds (user + system, all threads) per stage, in the same order (NaN
    /// where the system does not tell).
    pub cpu_seconds: [f64; 6],
}

/// A plan and what it rests on.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Stations in tour order.
    pub stations: Vec<Station>,
    /// The room split.
    pub rooms: RoomMap,
    /// Fraction of coverable wall cells seen.
    pub wall_coverage: f64,
    /// Fraction of floor samples seen.
    pub floor_coverage: f64,
    /// Coverable wall cells no station sees, m.
    pub uncovered: Vec<[f64; 2]>,
    /// Wall cells of the reachable area no candidate position sees at all, m.
    pub unseeable: Vec<[f64; 2]>,
    /// The drive: start, then through the stations in order, m.
    pub path: Vec<[f64; 2]>,
    /// Its length, m.
    pub tour_length_m: f64,
    /// The start used, m.
    pub start: [f64; 2],
    /// Counts and timings.
    pub stats: PlanStats,
    /// Intermediate results for drawing and checking.
    pub detail: PlanDetail,
}

/// Intermediate results of a plan.
#[derive(Debug, Clone)]
pub struct PlanDetail {
    /// The robot model used.
    pub robot: RobotGeometry,
    /// Cells the robot centre can reach.
    pub reachable: Mask,
    /// Free cells connected to the reachable region (what the plan is for).
    pub area: Mask,
    /// The targets.
    pub targets: Targets,
    /// Per target: seen by a station of the plan.
    pub seen: Vec<bool>,
    /// Per target: seen by some candidate.
    pub coverable: Vec<bool>,
    /// Per station (tour order): the target ids it sees.
    pub station_sees: Vec<Vec<u32>>,
    /// Obstacles: occupied in `updated`, not in the BIM map.
    pub obstacles: Mask,
    /// Every candidate evaluated (kept stations first).
    pub candidates: Vec<Candidate>,
    /// What each candidate sees (the set-cover instance the selection solved).
    pub coverage: Coverage,
}

/// Plans stations (see the crate documentation).
pub fn plan(req: &PlanRequest, params: &PlannerParams) -> Result<Plan, PlanError> {
    params.validate()?;
    let map = req.map;
    let g = map.geometry;
    if g.is_empty() || map.data.len() != g.len() {
        return Err(PlanError::Map(format!(
            "grid {}x{} holds {} cells",
            g.width,
            g.height,
            map.data.len()
        )));
    }
    if !(g.resolution.is_finite() && g.resolution > 0.0) {
        return Err(PlanError::Map(format!(
            "resolution {} is not positive",
            g.resolution
        )));
    }
    if let Some(u) = req.updated {
        if u.geometry != g || u.data.len() != map.data.len() {
            return Err(PlanError::Map(format!(
                "the updated map's grid {:?} differs from the BIM map's {:?}",
                u.geometry, g
            )));
        }
    }
    let mut stats = PlanStats::default();
    let robot = robot_geometry(params)?;
    let t0 = Instant::now();
    let c0 = bimscan_core::resources::process_cpu_s();

    // Rooms from the BIM map (obstacles do not split rooms).
    let door_width_m = req
        .door_widths_m
        .iter()
        .copied()
        .filter(|w| w.is_finite() && *w > 0.0)
        .fold(None, |a: Option<f64>, w| Some(a.map_or(w, |a| a.max(w))))
        .map_or(params.rooms.door_width_m, |w| {
            w + params.rooms.door_margin_m
        });
    stats.door_width_m = door_width_m;
    let rooms = segment_rooms(
        map,
        &RoomParams {
            door_width_m,
            min_room_area_m2: params.rooms.min_room_area_m2,
        },
    );
    let t1 = Instant::now();
    let c1 = bimscan_core::resources::process_cpu_s();

    // What blocks the robot and the scanner: anything not free in the newest map.
    let newest = req.updated.unwrap_or(map);
    let free = Mask::free(newest);
    let blocked = free.not();
    let walls = Mask::occupied(map);
    let obstacles = Mask::occupied(newest).and(&walls.not());
    let reach = reachability(&blocked, &g, &robot, req.start)?;
    let start = g.cell_center(reach.start_cell.0, reach.start_cell.1);
    // The area to plan: free regions the robot reaches.
    let comps = label_components(&free, Connectivity::Four);
    let mut wanted = vec![false; comps.count as usize + 1];
    for (i, &r) in reach.reachable.data.iter().enumerate() {
        if r {
            wanted[comps.labels[i] as usize] = true;
        }
    }
    wanted[0] = false;
    let area = Mask {
        width: g.width,
        height: g.height,
        data: comps.labels.iter().map(|&l| wanted[l as usize]).collect(),
    };
    let t2 = Instant::now();
    let c2 = bimscan_core::resources::process_cpu_s();

    // Candidates, with the kept stations first.
    let stencils = FootprintStencils::new(&robot, g.resolution);
    let mut cands: Vec<Candidate> = Vec::new();
    for k in req.scanned {
        let cell = g.cell_of(k.x, k.y).ok_or_else(|| {
            PlanError::Map(format!(
                "kept station {} at ({:.2}, {:.2}) is outside the map",
                k.id, k.x, k.y
            ))
        })?;
        cands.push(Candidate {
            cell,
            yaw: k.yaw,
            room: rooms.labels[cell.1 * g.width + cell.0],
        });
    }
    let fixed: Vec<usize> = (0..cands.len()).collect();
    cands.extend(candidates(
        &reach,
        &blocked,
        &rooms,
        &g,
        &stencils,
        params.candidate_spacing_m,
        params.max_candidate_spacing_m,
        params.candidates_per_room,
    ));
    stats.candidates = cands.len();
    let t3 = Instant::now();
    let c3 = bimscan_core::resources::process_cpu_s();

    // Visibility.
    let floor_step = ((params.floor_sample_m / g.resolution).round() as usize).max(1);
    let floor_area = (floor_step as f64 * g.resolution).powi(2);
    let tg = targets(&area, &walls, &rooms.labels, floor_step, floor_area);
    let limits = SightLimits::new(&params.scanner, robot.scanner_height_m, g.resolution);
    let cells: Vec<(usize, usize)> = cands.iter().map(|c| c.cell).collect();
    let mut cov: Coverage = cover(&cells, &blocked, &reach.clearance, &tg, &limits);
    let t4 = Instant::now();
    let c4 = bimscan_core::resources::process_cpu_s();

    // Selection.
    let cand_room: Vec<u32> = cands.iter().map(|c| c.room).collect();
    let room_order = room_order(&rooms, &reach.reachable, reach.start_cell, start, g.width);
    let select_params = SelectParams {
        room_target: params.room_coverage_target,
        floor_weight: params.floor_weight,
        min_overlap_wall: params.min_overlap_wall_cells,
        min_overlap_floor: (params.min_overlap_floor_m2 / floor_area).ceil() as usize,
    };
    let mut sel = select(&cov, &tg, &cand_room, &room_order, &fixed, select_params);
    let tour_factor = (params.tour_cell_m / g.resolution).round().max(1.0) as usize;
    let tour_grid = TourGrid::new(&reach.reachable, tour_factor);
    // Stations that still register with none of the first group: candidates every
    // `candidate_spacing_m` along the drive from the group to the nearest registered
    // station overlap each other, so the bridge pass can chain them across.
    if !sel.unregistered.is_empty() {
        let extra = candidates_towards_partners(
            &sel,
            &cands,
            &tour_grid,
            &blocked,
            &reach,
            &stencils,
            &rooms,
            &g,
            params.candidate_spacing_m,
        );
        if !extra.is_empty() {
            let cells: Vec<(usize, usize)> = extra.iter().map(|c| c.cell).collect();
            cov.append(&cover(&cells, &blocked, &reach.clearance, &tg, &limits));
            stats.route_candidates = extra.len();
            cands.extend(extra);
            sel = bridge(&cov, &tg, sel, fixed.len(), select_params);
        }
    }
    let t5 = Instant::now();
    let c5 = bimscan_core::resources::process_cpu_s();

    // Tour: kept stations first in their given order, then the rest from the start.
    let kept: Vec<usize> = sel
        .stations
        .iter()
        .copied()
        .filter(|k| fixed.contains(k))
        .collect();
    let fresh: Vec<usize> = sel
        .stations
        .iter()
        .copied()
        .filter(|k| !fixed.contains(k))
        .collect();
    // The order needs a distance matrix (one search per station, until it has settled every
    // station); on big floors it runs on blocks of MATRIX_BLOCK_MAX_M, capped so a
    // block never holds reachable cells from both sides of a wall (they are two inscribed
    // radii apart). The legs are then searched on the tour grid itself.
    let max_factor = ((MATRIX_BLOCK_MAX_M
        .min(robot.inscribed_radius_m() * std::f64::consts::SQRT_2)
        / g.resolution)
        .floor() as usize)
        .max(tour_factor);
    let matrix_factor = if tour_grid.blocks() > MATRIX_BLOCKS {
        max_factor
    } else {
        tour_factor
    };
    let mut points = vec![reach.start_cell];
    points.extend(fresh.iter().map(|&k| cands[k].cell));
    let d = if matrix_factor == tour_factor {
        tour_grid.distances(&points, g.resolution)
    } else {
        TourGrid::new(&reach.reachable, matrix_factor).distances(&points, g.resolution)
    };
    let (visit, _) = tour::order(&d);
    let legs: Vec<(Vec<(usize, usize)>, f64)> = visit
        .par_windows(2)
        .map(|leg| tour_grid.path_and_length(points[leg[0]], points[leg[1]], g.resolution))
        .collect();
    let tour_length_m: f64 = legs.iter().map(|l| l.1).sum();
    let mut path_cells = Vec::new();
    for (seg, _) in legs {
        let skip = usize::from(!path_cells.is_empty());
        path_cells.extend(seg.into_iter().skip(skip));
    }
    if path_cells.is_empty() {
        path_cells.push(reach.start_cell);
    }
    let path: Vec<[f64; 2]> = path_cells
        .iter()
        .map(|&(c, r)| g.cell_center(c, r))
        .collect();
    let t6 = Instant::now();
    let c6 = bimscan_core::resources::process_cpu_s();

    // Stations in order.
    let mut stations = Vec::new();
    let mut station_sees = Vec::new();
    let in_order: Vec<usize> = kept
        .iter()
        .copied()
        .chain(visit.iter().skip(1).map(|&p| fresh[p - 1]))
        .collect();
    for (order, &k) in in_order.iter().enumerate() {
        let c = cands[k];
        let [x, y] = g.cell_center(c.cell.0, c.cell.1);
        let scanned = fixed.contains(&k);
        let (x, y) = if scanned {
            (req.scanned[k].x, req.scanned[k].y)
        } else {
            (x, y)
        };
        let id = if scanned {
            req.scanned[k].id.clone()
        } else {
            format!("s{:02}", order + 1)
        };
        stations.push(Station {
            id,
            x,
            y,
            yaw: c.yaw,
            room: c.room,
            order,
            scanned,
            cell: c.cell,
        });
        station_sees.push(cov.of(k).to_vec());
    }

    // Coverage figures.
    let seen: Vec<bool> = sel.seen_by.iter().map(|&n| n > 0).collect();
    let n_wall = tg.n_wall;
    let coverable_walls = (0..n_wall).filter(|&i| sel.coverable[i]).count();
    let covered_walls = (0..n_wall).filter(|&i| sel.coverable[i] && seen[i]).count();
    let floor_total = tg.len() - n_wall;
    let floor_seen = (n_wall..tg.len()).filter(|&i| seen[i]).count();
    let at = |id: usize| {
        let i = tg.cell[id] as usize;
        g.cell_center(i % g.width, i / g.width)
    };
    let uncovered = (0..n_wall)
        .filter(|&i| sel.coverable[i] && !seen[i])
        .map(at)
        .collect();
    let unseeable = (0..n_wall).filter(|&i| !sel.coverable[i]).map(at).collect();
    let with_station: Vec<u32> = stations.iter().map(|s| s.room).collect();
    stats.rooms_reached = room_order.len();
    stats.rooms_without_station = room_order
        .iter()
        .copied()
        .filter(|r| !with_station.contains(r))
        .collect();
    stats.wall_cells = n_wall;
    stats.coverable_wall_cells = coverable_walls;
    stats.floor_samples = floor_total;
    stats.from_rooms = sel.from_rooms;
    stats.from_verification = sel.from_verification;
    stats.removed = sel.removed;
    stats.bridges = sel.bridges;
    stats.unregistered = sel.unregistered.clone();
    let secs = |a: Instant, b: Instant| (b - a).as_secs_f64();
    stats.seconds = [
        secs(t0, t1),
        secs(t1, t2),
        secs(t2, t3),
        secs(t3, t4),
        secs(t4, t5),
        secs(t5, t6),
    ];
    stats.cpu_seconds = [c1 - c0, c2 - c1, c3 - c2, c4 - c3, c5 - c4, c6 - c5];
    Ok(Plan {
        stations,
        rooms,
        wall_coverage: if coverable_walls == 0 {
            1.0
        } else {
            covered_walls as f64 / coverable_walls as f64
        },
        floor_coverage: if floor_total == 0 {
            1.0
        } else {
            floor_seen as f64 / floor_total as f64
        },
        uncovered,
        unseeable,
        path,
        tour_length_m,
        start,
        stats,
        detail: PlanDetail {
            robot,
            reachable: reach.reachable,
            area,
            targets: tg,
            seen,
            coverable: sel.coverable,
            station_sees,
            obstacles,
            candidates: cands,
            coverage: cov,
        },
    })
}

/// Rooms with reachable cells, breadth first through the doors from the start's room
/// (rooms only reached through wide openings come after, by distance from the start).
fn room_order(
    rooms: &RoomMap,
    reachable: &Mask,
    start: (usize, usize),
    start_xy: [f64; 2],
    width: usize,
) -> Vec<u32> {
    let n = rooms.rooms.len();
    let mut has = vec![false; n + 1];
    for (i, &r) in reachable.data.iter().enumerate() {
        if r {
            has[rooms.labels[i] as usize] = true;
        }
    }
    has[0] = false;
    let first = rooms.labels[start.1 * width + start.0];
    let mut order = Vec::new();
    let mut seen = vec![false; n + 1];
    let mut queue = VecDeque::new();
    if first != 0 {
        seen[first as usize] = true;
        queue.push_back(first);
    }
    while let Some(r) = queue.pop_front() {
        if has[r as usize] {
            order.push(r);
        }
        for &d in &rooms.rooms[r as usize - 1].doors {
            let (a, b) = rooms.doors[d].rooms;
            let other = if a == r { b } else { a };
            if !seen[other as usize] {
                seen[other as usize] = true;
                queue.push_back(other);
            }
        }
    }
    // Rooms no door chain reaches, nearest first.
    let mut rest: Vec<u32> = (1..=n as u32)
        .filter(|&r| has[r as usize] && !seen[r as usize])
        .collect();
    let d = |r: u32| {
        let c = rooms.rooms[r as usize - 1].centroid;
        (c[0] - start_xy[0]).hypot(c[1] - start_xy[1])
    };
    rest.sort_by(|a, b| d(*a).total_cmp(&d(*b)));
    order.extend(rest);
    order
}

/// For each group of stations in `sel` that registers with none of the first group: the
/// candidates along the drive from the group's station nearest (straight line) to a
/// station of the first group, to that station ([`route_candidates`]).
#[allow(clippy::too_many_arguments)]
fn candidates_towards_partners(
    sel: &Selection,
    cands: &[Candidate],
    tour_grid: &TourGrid,
    blocked: &Mask,
    reach: &reach::Reach,
    stencils: &FootprintStencils,
    rooms: &RoomMap,
    g: &bimscan_maps::grid::GridGeometry,
    spacing_m: f64,
) -> Vec<Candidate> {
    let heads = &sel.unregistered;
    let Some(&cut) = heads.first() else {
        return Vec::new();
    };
    let cell = |pos: usize| cands[sel.stations[pos]].cell;
    let d2 = |a: (usize, usize), b: (usize, usize)| {
        let (dx, dy) = (a.0 as f64 - b.0 as f64, a.1 as f64 - b.1 as f64);
        dx * dx + dy * dy
    };
    let mut out = Vec::new();
    for (n, &head) in heads.iter().enumerate() {
        let end = heads.get(n + 1).copied().unwrap_or(sel.stations.len());
        let closest = (head..end)
            .flat_map(|a| (0..cut).map(move |b| (a, b)))
            .min_by(|&(a, b), &(c, d)| d2(cell(a), cell(b)).total_cmp(&d2(cell(c), cell(d))));
        let Some((a, b)) = closest else {
            continue;
        };
        let (route, length) = tour_grid.path_and_length(cell(a), cell(b), g.resolution);
        if length.is_finite() {
            out.extend(route_candidates(
                &route, reach, blocked, rooms, g, stencils, spacing_m,
            ));
        }
    }
    out
}
