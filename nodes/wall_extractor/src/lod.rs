//! The voxel level of detail segmentation runs on, together with the voxel of every
//! full-resolution point, so the points can later be given back to their voxel's plane by an
//! array lookup instead of a second search.
//!
//! The LoD points are exactly those of `bimscan_maps::cloud::voxel::voxel_downsample` (and so
//! of PCL's `VoxelGrid`): the cell on each axis is `floor(x * (1/size))` in `f32` on the
//! global lattice, voxels are ordered by z, then y, then x cell, and each is the centroid of
//! its points summed in point order in `f64` about the cloud's lower corner (tested against
//! maps). The grouping differs: no sort of the 20 M points, but one occupancy array over the
//! room's cells (a room at 3 cm has a few million) or, for sparse clouds spread over a large
//! box, a hash map of the occupied cells.

use bimscan_maps::cloud::Aabb;
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;
use std::sync::atomic::{AtomicU32, Ordering};

use crate::Error;

/// Cells per axis the packed keys can hold (as in maps).
const AXIS_CELLS: i64 = (1 << 21) - 1;

/// A voxel level of detail and the voxel of every source point.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Lod {
    /// One centroid per occupied voxel.
    pub points: Vec<Point3<f32>>,
    /// `voxel_of[i]` is the LoD point of source point `i`.
    pub voxel_of: Vec<u32>,
}

/// `x.floor() as i64` without the libm call `floor` costs on baseline x86-64 (no SSE4.1):
/// truncation is exact for every finite `f32` (one of magnitude 2^24 or more is an integer
/// already), and one less for a negative non-integer.
#[inline]
fn floor_i64(x: f32) -> i64 {
    let t = x as i64;
    if (t as f32) > x {
        // Saturating: below i64::MIN the cast already saturated.
        t.saturating_sub(1)
    } else {
        t
    }
}

/// Per-axis cell indices of the lattice of edge `size`, offset to the box's first cell.
#[derive(Debug, Clone, Copy)]
struct Lattice {
    inv: f32,
    base: [i64; 3],
    dims: [i64; 3],
}

impl Lattice {
    fn new(bounds: &Aabb, size: f32) -> Result<Self, Error> {
        if !(size.is_finite() && size > 0.0) {
            return Err(Error::Param {
                key: "voxel".into(),
                message: format!("voxel size {size} is not a positive length"),
            });
        }
        let inv = 1.0 / size;
        let base: [i64; 3] = std::array::from_fn(|a| floor_i64(bounds.min[a] * inv));
        let dims: [i64; 3] =
            std::array::from_fn(|a| (floor_i64(bounds.max[a] * inv) - base[a] + 1).max(1));
        if let Some(a) = (0..3).find(|&a| dims[a] > AXIS_CELLS) {
            return Err(Error::Param {
                key: "voxel".into(),
                message: format!(
                    "voxel size {size} m gives {} cells along axis {a} (max {AXIS_CELLS}); use larger voxels or tile the cloud",
                    dims[a]
                ),
            });
        }
        Ok(Self { inv, base, dims })
    }

    #[inline]
    fn cell(&self, p: &Point3<f32>) -> [i64; 3] {
        std::array::from_fn(|a| {
            (floor_i64(p[a] * self.inv) - self.base[a]).clamp(0, self.dims[a] - 1)
        })
    }

    /// Key ordered as z, then y, then x cell.
    #[inline]
    fn key(&self, p: &Point3<f32>) -> u64 {
        let c = self.cell(p);
        ((c[2] * self.dims[1] + c[1]) * self.dims[0] + c[0]) as u64
    }

    fn cells(&self) -> u64 {
        self.dims.iter().map(|&d| d as u64).product()
    }
}

/// Most cells the occupancy array may have: 4 bytes each, so at most 4x the 4 bytes per
/// point that `voxel_of` takes anyway (and 64 M cells whatever the cloud).
fn dense_limit(points: usize) -> u64 {
    (4 * points as u64).clamp(1 << 20, 1 << 26)
}

