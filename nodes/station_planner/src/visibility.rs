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
use bimscan_maps::grid::raycast::axis_crossing;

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
    /// Floor samples sit on cells (c, r) with `c % floor_step == r % floor_step ==
    /// floor_step / 2`.
    pub floor_step: usize,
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
        floor_step: step,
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

    /// Appends the candidates of `more` after this one's.
    pub fn append(&mut self, more: &Coverage) {
        if self.offsets.is_empty() {
            self.offsets.push(0);
        }
        let base = self.ids.len();
        self.ids.extend_from_slice(&more.ids);
        self.offsets
            .extend(more.offsets.iter().skip(1).map(|&o| base + o));
    }
}

/// A gap of the ray fan: direction and length of both rays, and the angle between them.
type Gap = ([f64; 2], f64, [f64; 2], f64, f64);

/// Per-thread scratch of [`cover`].
struct Scratch {
    seen: Vec<u64>,
    list: Vec<u32>,
    /// Gaps of the fan still to split.
    stack: Vec<Gap>,
}

/// [`SkipTable`] code of a cell that stops a ray.
const STOP: u8 = u8::MAX;
/// [`SkipTable`] code of a wall target cell (walked, not jumped).
const TARGET: u8 = u8::MAX - 1;
/// Largest jump code.
const MAX_JUMP: u8 = u8::MAX - 2;
/// Edge of the square tiles the table is stored in (a tile of codes is one cache line, so a
/// ray stepping through a tile does not miss the cache at every row it crosses).
const TILE: usize = 8;

/// Per cell: [`STOP`] for a blocked cell, [`TARGET`] for a wall target, else how far
/// (cells) a ray entering it may jump without passing a blocked cell or a wall target. Rays
/// in open rooms then take a few jumps instead of hundreds of cell steps, and see exactly
/// what a full walk would. Stored in 8 x 8 tiles with a ring of [`STOP`] cells around the
/// grid, so a ray's single steps need no bounds checks.
struct SkipTable {
    code: Vec<u8>,
    /// The target id of each [`TARGET`] cell, in the same layout.
    target: Vec<u32>,
    /// Grid size without the ring.
    width: usize,
    height: usize,
    /// Tiles per padded row.
    tiles_x: usize,
}

impl SkipTable {
    /// From `clearance`, the distance (cells, centre to centre) to the nearest blocked cell.
    /// A cell entered at ray distance t is within √2/2 of the ray point, and every cell the
    /// ray crosses up to t + s has its centre within s + √2 of this cell's centre, so its
    /// clearance is above c − s − √2 (a distance function is 1-Lipschitz). Wall targets
    /// touch a wall (clearance ≤ 1), so jumping s = c − 2.5 passes neither.
    fn new(blocked: &Mask, clearance: &[f32], targets: &Targets) -> Self {
        let (w, h) = (blocked.width, blocked.height);
        let tiles_x = (w + 2).div_ceil(TILE);
        let tiles_y = (h + 2).div_ceil(TILE);
        let mut code = vec![STOP; tiles_x * tiles_y * TILE * TILE];
        let mut ids = vec![NO_TARGET; code.len()];
        let mut t = Self {
            code: Vec::new(),
            target: Vec::new(),
            width: w,
            height: h,
            tiles_x,
        };
        // One band of tile rows per task.
        let band_len = tiles_x * TILE * TILE;
        code.par_chunks_mut(band_len)
            .zip(ids.par_chunks_mut(band_len))
            .enumerate()
            .for_each(|(ty, (band, band_ids))| {
                for pr in ty * TILE..(ty + 1) * TILE {
                    if pr == 0 || pr > h {
                        continue;
                    }
                    let r = pr - 1;
                    for c in 0..w {
                        let i = r * w + c;
                        let id = targets.id_of_cell[i];
                        let at = t.index(c + 1, pr) - ty * band_len;
                        band[at] = if blocked.data[i] {
                            STOP
                        } else if id != NO_TARGET && targets.is_wall(id) {
                            band_ids[at] = id;
                            TARGET
                        } else {
                            // Truncation of a non-negative value is its floor.
                            (clearance[i] - 2.5).clamp(0.0, f32::from(MAX_JUMP)) as u8
                        };
                    }
                }
            });
        t.code = code;
        t.target = ids;
        t
    }

