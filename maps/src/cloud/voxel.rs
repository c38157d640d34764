//! Voxel-grid level of detail: one centroid per occupied voxel (attributes averaged), by a
//! radix sort of packed (voxel key, point index) words: no hash map, no per-point allocation,
//! 16 bytes of scratch per point, so it scales to the 89 M-point scans of seed 000.
//!
//! A point's cell on each axis is `floor(x * (1/size))` in `f32`, exactly as PCL's `VoxelGrid`
//! computes it, and voxels come out in PCL's order (by z, then y, then x cell), so both give
//! the same voxels from the same file.

use super::{bounds_of, floor_i64, Aabb, CloudError, CloudResult, PointCloud};
use nalgebra::{Point3, Vector3};
use rayon::prelude::*;

/// Voxel LoD parameters: a voxel edge, a target point count, or both (then the edge is grown
/// until the output has at most `point_count` points).
#[derive(Debug, Clone, Copy, PartialEq, Default, serde::Serialize, serde::Deserialize)]
pub struct VoxelParams {
    /// Voxel edge (m).
    pub size: Option<f32>,
    /// Maximum number of output points.
    pub point_count: Option<usize>,
}

/// A downsampled cloud and the voxel edge that produced it.
#[derive(Debug, Clone, PartialEq)]
pub struct VoxelResult {
    /// One point per occupied voxel (the centroid of its points).
    pub cloud: PointCloud,
    /// Voxel edge used (m).
    pub size: f32,
}

/// Bits per axis of the packed key: 2^21 voxels per axis (42 km at 2 cm).
const AXIS_BITS: u32 = 21;
const AXIS_MAX: f32 = ((1u32 << AXIS_BITS) - 1) as f32;

fn check_size(bounds: &Aabb, size: f32) -> CloudResult<()> {
    if !(size.is_finite() && size > 0.0) {
        return Err(CloudError::param(
            "size",
            format!("voxel size {size} is not a positive length"),
        ));
    }
    let cells = bounds.extent().max() / size + 1.0;
    if cells >= AXIS_MAX {
        return Err(CloudError::param(
            "size",
            format!("voxel size {size} m over a {} m extent gives {cells:.0} voxels per axis (max {AXIS_MAX}); tile the cloud or use larger voxels", bounds.extent().max()),
        ));
    }
    Ok(())
}

/// The voxel lattice: cells `[k size, (k+1) size)` on every axis (up to `f32` rounding of
/// `x * (1/size)`, as in PCL), aligned to the global origin so tiles downsampled separately
/// share one lattice. Keys pack the cell offsets from the box's first cell with just enough
/// bits per axis, x lowest.
#[derive(Debug, Clone, Copy)]
struct Lattice {
    inv: f32,
    base: [i64; 3],
    shift: [u32; 3],
    /// Bits of a packed key.
    bits: u32,
}

impl Lattice {
    fn new(bounds: &Aabb, size: f32) -> Self {
        let inv = 1.0 / size;
        let base: [i64; 3] = std::array::from_fn(|a| floor_i64(bounds.min[a] * inv));
        let axis_bits: [u32; 3] = std::array::from_fn(|a| {
            let cells = (floor_i64(bounds.max[a] * inv) - base[a] + 1).max(1) as u64;
            64 - cells.leading_zeros()
        });
        Self {
            inv,
            base,
            shift: [0, axis_bits[0], axis_bits[0] + axis_bits[1]],
            bits: axis_bits.iter().sum(),
        }
    }

    #[inline]
    fn key(&self, p: &Point3<f32>) -> u64 {
        let c = |a: usize| {
            ((floor_i64(p[a] * self.inv) - self.base[a]).clamp(0, AXIS_MAX as i64) as u64)
                << self.shift[a]
        };
        c(0) | c(1) | c(2)
    }
}

