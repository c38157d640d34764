//! Where the robot can be: clearance, reachability from the start, footprint checks and
//! the candidate stations.

use rayon::prelude::*;

use bimscan_maps::grid::morphology::{distance_transform, Mask};
use bimscan_maps::grid::rooms::{label_components, Components, Connectivity, RoomMap};
use bimscan_maps::grid::GridGeometry;

use bimscan_core::robot::RobotModel;

use crate::error::PlanError;
use crate::params::PlannerParams;

/// The geometry the planner needs from the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotGeometry {
    /// Footprint length along the robot's x axis, m (padding included).
    pub length_m: f64,
    /// Footprint width along y, m (padding included).
    pub width_m: f64,
    /// Footprint centre in the robot frame (x, y), m.
    pub center_offset: [f64; 2],
    /// Scanner optical centre above the floor, m.
    pub scanner_height_m: f64,
}

impl RobotGeometry {
    /// Radius of the largest circle inside the footprint, m: the clearance a path needs.
    pub fn inscribed_radius_m(&self) -> f64 {
        0.5 * self.length_m.min(self.width_m)
    }
}

/// Scanner height used when neither a URDF nor `scanner.mount_height_m` says otherwise.
pub const DEFAULT_SCANNER_HEIGHT_M: f64 = 1.3;

/// The robot geometry of `params`: footprint and scanner height from the URDF's
/// [`RobotModel`] when one is named (footprint = collision box of `robot.footprint_link`,
/// scanner = `robot.scanner_link` above the floor), else the footprint box of the parameters;
/// `scanner.mount_height_m` overrides the height; `robot.padding_m` pads every side.
pub fn robot_geometry(params: &PlannerParams) -> Result<RobotGeometry, PlanError> {
    let r = &params.robot;
    let mut geometry = RobotGeometry {
        length_m: r.length_m + 2.0 * r.padding_m,
        width_m: r.width_m + 2.0 * r.padding_m,
        center_offset: [0.0, 0.0],
        scanner_height_m: params
            .scanner
            .mount_height_m
            .unwrap_or(DEFAULT_SCANNER_HEIGHT_M),
    };
    if let Some(path) = &r.urdf {
        let model = RobotModel::from_urdf_file(path.as_ref(), None, &r.footprint_link)?;
        let scanner_height_m = model.height_above_floor(&r.scanner_link, "scanner")?;
        let [length, width] = model.footprint_size();
        geometry.length_m = length + 2.0 * r.padding_m;
        geometry.width_m = width + 2.0 * r.padding_m;
        geometry.center_offset = model.footprint_center();
        if params.scanner.mount_height_m.is_none() {
            geometry.scanner_height_m = scanner_height_m;
        }
    }
    Ok(geometry)
}

/// Yaws tried for a station's footprint, radians (the box is symmetric under 180°).
pub const STATION_YAWS: [f64; 4] = [
    0.0,
    std::f64::consts::FRAC_PI_2,
    std::f64::consts::FRAC_PI_4,
    3.0 * std::f64::consts::FRAC_PI_4,
];

/// Where the robot's centre may be.
#[derive(Debug, Clone)]
pub struct Reach {
    /// Distance in cells from each cell to the nearest blocked (non-free) cell.
    pub clearance: Vec<f32>,
    /// Cells the robot centre can reach from the start, driving with its inscribed circle.
    pub reachable: Mask,
    /// The start cell (col, row).
    pub start_cell: (usize, usize),
}

