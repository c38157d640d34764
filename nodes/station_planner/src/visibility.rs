//! What a scanner standing on a cell sees: 2D ray casting over the grid against the wall
//! surface cells and floor samples, with the scanner's range, blind-cone, incidence and
//! point-spacing limits.
//!
//! Wall rays are cast adaptively: a coarse fan first, then the gap between two neighbouring
//! rays is split while the arc between them at the longer one's length exceeds one cell, so
//! a station in a small room casts few rays and one looking down a corridor casts many.
//! A ray jumps through open space by the distance transform (a cell far from every wall
//! can hold neither a blocker nor a wall target), so its cost grows with the walls it passes
//! near, not with its length. Floor samples (only a few metres out) are tested one by one
//! with a segment from the station, skipping the same way. Each thread owns its scratch (a
//! bit set over all targets, the seen list and the ray stack); a ray itself allocates
//! nothing. Candidates run in parallel with rayon.

use rayon::prelude::*;

use bimscan_maps::grid::morphology::{distance_transform, Mask};
use bimscan_maps::grid::raycast::GridRay;

use crate::params::ScannerParams;

/// "No target here" in [`Targets::id_of_cell`].
pub const NO_TARGET: u32 = u32::MAX;

/// The cells the plan must see: wall surface cells (ids `0..n_wall`) then floor samples.
#[derive(Debug, Clone)]
pub struct Targets {
    /// Grid index of each target.
    pub cell: Vec<u32>,
    /// Unit normal of each wall target (pointing from the wall into the room).
    pub normal: Vec<[f32; 2]>,
    /// Room label of each target.
    pub room: Vec<u32>,
    /// Number of wall targets (they come first).
    pub n_wall: usize,
    /// Per grid cell, its target id or [`NO_TARGET`].
    pub id_of_cell: Vec<u32>,
    /// Floor area one floor sample stands for, m².
    pub floor_sample_area_m2: f64,
}

impl Targets {
    /// Number of targets.
    pub fn len(&self) -> usize {
        self.cell.len()
    }

    /// True without targets.
    pub fn is_empty(&self) -> bool {
        self.cell.is_empty()
    }

    /// True for a wall target id.
    pub fn is_wall(&self, id: u32) -> bool {
        (id as usize) < self.n_wall
    }
}

/// Wall targets: cells of `area` with an edge neighbour in `walls`; floor targets: cells of
/// `area` on a lattice of `floor_step` cells that are not wall targets. Normals from the
/// wall cells in a 5 x 5 window.
pub fn targets(
    area: &Mask,
    walls: &Mask,
    room_of: &[u32],
    floor_step: usize,
    floor_sample_area_m2: f64,
) -> Targets {
    let (w, h) = (area.width, area.height);
    let mut cell = Vec::new();
    let mut normal = Vec::new();
    let mut id_of_cell = vec![NO_TARGET; w * h];
    for r in 0..h {
        for c in 0..w {
            let i = r * w + c;
            if !area.data[i] {
                continue;
            }
            let (ci, ri) = (c as isize, r as isize);
            let touches = [(1, 0), (-1, 0), (0, 1), (0, -1)]
                .iter()
                .any(|&(dc, dr)| walls.get_or_unset(ci + dc, ri + dr));
            if !touches {
                continue;
            }
            let (mut nx, mut ny) = (0.0f64, 0.0f64);
            for dr in -2isize..=2 {
                for dc in -2isize..=2 {
                    if (dc, dr) != (0, 0) && walls.get_or_unset(ci + dc, ri + dr) {
                        let d2 = (dc * dc + dr * dr) as f64;
                        nx -= dc as f64 / d2;
                        ny -= dr as f64 / d2;
                    }
                }
            }
            let n = (nx * nx + ny * ny).sqrt();
            // A cell between two walls has no side: any direction of view is as good.
            let nrm = if n > 1e-9 {
                [(nx / n) as f32, (ny / n) as f32]
            } else {
                [0.0, 0.0]
            };
            id_of_cell[i] = cell.len() as u32;
            cell.push(i as u32);
            normal.push(nrm);
        }
    }
    let n_wall = cell.len();
    let step = floor_step.max(1);
    for r in (step / 2..h).step_by(step) {
        for c in (step / 2..w).step_by(step) {
            let i = r * w + c;
            if area.data[i] && id_of_cell[i] == NO_TARGET {
                id_of_cell[i] = cell.len() as u32;
                cell.push(i as u32);
            }
        }
    }
    let room = cell.iter().map(|&i| room_of[i as usize]).collect();
    Targets {
        cell,
        normal,
        room,
        n_wall,
        id_of_cell,
        floor_sample_area_m2,
    }
}

