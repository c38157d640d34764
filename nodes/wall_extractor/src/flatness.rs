//! Flatness the way a plasterer checks it with a 2 m straightedge.
//!
//! The wall's points are expressed in its frame (u along the wall, v up the face, w the
//! deviation from the wall's best-fit plane) and binned into square cells. The surface at a
//! cell centre is estimated from a local linear fit over the cell and its neighbours, so 1 mm
//! sensor noise averages out instead of being reported as unevenness. Patches of 2 m x 2 m
//! (the wall's own size when it is smaller) are placed on a 0.25 m grid; a patch counts when
//! at least 75 % of its cells hold surface. Per patch a plane is fitted to the estimated
//! surface; flatness = the largest absolute deviation from it, peak-to-valley = max - min.

use nalgebra::{Matrix3, Point3, Vector3};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::plane::Plane;

/// Straightedge parameters.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FlatnessParams {
    /// Straightedge length = patch side (m).
    pub patch_size: f64,
    /// Spacing of patch origins (m).
    pub patch_step: f64,
    /// Fraction of a patch that must be wall surface for it to count.
    pub min_coverage: f64,
    /// Cell size of the surface estimate (m).
    pub cell: f64,
    /// Neighbourhood of the local surface fit, in cells each side (1 = 3 x 3 cells).
    pub local_cells: usize,
    /// Points a cell needs to count as surface.
    pub min_cell_points: u32,
    /// Pass/fail tolerance for the largest deviation per patch (mm); 4 mm per 2 m is
    /// ordinary plaster in GB 50210, 3 mm high grade.
    pub tolerance_mm: f64,
}

impl Default for FlatnessParams {
    fn default() -> Self {
        Self {
            patch_size: 2.0,
            patch_step: 0.25,
            min_coverage: 0.75,
            cell: 0.05,
            local_cells: 1,
            min_cell_points: 3,
            tolerance_mm: 4.0,
        }
    }
}

/// A wall's own frame: `u` horizontal along the wall, `v` up the face, `n` into the room.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct WallFrame {
    /// A point on the wall's best-fit plane.
    pub origin: Point3<f64>,
    /// Horizontal unit vector along the wall.
    pub u: Vector3<f64>,
    /// Unit vector up the face (perpendicular to `u` and `n`).
    pub v: Vector3<f64>,
    /// Unit normal into the room.
    pub n: Vector3<f64>,
}

impl WallFrame {
    /// The frame of `plane` (not horizontal) with its origin at the projection of `near`.
    pub fn new(plane: &Plane, near: &Point3<f64>) -> Self {
        let n = plane.normal;
        let u = Vector3::new(-n.y, n.x, 0.0).normalize();
        let v = n.cross(&u);
        Self {
            origin: plane.project(near),
            u,
            v,
            n,
        }
    }

    /// (u, v, w) of a point.
    pub fn local(&self, p: &Point3<f64>) -> Vector3<f64> {
        let q = p - self.origin;
        Vector3::new(self.u.dot(&q), self.v.dot(&q), self.n.dot(&q))
    }

    /// The point at (u, v, w).
    pub fn world(&self, u: f64, v: f64, w: f64) -> Point3<f64> {
        self.origin + self.u * u + self.v * v + self.n * w
    }
}

/// Per-cell sums for a local linear fit `w = a + b du + c dv` (du, dv from the cell centre).
#[derive(Debug, Clone, Copy, Default)]
struct CellSums {
    n: f64,
    su: f64,
    sv: f64,
    sw: f64,
    suu: f64,
    suv: f64,
    svv: f64,
    suw: f64,
    svw: f64,
}

impl CellSums {
    fn add(&mut self, du: f64, dv: f64, w: f64) {
        self.n += 1.0;
        self.su += du;
        self.sv += dv;
        self.sw += w;
        self.suu += du * du;
        self.suv += du * dv;
        self.svv += dv * dv;
        self.suw += du * w;
        self.svw += dv * w;
    }

    fn merge(&mut self, o: &CellSums) {
        self.n += o.n;
        self.su += o.su;
        self.sv += o.sv;
        self.sw += o.sw;
        self.suu += o.suu;
        self.suv += o.suv;
        self.svv += o.svv;
        self.suw += o.suw;
        self.svw += o.svw;
    }

