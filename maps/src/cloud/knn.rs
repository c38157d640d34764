//! k-nearest-neighbour and radius queries over a cloud: kiddo's immutable k-d tree with `u32`
//! point indices and squared Euclidean distances, arranged for scans of buildings.
//!
//! Two things make kiddo slow on such scans and both are fixed here, outside kiddo:
//!
//! * kiddo splits on x, y, z in turn. A floor, a ceiling or a wall parallel to an axis has
//!   (almost) no extent along that axis, so one split in three does not divide it and every
//!   query descends both sides there: on a 1 M-point room that made a k=16 query 2x slower. The
//!   tree is therefore built over the points turned by a fixed rotation ([`ROTATION`]) whose
//!   three axes are each at least 26° from every axis, face diagonal and body diagonal of the
//!   cloud's frame, so no axis-aligned or 45° plane is perpendicular to a split axis.
//!   Distances are invariant under rotation; every reported distance is recomputed from the
//!   original coordinates (one extra neighbour is fetched so that rotation rounding cannot
//!   change which `k` are reported).
//! * Queries in the cloud's own order jump around the tree. The points are sorted along a
//!   Morton (Z-order) curve before the tree is built, and whole-cloud passes
//!   ([`KnnIndex::for_each_self_nearest`], [`KnnIndex::self_table`], normals, outlier filters,
//!   region growing) query in that order, in rayon chunks with one reusable buffer per chunk:
//!   another 2x on the same room.
//!
//! Neighbours are always sorted by (squared distance, index), so results do not depend on the
//! internal order and agree with a brute-force search.

use super::{bounds_of, CloudError, CloudResult};
use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;
use nalgebra::Point3;
use rayon::prelude::*;
use std::num::NonZero;

/// Bucket size of the tree's leaves: 32 balances build time and query time for 3-D scans.
type Tree = ImmutableKdTree<f32, u32, 3, 32>;

/// The rotation applied to the points the tree is built over (rows are the tree's axes).
/// Found by a search over random rotations maximising the smallest angle between a row and
/// the 13 directions (±1, 0)³ (axes, face and body diagonals): every row is at least 26.4° away
/// from all of them. Orthonormal to 1e-16.
pub const ROTATION: [[f64; 3]; 3] = [
    [
        -0.8924642741440825,
        -0.27243144129093827,
        -0.35956728045335024,
    ],
    [0.24721756083093954, 0.3713593758848976, -0.8949724529610843],
    [
        0.37734731613366074,
        -0.8876222866391545,
        -0.26407513943611155,
    ],
];

/// Queries per rayon task in whole-cloud passes (consecutive along the Morton curve).
const CHUNK: usize = 2048;

/// A neighbour found by a query.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Neighbour {
    /// Index of the point in the cloud the index was built from.
    pub index: u32,
    /// Squared distance to the query point (m²).
    pub sq_dist: f32,
}

/// A spatial index over a fixed set of points.
#[derive(Debug, Clone)]
pub struct KnnIndex {
    tree: Option<Tree>,
    /// Original index of each point, in Morton order (the tree's items are positions in this).
    order: Vec<u32>,
    /// The points in Morton order, original coordinates.
    sorted: Vec<Point3<f32>>,
    /// Centre subtracted before rotating (keeps the rotated coordinates small and precise).
    centre: [f64; 3],
}

/// The `k` nearest neighbours of many query points, flat: row `i` is
/// `indices[i*k .. (i+1)*k]`, nearest first. A query point that is itself in the cloud finds
/// itself first (distance 0). Rows are shorter than the requested `k` only when the cloud has
/// fewer points; `k` here is the effective row length. Tables limited by a radius pad short
/// rows with index `u32::MAX` and distance infinity.
#[derive(Debug, Clone, Default)]
pub struct KnnTable {
    /// Row length.
    pub k: usize,
    /// Neighbour indices, `k` per query.
    pub indices: Vec<u32>,
    /// Squared distances matching `indices`.
    pub sq_dists: Vec<f32>,
}