/// The limits of [`ScannerParams`] in the form the ray loop tests them.
#[derive(Debug, Clone, Copy)]
pub struct SightLimits {
    /// Metres per cell.
    pub resolution: f64,
    /// Scanner height above the floor, m.
    pub height_m: f64,
    min_range_m: f64,
    max_range_m: f64,
    cos_max_incidence: f64,
    step_rad: f64,
    max_spacing_m: f64,
    blind_radius_m: f64,
    /// Longest horizontal distance at which anything can count, cells.
    pub reach_cells: f64,
}

impl SightLimits {
    /// Limits for `scanner` at `height_m` on a grid of `resolution`.
    pub fn new(scanner: &ScannerParams, height_m: f64, resolution: f64) -> Self {
        let step_rad = scanner.angular_step_deg.to_radians();
        // At normal incidence the spacing limit alone allows this range.
        let spacing_range = scanner.max_point_spacing_m / step_rad;
        let reach_m = scanner.max_range_m.min(spacing_range);
        Self {
            resolution,
            height_m,
            min_range_m: scanner.min_range_m,
            max_range_m: scanner.max_range_m,
            cos_max_incidence: scanner.max_incidence_deg.to_radians().cos(),
            step_rad,
            max_spacing_m: scanner.max_point_spacing_m,
            blind_radius_m: height_m * scanner.blind_cone_half_angle_deg.to_radians().tan(),
            reach_cells: reach_m / resolution,
        }
    }

    /// Does a wall cell at horizontal offset (`dx`, `dy`) cells from the scanner (cell
    /// centre to cell centre), with unit normal `n`, count as scanned? Tested at the
    /// scanner's own height, where range and incidence are smallest.
    #[inline]
    pub fn wall_ok(&self, dx: f64, dy: f64, n: [f32; 2]) -> bool {
        let d = (dx * dx + dy * dy).sqrt();
        let range = d * self.resolution;
        if range < self.min_range_m || range > self.max_range_m || d == 0.0 {
            return false;
        }
        // Direction from the wall cell back to the scanner.
        let cos_inc = if n == [0.0, 0.0] {
            1.0
        } else {
            (-(dx * n[0] as f64) - dy * n[1] as f64) / d
        };
        cos_inc >= self.cos_max_incidence && range * self.step_rad <= self.max_spacing_m * cos_inc
    }

    /// Does a floor cell at horizontal distance `d` cells count as scanned?
    #[inline]
    pub fn floor_ok(&self, d: f64) -> bool {
        let horizontal = d * self.resolution;
        if horizontal < self.blind_radius_m {
            return false;
        }
        let range = horizontal.hypot(self.height_m);
        let cos_inc = self.height_m / range;
        range >= self.min_range_m
            && range <= self.max_range_m
            && cos_inc >= self.cos_max_incidence
            && range * self.step_rad <= self.max_spacing_m * cos_inc
    }

    /// Horizontal distance (cells) beyond which no floor sample can count.
    fn floor_reach_cells(&self) -> f64 {
        // cos(inc) = h / r ≥ cos_max and r·step ≤ spacing·h/r ⇒ r ≤ min(h / cos_max, sqrt(spacing·h/step)).
        let r = (self.height_m / self.cos_max_incidence)
            .min((self.max_spacing_m * self.height_m / self.step_rad).sqrt())
            .min(self.max_range_m);
        (r * r - self.height_m * self.height_m).max(0.0).sqrt() / self.resolution
    }
}

/// Which targets each candidate sees, as sorted id lists (compressed rows).
#[derive(Debug, Clone, Default)]
pub struct Coverage {
    /// `ids[offsets[k]..offsets[k + 1]]` are the targets candidate `k` sees.
    pub offsets: Vec<usize>,
    /// Target ids, sorted within each candidate.
    pub ids: Vec<u32>,
}