/// Computes clearance and the reachable region. `blocked` = cells the robot may not touch
/// (occupied, unknown, obstacles). Without a `start`, the largest drivable region is used
/// and the start is its cell of largest clearance.
pub fn reachability(
    blocked: &Mask,
    geometry: &GridGeometry,
    robot: &RobotGeometry,
    start: Option<[f64; 2]>,
) -> Result<Reach, PlanError> {
    let (w, h) = (blocked.width, blocked.height);
    let clearance = distance_transform(blocked);
    let need = (robot.inscribed_radius_m() / geometry.resolution) as f32;
    let drivable = |i: usize| clearance[i] >= need;
    // The drivable regions, 8-connected (the robot's centre moves diagonally too).
    let regions = label_components(
        &Mask {
            width: w,
            height: h,
            data: clearance.par_iter().map(|&c| c >= need).collect(),
        },
        Connectivity::Eight,
    );
    let start_cell = match start {
        Some([x, y]) => {
            let (c, r) = geometry.cell_of(x, y).ok_or_else(|| PlanError::Start {
                x,
                y,
                reason: "outside the map".into(),
            })?;
            if drivable(r * w + c) {
                (c, r)
            } else {
                // Snap to the nearest drivable cell within 1 m (a start given by hand is
                // rarely exactly clear of the walls).
                let reach = (1.0 / geometry.resolution).ceil() as isize;
                let mut best: Option<(isize, usize, usize)> = None;
                for dr in -reach..=reach {
                    for dc in -reach..=reach {
                        let (nc, nr) = (c as isize + dc, r as isize + dr);
                        if nc < 0 || nr < 0 || nc >= w as isize || nr >= h as isize {
                            continue;
                        }
                        let d2 = dc * dc + dr * dr;
                        if d2 <= reach * reach
                            && drivable(nr as usize * w + nc as usize)
                            && best.is_none_or(|b| d2 < b.0)
                        {
                            best = Some((d2, nc as usize, nr as usize));
                        }
                    }
                }
                let b = best.ok_or_else(|| PlanError::Start {
                    x,
                    y,
                    reason: format!(
                        "the robot (inscribed radius {:.2} m) does not fit within 1 m of it",
                        robot.inscribed_radius_m()
                    ),
                })?;
                (b.1, b.2)
            }
        }
        None => largest_region_start(&regions, &clearance).ok_or_else(|| {
            PlanError::Map(format!(
                "no free area where the robot (inscribed radius {:.2} m) fits",
                robot.inscribed_radius_m()
            ))
        })?,
    };
    // The region of the start.
    let label = regions.labels[start_cell.1 * w + start_cell.0];
    let reachable = Mask {
        width: w,
        height: h,
        data: regions.labels.par_iter().map(|&l| l == label).collect(),
    };
    Ok(Reach {
        clearance,
        reachable,
        start_cell,
    })
}

/// The cell of largest clearance in the largest of the drivable `regions` (the first such
/// cell in row-major order, and the first region of that size).
fn largest_region_start(regions: &Components, clearance: &[f32]) -> Option<(usize, usize)> {
    let n = regions.count as usize;
    let mut size = vec![0usize; n + 1];
    // Per region: (clearance, cell) of its first cell of largest clearance.
    let mut top: Vec<Option<(f32, usize)>> = vec![None; n + 1];
    for (i, &l) in regions.labels.iter().enumerate() {
        if l == 0 {
            continue;
        }
        size[l as usize] += 1;
        let t = &mut top[l as usize];
        if t.is_none_or(|t| clearance[i] > t.0) {
            *t = Some((clearance[i], i));
        }
    }
    let best = (1..=n).fold(None, |b: Option<usize>, l| match b {
        Some(b) if size[b] >= size[l] => Some(b),
        _ => Some(l),
    })?;
    let (_, i) = top[best]?;
    Some((i % regions.width, i / regions.width))
}

/// Cell offsets covered by the footprint rectangle at each of [`STATION_YAWS`].
#[derive(Debug, Clone)]
pub struct FootprintStencils {
    stencils: Vec<Vec<(i32, i32)>>,
    /// Clearance (cells) beyond which every yaw is clear: the circumscribed radius.
    circumradius_cells: f32,
}