impl KnnTable {
    /// Neighbour indices of query `i`.
    pub fn row(&self, i: usize) -> &[u32] {
        &self.indices[i * self.k..(i + 1) * self.k]
    }

    /// Squared distances of query `i`.
    pub fn row_sq_dists(&self, i: usize) -> &[f32] {
        &self.sq_dists[i * self.k..(i + 1) * self.k]
    }

    /// Number of query rows.
    pub fn len(&self) -> usize {
        self.indices.len().checked_div(self.k).unwrap_or(0)
    }

    /// True when the table has no rows.
    pub fn is_empty(&self) -> bool {
        self.indices.is_empty()
    }

    /// Fails unless the table has one row per point of a cloud of `points` points and, when
    /// the cloud has more than `need` points, rows of at least `need` entries (`what` names the
    /// stage asking, for the message).
    pub fn check_rows(&self, points: usize, need: usize, what: &str) -> CloudResult<()> {
        if self.len() != points || self.sq_dists.len() != self.indices.len() {
            return Err(CloudError::param(
                "table",
                format!(
                    "{what}: the k-NN table has {} rows ({} distances), the cloud {points} points",
                    self.len(),
                    self.sq_dists.len()
                ),
            ));
        }
        if self.k < need.min(points) {
            return Err(CloudError::param(
                "table",
                format!(
                    "{what}: needs {need} neighbours per point, the k-NN table has {}",
                    self.k
                ),
            ));
        }
        Ok(())
    }

    /// The table of the cloud with the points where `keep` is false removed (as by
    /// [`PointCloud::retain_mask`](super::PointCloud::retain_mask)): their rows go, they are
    /// dropped from every other row (the rest of the row moves up; the row is padded at its
    /// end with `u32::MAX` / infinity), and indices are renumbered to the kept cloud.
    ///
    /// This is how one k-NN pass serves a filter and the stages after it. It is exact for a
    /// point none of whose neighbours was removed; a point next to a removed one has one
    /// neighbour fewer (its `k`-th neighbour in the filtered cloud is not looked up), which for
    /// outlier filters (a few removed points, mostly far from the surface) changes normals and
    /// region growing only at those points.
    pub fn retain(&self, keep: &[bool]) -> CloudResult<KnnTable> {
        let n = self.len();
        if keep.len() != n {
            return Err(CloudError::AttributeLength {
                name: "keep mask",
                found: keep.len(),
                points: n,
            });
        }
        let k = self.k;
        let mut renumber = vec![u32::MAX; n];
        let mut kept = 0u32;
        for (r, &kp) in renumber.iter_mut().zip(keep) {
            if kp {
                *r = kept;
                kept += 1;
            }
        }
        let rows: Vec<u32> = (0..n as u32).filter(|&i| keep[i as usize]).collect();
        let mut indices = vec![u32::MAX; rows.len() * k];
        let mut sq_dists = vec![f32::INFINITY; rows.len() * k];
        if k > 0 {
            indices
                .par_chunks_mut(k)
                .zip(sq_dists.par_chunks_mut(k))
                .zip(rows.par_iter())
                .for_each(|((ix, d), &i)| {
                    let mut w = 0;
                    for (&j, &dist) in self
                        .row(i as usize)
                        .iter()
                        .zip(self.row_sq_dists(i as usize))
                    {
                        if j == u32::MAX {
                            break;
                        }
                        let r = renumber[j as usize];
                        if r != u32::MAX {
                            ix[w] = r;
                            d[w] = dist;
                            w += 1;
                        }
                    }
                });
        }
        Ok(KnnTable {
            k,
            indices,
            sq_dists,
        })
    }
}