/// Stably sorts `words` by bits `low..low + bits` (LSD radix sort, 11-bit digits). Each pass
/// counts its digit per chunk of words and every chunk scatters its own words to its own
/// offsets, chunks in parallel (stable: chunks are in order and each keeps its order); digits
/// equal in every word are skipped.
pub(crate) fn radix_sort(words: &mut Vec<u64>, low: u32, bits: u32) {
    const DIGIT: u32 = 11;
    const BUCKETS: usize = 1 << DIGIT;
    let passes = bits.div_ceil(DIGIT) as usize;
    let n = words.len();
    if passes == 0 || n < 2 {
        return;
    }
    let chunk = n
        .div_ceil(rayon::current_num_threads().max(1) * 4)
        .max(1 << 14);
    let mut scratch = vec![0u64; n];
    struct Dst(*mut u64);
    // SAFETY: chunks write disjoint slots (their own offsets per digit), see below.
    unsafe impl Sync for Dst {}
    for pass in 0..passes {
        let shift = low + pass as u32 * DIGIT;
        let digit = |w: u64| ((w >> shift) as usize) & (BUCKETS - 1);
        let counts: Vec<Vec<usize>> = words
            .par_chunks(chunk)
            .map(|c| {
                let mut h = vec![0usize; BUCKETS];
                for &w in c {
                    h[digit(w)] += 1;
                }
                h
            })
            .collect();
        let mut offsets = counts.clone();
        let mut sum = 0;
        let mut skip = false;
        for d in 0..BUCKETS {
            let total: usize = counts.iter().map(|h| h[d]).sum();
            skip |= total == n;
            for (o, h) in offsets.iter_mut().zip(&counts) {
                o[d] = sum;
                sum += h[d];
            }
        }
        if skip {
            continue;
        }
        let dst = Dst(scratch.as_mut_ptr());
        let dst = &dst;
        words
            .par_chunks(chunk)
            .zip(offsets.into_par_iter())
            .for_each(|(c, mut off)| {
                for &w in c {
                    let d = digit(w);
                    // SAFETY: `off[d]` runs over this chunk's slots for digit `d` (counted
                    // above), disjoint from every other chunk's and inside `scratch` (n words).
                    unsafe { *dst.0.add(off[d]) = w };
                    off[d] += 1;
                }
            });
        std::mem::swap(words, &mut scratch);
    }
}

/// Points sorted by voxel key, as packed `key << index_bits | index` words, the number of
/// index bits, and the start of each voxel's run.
fn sorted_runs(points: &[Point3<f32>], lattice: Lattice) -> (Vec<u64>, u32, Vec<usize>) {
    let index_bits = 64 - (points.len() as u64).leading_zeros();
    let mut words: Vec<u64> = if lattice.bits + index_bits <= 64 {
        points
            .par_iter()
            .enumerate()
            .map(|(i, p)| lattice.key(p) << index_bits | i as u64)
            .collect()
    } else {
        // Too many bits to pack: a comparison sort of (key, index) pairs, then pack the
        // run boundaries the same way (index_bits = 32, keys compared separately).
        let mut keyed: Vec<(u64, u32)> = points
            .par_iter()
            .enumerate()
            .map(|(i, p)| (lattice.key(p), i as u32))
            .collect();
        keyed.par_sort_unstable_by_key(|e| e.0);
        let mut starts: Vec<usize> = (1..keyed.len())
            .into_par_iter()
            .filter(|&i| keyed[i].0 != keyed[i - 1].0)
            .collect();
        if !keyed.is_empty() {
            starts.insert(0, 0);
        }
        return (keyed.into_iter().map(|e| e.1 as u64).collect(), 0, starts);
    };
    // The words start in index order and the sort is stable, so sorting the key bits alone
    // leaves every voxel's points in index order.
    radix_sort(&mut words, index_bits, lattice.bits);
    let mut starts: Vec<usize> = (1..words.len())
        .into_par_iter()
        .filter(|&i| words[i] >> index_bits != words[i - 1] >> index_bits)
        .collect();
    if !words.is_empty() {
        starts.insert(0, 0);
    }
    (words, index_bits, starts)
}

/// Number of occupied voxels of edge `size` (without building the output).
pub fn count_voxels(points: &[Point3<f32>], size: f32) -> CloudResult<usize> {
    let Some(bounds) = bounds_of(points) else {
        return Ok(0);
    };
    check_size(&bounds, size)?;
    let lattice = Lattice::new(&bounds, size);
    let mut keys: Vec<u64> = points.par_iter().map(|p| lattice.key(p)).collect();
    radix_sort(&mut keys, 0, lattice.bits);
    Ok(if keys.is_empty() {
        0
    } else {
        1 + (1..keys.len())
            .into_par_iter()
            .filter(|&i| keys[i] != keys[i - 1])
            .count()
    })
}

