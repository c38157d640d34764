//! Exact self k-NN of a whole cloud over a uniform grid of cubic cells: the fast path of
//! [`super::knn::self_knn_table`] for scans (surfaces of roughly even density, as after a
//! voxel LoD).
//!
//! Points are sorted by cell (row-major keys, x fastest). Cells are visited in key order; the
//! candidates of every point of a cell are the points of the 3 x 3 x 3 block around it, which
//! come as 9 contiguous runs of the sorted array (three consecutive x cells of one (y, z) row
//! are consecutive keys). Nine cursors into the sorted cell keys, one per (dy, dz), only move
//! forward as the cells are visited in order, so finding the runs costs O(1) per cell. The `k`
//! nearest candidates nearer than the block's boundary (less a rounding margin) are the `k`
//! nearest when there are `k` of them; otherwise the block of radius 2 is tried (when the
//! first block found at least half of them), and what is still open (isolated points:
//! outliers, stray returns) is answered by the k-d tree ([`super::knn::KnnIndex`], built only
//! when more than 256 points need it) or, for a few, by blocks grown until they hold the `k`
//! nearest. Distances are computed from the original `f32` coordinates as the k-d tree path
//! computes them, and neighbours are ordered by (squared distance, index), so rows equal the
//! tree's except where the tree breaks an exact tie at the `k`-th distance differently (it
//! fetches one extra neighbour by rotated distance; the grid's rows are then the brute-force
//! ones).
//!
//! The cell edge is chosen so that a point's cell holds about `k / 2` points (point-weighted
//! mean), from a sample first and checked on the full cloud.

use super::knn::KnnTable;
use super::{bounds_of, Aabb};
use nalgebra::Point3;
use rayon::prelude::*;

/// Cells per rayon task.
const CELL_CHUNK: usize = 512;

/// Largest number of cells per axis (keys must fit 63 bits).
const MAX_AXIS: u64 = 1 << 20;

struct Grid {
    origin: [f64; 3],
    h: f64,
    inv: f64,
    n: [u64; 3],
}

impl Grid {
    fn new(b: &Aabb, h: f64) -> Option<Self> {
        let origin = [b.min.x as f64, b.min.y as f64, b.min.z as f64];
        let e = b.extent();
        let n: [u64; 3] = std::array::from_fn(|a| (e[a] as f64 / h).floor() as u64 + 1);
        if n.iter().any(|&c| c > MAX_AXIS) || !(h > 0.0 && h.is_finite()) {
            return None;
        }
        Some(Self {
            origin,
            h,
            inv: 1.0 / h,
            n,
        })
    }

    #[inline]
    fn cell(&self, p: &Point3<f32>) -> [u64; 3] {
        std::array::from_fn(|a| {
            // `as u64` truncates, which is the floor for the non-negative offsets (and maps a
            // rounding-negative one to 0).
            (((p[a] as f64 - self.origin[a]) * self.inv) as u64).min(self.n[a] - 1)
        })
    }

    #[inline]
    fn key_of(&self, c: [u64; 3]) -> u64 {
        (c[2] * self.n[1] + c[1]) * self.n[0] + c[0]
    }

    #[inline]
    fn cell_of_key(&self, key: u64) -> [u64; 3] {
        [
            key % self.n[0],
            (key / self.n[0]) % self.n[1],
            key / (self.n[0] * self.n[1]),
        ]
    }

    /// Distance from `q` (in cell `c`) to the boundary of the block of cells within `r` of `c`
    /// on every axis; sides at the grid's end (no points beyond) count as infinitely far.
    fn boundary_distance(&self, q: &Point3<f32>, c: [u64; 3], r: u64) -> f64 {
        let mut b = f64::INFINITY;
        for a in 0..3 {
            let qa = q[a] as f64;
            if c[a] > r {
                b = b.min(qa - (self.origin[a] + (c[a] - r) as f64 * self.h));
            }
            if c[a] + r < self.n[a] - 1 {
                b = b.min(self.origin[a] + (c[a] + r + 1) as f64 * self.h - qa);
            }
        }
        b
    }
}

/// Point-weighted mean cell occupancy (Σ m_c² / n) of `points` at cell edge `h`.
fn occupancy(points: &[Point3<f32>], grid: &Grid) -> f64 {
    let mut keys: Vec<u64> = points
        .par_iter()
        .map(|p| grid.key_of(grid.cell(p)))
        .collect();
    keys.par_sort_unstable();
    let mut sum = 0u64;
    let mut run = 0u64;
    for i in 0..keys.len() {
        run += 1;
        if i + 1 == keys.len() || keys[i + 1] != keys[i] {
            sum += run * run;
            run = 0;
        }
    }
    sum as f64 / keys.len().max(1) as f64
}