/// The voxel level of detail of edge `size` of `points` (at most `u32::MAX` points) and the
/// voxel of every point; [`Error::NonFinite`] when a coordinate is NaN or infinite.
pub fn voxel_lod(points: &[Point3<f32>], size: f32) -> Result<Lod, Error> {
    voxel_lod_with(points, size, dense_limit(points.len()))
}

fn voxel_lod_with(points: &[Point3<f32>], size: f32, dense_max: u64) -> Result<Lod, Error> {
    let Some(bounds) = finite_bounds(points)? else {
        return Ok(Lod::default());
    };
    if points.len() > u32::MAX as usize {
        return Err(Error::Param {
            key: "points".into(),
            message: format!(
                "{} points exceed the u32 index range: tile the cloud",
                points.len()
            ),
        });
    }
    let lattice = Lattice::new(&bounds, size)?;
    let (voxel_of, voxels) = if lattice.cells() <= dense_max {
        group_dense(points, &lattice)
    } else {
        group_hashed(points, &lattice)
    };
    // Centroids: every voxel's points summed in point order, as maps does (one sequential
    // pass; the sums of a few hundred thousand voxels stay in cache).
    let origin = bounds.min.coords.cast::<f64>();
    let mut sums = vec![(Vector3::<f64>::zeros(), 0u32); voxels];
    for (p, &v) in points.iter().zip(&voxel_of) {
        let s = &mut sums[v as usize];
        s.0 += p.coords.cast::<f64>() - origin;
        s.1 += 1;
    }
    let points = sums
        .par_iter()
        .map(|(s, n)| Point3::from((s / *n as f64 + origin).cast::<f32>()))
        .collect();
    Ok(Lod { points, voxel_of })
}

/// The bounding box of `points` (`None` when empty) in the same pass as the check that every
/// coordinate is finite.
fn finite_bounds(points: &[Point3<f32>]) -> Result<Option<Aabb>, Error> {
    let Some(&first) = points.first() else {
        return Ok(None);
    };
    let (min, max, bad) = points
        .par_iter()
        .fold(
            || (first, first, 0usize),
            |(lo, hi, bad), p| {
                if p.iter().all(|c| c.is_finite()) {
                    (lo.inf(p), hi.sup(p), bad)
                } else {
                    (lo, hi, bad + 1)
                }
            },
        )
        .reduce(
            || (first, first, 0),
            |(a, b, n), (c, d, m)| (a.inf(&c), b.sup(&d), n + m),
        );
    if bad > 0 {
        return Err(Error::NonFinite(bad));
    }
    Ok(Some(Aabb { min, max }))
}

/// Occupancy over all cells of the box, voxel ids in cell order.
fn group_dense(points: &[Point3<f32>], lattice: &Lattice) -> (Vec<u32>, usize) {
    let mut keys: Vec<u32> = points.par_iter().map(|p| lattice.key(p) as u32).collect();
    let occupied: Vec<AtomicU32> = (0..lattice.cells()).map(|_| AtomicU32::new(0)).collect();
    keys.par_iter()
        .with_min_len(1 << 14)
        .for_each(|&k| occupied[k as usize].store(1, Ordering::Relaxed));
    let mut ids: Vec<u32> = occupied.into_iter().map(AtomicU32::into_inner).collect();
    let mut next = 0u32;
    for id in &mut ids {
        if *id != 0 {
            *id = next;
            next += 1;
        }
    }
    keys.par_iter_mut()
        .with_min_len(1 << 14)
        .for_each(|k| *k = ids[*k as usize]);
    (keys, next as usize)
}