impl FootprintStencils {
    /// Stencils for `robot` on a grid of `resolution`.
    pub fn new(robot: &RobotGeometry, resolution: f64) -> Self {
        let (hl, hw) = (0.5 * robot.length_m, 0.5 * robot.width_m);
        let reach = ((hl * hl + hw * hw).sqrt()
            + robot.center_offset[0].hypot(robot.center_offset[1]))
            / resolution;
        let n = reach.ceil() as i32 + 1;
        let stencils = STATION_YAWS
            .iter()
            .map(|&yaw| {
                let (s, c) = yaw.sin_cos();
                let mut v = Vec::new();
                for dr in -n..=n {
                    for dc in -n..=n {
                        // Cell touches the rectangle when its centre is within half a cell of it.
                        let (x, y) = (dc as f64 * resolution, dr as f64 * resolution);
                        let lx = c * x + s * y - robot.center_offset[0];
                        let ly = -s * x + c * y - robot.center_offset[1];
                        let m = 0.5 * resolution;
                        if lx.abs() <= hl + m && ly.abs() <= hw + m {
                            v.push((dc, dr));
                        }
                    }
                }
                v
            })
            .collect();
        Self {
            stencils,
            circumradius_cells: (reach + 1.0) as f32,
        }
    }

    /// The first yaw of [`STATION_YAWS`] at which the footprint centred on cell (`c`, `r`)
    /// touches no blocked cell.
    pub fn clear_yaw(&self, blocked: &Mask, clearance: &[f32], c: usize, r: usize) -> Option<f64> {
        let i = r * blocked.width + c;
        if clearance[i] >= self.circumradius_cells {
            return Some(STATION_YAWS[0]);
        }
        'yaw: for (k, st) in self.stencils.iter().enumerate() {
            for &(dc, dr) in st {
                if blocked.get_or_unset(c as isize + dc as isize, r as isize + dr as isize)
                    || !in_grid(blocked, c as isize + dc as isize, r as isize + dr as isize)
                {
                    continue 'yaw;
                }
            }
            return Some(STATION_YAWS[k]);
        }
        None
    }
}

fn in_grid(m: &Mask, c: isize, r: isize) -> bool {
    c >= 0 && r >= 0 && (c as usize) < m.width && (r as usize) < m.height
}

/// A candidate station.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Candidate {
    /// Cell (col, row).
    pub cell: (usize, usize),
    /// A yaw at which the footprint is clear, radians.
    pub yaw: f64,
    /// Room label (0 when the cell is in no room).
    pub room: u32,
}

/// Candidates: per room a lattice of spacing `sqrt(area / per_room)` clamped to
/// [`min_spacing_m`, `max_spacing_m`], the room's cell of largest clearance, and on both
/// sides of every door positions looking through it ([`door_candidates`]), keeping only
/// reachable cells where the footprint is clear at some yaw.
#[allow(clippy::too_many_arguments)]
pub fn candidates(
    reach: &Reach,
    blocked: &Mask,
    rooms: &RoomMap,
    geometry: &GridGeometry,
    stencils: &FootprintStencils,
    min_spacing_m: f64,
    max_spacing_m: f64,
    per_room: usize,
) -> Vec<Candidate> {
    let w = blocked.width;
    let res = geometry.resolution;
    let step: Vec<usize> = std::iter::once(1)
        .chain(rooms.rooms.iter().map(|room| {
            let s = (room.area_m2 / per_room as f64)
                .sqrt()
                .clamp(min_spacing_m, max_spacing_m.max(min_spacing_m));
            ((s / res).round() as usize).max(1)
        }))
        .collect();
    let mut best_in_room: Vec<Option<(f32, usize)>> = vec![None; rooms.rooms.len() + 1];
    let mut out = Vec::new();
    for (i, &ok) in reach.reachable.data.iter().enumerate() {
        if !ok {
            continue;
        }
        let room = rooms.labels[i];
        let (c, r) = (i % w, i / w);
        let k = step[room as usize];
        let on_lattice = c % k == k / 2 && r % k == k / 2;
        let slot = &mut best_in_room[room as usize];
        let better = slot.is_none_or(|b| reach.clearance[i] > b.0);
        if !on_lattice && !better {
            continue;
        }
        let Some(yaw) = stencils.clear_yaw(blocked, &reach.clearance, c, r) else {
            continue;
        };
        if on_lattice {
            out.push(Candidate {
                cell: (c, r),
                yaw,
                room,
            });
        } else if better {
            *slot = Some((reach.clearance[i], i));
        }
    }
    for (room, slot) in best_in_room.iter().enumerate() {
        if let Some((_, i)) = slot {
            let (c, r) = (i % w, i / w);
            if let Some(yaw) = stencils.clear_yaw(blocked, &reach.clearance, c, r) {
                out.push(Candidate {
                    cell: (c, r),
                    yaw,
                    room: room as u32,
                });
            }
        }
    }
    out.extend(door_candidates(reach, blocked, rooms, geometry, stencils));
    out
}