    /// Adds `o` whose coordinates are relative to a centre at (+a, +b) from this one.
    fn add_shifted(&mut self, o: &CellSums, a: f64, b: f64) {
        self.n += o.n;
        self.su += o.su + a * o.n;
        self.sv += o.sv + b * o.n;
        self.sw += o.sw;
        self.suu += o.suu + 2.0 * a * o.su + a * a * o.n;
        self.svv += o.svv + 2.0 * b * o.sv + b * b * o.n;
        self.suv += o.suv + a * o.sv + b * o.su + a * b * o.n;
        self.suw += o.suw + a * o.sw;
        self.svw += o.svw + b * o.sw;
    }

    /// The fitted `a` (surface at the centre); falls back to the mean when the points are
    /// too few or collinear for a slope.
    fn value_at_centre(&self) -> Option<f64> {
        if self.n < 1.0 {
            return None;
        }
        let m = Matrix3::new(
            self.n, self.su, self.sv, self.su, self.suu, self.suv, self.sv, self.suv, self.svv,
        );
        let rhs = Vector3::new(self.sw, self.suw, self.svw);
        if self.n >= 6.0 && m.determinant().abs() > 1e-18 * self.n.powi(3) {
            if let Some(x) = m.lu().solve(&rhs) {
                return Some(x[0]);
            }
        }
        Some(self.sw / self.n)
    }
}

/// The estimated surface of one wall on a regular cell grid.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SurfaceGrid {
    /// The wall's frame; `w` is the deviation from the best-fit plane.
    pub frame: WallFrame,
    /// u of the first cell's lower edge (m).
    pub u0: f64,
    /// v of the first cell's lower edge (m).
    pub v0: f64,
    /// Cell size (m).
    pub cell: f64,
    /// Cells along u.
    pub nu: usize,
    /// Cells along v.
    pub nv: usize,
    /// Points per cell, row-major (v rows).
    pub counts: Vec<u32>,
    /// Estimated deviation of the surface at each cell centre (m); NaN when not surface.
    pub deviation: Vec<f64>,
}

impl SurfaceGrid {
    /// Centre (u, v) of cell (iu, iv).
    pub fn centre(&self, iu: usize, iv: usize) -> (f64, f64) {
        (
            self.u0 + (iu as f64 + 0.5) * self.cell,
            self.v0 + (iv as f64 + 0.5) * self.cell,
        )
    }

    /// True when the cell holds surface.
    pub fn is_surface(&self, iu: usize, iv: usize) -> bool {
        self.deviation[iv * self.nu + iu].is_finite()
    }

    /// (u min, u max, v min, v max) over surface cells, else (a scan too sparse for any cell
    /// to hold a surface estimate) over cells holding points; `None` when the grid is empty.
    pub fn extent(&self) -> Option<[f64; 4]> {
        self.surface_extent()
            .or_else(|| self.extent_where(|iu, iv| self.counts[iv * self.nu + iu] > 0))
    }

    /// (u min, u max, v min, v max) over surface cells, or `None` when there is none.
    pub fn surface_extent(&self) -> Option<[f64; 4]> {
        self.extent_where(|iu, iv| self.is_surface(iu, iv))
    }

    fn extent_where(&self, keep: impl Fn(usize, usize) -> bool) -> Option<[f64; 4]> {
        let mut e = [
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ];
        for iv in 0..self.nv {
            for iu in 0..self.nu {
                if keep(iu, iv) {
                    let (u, v) = self.centre(iu, iv);
                    let h = self.cell / 2.0;
                    e = [
                        e[0].min(u - h),
                        e[1].max(u + h),
                        e[2].min(v - h),
                        e[3].max(v + h),
                    ];
                }
            }
        }
        e[0].is_finite().then_some(e)
    }
}

