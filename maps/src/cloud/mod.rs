//! Point clouds: the in-memory type and the primitives built on it.
//!
//! # API overview (for the pipe and wall pipelines)
//!
//! All positions are `f32` metres; point indices are `u32` (up to 4.29 G points per cloud).
//! Every stage is parallel with rayon and allocates per batch, never per point.
//!
//! | need | call |
//! |---|---|
//! | load any file (by extension) | [`io::read_cloud`] → `(PointCloud, LoadReport)`; NaN/inf dropped and counted in the report |
//! | PLY in/out | [`io::ply::read_ply`], [`io::ply::write_ply`] with [`io::ply::PlyWriteOptions`] (`segment` int per point, normals) |
//! | XYZ text | [`io::xyz::read_xyz`], [`io::xyz::write_xyz`] |
//! | PCD | [`io::pcd::read_pcd`], [`io::pcd::write_pcd`] (ascii, binary, binary_compressed/LZF) |
//! | E57 | [`io::e57::read_e57`]: all scans, poses applied, spherical→cartesian; scanner positions in `LoadReport::scan_origins` |
//! | LAS/LAZ | [`io::las::read_las`]; large coordinates shifted, shift in `LoadReport::origin_shift` |
//! | k-NN | [`KnnIndex::build`], [`KnnIndex::nearest`], [`KnnIndex::within_radius`], [`KnnIndex::batch_nearest`] → [`KnnTable`] |
//! | one k-NN pass for several stages | [`knn::self_knn_table`] (k = the largest any stage needs) → [`KnnTable`]; [`filters::statistical_outliers_from_table`], [`filters::radius_outliers_from_table`] use its first columns; [`KnnTable::retain`] drops the filtered points; then [`normals::estimate_normals_from_table`], [`region_growing::region_growing_from_table`] |
//! | normals + curvature | [`normals::estimate_normals`] with [`normals::NormalParams`] → [`normals::Normals`] (curvature = λ0/(λ0+λ1+λ2)) |
//! | region growing | [`region_growing::region_growing`] with [`region_growing::RegionGrowingParams`] → [`region_growing::Segmentation`] (labels, -1 = none; segments as index lists) |
//! | plane fit | [`plane::fit_plane`], [`plane::fit_plane_subset`], [`plane::fit_plane_robust`] → [`plane::PlaneFit`] (`n·x + d = 0`, rms, eigenvalues, inliers) |
//! | voxel LoD | [`voxel::voxel_downsample`] with [`voxel::VoxelParams`] (`size` and/or `point_count`), [`voxel::count_voxels`] |
//! | tiling | [`tiles::tile_cloud`] with [`tiles::TileParams`] → `Vec<`[`tiles::Tile`]`>` (global indices, [`tiles::Tile::owns`] for de-duplication) |
//! | filters | [`filters::statistical_outliers`], [`filters::radius_outliers`], [`filters::crop_box`] → [`filters::FilterMask`]; apply with [`PointCloud::retain_mask`] |
//! | subsets | [`PointCloud::select`], [`PointCloud::retain_mask`], [`PointCloud::bounds`] |
//! | PCA | [`pca::Moments`], [`pca::eigen_symmetric`] (closed-form 3x3) |
//!
//! Conventions: a normal is NaN when its neighbourhood is degenerate (fewer than 3 points or
//! collinear); stages that consume normals treat NaN as "never joins".

// `!(x > t)` is how this module rejects NaN along with small values: intended, not a slip.
#![allow(clippy::neg_cmp_op_on_partial_ord)]

pub mod error;
pub mod filters;
pub(crate) mod grid_knn;
pub mod io;
pub mod knn;
pub mod normals;
pub mod pca;
pub mod plane;
pub mod region_growing;
pub mod ros;
pub mod tiles;
pub mod voxel;

pub use error::{CloudError, CloudResult};
pub use knn::{self_knn_table, KnnIndex, KnnTable, Neighbour};

use nalgebra::Point3;

/// An unorganised point cloud in one frame, structure of arrays.
///
/// Coordinates are `f32` metres in a local frame (a station or site frame): 89 M points are
/// about 1 GB as xyz. Optional attributes, when present, have exactly one entry per point.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointCloud {
    /// Point positions.
    pub points: Vec<Point3<f32>>,
    /// Return intensity per point, when the source has it (scanner units, usually 0..1).
    pub intensity: Option<Vec<f32>>,
    /// Colour per point, when the source has it.
    pub rgb: Option<Vec<[u8; 3]>>,
}

/// An axis-aligned box, `min <= max` component-wise when not empty.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Aabb {
    /// Lower corner.
    pub min: Point3<f32>,
    /// Upper corner.
    pub max: Point3<f32>,
}

impl Aabb {
    /// A box from its two corners (components are sorted, so any two opposite corners work).
    pub fn new(a: Point3<f32>, b: Point3<f32>) -> Self {
        Self {
            min: a.inf(&b),
            max: a.sup(&b),
        }
    }

    /// True when `p` lies inside or on the boundary.
    #[inline]
    pub fn contains(&self, p: &Point3<f32>) -> bool {
        p.x >= self.min.x
            && p.y >= self.min.y
            && p.z >= self.min.z
            && p.x <= self.max.x
            && p.y <= self.max.y
            && p.z <= self.max.z
    }