impl KnnTable {
    /// [`KnnTable::retain`] made exact: rows that lost neighbours to the filter so that fewer
    /// than `need` remain (of a kept cloud of more than `need` points) are recomputed over
    /// `kept` (the filtered cloud's points, as `retain_mask` leaves them), so the first `need`
    /// entries of every row are that cloud's exact `need` nearest (the full row width when the
    /// row was recomputed). With a few more columns than the later stages read, few rows need
    /// it.
    pub fn retain_exact(
        &self,
        keep: &[bool],
        kept: &[Point3<f32>],
        need: usize,
    ) -> CloudResult<KnnTable> {
        let mut t = self.retain(keep)?;
        if t.len() != kept.len() {
            return Err(CloudError::param(
                "kept",
                format!("{} points, the mask keeps {}", kept.len(), t.len()),
            ));
        }
        let need = need.min(t.k).min(kept.len());
        let k = t.k.min(kept.len());
        let short: Vec<u32> = (0..t.len() as u32)
            .into_par_iter()
            .filter(|&i| t.row(i as usize).get(need.max(1) - 1) == Some(&u32::MAX))
            .collect();
        if short.is_empty() || k == 0 {
            return Ok(t);
        }
        let rows: Vec<Vec<(u32, f32)>> = match super::grid_knn::exact_rows(kept, k, &short) {
            Some(rows) => rows
                .into_iter()
                .map(|r| {
                    r.into_iter()
                        .map(|w| (w as u32, f32::from_bits((w >> 32) as u32)))
                        .collect()
                })
                .collect(),
            None => {
                let index = KnnIndex::build(kept)?;
                short
                    .par_iter()
                    .map(|&i| {
                        index
                            .nearest(&kept[i as usize], k)
                            .into_iter()
                            .map(|nb| (nb.index, nb.sq_dist))
                            .collect()
                    })
                    .collect()
            }
        };
        let width = t.k;
        for (&i, row) in short.iter().zip(rows) {
            let at = i as usize * width;
            for slot in 0..width {
                let (ix, d) = row.get(slot).copied().unwrap_or((u32::MAX, f32::INFINITY));
                t.indices[at + slot] = ix;
                t.sq_dists[at + slot] = d;
            }
        }
        Ok(t)
    }
}

/// The `k` nearest neighbours of every point of `points` (itself first), as a table in cloud
/// order: the same table as `KnnIndex::build(points)?.self_table(k, None)`, computed the
/// fastest way available. Build it once with the largest `k` any later stage needs and pass it
/// to the `*_from_table` stages ([`statistical_outliers_from_table`], [`radius_outliers_from_table`],
/// [`estimate_normals_from_table`], [`region_growing_from_table`]); after a filter,
/// [`KnnTable::retain`] gives the table of the kept points.
///
/// [`statistical_outliers_from_table`]: super::filters::statistical_outliers_from_table
/// [`radius_outliers_from_table`]: super::filters::radius_outliers_from_table
/// [`estimate_normals_from_table`]: super::normals::estimate_normals_from_table
/// [`region_growing_from_table`]: super::region_growing::region_growing_from_table
///
/// Scans (surfaces of even density, as after a voxel LoD) are answered over a uniform grid of
/// cells ([`super::grid_knn`]), several times faster than the k-d tree and with the same rows;
/// other clouds (tiny ones, extents no grid of 2^20 cells per axis covers) use the tree.
pub fn self_knn_table(points: &[Point3<f32>], k: usize) -> CloudResult<KnnTable> {
    check_points(points)?;
    let k = k.min(points.len());
    if k == 0 {
        return Ok(KnnTable {
            k,
            ..Default::default()
        });
    }
    if let Some(t) = super::grid_knn::self_table(points, k) {
        return Ok(t);
    }
    Ok(KnnIndex::build(points)?.self_table(k, None))
}

/// The checks of [`KnnIndex::build`]: at most `u32::MAX` points, all finite.
fn check_points(points: &[Point3<f32>]) -> CloudResult<()> {
    if points.len() > u32::MAX as usize {
        return Err(CloudError::param(
            "points",
            format!(
                "{} points exceed the u32 index range: tile the cloud",
                points.len()
            ),
        ));
    }
    if let Some(i) = points
        .par_iter()
        .position_any(|p| !(p.x.is_finite() && p.y.is_finite() && p.z.is_finite()))
    {
        return Err(CloudError::param(
            "points",
            format!("point {i} is not finite ({:?})", points[i]),
        ));
    }
    Ok(())
}