/// One straightedge position.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Patch {
    /// Lower-left corner (u, v) in the wall frame (m).
    pub u0: f64,
    /// Lower-left v (m).
    pub v0: f64,
    /// Side along u (m).
    pub width: f64,
    /// Side along v (m).
    pub height: f64,
    /// Fraction of its cells that are surface.
    pub coverage: f64,
    /// Largest |deviation| of the estimated surface from the patch plane (mm).
    pub flatness_mm: f64,
    /// Peak-to-valley of the estimated surface about the patch plane (mm).
    pub ptv_mm: f64,
}

/// The flatness result of one wall.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallFlatness {
    /// The estimated surface.
    pub grid: SurfaceGrid,
    /// Every patch that reached the coverage threshold.
    pub patches: Vec<Patch>,
    /// Worst patch flatness (mm); `None` when no patch reached the coverage threshold.
    pub flatness_mm: Option<f64>,
    /// Worst patch peak-to-valley (mm).
    pub ptv_mm: Option<f64>,
    /// Largest |deviation| of the surface from the wall's best-fit plane (mm).
    pub max_abs_deviation_mm: f64,
    /// Flatness within tolerance.
    pub pass: bool,
}

/// Estimates the surface of a wall from its points and measures straightedge flatness.
///
/// `plane` is the wall's best-fit plane (normal into the room), `points` its inliers.
pub fn measure(
    points: &[Point3<f64>],
    plane: &Plane,
    params: &FlatnessParams,
) -> Option<WallFlatness> {
    let first = points.first()?;
    let frame = WallFrame::new(plane, first);
    let grid = surface_grid(points, frame, params)?;
    let patches = patches(&grid, params);
    let flatness_mm = patches.iter().map(|p| p.flatness_mm).reduce(f64::max);
    let ptv_mm = patches.iter().map(|p| p.ptv_mm).reduce(f64::max);
    let max_abs_deviation_mm = grid
        .deviation
        .iter()
        .filter(|d| d.is_finite())
        .fold(0.0f64, |m, d| m.max(d.abs()))
        * 1e3;
    let pass = flatness_mm.is_some_and(|f| f <= params.tolerance_mm);
    Some(WallFlatness {
        grid,
        patches,
        flatness_mm,
        ptv_mm,
        max_abs_deviation_mm,
        pass,
    })
}

/// `x.floor() as usize` (negative and NaN give 0) without the libm call `floor` costs on
/// baseline x86-64: truncation is exact for every f64 (one of magnitude 2^53 or more is an
/// integer already), one less for a negative non-integer.
#[inline]
fn floor_index(x: f64) -> usize {
    if x >= (1u64 << 63) as f64 {
        // 2^63 and above: an integer already, beyond i64.
        return x as usize;
    }
    let t = x as i64;
    let f = if (t as f64) > x {
        t.saturating_sub(1)
    } else {
        t
    };
    f.max(0) as usize
}

fn surface_grid(
    points: &[Point3<f64>],
    frame: WallFrame,
    params: &FlatnessParams,
) -> Option<SurfaceGrid> {
    let cell = params.cell;
    // Extent in the wall frame (min and max are exact in any order, so in parallel).
    let empty = [
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    ];
    let [umin, umax, vmin, vmax] = points
        .par_iter()
        .fold(
            || empty,
            |[a, b, c, d], p| {
                let l = frame.local(p);
                [a.min(l.x), b.max(l.x), c.min(l.y), d.max(l.y)]
            },
        )
        .reduce(
            || empty,
            |x, y| {
                [
                    x[0].min(y[0]),
                    x[1].max(y[1]),
                    x[2].min(y[2]),
                    x[3].max(y[3]),
                ]
            },
        );
    let u0 = (umin / cell).floor() * cell;
    let v0 = (vmin / cell).floor() * cell;
    let nu = (((umax - u0) / cell).floor() as usize + 1).min(20_000);
    let nv = (((vmax - v0) / cell).floor() as usize + 1).min(20_000);
    let cells = nu.checked_mul(nv)?;
    let sums = points
        .par_chunks(65_536)
        .fold(
            || vec![CellSums::default(); cells],
            |mut acc, chunk| {
                for p in chunk {
                    let l = frame.local(p);
                    let iu = floor_index((l.x - u0) / cell).min(nu - 1);
                    let iv = floor_index((l.y - v0) / cell).min(nv - 1);
                    let cu = u0 + (iu as f64 + 0.5) * cell;
                    let cv = v0 + (iv as f64 + 0.5) * cell;
                    acc[iv * nu + iu].add(l.x - cu, l.y - cv, l.z);
                }
                acc
            },
        )
        .reduce(
            || vec![CellSums::default(); cells],
            |mut a, b| {
                for (x, y) in a.iter_mut().zip(&b) {
                    x.merge(y);
                }
                a
            },
        );
    let counts: Vec<u32> = sums.iter().map(|s| s.n as u32).collect();
    let r = params.local_cells as isize;
    let deviation: Vec<f64> = (0..cells)
        .into_par_iter()
        .map(|k| {
            let (iu, iv) = ((k % nu) as isize, (k / nu) as isize);
            if counts[k] < params.min_cell_points {
                return f64::NAN;
            }
            let mut acc = CellSums::default();
            for dv in -r..=r {
                for du in -r..=r {
                    let (ju, jv) = (iu + du, iv + dv);
                    if ju < 0 || jv < 0 || ju >= nu as isize || jv >= nv as isize {
                        continue;
                    }
                    let o = &sums[jv as usize * nu + ju as usize];
                    acc.add_shifted(o, du as f64 * cell, dv as f64 * cell);
                }
            }
            acc.value_at_centre().unwrap_or(f64::NAN)
        })
        .collect();
    Some(SurfaceGrid {
        frame,
        u0,
        v0,
        cell,
        nu,
        nv,
        counts,
        deviation,
    })
}