/// The cell edge giving about `target` points in a point's cell, for surface-like clouds
/// (occupancy grows with the square of the edge), from a sample. `None` when no usable grid
/// exists.
fn choose_edge(points: &[Point3<f32>], b: &Aabb, target: f64) -> Option<Grid> {
    let e = b.extent().map(|v| (v as f64).max(1e-9));
    let area = 2.0 * (e.x * e.y + e.y * e.z + e.x * e.z);
    let n = points.len() as f64;
    let mut h = (target * area / n).sqrt();
    // A strided sample at an edge grown by 1/sqrt(fraction) has the same surface occupancy.
    let step = (points.len() / 32_768).max(1);
    let fraction = 1.0 / step as f64;
    let sample: Vec<Point3<f32>> = points.iter().step_by(step).copied().collect();
    for _ in 0..6 {
        let m = occupancy(&sample, &Grid::new(b, h / fraction.sqrt())?);
        let ratio = target / m.max(1.0 / n);
        h *= ratio.sqrt().clamp(0.25, 4.0);
        if (0.8..1.25).contains(&ratio) {
            break;
        }
    }
    Grid::new(b, h)
}

/// Point indices sorted by cell key (ties by index), with their keys.
fn sort_by_cell(points: &[Point3<f32>], grid: &Grid) -> (Vec<u32>, Vec<u64>) {
    let n = points.len();
    let cells = grid.n[0] * grid.n[1] * grid.n[2];
    let key_bits = 64 - cells.saturating_sub(1).leading_zeros();
    let index_bits = 64 - (n as u64).leading_zeros();
    if key_bits + index_bits <= 64 {
        // Packed words, radix-sorted on the key bits (stable, so ties stay in index order).
        let mut words: Vec<u64> = points
            .par_iter()
            .enumerate()
            .map(|(i, p)| grid.key_of(grid.cell(p)) << index_bits | i as u64)
            .collect();
        super::voxel::radix_sort(&mut words, index_bits, key_bits);
        let mask = (1u64 << index_bits) - 1;
        let order = words.par_iter().map(|w| (w & mask) as u32).collect();
        let keys = words.par_iter().map(|w| w >> index_bits).collect();
        (order, keys)
    } else {
        let mut keyed: Vec<(u64, u32)> = points
            .par_iter()
            .enumerate()
            .map(|(i, p)| (grid.key_of(grid.cell(p)), i as u32))
            .collect();
        keyed.par_sort_unstable();
        keyed.into_par_iter().map(|(k, i)| (i, k)).unzip()
    }
}

/// Per (y, z) row of the grid, the index of its first occupied cell in `cell_keys` (sorted),
/// `None` when the grid has many more rows than cells.
fn row_first(grid: &Grid, cell_keys: &[u64]) -> Option<Vec<u32>> {
    let rows = grid.n[1].checked_mul(grid.n[2])? as usize;
    if rows > 4 * cell_keys.len() + (1 << 20) {
        return None;
    }
    let mut first = vec![0u32; rows + 1];
    let mut c = 0usize;
    for (row, f) in first.iter_mut().enumerate() {
        let start = row as u64 * grid.n[0];
        while c < cell_keys.len() && cell_keys[c] < start {
            c += 1;
        }
        *f = c as u32;
    }
    Some(first)
}

/// Raw pointer to the output rows, written at distinct rows from parallel tasks.
struct Rows(*mut u32, *mut f32);
// SAFETY: every row is written by exactly one task (the rows of distinct points, and the points
// are a permutation of the cloud), see `self_table`.
unsafe impl Sync for Rows {}