/// Spreads the low 21 bits of `v` to every third bit.
#[inline]
fn spread3(v: u64) -> u64 {
    let mut x = v & 0x1f_ffff;
    x = (x | x << 32) & 0x1f00000000ffff;
    x = (x | x << 16) & 0x1f0000ff0000ff;
    x = (x | x << 8) & 0x100f00f00f00f00f;
    x = (x | x << 4) & 0x10c30c30c30c30c3;
    (x | x << 2) & 0x1249249249249249
}

/// Morton order of `points`: their indices sorted along the Z-order curve of their bounding box.
pub fn morton_order(points: &[Point3<f32>]) -> Vec<u32> {
    let Some(b) = bounds_of(points) else {
        return Vec::new();
    };
    let lo = b.min.coords.cast::<f64>();
    let scale = ((1u64 << 21) - 1) as f64 / (b.extent().max() as f64).max(1e-30);
    let mut keyed: Vec<(u64, u32)> = points
        .par_iter()
        .enumerate()
        .map(|(i, p)| {
            let c = |a: usize| ((p[a] as f64 - lo[a]) * scale) as u64;
            (
                spread3(c(0)) | spread3(c(1)) << 1 | spread3(c(2)) << 2,
                i as u32,
            )
        })
        .collect();
    keyed.par_sort_unstable();
    keyed.into_par_iter().map(|(_, i)| i).collect()
}

/// Writes `values[p]` to `out[order[p]]` for every `p`: the inverse of gathering by `order`.
/// `order` must be a permutation of `0..values.len()`.
pub(crate) fn scatter<T: Copy + Send + Sync + Default>(order: &[u32], values: &[T]) -> Vec<T> {
    scatter_rows(order, values, 1)
}

/// Hits of one query: (exact squared distance, cloud index, internal position).
pub type Hit = (f32, u32, u32);

impl KnnIndex {
    /// Builds the index over `points` (Morton sort in parallel, then kiddo's construction).
    ///
    /// Fails on non-finite coordinates (drop them first: readers already do) and on clouds of
    /// more than `u32::MAX` points (tile them).
    pub fn build(points: &[Point3<f32>]) -> CloudResult<Self> {
        check_points(points)?;
        let centre = bounds_of(points).map_or([0.0; 3], |b| {
            std::array::from_fn(|a| (b.min[a] as f64 + b.max[a] as f64) / 2.0)
        });
        let order = morton_order(points);
        let sorted: Vec<Point3<f32>> = order.par_iter().map(|&i| points[i as usize]).collect();
        let mut index = Self {
            tree: None,
            order,
            sorted,
            centre,
        };
        if !points.is_empty() {
            let turned: Vec<[f32; 3]> = index.sorted.par_iter().map(|p| index.turn(p)).collect();
            index.tree = Some(Tree::new_from_slice(&turned));
        }
        Ok(index)
    }

    /// The tree's coordinates of `p`.
    #[inline]
    fn turn(&self, p: &Point3<f32>) -> [f32; 3] {
        let d = [
            p.x as f64 - self.centre[0],
            p.y as f64 - self.centre[1],
            p.z as f64 - self.centre[2],
        ];
        ROTATION.map(|r| (r[0] * d[0] + r[1] * d[1] + r[2] * d[2]) as f32)
    }

    /// Number of indexed points.
    pub fn len(&self) -> usize {
        self.order.len()
    }

    /// Fails unless the index was built over exactly as many points as `points` holds (the
    /// cheap guard against pairing an index with the wrong cloud).
    pub fn check_built_over(&self, points: &[Point3<f32>]) -> CloudResult<()> {
        if self.len() != points.len() {
            return Err(CloudError::param(
                "index",
                format!(
                    "built over {} points, cloud has {}",
                    self.len(),
                    points.len()
                ),
            ));
        }
        Ok(())
    }

    /// True when no point is indexed.
    pub fn is_empty(&self) -> bool {
        self.order.is_empty()
    }

    /// The indexed points in the index's internal (Morton) order: position `p` holds point
    /// [`KnnIndex::original_index`]`(p)` of the cloud.
    pub fn sorted_points(&self) -> &[Point3<f32>] {
        &self.sorted
    }

