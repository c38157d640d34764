//! Grid tiling with overlap: splits a cloud into axis-aligned tiles so big scans are processed
//! tile by tile. Each point is owned by exactly one tile (its core box) and also appears in
//! every neighbouring tile whose box grown by the overlap margin contains it, so objects
//! crossing a border are seen whole by at least one tile. Keep a result found in a tile only
//! when [`Tile::owns`] its anchor point, and nothing is reported twice.

use super::{bounds_of, floor_i64, Aabb, CloudError, CloudResult};
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

/// How to cut the bounding box into tiles.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum TileSize {
    /// Tile edges `size_x, size_y, size_z` in metres.
    Metres([f32; 3]),
    /// Number of tiles along x, y, z (seed 000 divides the box by three on each axis).
    Divisions([u32; 3]),
}

/// Tiling parameters.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct TileParams {
    /// Tile edge or count per axis.
    pub size: TileSize,
    /// Margin (m) each tile extends past its core box into its neighbours.
    pub overlap: f32,
}

/// One tile: its boxes and the global indices of its points (core and margin).
#[derive(Debug, Clone, PartialEq)]
pub struct Tile {
    /// Grid coordinates of the tile.
    pub cell: [u32; 3],
    /// The box this tile owns (half-open on the upper side except at the grid's end).
    pub core: Aabb,
    /// The core grown by the overlap margin.
    pub extended: Aabb,
    /// Global indices (into the tiled cloud) of every point in `extended`, ascending.
    pub indices: Vec<u32>,
    grid: Grid,
}

impl Tile {
    /// True when `p` falls in this tile's core: the tile that should report a result anchored
    /// at `p` (a segment centroid, a pipe midpoint).
    pub fn owns(&self, p: &Point3<f32>) -> bool {
        self.grid.cell_of(p) == self.cell
    }
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Grid {
    origin: Point3<f32>,
    edge: Vector3<f32>,
    cells: [u32; 3],
}

impl Grid {
    #[inline]
    fn axis(&self, v: f32, a: usize) -> i64 {
        floor_i64((v - self.origin[a]) / self.edge[a])
    }

    #[inline]
    fn cell_of(&self, p: &Point3<f32>) -> [u32; 3] {
        std::array::from_fn(|a| self.axis(p[a], a).clamp(0, self.cells[a] as i64 - 1) as u32)
    }