/// Occupied cells in a hash map (ids by first appearance), then renumbered in cell order.
fn group_hashed(points: &[Point3<f32>], lattice: &Lattice) -> (Vec<u32>, usize) {
    let mut first: std::collections::HashMap<u64, u32> = std::collections::HashMap::new();
    let mut voxel_of: Vec<u32> = points
        .iter()
        .map(|p| {
            let next = first.len() as u32;
            *first.entry(lattice.key(p)).or_insert(next)
        })
        .collect();
    let mut by_key: Vec<(u64, u32)> = first.into_iter().collect();
    by_key.par_sort_unstable();
    let mut rank = vec![0u32; by_key.len()];
    for (r, &(_, id)) in by_key.iter().enumerate() {
        rank[id as usize] = r as u32;
    }
    voxel_of
        .par_iter_mut()
        .with_min_len(1 << 14)
        .for_each(|v| *v = rank[*v as usize]);
    (voxel_of, by_key.len())
}

#[cfg(test)]
mod tests {
    use super::*;
    use bimscan_maps::cloud::voxel::{voxel_downsample, VoxelParams};
    use bimscan_maps::cloud::{bounds_of, PointCloud};
    use rand::{Rng, SeedableRng};

    fn cloud(n: usize, seed: u64) -> Vec<Point3<f32>> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        (0..n)
            .map(|i| {
                // Three faces of a room, some points exactly on cell boundaries.
                let (u, v) = (rng.gen_range(-1.3f32..4.1), rng.gen_range(0.0f32..2.7));
                match i % 4 {
                    0 => Point3::new(u, v, 0.0),
                    1 => Point3::new(u, -0.51, v),
                    2 => Point3::new(3.99, u, v),
                    _ => Point3::new((u * 10.0).round() * 0.03, v, 2.7),
                }
            })
            .collect()
    }

    #[test]
    fn same_voxels_as_maps_on_both_paths() {
        let pts = cloud(60_000, 7);
        let maps = voxel_downsample(
            &PointCloud {
                points: pts.clone(),
                ..Default::default()
            },
            &VoxelParams {
                size: Some(0.03),
                point_count: None,
            },
        )
        .unwrap();
        assert_eq!(finite_bounds(&pts).unwrap(), bounds_of(&pts));
        for dense_max in [u64::MAX, 0] {
            let lod = voxel_lod_with(&pts, 0.03, dense_max).unwrap();
            assert_eq!(lod.points, maps.cloud.points, "dense_max {dense_max}");
            // Every point's voxel is the one whose centroid came from it.
            let mut n = vec![0usize; lod.points.len()];
            for (p, &v) in pts.iter().zip(&lod.voxel_of) {
                n[v as usize] += 1;
                let c = lod.points[v as usize];
                assert!((p - c).amax() < 0.03 + 1e-6, "{p:?} in voxel at {c:?}");
            }
            assert!(n.iter().all(|&c| c > 0));
        }
    }

    #[test]
    fn fast_floor_is_floor() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let special = [
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.0,
            -1.0,
            -1e-30,
            1e-30,
            16_777_215.5,
            -16_777_216.0,
            3e9,
            -3e9,
            f32::MAX,
            f32::MIN,
            f32::INFINITY,
            f32::NEG_INFINITY,
        ];
        let random = (0..100_000)
            .map(|_| f32::from_bits(rng.gen::<u32>()))
            .filter(|x| !x.is_nan());
        for x in special.into_iter().chain(random) {
            assert_eq!(floor_i64(x), x.floor() as i64, "{x:e}");
        }
    }

    #[test]
    fn bad_sizes_are_named() {
        let pts = cloud(100, 1);
        for s in [0.0, -1.0, f32::NAN] {
            let e = voxel_lod(&pts, s).unwrap_err().to_string();
            assert!(e.contains("voxel"), "{e}");
        }
        let e = voxel_lod(&pts, 1e-7).unwrap_err().to_string();
        assert!(e.contains("cells along axis"), "{e}");
        assert_eq!(voxel_lod(&[], 0.03).unwrap(), Lod::default());
        let mut nan = pts.clone();
        nan[7].y = f32::NAN;
        nan[9].z = f32::INFINITY;
        let e = voxel_lod(&nan, 0.03).unwrap_err().to_string();
        assert!(e.contains("2 non-finite points"), "{e}");
    }
}