    /// Position in `code` of padded cell (`pc`, `pr`).
    #[inline]
    fn index(&self, pc: usize, pr: usize) -> usize {
        (((pr / TILE) * self.tiles_x + pc / TILE) * TILE + pr % TILE) * TILE + pc % TILE
    }

    /// Walks from the centre of cell (`c`, `r`) along the unit direction `u` for `length`
    /// cells (Amanatides-Woo, x first on ties so the cells form a 4-connected chain, as
    /// [`GridRay`] does), jumping where the table allows, and calls `target` with every
    /// wall target cell entered (column, row, target id). Returns the distance at which a blocking cell (or the edge
    /// of the grid) was entered, or `None` when the ray got to `length` unblocked.
    #[inline]
    fn walk(
        &self,
        c: usize,
        r: usize,
        u: [f64; 2],
        length: f64,
        mut target: impl FnMut(usize, usize, u32),
    ) -> Option<f64> {
        let o = [c as f64 + 1.5, r as f64 + 1.5];
        let (mut col, mut row) = (c as i64 + 1, r as i64 + 1);
        let (sx, mut tx, dx) = axis_crossing(o[0], col, u[0]);
        let (sy, mut ty, dy) = axis_crossing(o[1], row, u[1]);
        let mut entry = 0.0;
        let (pw, ph) = (self.width as i64 + 2, self.height as i64 + 2);
        loop {
            let i = self.index(col as usize, row as usize);
            let code = self.code[i];
            if code == STOP {
                return Some(entry);
            }
            if code == TARGET {
                target(col as usize - 1, row as usize - 1, self.target[i]);
            } else if code > 0 {
                let t = entry + f64::from(code);
                if t > length {
                    return None;
                }
                let p = [o[0] + t * u[0], o[1] + t * u[1]];
                if p[0] < 0.0 || p[1] < 0.0 {
                    return Some(t);
                }
                // Truncation is the floor here (p ≥ 0), without a libm call.
                col = p[0] as i64;
                row = p[1] as i64;
                if col >= pw || row >= ph {
                    return Some(t);
                }
                let cross = |pos: f64, cell: i64, step: i64, delta: f64| match step {
                    1 => t + ((cell + 1) as f64 - pos) * delta,
                    -1 => t + (pos - cell as f64) * delta,
                    _ => f64::INFINITY,
                };
                tx = cross(p[0], col, sx, dx);
                ty = cross(p[1], row, sy, dy);
                entry = t;
                continue;
            }
            // Branch-free step (which axis comes next is a coin toss on diagonal rays).
            let x_first = tx <= ty;
            let next = if x_first { tx } else { ty };
            if next > length {
                return None;
            }
            entry = next;
            col += if x_first { sx } else { 0 };
            row += if x_first { 0 } else { sy };
            tx += if x_first { dx } else { 0.0 };
            ty += if x_first { 0.0 } else { dy };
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
    let skip = SkipTable::new(blocked, clearance, targets);
    let floor = FloorDisc::new(limits);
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

/// The offsets (cells) at which a floor sample can count by [`SightLimits::floor_ok`], as a
/// square table of half-size `n`.
struct FloorDisc {
    n: i64,
    ok: Vec<bool>,
}

impl FloorDisc {
    fn new(limits: &SightLimits) -> Self {
        let n = limits.floor_reach_cells().ceil() as i64 + 1;
        let side = 2 * n + 1;
        let ok = (0..side * side)
            .map(|k| limits.floor_ok(((k % side - n) as f64).hypot((k / side - n) as f64)))
            .collect();
        Self { n, ok }
    }

    fn ok(&self, dc: i64, dr: i64) -> bool {
        self.ok[((dr + self.n) * (2 * self.n + 1) + dc + self.n) as usize]
    }
}

/// The sample coordinates `k·step + step/2` in `[lo, hi]` (clamped to `0..size`).
fn lattice(lo: i64, hi: i64, step: usize, size: usize) -> impl Iterator<Item = usize> {
    let (step, half) = (step as i64, (step / 2) as i64);
    let lo = lo.max(0);
    let first = lo + (half - lo).rem_euclid(step);
    (first..=hi.min(size as i64 - 1))
        .step_by(step as usize)
        .map(|v| v as usize)
}

/// Adds the floor samples seen from the centre of cell (`c`, `r`) to `s.list`.
fn see_floor(
    c: usize,
    r: usize,
    skip: &SkipTable,
    targets: &Targets,
    disc: &FloorDisc,
    s: &mut Scratch,
) {
    let (w, h) = (skip.width, skip.height);
    let (ci, ri) = (c as i64, r as i64);
    let step = targets.floor_step.max(1);
    for tr in lattice(ri - disc.n, ri + disc.n, step, h) {
        for tc in lattice(ci - disc.n, ci + disc.n, step, w) {
            let (dc, dr) = (tc as i64 - ci, tr as i64 - ri);
            if !disc.ok(dc, dr) {
                continue;
            }
            let id = targets.id_of_cell[tr * w + tc];
            if id == NO_TARGET || targets.is_wall(id) {
                continue;
            }
            let (dx, dy) = (dc as f64, dr as f64);
            let d = (dx * dx + dy * dy).sqrt();
            if skip.walk(c, r, [dx / d, dy / d], d, |_, _, _| {}).is_none() {
                s.list.push(id);
            }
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
    let reach = limits.reach_cells + 1.0;
    // One ray: walk to the first blocking cell or the reach; returns the length walked.
    let cast = |u: [f64; 2], s: &mut Scratch| -> f64 {
        let seen = &mut s.seen;
        let list = &mut s.list;
        skip.walk(c, r, u, reach, |tc, tr, id| {
            if seen[id as usize / 64] & (1 << (id % 64)) != 0 {
                return;
            }
            let dx = tc as f64 - c as f64;
            let dy = tr as f64 - r as f64;
            if limits.wall_ok(dx, dy, targets.normal[id as usize]) {
                seen[id as usize / 64] |= 1 << (id % 64);
                list.push(id);
            }
        })
        .unwrap_or(reach)
    };
    const FAN: usize = 64;
    let gap = std::f64::consts::TAU / FAN as f64;
    let dir = |k: usize| {
        let (sin, cos) = (gap * k as f64).sin_cos();
        [cos, sin]
    };
    let first = cast(dir(0), s);
    let mut prev = (dir(0), first);
    for k in 1..=FAN {
        let u = if k == FAN { dir(0) } else { dir(k) };
        let l = if k == FAN { first } else { cast(u, s) };
        s.stack.push((prev.0, prev.1, u, l, gap));
        prev = (u, l);
    }
    // Split gaps whose arc at the longer ray exceeds one cell; the middle ray's direction
    // is the bisector of the two (no trigonometry per ray).
    while let Some((u0, l0, u1, l1, g)) = s.stack.pop() {
        if g * l0.max(l1) <= 1.0 || g < 1e-5 {
            continue;
        }
        let (x, y) = (u0[0] + u1[0], u0[1] + u1[1]);
        let n = (x * x + y * y).sqrt();
        let m = [x / n, y / n];
        let lm = cast(m, s);
        s.stack.push((u0, l0, m, lm, 0.5 * g));
        s.stack.push((m, lm, u1, l1, 0.5 * g));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bimscan_maps::grid::raycast::GridRay;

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