    fn id(&self, c: [u32; 3]) -> usize {
        c[0] as usize
            + self.cells[0] as usize * (c[1] as usize + self.cells[1] as usize * c[2] as usize)
    }
}

/// Splits `points` into tiles; empty tiles are left out. Tiles come in x-fastest grid order.
pub fn tile_cloud(points: &[Point3<f32>], params: &TileParams) -> CloudResult<Vec<Tile>> {
    if !(params.overlap >= 0.0 && params.overlap.is_finite()) {
        return Err(CloudError::param(
            "overlap",
            format!("{} is not a non-negative margin", params.overlap),
        ));
    }
    let Some(bounds) = bounds_of(points) else {
        return Ok(Vec::new());
    };
    let extent = bounds.extent();
    let (edge, cells) = match params.size {
        TileSize::Metres(s) => {
            if !s.iter().all(|v| v.is_finite() && *v > 0.0) {
                return Err(CloudError::param(
                    "size",
                    format!("{s:?} must be positive lengths"),
                ));
            }
            let cells: [u32; 3] =
                std::array::from_fn(|a| ((extent[a] / s[a]).floor() as u32 + 1).max(1));
            (Vector3::from(s), cells)
        }
        TileSize::Divisions(d) => {
            if d.contains(&0) {
                return Err(CloudError::param(
                    "size",
                    format!("{d:?} divisions must be at least 1"),
                ));
            }
            let edge = Vector3::from_fn(|a, _| {
                (extent[a] / d[a] as f32).max(f32::MIN_POSITIVE) * (1.0 + 1e-6)
            });
            (edge, d)
        }
    };
    let total = cells.iter().map(|&c| c as u64).product::<u64>();
    if total > 1 << 24 {
        return Err(CloudError::param(
            "size",
            format!("{total} tiles; choose larger tiles"),
        ));
    }
    let grid = Grid {
        origin: bounds.min,
        edge,
        cells,
    };
    // Each point goes to its own tile and to the neighbours within the overlap. A counting
    // sort by tile: count per (chunk of points, tile), then every chunk writes its indices at
    // its own offsets, so each tile's indices come out ascending with no comparison sort.
    let ov = params.overlap;
    let span = |p: &Point3<f32>| -> ([i64; 3], [i64; 3]) {
        (
            std::array::from_fn(|a| grid.axis(p[a] - ov, a).clamp(0, cells[a] as i64 - 1)),
            std::array::from_fn(|a| grid.axis(p[a] + ov, a).clamp(0, cells[a] as i64 - 1)),
        )
    };
    let ntiles = total as usize;
    // Chunks of at least 2^16 points, at most 2^26 counters in all.
    let max_chunks = ((1usize << 26) / ntiles).max(1);
    let chunk_len = points.len().div_ceil(max_chunks).max(1 << 16);
    let chunks = points.len().div_ceil(chunk_len);
    let counts: Vec<Vec<u32>> = points
        .par_chunks(chunk_len)
        .map(|ch| {
            let mut c = vec![0u32; ntiles];
            for p in ch {
                let (lo, hi) = span(p);
                for z in lo[2]..=hi[2] {
                    for y in lo[1]..=hi[1] {
                        for x in lo[0]..=hi[0] {
                            c[grid.id([x as u32, y as u32, z as u32])] += 1;
                        }
                    }
                }
            }
            c
        })
        .collect();
    let mut tile_start = vec![0usize; ntiles + 1];
    for t in 0..ntiles {
        tile_start[t + 1] = tile_start[t] + counts.iter().map(|c| c[t] as usize).sum::<usize>();
    }
    let mut offsets: Vec<Vec<usize>> = Vec::with_capacity(chunks);
    let mut running: Vec<usize> = tile_start[..ntiles].to_vec();
    for c in &counts {
        offsets.push(running.clone());
        running
            .iter_mut()
            .zip(c)
            .for_each(|(r, &n)| *r += n as usize);
    }
    drop(counts);
    let mut flat = vec![0u32; tile_start[ntiles]];
    struct Dst(*mut u32);
    // SAFETY: chunks write disjoint ranges of `flat` (their own counted slots per tile).
    unsafe impl Sync for Dst {}
    let dst = Dst(flat.as_mut_ptr());
    let dst = &dst;
    points
        .par_chunks(chunk_len)
        .zip(offsets.into_par_iter())
        .enumerate()
        .for_each(|(ci, (ch, mut off))| {
            for (j, p) in ch.iter().enumerate() {
                let i = (ci * chunk_len + j) as u32;
                let (lo, hi) = span(p);
                for z in lo[2]..=hi[2] {
                    for y in lo[1]..=hi[1] {
                        for x in lo[0]..=hi[0] {
                            let t = grid.id([x as u32, y as u32, z as u32]);
                            // SAFETY: `off[t]` stays inside this chunk's slots for tile `t`
                            // (counted by the same loop above), all within `flat`.
                            unsafe { *dst.0.add(off[t]) = i };
                            off[t] += 1;
                        }
                    }
                }
            }
        });
    let (nx, ny) = (cells[0] as usize, cells[1] as usize);
    let margin = Vector3::repeat(ov);
    let tiles = (0..ntiles)
        .into_par_iter()
        .filter(|&id| tile_start[id + 1] > tile_start[id])
        .map(|id| {
            let cell = [
                (id % nx) as u32,
                ((id / nx) % ny) as u32,
                (id / (nx * ny)) as u32,
            ];
            let min = Point3::from(Vector3::from_fn(|a, _| {
                grid.origin[a] + cell[a] as f32 * edge[a]
            }));
            let core = Aabb {
                min,
                max: min + edge,
            };
            Tile {
                cell,
                core,
                extended: Aabb {
                    min: core.min - margin,
                    max: core.max + margin,
                },
                indices: flat[tile_start[id]..tile_start[id + 1]].to_vec(),
                grid,
            }
        })
        .collect();
    Ok(tiles)
}