/// Sorts `points` into the grid for queries with `k` neighbours; `None` for clouds the grid
/// does not suit (tiny, or extents past 2^20 cells per axis).
fn prepare(points: &[Point3<f32>], k: usize) -> Option<Ctx> {
    let n = points.len();
    if k == 0 || k > n || n < 256 {
        return None;
    }
    let b = bounds_of(points)?;
    let target = (k as f64 / 2.0).max(2.0);
    let mut grid = choose_edge(points, &b, target)?;
    let max_abs = [b.min, b.max]
        .iter()
        .flat_map(|p| p.iter().map(|c| c.abs()))
        .fold(0f32, f32::max) as f64;
    // Rounding of f32 coordinate differences and of the f32 squared distances.
    let margin = 1e-7 + 8.0 * f32::EPSILON as f64 * (max_abs + b.extent().max() as f64);

    // Sort point indices by cell key (ties by index: stable order inside a cell); check the
    // sample's choice of edge on the whole cloud once.
    let (mut order, mut sorted_keys) = sort_by_cell(points, &grid);
    let mut rechecked = false;
    let (cell_keys, cell_start) = loop {
        let mut cell_keys: Vec<u64> = Vec::new();
        let mut cell_start: Vec<u32> = Vec::new();
        let mut weighted = 0u64;
        for (i, &key) in sorted_keys.iter().enumerate() {
            if i == 0 || key != sorted_keys[i - 1] {
                if let Some(&s) = cell_start.last() {
                    weighted += (i as u64 - s as u64).pow(2);
                }
                cell_keys.push(key);
                cell_start.push(i as u32);
            }
        }
        weighted += (n as u64 - *cell_start.last().unwrap_or(&0) as u64).pow(2);
        cell_start.push(n as u32);
        let ratio = target / (weighted as f64 / n as f64);
        if rechecked || (0.4..2.5).contains(&ratio) {
            break (cell_keys, cell_start);
        }
        grid = Grid::new(&b, grid.h * ratio.sqrt().clamp(0.25, 4.0))?;
        (order, sorted_keys) = sort_by_cell(points, &grid);
        rechecked = true;
    };
    drop(sorted_keys);
    let xs: Vec<f32> = order.par_iter().map(|&i| points[i as usize].x).collect();
    let ys: Vec<f32> = order.par_iter().map(|&i| points[i as usize].y).collect();
    let zs: Vec<f32> = order.par_iter().map(|&i| points[i as usize].z).collect();

    Some(Ctx {
        row_first: row_first(&grid, &cell_keys),
        grid,
        cell_keys,
        cell_start,
        xs,
        ys,
        zs,
        order,
        k,
        margin,
    })
}

/// The exact `k` nearest (rows as `(squared distance bits << 32 | index)` words, ascending)
/// of the points `queries` of `points`, or `None` when the grid does not suit the cloud.
pub(crate) fn exact_rows(
    points: &[Point3<f32>],
    k: usize,
    queries: &[u32],
) -> Option<Vec<Vec<u64>>> {
    let ctx = prepare(points, k)?;
    let mut position = vec![0u32; points.len()];
    for (p, &i) in ctx.order.iter().enumerate() {
        position[i as usize] = p as u32;
    }
    Some(
        queries
            .par_iter()
            .map(|&i| {
                let p = position[i as usize] as usize;
                let q = Point3::new(ctx.xs[p], ctx.ys[p], ctx.zs[p]);
                let mut best = Vec::new();
                ctx.exhaustive(&q, p, ctx.grid.cell(&q), &mut best);
                best
            })
            .collect(),
    )
}