    /// Cloud index of the point at internal position `p`.
    pub fn original_index(&self, p: usize) -> u32 {
        self.order[p]
    }

    /// The internal order: `order()[p]` is the cloud index of internal position `p`.
    pub fn order(&self) -> &[u32] {
        &self.order
    }

    /// Core query: the `k` nearest of `query` within squared radius `r2`, as (exact squared
    /// distance, internal position) sorted by (distance, cloud index), into `out`.
    fn query_into(&self, query: &Point3<f32>, k: usize, r2: f32, out: &mut Vec<Hit>) {
        out.clear();
        let (Some(tree), Some(want)) = (&self.tree, NonZero::new((k + 1).min(self.len()))) else {
            return;
        };
        let q = self.turn(query);
        // Widen the radius by the rotation's rounding (a few ulps of the coordinates).
        let r2_tree = if r2.is_finite() {
            let r = r2.sqrt() + 1e-6 * (1.0 + q.iter().fold(0f32, |m, c| m.max(c.abs())));
            r * r
        } else {
            f32::INFINITY
        };
        for nb in tree.nearest_n_within::<SquaredEuclidean>(&q, r2_tree, want, true) {
            let pos = nb.item;
            let d = (self.sorted[pos as usize] - query).norm_squared();
            if d <= r2 {
                out.push((d, self.order[pos as usize], pos));
            }
        }
        // Rotation rounding can swap near-ties: restore the exact order (the list is nearly
        // sorted, so this is an insertion pass), then drop the extra neighbour.
        out.sort_unstable_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        out.truncate(k);
    }

    fn to_neighbours(hits: &[Hit]) -> Vec<Neighbour> {
        hits.iter()
            .map(|&(sq_dist, index, _)| Neighbour { index, sq_dist })
            .collect()
    }

    /// The `k` nearest points to `query`, nearest first (fewer when the cloud is smaller).
    pub fn nearest(&self, query: &Point3<f32>, k: usize) -> Vec<Neighbour> {
        let mut hits = Vec::with_capacity(k + 1);
        self.query_into(query, k, f32::INFINITY, &mut hits);
        Self::to_neighbours(&hits)
    }

    /// The nearest point to `query`, `None` for an empty index.
    pub fn nearest_one(&self, query: &Point3<f32>) -> Option<Neighbour> {
        let mut hits = Vec::with_capacity(2);
        self.query_into(query, 1, f32::INFINITY, &mut hits);
        hits.first()
            .map(|&(sq_dist, index, _)| Neighbour { index, sq_dist })
    }

    /// All points within `radius` of `query`, in no particular order.
    pub fn within_radius(&self, query: &Point3<f32>, radius: f32) -> Vec<Neighbour> {
        let Some(tree) = &self.tree else {
            return Vec::new();
        };
        let q = self.turn(query);
        let r = radius + 1e-6 * (1.0 + q.iter().fold(0f32, |m, c| m.max(c.abs())));
        let r2 = radius * radius;
        tree.within_unsorted::<SquaredEuclidean>(&q, r * r)
            .into_iter()
            .filter_map(|n| {
                let d = (self.sorted[n.item as usize] - query).norm_squared();
                (d <= r2).then(|| Neighbour {
                    index: self.order[n.item as usize],
                    sq_dist: d,
                })
            })
            .collect()
    }

    /// At most `k` nearest points within `radius` of `query`, nearest first.
    pub fn nearest_within(&self, query: &Point3<f32>, k: usize, radius: f32) -> Vec<Neighbour> {
        let mut hits = Vec::with_capacity(k + 1);
        self.query_into(query, k, radius * radius, &mut hits);
        Self::to_neighbours(&hits)
    }