    /// Edge lengths.
    pub fn extent(&self) -> nalgebra::Vector3<f32> {
        self.max - self.min
    }
}

impl PointCloud {
    /// A cloud of bare positions.
    pub fn from_points(points: Vec<Point3<f32>>) -> Self {
        Self {
            points,
            intensity: None,
            rgb: None,
        }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the cloud holds no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }

    /// Checks that every attribute has one entry per point.
    pub fn validate(&self) -> CloudResult<()> {
        let points = self.points.len();
        if let Some(i) = &self.intensity {
            if i.len() != points {
                return Err(CloudError::AttributeLength {
                    name: "intensity",
                    found: i.len(),
                    points,
                });
            }
        }
        if let Some(c) = &self.rgb {
            if c.len() != points {
                return Err(CloudError::AttributeLength {
                    name: "rgb",
                    found: c.len(),
                    points,
                });
            }
        }
        Ok(())
    }

    /// Bounding box, `None` for an empty cloud. Non-finite points must have been removed.
    pub fn bounds(&self) -> Option<Aabb> {
        bounds_of(&self.points)
    }

    /// A new cloud holding the points at `indices` (in that order) with their attributes.
    ///
    /// # Panics
    /// Never for indices produced by this module; an index `>= len()` is a caller bug and panics.
    pub fn select(&self, indices: &[u32]) -> PointCloud {
        use rayon::prelude::*;
        let pick = |i: &u32| *i as usize;
        PointCloud {
            points: indices.par_iter().map(|i| self.points[pick(i)]).collect(),
            intensity: self
                .intensity
                .as_ref()
                .map(|v| indices.par_iter().map(|i| v[pick(i)]).collect()),
            rgb: self
                .rgb
                .as_ref()
                .map(|v| indices.par_iter().map(|i| v[pick(i)]).collect()),
        }
    }

    /// Keeps the points for which `keep[i]` is true, in order; attributes follow.
    ///
    /// Returns the number of points removed. `keep` must have one entry per point.
    pub fn retain_mask(&mut self, keep: &[bool]) -> CloudResult<usize> {
        if keep.len() != self.points.len() {
            return Err(CloudError::AttributeLength {
                name: "keep mask",
                found: keep.len(),
                points: self.points.len(),
            });
        }
        fn compact<T: Copy>(v: &mut Vec<T>, keep: &[bool]) {
            let mut w = 0;
            for r in 0..v.len() {
                if keep[r] {
                    v[w] = v[r];
                    w += 1;
                }
            }
            v.truncate(w);
        }
        let before = self.points.len();
        compact(&mut self.points, keep);
        if let Some(v) = &mut self.intensity {
            compact(v, keep);
        }
        if let Some(v) = &mut self.rgb {
            compact(v, keep);
        }
        Ok(before - self.points.len())
    }

    /// Removes points with a NaN or infinite coordinate and returns how many were removed.
    pub fn drop_non_finite(&mut self) -> usize {
        use rayon::prelude::*;
        let finite = |p: &Point3<f32>| p.x.is_finite() && p.y.is_finite() && p.z.is_finite();
        if self.points.par_iter().all(finite) {
            return 0;
        }
        let keep: Vec<bool> = self.points.par_iter().map(finite).collect();
        // The mask has one entry per point by construction.
        self.retain_mask(&keep).unwrap_or(0)
    }
}

/// `x.floor() as i64` without the libm call (the baseline x86-64 target has no floor
/// instruction): truncate, then step down when truncation went up (negative non-integers).
/// Exact for every finite `x` within the `i64` range.
#[inline]
pub(crate) fn floor_i64(x: f32) -> i64 {
    let t = x as i64;
    t - i64::from((t as f32) > x)
}

/// Bounding box of `points` (parallel), `None` when empty.
pub fn bounds_of(points: &[Point3<f32>]) -> Option<Aabb> {
    use rayon::prelude::*;
    let first = *points.first()?;
    let (min, max) = points
        .par_iter()
        .fold(|| (first, first), |(lo, hi), p| (lo.inf(p), hi.sup(p)))
        .reduce(|| (first, first), |(a, b), (c, d)| (a.inf(&c), b.sup(&d)));
    Some(Aabb { min, max })
}

/// Views positions as plain `[f32; 3]` triples without copying (what kiddo and writers want).
pub fn as_xyz_slice(points: &[Point3<f32>]) -> &[[f32; 3]] {
    const _: () = assert!(std::mem::size_of::<Point3<f32>>() == std::mem::size_of::<[f32; 3]>());
    const _: () = assert!(std::mem::align_of::<Point3<f32>>() == std::mem::align_of::<[f32; 3]>());
    // SAFETY: nalgebra's OPoint and Matrix are #[repr(C)] over an ArrayStorage [[f32; 3]; 1],
    // so Point3<f32> has exactly the layout of [f32; 3] (size and alignment checked above).
    unsafe { std::slice::from_raw_parts(points.as_ptr().cast::<[f32; 3]>(), points.len()) }
}

#[cfg(test)]
mod tests;