/// Downsamples `cloud` to one centroid per voxel.
pub fn voxel_downsample(cloud: &PointCloud, params: &VoxelParams) -> CloudResult<VoxelResult> {
    cloud.validate()?;
    let Some(bounds) = bounds_of(&cloud.points) else {
        return Ok(VoxelResult {
            cloud: PointCloud::default(),
            size: params.size.unwrap_or(0.0),
        });
    };
    if let Some(target) = params.point_count {
        if target == 0 {
            return Err(CloudError::param(
                "point_count",
                "a target of 0 points leaves nothing",
            ));
        }
    }
    let size = match (params.size, params.point_count) {
        (None, None) => {
            return Err(CloudError::param(
                "voxel",
                "give `size`, `point_count` or both",
            ))
        }
        (Some(s), None) => s,
        (s, Some(target)) => size_for_count(&cloud.points, &bounds, s, target)?,
    };
    check_size(&bounds, size)?;
    let (words, index_bits, starts) = sorted_runs(&cloud.points, Lattice::new(&bounds, size));
    let mask = if index_bits == 0 {
        u64::MAX
    } else {
        (1u64 << index_bits) - 1
    };
    let idx = |e: &u64| (e & mask) as usize;
    let run = |r: usize| starts[r]..starts.get(r + 1).copied().unwrap_or(words.len());
    let origin = bounds.min.coords.cast::<f64>();
    let points = (0..starts.len())
        .into_par_iter()
        .map(|r| {
            let range = run(r);
            let mut s = Vector3::<f64>::zeros();
            for e in &words[range.clone()] {
                s += cloud.points[idx(e)].coords.cast::<f64>() - origin;
            }
            Point3::from((s / range.len() as f64 + origin).cast::<f32>())
        })
        .collect();
    let intensity = cloud.intensity.as_ref().map(|v| {
        (0..starts.len())
            .into_par_iter()
            .map(|r| {
                let range = run(r);
                (words[range.clone()]
                    .iter()
                    .map(|e| v[idx(e)] as f64)
                    .sum::<f64>()
                    / range.len() as f64) as f32
            })
            .collect()
    });
    let rgb = cloud.rgb.as_ref().map(|v| {
        (0..starts.len())
            .into_par_iter()
            .map(|r| {
                let range = run(r);
                let mut s = [0u64; 3];
                for e in &words[range.clone()] {
                    for (acc, c) in s.iter_mut().zip(v[idx(e)]) {
                        *acc += c as u64;
                    }
                }
                let n = range.len() as u64;
                s.map(|c| ((c + n / 2) / n) as u8)
            })
            .collect()
    });
    Ok(VoxelResult {
        cloud: PointCloud {
            points,
            intensity,
            rgb,
        },
        size,
    })
}

/// The smallest voxel edge (at least `min_size` when given) whose output has at most
/// `target` points, by a few secant steps on log(count) vs log(size).
fn size_for_count(
    points: &[Point3<f32>],
    bounds: &Aabb,
    min_size: Option<f32>,
    target: usize,
) -> CloudResult<f32> {
    let e = bounds.extent().map(|v| v.max(1e-6) as f64);
    let count = |s: f32| count_voxels(points, s);
    let mut size = match min_size {
        Some(s) => s,
        // Surface scans: occupied voxels ~ area / size^2.
        None => (2.0 * (e.x * e.y + e.y * e.z + e.x * e.z) / target as f64)
            .sqrt()
            .max(e.max() / AXIS_MAX as f64 * 2.0) as f32,
    };
    let mut n = count(size)?;
    if n <= target && min_size.is_some() {
        return Ok(size);
    }
    // Refine towards `target` from whichever side we are on.
    for _ in 0..8 {
        let ratio = n as f64 / target as f64;
        if n <= target && ratio > 0.97 {
            break;
        }
        let next = size as f64 * ratio.sqrt().clamp(0.5, 2.0);
        let next = (next as f32).max(min_size.unwrap_or(0.0));
        let m = count(next)?;
        size = next;
        n = m;
    }
    // Guarantee the bound.
    while n > target {
        size *= ((n as f64 / target as f64).sqrt() * 1.01) as f32;
        n = count(size)?;
    }
    Ok(size)
}
