//! k-nearest-neighbour and radius queries over a cloud: a thin wrapper over kiddo's
//! immutable k-d tree with `u32` point indices and squared Euclidean distances.

use super::{as_xyz_slice, CloudError, CloudResult};
use kiddo::immutable::float::kdtree::ImmutableKdTree;
use kiddo::SquaredEuclidean;
use nalgebra::Point3;
use rayon::prelude::*;
use std::num::NonZero;

/// Bucket size of the tree's leaves: 32 balances build time and query time for 3-D scans.
type Tree = ImmutableKdTree<f32, u32, 3, 32>;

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
    len: usize,
}

/// The `k` nearest neighbours of many query points, flat: row `i` is
/// `indices[i*k .. (i+1)*k]`, nearest first. A query point that is itself in the cloud finds
/// itself first (distance 0). Rows are shorter than the requested `k` only when the cloud has
/// fewer points; `k` here is the effective row length.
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
}

impl KnnIndex {
    /// Builds the index over `points` (in parallel inside kiddo's construction).
    ///
    /// Fails on non-finite coordinates (drop them first: readers already do) and on clouds of
    /// more than `u32::MAX` points (tile them).
    pub fn build(points: &[Point3<f32>]) -> CloudResult<Self> {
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
        let tree = (!points.is_empty()).then(|| Tree::new_from_slice(as_xyz_slice(points)));
        Ok(Self {
            tree,
            len: points.len(),
        })
    }

    /// Number of indexed points.
    pub fn len(&self) -> usize {
        self.len
    }

    /// Fails unless the index was built over exactly as many points as `points` holds (the
    /// cheap guard against pairing an index with the wrong cloud).
    pub fn check_built_over(&self, points: &[Point3<f32>]) -> CloudResult<()> {
        if self.len != points.len() {
            return Err(CloudError::param(
                "index",
                format!("built over {} points, cloud has {}", self.len, points.len()),
            ));
        }
        Ok(())
    }

    /// True when no point is indexed.
    pub fn is_empty(&self) -> bool {
        self.len == 0
    }

    /// The `k` nearest points to `query`, nearest first (fewer when the cloud is smaller).
    pub fn nearest(&self, query: &Point3<f32>, k: usize) -> Vec<Neighbour> {
        let (Some(tree), Some(k)) = (&self.tree, NonZero::new(k)) else {
            return Vec::new();
        };
        tree.nearest_n::<SquaredEuclidean>(&[query.x, query.y, query.z], k)
            .into_iter()
            .map(|n| Neighbour {
                index: n.item,
                sq_dist: n.distance,
            })
            .collect()
    }

    /// The nearest point to `query`, `None` for an empty index.
    pub fn nearest_one(&self, query: &Point3<f32>) -> Option<Neighbour> {
        let tree = self.tree.as_ref()?;
        let best = tree.nearest_one::<SquaredEuclidean>(&[query.x, query.y, query.z]);
        Some(Neighbour {
            index: best.item,
            sq_dist: best.distance,
        })
    }

    /// All points within `radius` of `query`, in no particular order.
    pub fn within_radius(&self, query: &Point3<f32>, radius: f32) -> Vec<Neighbour> {
        let Some(tree) = &self.tree else {
            return Vec::new();
        };
        tree.within_unsorted::<SquaredEuclidean>(&[query.x, query.y, query.z], radius * radius)
            .into_iter()
            .map(|n| Neighbour {
                index: n.item,
                sq_dist: n.distance,
            })
            .collect()
    }

    /// At most `k` nearest points within `radius` of `query`, nearest first.
    pub fn nearest_within(&self, query: &Point3<f32>, k: usize, radius: f32) -> Vec<Neighbour> {
        let (Some(tree), Some(k)) = (&self.tree, NonZero::new(k)) else {
            return Vec::new();
        };
        tree.nearest_n_within::<SquaredEuclidean>(
            &[query.x, query.y, query.z],
            radius * radius,
            k,
            true,
        )
        .into_iter()
        .map(|n| Neighbour {
            index: n.item,
            sq_dist: n.distance,
        })
        .collect()
    }

    /// k nearest neighbours of every query point, in parallel, into one flat table.
    ///
    /// Memory is `8 k` bytes per query: for very large clouds query tile by tile, or use
    /// [`KnnIndex::for_each_nearest`] which keeps nothing.
    pub fn batch_nearest(&self, queries: &[Point3<f32>], k: usize) -> KnnTable {
        let k = k.min(self.len);
        if k == 0 {
            return KnnTable {
                k,
                ..Default::default()
            };
        }
        let mut indices = vec![0u32; queries.len() * k];
        let mut sq_dists = vec![0f32; queries.len() * k];
        indices
            .par_chunks_mut(k)
            .zip(sq_dists.par_chunks_mut(k))
            .zip(queries.par_iter())
            .for_each(|((ix, d), q)| {
                for (j, n) in self.nearest(q, k).into_iter().enumerate() {
                    ix[j] = n.index;
                    d[j] = n.sq_dist;
                }
            });
        KnnTable {
            k,
            indices,
            sq_dists,
        }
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
        queries
            .par_iter()
            .enumerate()
            .for_each(|(i, q)| f(i, &self.nearest(q, k)));
    }
}