/// The exact self k-NN table of `points` (k already clamped to `1..=len`), or `None` when the
/// cloud has no usable grid (then use the k-d tree).
pub(crate) fn self_table(points: &[Point3<f32>], k: usize) -> Option<KnnTable> {
    let n = points.len();
    let ctx = prepare(points, k)?;
    let (grid, cell_keys, cell_start, order) =
        (&ctx.grid, &ctx.cell_keys, &ctx.cell_start, &ctx.order);
    let (xs, ys, zs, margin) = (&ctx.xs, &ctx.ys, &ctx.zs, ctx.margin);
    let mut indices = vec![u32::MAX; n * k];
    let mut sq_dists = vec![f32::INFINITY; n * k];
    let rows = Rows(indices.as_mut_ptr(), sq_dists.as_mut_ptr());
    let rows = &rows;
    let chunks = cell_keys.len().div_ceil(CELL_CHUNK);
    let write_row = |p: usize, best: &[u64]| {
        let i = order[p] as usize;
        // SAFETY: row `i` belongs to point `i` only, and each point's row is written once
        // (cells partition the sorted points, chunks partition the cells, and a deferred point
        // is written only after the parallel pass); the row is in bounds (i < n, buffers hold
        // n * k).
        unsafe {
            let (ix, d) = (rows.0.add(i * k), rows.1.add(i * k));
            for (slot, &w) in best.iter().take(k).enumerate() {
                *ix.add(slot) = w as u32;
                *d.add(slot) = f32::from_bits((w >> 32) as u32);
            }
        }
    };
    let deferred: Vec<u32> = (0..chunks)
        .into_par_iter()
        .flat_map_iter(|ch| {
            let mut deferred = Vec::new();
            let first = ch * CELL_CHUNK;
            let last = ((ch + 1) * CELL_CHUNK).min(cell_keys.len());
            let (nx, ny, nz) = (grid.n[0], grid.n[1], grid.n[2]);
            let mut ranges: Vec<(usize, usize)> = Vec::with_capacity(9);
            let mut best: Vec<u64> = Vec::with_capacity(256);
            // Cursor per (dy, dz): the first cell with key >= the run's first key. Run starts grow
            // with the cell key, so cursors only move forward.
            let mut cursors: [Option<usize>; 9] = [None; 9];
            for ci in first..last {
                let c = grid.cell_of_key(cell_keys[ci]);
                ranges.clear();
                let x0 = c[0].saturating_sub(1);
                let x1 = (c[0] + 1).min(nx - 1);
                for (slot, cursor) in cursors.iter_mut().enumerate() {
                    let (y, z) = (c[1] + slot as u64 % 3, c[2] + slot as u64 / 3);
                    if y == 0 || z == 0 || y > ny || z > nz {
                        continue;
                    }
                    let (y, z) = (y - 1, z - 1);
                    let lo = grid.key_of([x0, y, z]);
                    let hi = grid.key_of([x1, y, z]);
                    let cur = match *cursor {
                        None => cell_keys.partition_point(|&v| v < lo),
                        Some(cur) => {
                            let window = &cell_keys[cur..(cur + 32).min(cell_keys.len())];
                            let step = window.partition_point(|&v| v < lo);
                            if step < window.len() {
                                cur + step
                            } else {
                                cur + cell_keys[cur..].partition_point(|&v| v < lo)
                            }
                        }
                    };
                    *cursor = Some(cur);
                    let mut end = cur;
                    while end < cell_keys.len() && cell_keys[end] <= hi {
                        end += 1;
                    }
                    let (s, e) = (cell_start[cur] as usize, cell_start[end] as usize);
                    if s < e {
                        ranges.push((s, e));
                    }
                }
                let (ps, pe) = (cell_start[ci] as usize, cell_start[ci + 1] as usize);
                for p in ps..pe {
                    let q = Point3::new(xs[p], ys[p], zs[p]);
                    // Only candidates nearer than the block's boundary (less the rounding margin)
                    // can be kept without looking further, so only those are ranked: when k of them
                    // are found they are the k nearest.
                    let b = grid.boundary_distance(&q, c, 1) - margin;
                    let limit = if b > 0.0 { (b * b) as f32 } else { 0.0 };
                    ctx.nearest_in(&ranges, p, limit, &mut best);
                    if best.len() < k && !ctx.fallback(&q, p, c, &mut best) {
                        deferred.push(p as u32);
                        continue;
                    }
                    write_row(p, &best);
                }
            }
            deferred
        })
        .collect();
    // Points far from the rest (stray returns, outliers): by the k-d tree when there are many,
    // else by blocks grown until they hold the k nearest.
    if deferred.len() > 256 {
        let index = super::knn::KnnIndex::build(points).ok()?;
        deferred.par_iter().for_each_init(Vec::new, |best, &p| {
            let q = Point3::new(xs[p as usize], ys[p as usize], zs[p as usize]);
            best.clear();
            best.extend(
                index
                    .nearest(&q, k)
                    .iter()
                    .map(|nb| (nb.sq_dist.to_bits() as u64) << 32 | nb.index as u64),
            );
            write_row(p as usize, best);
        });
    } else {
        deferred.par_iter().for_each_init(Vec::new, |best, &p| {
            let p = p as usize;
            let q = Point3::new(xs[p], ys[p], zs[p]);
            ctx.exhaustive(&q, p, grid.cell(&q), best);
            write_row(p, best);
        });
    }
    Some(KnnTable {
        k,
        indices,
        sq_dists,
    })
}

struct Ctx {
    grid: Grid,
    cell_keys: Vec<u64>,
    cell_start: Vec<u32>,
    xs: Vec<f32>,
    ys: Vec<f32>,
    zs: Vec<f32>,
    order: Vec<u32>,
    /// Per (y, z) row, the first cell of the row (dense, `ny * nz + 1` entries), when small.
    row_first: Option<Vec<u32>>,
    k: usize,
    margin: f64,
}