    /// k nearest neighbours of every query point, in parallel, into one flat table (queries
    /// are answered in Morton order for locality; rows are in the caller's order).
    ///
    /// Memory is `8 k` bytes per query: for very large clouds query tile by tile, or use
    /// [`KnnIndex::for_each_nearest`] which keeps nothing.
    pub fn batch_nearest(&self, queries: &[Point3<f32>], k: usize) -> KnnTable {
        let k = k.min(self.len());
        if k == 0 {
            return KnnTable {
                k,
                ..Default::default()
            };
        }
        let order = morton_order(queries);
        let sorted: Vec<Point3<f32>> = order.par_iter().map(|&i| queries[i as usize]).collect();
        let (indices, sq_dists) = self.table_rows(&sorted, k, f32::INFINITY);
        KnnTable {
            k,
            indices: scatter_rows(&order, &indices, k),
            sq_dists: scatter_rows(&order, &sq_dists, k),
        }
    }

    /// Rows of the `k` nearest (within squared radius `r2`) for `queries` in their order,
    /// padded with `u32::MAX` / infinity.
    fn table_rows(&self, queries: &[Point3<f32>], k: usize, r2: f32) -> (Vec<u32>, Vec<f32>) {
        let mut indices = vec![u32::MAX; queries.len() * k];
        let mut sq_dists = vec![f32::INFINITY; queries.len() * k];
        indices
            .par_chunks_mut(k * CHUNK)
            .zip(sq_dists.par_chunks_mut(k * CHUNK))
            .zip(queries.par_chunks(CHUNK))
            .for_each(|((ix, d), qs)| {
                let mut hits = Vec::with_capacity(k + 1);
                for (j, q) in qs.iter().enumerate() {
                    self.query_into(q, k, r2, &mut hits);
                    for (slot, &(dist, index, _)) in hits.iter().enumerate() {
                        ix[j * k + slot] = index;
                        d[j * k + slot] = dist;
                    }
                }
            });
        (indices, sq_dists)
    }

    /// The `k` nearest neighbours (within `radius` when given) of every indexed point, as a
    /// table whose row `i` belongs to point `i` of the cloud (itself first, unless it has an
    /// exact duplicate of lower index). Rows limited by the radius are padded with `u32::MAX`.
    pub fn self_table(&self, k: usize, radius: Option<f32>) -> KnnTable {
        let k = k.min(self.len());
        if k == 0 {
            return KnnTable {
                k,
                ..Default::default()
            };
        }
        let r2 = radius.map_or(f32::INFINITY, |r| r * r);
        let (indices, sq_dists) = self.table_rows(&self.sorted, k, r2);
        KnnTable {
            k,
            indices: scatter_rows(&self.order, &indices, k),
            sq_dists: scatter_rows(&self.order, &sq_dists, k),
        }
    }

    /// The indices of the `k` nearest neighbours of every indexed point (the index part of
    /// [`KnnIndex::self_table`], half its memory): `(row length, rows in cloud order)`.
    pub fn self_indices(&self, k: usize) -> (usize, Vec<u32>) {
        let k = k.min(self.len());
        if k == 0 {
            return (0, Vec::new());
        }
        let mut rows = vec![u32::MAX; self.len() * k];
        rows.par_chunks_mut(k * CHUNK)
            .zip(self.sorted.par_chunks(CHUNK))
            .for_each(|(ix, qs)| {
                let mut hits = Vec::with_capacity(k + 1);
                for (j, q) in qs.iter().enumerate() {
                    self.query_into(q, k, f32::INFINITY, &mut hits);
                    for (slot, h) in hits.iter().enumerate() {
                        ix[j * k + slot] = h.1;
                    }
                }
            });
        (k, scatter_rows(&self.order, &rows, k))
    }

    /// Radius neighbours of every query point, in parallel (unsorted per query).
    pub fn batch_within_radius(&self, queries: &[Point3<f32>], radius: f32) -> Vec<Vec<Neighbour>> {
        queries
            .par_iter()
            .map(|q| self.within_radius(q, radius))
            .collect()
    }