/// Distances from a door's centre at which [`door_candidates`] places stations, m.
pub const DOOR_DISTANCES_M: [f64; 3] = [0.9, 1.6, 2.5];

/// Stations that look through the doors: per door, per side and per distance of
/// [`DOOR_DISTANCES_M`], the reachable cell with the largest clearance among 24 directions
/// from the door's centre (in front of an opening is open room, beside it is wall). A
/// station there sees a wide wedge of the next room, which is what lets the first station
/// of a room register with the stations of the room before.
pub fn door_candidates(
    reach: &Reach,
    blocked: &Mask,
    rooms: &RoomMap,
    geometry: &GridGeometry,
    stencils: &FootprintStencils,
) -> Vec<Candidate> {
    let (w, h) = (blocked.width as f64, blocked.height as f64);
    let mut out = Vec::new();
    for door in &rooms.doors {
        let centre = [
            (door.center[0] - geometry.origin[0]) / geometry.resolution,
            (door.center[1] - geometry.origin[1]) / geometry.resolution,
        ];
        for d in DOOR_DISTANCES_M {
            let dist = d / geometry.resolution;
            // Best (clearance, cell) per side.
            let mut best: [Option<(f32, usize)>; 2] = [None, None];
            for k in 0..24 {
                let a = std::f64::consts::TAU * k as f64 / 24.0;
                let (x, y) = (centre[0] + dist * a.cos(), centre[1] + dist * a.sin());
                if x < 0.0 || y < 0.0 || x >= w || y >= h {
                    continue;
                }
                let i = y as usize * blocked.width + x as usize;
                if !reach.reachable.data[i] {
                    continue;
                }
                let room = rooms.labels[i];
                let side = if room == door.rooms.0 {
                    0
                } else if room == door.rooms.1 {
                    1
                } else {
                    continue;
                };
                if best[side].is_none_or(|b| reach.clearance[i] > b.0) {
                    best[side] = Some((reach.clearance[i], i));
                }
            }
            for (_, i) in best.into_iter().flatten() {
                let (c, r) = (i % blocked.width, i / blocked.width);
                if let Some(yaw) = stencils.clear_yaw(blocked, &reach.clearance, c, r) {
                    out.push(Candidate {
                        cell: (c, r),
                        yaw,
                        room: rooms.labels[i],
                    });
                }
            }
        }
    }
    out
}

/// Candidates every `spacing_m` along `route` (fine cells, as [`crate::tour::TourGrid`]
/// paths give them), where the footprint is clear at some yaw.
pub fn route_candidates(
    route: &[(usize, usize)],
    reach: &Reach,
    blocked: &Mask,
    rooms: &RoomMap,
    geometry: &GridGeometry,
    stencils: &FootprintStencils,
    spacing_m: f64,
) -> Vec<Candidate> {
    let step = spacing_m / geometry.resolution;
    let mut out = Vec::new();
    let mut travelled = step; // the route's first cell is a station already
    for pair in route.windows(2) {
        let (a, b) = (pair[0], pair[1]);
        travelled += ((a.0 as f64 - b.0 as f64).powi(2) + (a.1 as f64 - b.1 as f64).powi(2)).sqrt();
        if travelled < step {
            continue;
        }
        let i = b.1 * blocked.width + b.0;
        if !reach.reachable.data[i] {
            continue;
        }
        if let Some(yaw) = stencils.clear_yaw(blocked, &reach.clearance, b.0, b.1) {
            out.push(Candidate {
                cell: b,
                yaw,
                room: rooms.labels[i],
            });
            travelled = 0.0;
        }
    }
    out
}