impl Ctx {
    /// The `k` nearest of the candidates (runs of sorted positions) closer than `sqrt(limit)`
    /// to the point at sorted position `p`, as `(squared distance bits << 32 | cloud index)`
    /// words, ascending, into `best` (fewer when fewer candidates are that close).
    #[inline]
    fn nearest_in(&self, ranges: &[(usize, usize)], p: usize, limit: f32, best: &mut Vec<u64>) {
        let (qx, qy, qz) = (self.xs[p], self.ys[p], self.zs[p]);
        let total: usize = ranges.iter().map(|r| r.1 - r.0).sum();
        best.clear();
        best.resize(total + 1, 0);
        let mut w = 0;
        for &(s, e) in ranges {
            let (xs, ys, zs, ids) = (
                &self.xs[s..e],
                &self.ys[s..e],
                &self.zs[s..e],
                &self.order[s..e],
            );
            for (((x, y), z), &i) in xs.iter().zip(ys).zip(zs).zip(ids) {
                let (dx, dy, dz) = (x - qx, y - qy, z - qz);
                let d = dx * dx + dy * dy + dz * dz;
                // Non-negative floats order like their bits: one u64 compare sorts by
                // (distance, index). Written always, kept when near enough (no branch).
                best[w] = (d.to_bits() as u64) << 32 | i as u64;
                w += usize::from(d < limit);
            }
        }
        best.truncate(w);
        let k = self.k;
        if best.len() > k {
            best.select_nth_unstable(k - 1);
            best.truncate(k);
        }
        best.sort_unstable();
    }

    /// Runs of sorted positions of the points in the cells within `r` of `c` on every axis.
    fn block_ranges(&self, c: [u64; 3], r: u64, ranges: &mut Vec<(usize, usize)>) {
        let g = &self.grid;
        ranges.clear();
        let lo: [u64; 3] = std::array::from_fn(|a| c[a].saturating_sub(r));
        let hi: [u64; 3] = std::array::from_fn(|a| (c[a] + r).min(g.n[a] - 1));
        for z in lo[2]..=hi[2] {
            for y in lo[1]..=hi[1] {
                let klo = g.key_of([lo[0], y, z]);
                let khi = g.key_of([hi[0], y, z]);
                // The row's cells, then the x range inside it.
                let (rs, re) = match &self.row_first {
                    Some(rf) => {
                        let row = (z * g.n[1] + y) as usize;
                        (rf[row] as usize, rf[row + 1] as usize)
                    }
                    None => (0, self.cell_keys.len()),
                };
                let cells = &self.cell_keys[rs..re];
                let s = rs + cells.partition_point(|&v| v < klo);
                let e = rs + cells.partition_point(|&v| v <= khi);
                let (s, e) = (self.cell_start[s] as usize, self.cell_start[e] as usize);
                if s < e {
                    ranges.push((s, e));
                }
            }
        }
    }

    /// The `k` nearest of `q` (sorted position `p`, in cell `c`) from the block of radius 2
    /// around its cell, tried when the 3 x 3 x 3 block found at least half of them near
    /// enough (`best` holds those); false when that does not settle them (the caller defers
    /// `q`: isolated points need blocks far larger than their own cell's).
    fn fallback(&self, q: &Point3<f32>, p: usize, c: [u64; 3], best: &mut Vec<u64>) -> bool {
        if 2 * best.len() < self.k {
            return false;
        }
        let mut ranges = Vec::new();
        self.block_ranges(c, 2, &mut ranges);
        let b = self.grid.boundary_distance(q, c, 2) - self.margin;
        let limit = if b > 0.0 { (b * b) as f32 } else { 0.0 };
        self.nearest_in(&ranges, p, limit, best);
        best.len() >= self.k
    }

    /// The exact `k` nearest of `q` (sorted position `p`, in cell `c`) by blocks grown until
    /// they hold them.
    fn exhaustive(&self, q: &Point3<f32>, p: usize, c: [u64; 3], best: &mut Vec<u64>) {
        let g = &self.grid;
        let span = g.n.iter().copied().max().unwrap_or(1);
        let mut r: u64 = 2;
        let mut ranges = Vec::new();
        loop {
            self.block_ranges(c, r, &mut ranges);
            self.nearest_in(&ranges, p, f32::INFINITY, best);
            if r >= span {
                return;
            }
            if best.len() >= self.k {
                let dk = (f32::from_bits((best[self.k - 1] >> 32) as u32) as f64).sqrt();
                if dk < g.boundary_distance(q, c, r) - self.margin {
                    return;
                }
                // A block reaching past the k-th distance holds all k nearest.
                r = (((dk + self.margin) * g.inv).ceil() as u64 + 1).max(r + 1);
            } else {
                r *= 2;
            }
        }
    }
}