/// Origins of patches of side `size` stepping by `step` over [lo, hi]; one patch of the
/// whole span when it is shorter than `size`.
fn patch_origins(lo: f64, hi: f64, size: f64, step: f64) -> (Vec<f64>, f64) {
    let span = hi - lo;
    if span <= size {
        return (vec![lo], span);
    }
    let mut v = Vec::new();
    let mut x = lo;
    while x + size <= hi + 1e-9 {
        v.push(x);
        x += step;
    }
    if v.last().is_some_and(|&last| last + size < hi - 1e-9) {
        v.push(hi - size);
    }
    (v, size)
}

/// Cells (iu, iv) whose centres lie in the rectangle.
pub fn cells_in(
    grid: &SurfaceGrid,
    u0: f64,
    v0: f64,
    w: f64,
    h: f64,
) -> impl Iterator<Item = (usize, usize)> + '_ {
    let c = grid.cell;
    let iu0 = (((u0 - grid.u0) / c) - 0.5).ceil().max(0.0) as usize;
    let iu1 = ((((u0 + w - grid.u0) / c) - 0.5).floor().max(-1.0) + 1.0) as usize;
    let iv0 = (((v0 - grid.v0) / c) - 0.5).ceil().max(0.0) as usize;
    let iv1 = ((((v0 + h - grid.v0) / c) - 0.5).floor().max(-1.0) + 1.0) as usize;
    let (iu1, iv1) = (iu1.min(grid.nu), iv1.min(grid.nv));
    (iv0..iv1).flat_map(move |iv| (iu0..iu1).map(move |iu| (iu, iv)))
}

fn patches(grid: &SurfaceGrid, params: &FlatnessParams) -> Vec<Patch> {
    let Some(ext) = grid.surface_extent() else {
        return Vec::new();
    };
    let (us, w) = patch_origins(ext[0], ext[1], params.patch_size, params.patch_step);
    let (vs, h) = patch_origins(ext[2], ext[3], params.patch_size, params.patch_step);
    let origins: Vec<(f64, f64)> = vs
        .iter()
        .flat_map(|&v| us.iter().map(move |&u| (u, v)))
        .collect();
    origins
        .par_iter()
        .filter_map(|&(u0, v0)| {
            let mut total = 0usize;
            let mut samples = Vec::new();
            for (iu, iv) in cells_in(grid, u0, v0, w, h) {
                total += 1;
                let d = grid.deviation[iv * grid.nu + iu];
                if d.is_finite() {
                    let (u, v) = grid.centre(iu, iv);
                    samples.push(Vector3::new(u, v, d));
                }
            }
            let coverage = samples.len() as f64 / total.max(1) as f64;
            if total == 0 || coverage < params.min_coverage || samples.len() < 3 {
                return None;
            }
            let (lo, hi) = plane_residual_range(&samples)?;
            Some(Patch {
                u0,
                v0,
                width: w,
                height: h,
                coverage,
                flatness_mm: lo.abs().max(hi.abs()) * 1e3,
                ptv_mm: (hi - lo) * 1e3,
            })
        })
        .collect()
}