impl Coverage {
    /// The targets candidate `k` sees.
    pub fn of(&self, k: usize) -> &[u32] {
        &self.ids[self.offsets[k]..self.offsets[k + 1]]
    }

    /// Number of candidates.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// True without candidates.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// Per-thread scratch of [`cover`].
struct Scratch {
    seen: Vec<u64>,
    list: Vec<u32>,
    stack: Vec<(f64, f64, f64, f64)>,
}

/// [`SkipTable`] code of a cell that stops a ray.
const STOP: u8 = u8::MAX;

/// Per cell: [`STOP`] for a blocked cell, else how far (cells) a ray entering it may jump
/// without passing a blocked cell or a wall target. Rays in open rooms then take a few
/// jumps instead of hundreds of cell steps, and see exactly what a full walk would.
struct SkipTable {
    code: Vec<u8>,
    width: usize,
}

impl SkipTable {
    /// From `clearance`, the distance (cells, centre to centre) to the nearest blocked cell.
    /// A cell entered at ray distance t is within √2/2 of the ray point, and every cell the
    /// ray crosses up to t + s has its centre within s + √2 of this cell's centre, so its
    /// clearance is above c − s − √2 (a distance function is 1-Lipschitz). Wall targets
    /// touch a wall (clearance ≤ 1), so jumping s = c − 2.5 passes neither.
    fn new(blocked: &Mask, clearance: &[f32]) -> Self {
        Self {
            width: blocked.width,
            code: blocked
                .data
                .par_iter()
                .zip(clearance.par_iter())
                .map(|(&b, &c)| {
                    if b {
                        STOP
                    } else {
                        (c - 2.5).floor().clamp(0.0, (STOP - 1) as f32) as u8
                    }
                })
                .collect(),
        }
    }
}

/// Casts from every `station` (cell) and lists what it sees. `blocked`: cells that stop a
/// ray (walls, obstacles, unknown); `clearance`: per cell, the Euclidean distance in cells
/// to the nearest blocked cell ([`bimscan_maps::grid::morphology::distance_transform`] of
/// `blocked`), used to skip open space.
///
/// Wall targets are found by a fan of rays (see the module comment); a floor sample counts
/// when the segment from the station's centre to its centre crosses no blocked cell.
pub fn cover(
    stations: &[(usize, usize)],
    blocked: &Mask,
    clearance: &[f32],
    targets: &Targets,
    limits: &SightLimits,
) -> Coverage {
    let words = targets.len().div_ceil(64);
    // The jump rule needs every wall target next to a blocked cell; a map update that freed
    // a BIM wall breaks that, and then the clearance to the targets themselves is used.
    let fresh;
    let clearance = if (0..targets.n_wall).all(|id| clearance[targets.cell[id] as usize] <= 1.0) {
        clearance
    } else {
        let mut stop = blocked.clone();
        for &i in &targets.cell[..targets.n_wall] {
            stop.data[i as usize] = true;
        }
        fresh = distance_transform(&stop);
        &fresh[..]
    };
    let skip = SkipTable::new(blocked, clearance);
    let floor = floor_offsets(limits);
    let lists: Vec<Vec<u32>> = stations
        .par_iter()
        .map_init(
            || Scratch {
                seen: vec![0; words],
                list: Vec::new(),
                stack: Vec::new(),
            },
            |s, &(c, r)| {
                see_walls(c, r, &skip, targets, limits, s);
                see_floor(c, r, &skip, targets, &floor, s);
                let mut out = std::mem::take(&mut s.list);
                for &id in &out {
                    s.seen[id as usize / 64] = 0;
                }
                out.sort_unstable();
                s.list = Vec::with_capacity(out.len());
                out
            },
        )
        .collect();
    let mut offsets = Vec::with_capacity(lists.len() + 1);
    offsets.push(0);
    let total: usize = lists.iter().map(Vec::len).sum();
    let mut ids = Vec::with_capacity(total);
    for l in lists {
        ids.extend_from_slice(&l);
        offsets.push(ids.len());
    }
    Coverage { offsets, ids }
}

/// Cell offsets at which a floor sample can count, by [`SightLimits::floor_ok`].
fn floor_offsets(limits: &SightLimits) -> Vec<(i32, i32)> {
    let n = limits.floor_reach_cells().ceil() as i32 + 1;
    let mut v = Vec::new();
    for dr in -n..=n {
        for dc in -n..=n {
            if limits.floor_ok(f64::from(dc).hypot(f64::from(dr))) {
                v.push((dc, dr));
            }
        }
    }
    v
}

/// Adds the floor samples seen from the centre of cell (`c`, `r`) to `s.list`.
fn see_floor(
    c: usize,
    r: usize,
    skip: &SkipTable,
    targets: &Targets,
    offsets: &[(i32, i32)],
    s: &mut Scratch,
) {
    let w = skip.width;
    let h = skip.code.len() / w;
    let origin = [c as f64 + 0.5, r as f64 + 0.5];
    for &(dc, dr) in offsets {
        let (tc, tr) = (c as i64 + i64::from(dc), r as i64 + i64::from(dr));
        if tc < 0 || tr < 0 || tc >= w as i64 || tr >= h as i64 {
            continue;
        }
        let id = targets.id_of_cell[tr as usize * w + tc as usize];
        if id == NO_TARGET || targets.is_wall(id) {
            continue;
        }
        let mut ray = GridRay::new(w, h, origin, [tc as f64 + 0.5, tr as f64 + 0.5]);
        let mut clear = true;
        while let Some(cell) = ray.next() {
            let code = skip.code[cell.row * w + cell.col];
            if code == STOP {
                clear = false;
                break;
            }
            if code > 0 {
                ray.skip_to(cell.entry + f64::from(code));
            }
        }
        if clear {
            s.list.push(id);
        }
    }
}

/// Adds the wall targets seen from the centre of cell (`c`, `r`) to `s.list`.
fn see_walls(
    c: usize,
    r: usize,
    skip: &SkipTable,
    targets: &Targets,
    limits: &SightLimits,
    s: &mut Scratch,
) {
    let w = skip.width;
    let h = skip.code.len() / w;
    let origin = [c as f64 + 0.5, r as f64 + 0.5];
    let reach = limits.reach_cells + 1.0;
    // One ray: walk to the first blocking cell or the reach; returns the length walked.
    let cast = |angle: f64, s: &mut Scratch| -> f64 {
        let mut ray = GridRay::polar(w, h, origin, angle, reach);
        while let Some(cell) = ray.next() {
            let i = cell.row * w + cell.col;
            let code = skip.code[i];
            if code == STOP {
                return cell.entry;
            }
            if code > 0 {
                ray.skip_to(cell.entry + f64::from(code));
                continue;
            }
            let id = targets.id_of_cell[i];
            if id == NO_TARGET
                || !targets.is_wall(id)
                || s.seen[id as usize / 64] & (1 << (id % 64)) != 0
            {
                continue;
            }
            let dx = cell.col as f64 - c as f64;
            let dy = cell.row as f64 - r as f64;
            if limits.wall_ok(dx, dy, targets.normal[id as usize]) {
                s.seen[id as usize / 64] |= 1 << (id % 64);
                s.list.push(id);
            }
        }
        reach
    };
    const FAN: usize = 64;
    let tau = std::f64::consts::TAU;
    let first = cast(0.0, s);
    let mut prev = (0.0, first);
    for k in 1..=FAN {
        let a = tau * k as f64 / FAN as f64;
        let l = if k == FAN { first } else { cast(a, s) };
        s.stack.push((prev.0, prev.1, a, l));
        prev = (a, l);
    }
    // Split gaps whose arc at the longer ray exceeds one cell.
    while let Some((a0, l0, a1, l1)) = s.stack.pop() {
        if (a1 - a0) * l0.max(l1) <= 1.0 || a1 - a0 < 1e-5 {
            continue;
        }
        let m = 0.5 * (a0 + a1);
        let lm = cast(m, s);
        s.stack.push((a0, l0, m, lm));
        s.stack.push((m, lm, a1, l1));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A square room of `n` cells inside a one-cell wall, with a pillar.
    fn room(n: usize, pillar: bool) -> (Mask, Mask) {
        let size = n + 2;
        let mut walls = Mask::new(size, size);
        for i in 0..size {
            walls.set(i, 0, true);
            walls.set(i, size - 1, true);
            walls.set(0, i, true);
            walls.set(size - 1, i, true);
        }
        if pillar {
            for r in size / 2 - 1..=size / 2 + 1 {
                for c in size / 2 - 1..=size / 2 + 1 {
                    walls.set(c, r, true);
                }
            }
        }
        let area = walls.not();
        (walls, area)
    }

    fn permissive() -> ScannerParams {
        ScannerParams {
            min_range_m: 0.0,
            max_incidence_deg: 89.9,
            max_point_spacing_m: 1.0,
            ..ScannerParams::default()
        }
    }

    #[test]
    fn a_station_in_an_empty_room_sees_every_wall_cell() {
        let (walls, area) = room(60, false);
        let t = targets(&area, &walls, &vec![1; area.data.len()], 5, 0.0625);
        assert_eq!(t.n_wall, 4 * 60 - 4);
        let limits = SightLimits::new(&permissive(), 1.3, 0.05);
        let cov = cover(
            &[(30, 30)],
            &walls,
            &distance_transform(&walls),
            &t,
            &limits,
        );
        let walls_seen = cov.of(0).iter().filter(|&&id| t.is_wall(id)).count();
        assert_eq!(walls_seen, t.n_wall);
    }

    #[test]
    fn a_pillar_casts_a_shadow_and_limits_bite() {
        let (walls, area) = room(60, true);
        let t = targets(&area, &walls, &vec![1; area.data.len()], 5, 0.0625);
        let limits = SightLimits::new(&permissive(), 1.3, 0.05);
        // From near the left wall the pillar hides part of the right wall.
        let cov = cover(&[(5, 31)], &walls, &distance_transform(&walls), &t, &limits);
        let right_wall: Vec<u32> = (1..61).map(|r| t.id_of_cell[r * 62 + 60]).collect();
        let seen = right_wall
            .iter()
            .filter(|id| cov.of(0).binary_search(id).is_ok())
            .count();
        assert!(
            seen < right_wall.len() && seen > right_wall.len() / 2,
            "{seen} of {}",
            right_wall.len()
        );
        // Ground truth by an exact segment test for every wall target.
        for &id in cov.of(0) {
            if !t.is_wall(id) {
                continue;
            }
            let i = t.cell[id as usize] as usize;
            let (tc, tr) = (i % 62, i / 62);
            let clear = GridRay::new(62, 62, [5.5, 31.5], [tc as f64 + 0.5, tr as f64 + 0.5])
                .all(|cell| !walls.get(cell.col, cell.row));
            // A ray seeing a cell may clip its corner: the centre line may still be clear or
            // touch the pillar's corner only. Count hard failures.
            assert!(
                clear || near_pillar(tc, tr),
                "target ({tc},{tr}) seen through the pillar"
            );
        }
        // Incidence: with a 45° limit a long wall seen from its end is mostly out.
        let strict = SightLimits::new(
            &ScannerParams {
                max_incidence_deg: 45.0,
                ..permissive()
            },
            1.3,
            0.05,
        );
        let cov2 = cover(&[(5, 31)], &walls, &distance_transform(&walls), &t, &strict);
        assert!(cov2.of(0).len() < cov.of(0).len());
    }

    fn near_pillar(c: usize, r: usize) -> bool {
        (28..=34).contains(&c) || (28..=34).contains(&r)
    }

    #[test]
    fn floor_model_has_a_blind_disc_and_an_incidence_edge() {
        let limits = SightLimits::new(&ScannerParams::default(), 1.3, 0.05);
        // Blind cone of 30°: radius 1.3 tan 30° = 0.75 m = 15 cells.
        assert!(!limits.floor_ok(14.0));
        assert!(limits.floor_ok(16.0));
        // 70° incidence: 1.3 tan 70° = 3.57 m = 71 cells.
        assert!(limits.floor_ok(70.0));
        assert!(!limits.floor_ok(73.0));
    }

    #[test]
    fn wall_spacing_limits_the_range() {
        let limits = SightLimits::new(&ScannerParams::default(), 1.3, 0.05);
        // 10 mm at 360°/10240 per step: 16.3 m head-on.
        assert!(limits.wall_ok(-320.0, 0.0, [1.0, 0.0]));
        assert!(!limits.wall_ok(-330.0, 0.0, [1.0, 0.0]));
        // Facing away: never.
        assert!(!limits.wall_ok(20.0, 0.0, [1.0, 0.0]));
    }
}