    /// Calls `f(i, neighbours)` for every query `i` in parallel with its `k` nearest
    /// neighbours, without storing them: the streaming form for huge clouds.
    pub fn for_each_nearest<F>(&self, queries: &[Point3<f32>], k: usize, f: F)
    where
        F: Fn(usize, &[Neighbour]) + Sync,
    {
        let order = morton_order(queries);
        order.par_chunks(CHUNK).for_each(|chunk| {
            let mut hits = Vec::with_capacity(k + 1);
            let mut nb = Vec::with_capacity(k + 1);
            for &i in chunk {
                self.query_into(&queries[i as usize], k, f32::INFINITY, &mut hits);
                nb.clear();
                nb.extend(
                    hits.iter()
                        .map(|&(sq_dist, index, _)| Neighbour { index, sq_dist }),
                );
                f(i as usize, &nb);
            }
        });
    }

    /// The whole-cloud pass: for every indexed point, in Morton order and in parallel, calls
    /// `f(p, neighbours)` with its internal position `p` and its `k` nearest (within
    /// `radius` when given) as (exact squared distance, cloud index, internal position),
    /// sorted by (distance, cloud index). Results for position `p` belong to cloud point
    /// [`KnnIndex::original_index`]`(p)`; `f` returns one value per point, collected in
    /// internal order (use [`KnnIndex::to_cloud_order`] to reorder).
    pub fn map_self_nearest<T, F>(&self, k: usize, radius: Option<f32>, f: F) -> Vec<T>
    where
        T: Send,
        F: Fn(usize, &[Hit]) -> T + Sync,
    {
        let r2 = radius.map_or(f32::INFINITY, |r| r * r);
        let n = self.len();
        (0..n)
            .into_par_iter()
            .with_min_len(CHUNK)
            .map_init(
                || Vec::with_capacity(k + 1),
                |hits, p| {
                    self.query_into(&self.sorted[p], k, r2, hits);
                    f(p, hits)
                },
            )
            .collect()
    }

    /// Reorders values given per internal position (as from [`KnnIndex::map_self_nearest`])
    /// into cloud order.
    pub fn to_cloud_order<T: Copy + Send + Sync + Default>(&self, values: &[T]) -> Vec<T> {
        scatter(&self.order, values)
    }

    /// Calls `f(i, neighbours)` for every indexed point `i` (cloud index) with its `k`
    /// nearest (within `radius` when given), in parallel and in Morton order, storing nothing.
    pub fn for_each_self_nearest<F>(&self, k: usize, radius: Option<f32>, f: F)
    where
        F: Fn(usize, &[Neighbour]) + Sync,
    {
        let r2 = radius.map_or(f32::INFINITY, |r| r * r);
        let n = self.len();
        (0..n.div_ceil(CHUNK)).into_par_iter().for_each(|c| {
            let mut hits = Vec::with_capacity(k + 1);
            let mut nb = Vec::with_capacity(k + 1);
            for p in c * CHUNK..((c + 1) * CHUNK).min(n) {
                self.query_into(&self.sorted[p], k, r2, &mut hits);
                nb.clear();
                nb.extend(
                    hits.iter()
                        .map(|&(sq_dist, index, _)| Neighbour { index, sq_dist }),
                );
                f(self.order[p] as usize, &nb);
            }
        });
    }
}

/// `scatter` for rows of `k` values.
fn scatter_rows<T: Copy + Send + Sync + Default>(order: &[u32], values: &[T], k: usize) -> Vec<T> {
    assert_eq!(order.len() * k, values.len(), "scatter_rows: sizes differ");
    let mut out = vec![T::default(); values.len()];
    struct Out<T>(*mut T);
    // SAFETY: the pointer is only written through at distinct rows (below).
    unsafe impl<T: Send> Sync for Out<T> {}
    let dst = Out(out.as_mut_ptr());
    let dst = &dst;
    order
        .par_iter()
        .zip(values.par_chunks(k))
        .for_each(|(&o, row)| {
            let o = o as usize;
            assert!(o < order.len());
            // SAFETY: row `o` is in bounds (asserted) and `order` is a permutation (built as one
            // by `morton_order`), so rows never overlap between iterations.
            unsafe { std::ptr::copy_nonoverlapping(row.as_ptr(), dst.0.add(o * k), k) };
        });
    out
}