/// Least-squares plane w = a + b u + c v through the samples (u, v, w); (min, max) residual.
/// Deviations are millimetres over metres, so this equals the total-least-squares plane to
/// well below a micrometre.
pub fn plane_residual_range(samples: &[Vector3<f64>]) -> Option<(f64, f64)> {
    let n = samples.len() as f64;
    let mean = samples.iter().fold(Vector3::zeros(), |a, s| a + s) / n;
    let mut m = Matrix3::zeros();
    let mut rhs = Vector3::zeros();
    for s in samples {
        let x = Vector3::new(1.0, s.x - mean.x, s.y - mean.y);
        m += x * x.transpose();
        rhs += x * s.z;
    }
    let coef = m.lu().solve(&rhs)?;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in samples {
        let r = s.z - (coef[0] + coef[1] * (s.x - mean.x) + coef[2] * (s.y - mean.y));
        lo = lo.min(r);
        hi = hi.max(r);
    }
    Some((lo, hi))
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use rand_distr::{Distribution, Normal};

    fn noisy_wall(bump: f64, sigma_noise: f64) -> Vec<Point3<f64>> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let noise = Normal::new(0.0, sigma_noise).unwrap();
        let mut pts = Vec::new();
        for i in 0..400 {
            for j in 0..270 {
                let (y, z) = (i as f64 * 0.01, j as f64 * 0.01);
                let r2 = (y - 2.0).powi(2) + (z - 1.35).powi(2);
                let x = bump * (-r2 / (2.0 * 0.4f64.powi(2))).exp() + noise.sample(&mut rng);
                pts.push(Point3::new(x, y, z));
            }
        }
        pts
    }

    #[test]
    fn floor_index_is_floor_as_usize() {
        let mut x = 0x9E37_79B9_7F4A_7C15u64;
        let mut values = vec![
            0.0,
            -0.0,
            0.5,
            -0.5,
            3.0,
            -3.0,
            1e300,
            -1e300,
            f64::NAN,
            9.0e15 + 0.5,
        ];
        for _ in 0..100_000 {
            x = x
                .wrapping_mul(6_364_136_223_846_793_005)
                .wrapping_add(1_442_695_040_888_963_407);
            values.push(((x >> 11) as f64 / (1u64 << 53) as f64 - 0.3) * 400.0);
        }
        for v in values {
            assert_eq!(floor_index(v), v.floor() as usize, "{v:e}");
        }
    }

    #[test]
    fn noise_alone_is_not_unevenness() {
        let pts = noisy_wall(0.0, 0.001);
        let plane = Plane {
            normal: Vector3::x(),
            d: 0.0,
        };
        let f = measure(&pts, &plane, &FlatnessParams::default()).unwrap();
        let flat = f.flatness_mm.unwrap();
        // Raw points would give about 4 mm (4 sigma of 1 mm noise); the estimate stays small.
        assert!(flat < 0.6, "flatness {flat} mm on a flat noisy wall");
        assert!(f.pass);
    }

    #[test]
    fn a_bump_is_measured() {
        let pts = noisy_wall(0.006, 0.001);
        let plane = Plane {
            normal: Vector3::x(),
            d: 0.0,
        };
        let f = measure(&pts, &plane, &FlatnessParams::default()).unwrap();
        let flat = f.flatness_mm.unwrap();
        // Patch 2 x 2 m over a 6 mm Gaussian bump: the worst patch keeps most of it.
        assert!(flat > 3.0 && flat < 6.0, "flatness {flat}");
        assert!(f.patches.len() > 10);
        assert!(f
            .patches
            .iter()
            .all(|p| (p.width - 2.0).abs() < 1e-9 && p.height <= 2.0 + 1e-9));
    }
}
