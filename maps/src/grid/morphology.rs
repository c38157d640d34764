//! Binary morphology on grid masks: dilation, erosion, opening, closing with a disc or a
//! square structuring element, and the exact Euclidean distance transform.
//!
//! Disc operations go through the distance transform (Felzenszwalb and Huttenlocher 2012,
//! "Distance Transforms of Sampled Functions"), so their cost does not grow with the radius:
//! `dilate(A, disc r)` is exactly `{p : dist(p, A) ≤ r}`. Square operations are separable
//! (rows, then columns). Everything is O(cells) and parallel over rows with rayon.
//!
//! Border convention: outside the grid counts as *unset* for dilation and as *set* for
//! erosion, so closing never shrinks a mask and opening never grows one.

use rayon::prelude::*;

use super::OccupancyGrid;

/// A binary image with the same layout as [`OccupancyGrid::data`] (row-major, row 0 at
/// the grid origin).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Mask {
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// `width * height` flags, row-major.
    pub data: Vec<bool>,
}

impl Mask {
    /// An all-unset mask.
    pub fn new(width: usize, height: usize) -> Self {
        Self {
            width,
            height,
            data: vec![false; width * height],
        }
    }

    /// The cells of `grid` whose value satisfies `keep`.
    pub fn from_grid(grid: &OccupancyGrid, keep: impl Fn(i8) -> bool + Sync) -> Self {
        let g = grid.geometry;
        Self {
            width: g.width,
            height: g.height,
            data: grid.data.par_iter().map(|&v| keep(v)).collect(),
        }
    }

    /// Occupied cells at the Nav2 default threshold (≥ 65 %).
    pub fn occupied(grid: &OccupancyGrid) -> Self {
        Self::from_grid(grid, |v| v >= 65)
    }

    /// Free cells at the Nav2 default threshold (0..=25 %).
    pub fn free(grid: &OccupancyGrid) -> Self {
        Self::from_grid(grid, |v| (0..=25).contains(&v))
    }

    /// Index of (`col`, `row`).
    #[inline]
    pub fn index(&self, col: usize, row: usize) -> usize {
        row * self.width + col
    }

    /// Flag of (`col`, `row`).
    #[inline]
    pub fn get(&self, col: usize, row: usize) -> bool {
        self.data[row * self.width + col]
    }

    /// Flag of (`col`, `row`), `false` outside the mask.
    #[inline]
    pub fn get_or_unset(&self, col: isize, row: isize) -> bool {
        col >= 0
            && row >= 0
            && (col as usize) < self.width
            && (row as usize) < self.height
            && self.data[row as usize * self.width + col as usize]
    }

    /// Sets (`col`, `row`).
    #[inline]
    pub fn set(&mut self, col: usize, row: usize, value: bool) {
        let i = self.index(col, row);
        self.data[i] = value;
    }

    /// Number of set cells.
    pub fn count(&self) -> usize {
        self.data.par_iter().filter(|&&b| b).count()
    }

    /// The complement.
    pub fn not(&self) -> Self {
        Self {
            width: self.width,
            height: self.height,
            data: self.data.par_iter().map(|&b| !b).collect(),
        }
    }

    /// Cell-wise AND with `other` (same size).
    pub fn and(&self, other: &Mask) -> Self {
        assert_eq!(
            (self.width, self.height),
            (other.width, other.height),
            "mask sizes differ"
        );
        let data = self
            .data
            .par_iter()
            .zip(&other.data)
            .map(|(&a, &b)| a && b)
            .collect();
        Self {
            width: self.width,
            height: self.height,
            data,
        }
    }

    /// Cell-wise OR with `other` (same size).
    pub fn or(&self, other: &Mask) -> Self {
        assert_eq!(
            (self.width, self.height),
            (other.width, other.height),
            "mask sizes differ"
        );
        let data = self
            .data
            .par_iter()
            .zip(&other.data)
            .map(|(&a, &b)| a || b)
            .collect();
        Self {
            width: self.width,
            height: self.height,
            data,
        }
    }
}

/// A structuring element, sized in cells.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Element {
    /// All offsets `o` with `|o| ≤ radius` (Euclidean, in cells).
    Disc {
        /// Radius in cells (fractional radii are exact: the test is `|o| ≤ radius`).
        radius: f64,
    },
    /// All offsets with `max(|dx|, |dy|) ≤ half`: a `(2 half + 1)²` square.
    Square {
        /// Half the edge in cells.
        half: usize,
    },
}

impl Element {
    /// A disc of `radius_m` metres on a grid of `resolution` metres per cell.
    pub fn disc_m(radius_m: f64, resolution: f64) -> Self {
        Element::Disc {
            radius: (radius_m / resolution).max(0.0),
        }
    }
}

/// Dilation: a cell is set when the element centred on it touches a set cell.
pub fn dilate(mask: &Mask, element: Element) -> Mask {
    match element {
        Element::Disc { radius } => {
            let d2 = squared_distance_transform(mask);
            // Offsets are integer, so |o|² ≤ r² compares exactly with a small epsilon.
            let r2 = radius * radius + 1e-9;
            Mask {
                width: mask.width,
                height: mask.height,
                data: d2.par_iter().map(|&d| (d as f64) <= r2).collect(),
            }
        }
        Element::Square { half } => square_dilate(mask, half),
    }
}

/// Erosion: a cell stays set when the element centred on it lies inside the mask (outside
/// the grid counts as set).
pub fn erode(mask: &Mask, element: Element) -> Mask {
    dilate(&mask.not(), element).not()
}

/// Closing (dilate, then erode): fills gaps narrower than the element; never removes a cell.
pub fn close(mask: &Mask, element: Element) -> Mask {
    erode(&dilate(mask, element), element)
}

/// Opening (erode, then dilate): removes parts narrower than the element; never adds a cell.
pub fn open(mask: &Mask, element: Element) -> Mask {
    dilate(&erode(mask, element), element)
}

/// Euclidean distance in cells from every cell to the nearest set cell of `mask`
/// (0 on set cells, `f32::INFINITY` everywhere when no cell is set).
pub fn distance_transform(mask: &Mask) -> Vec<f32> {
    squared_distance_transform(mask)
        .into_par_iter()
        .map(|d| d.sqrt())
        .collect()
}

/// Squared Euclidean distance in cells to the nearest set cell (exact for grids up to
/// 4096 cells on a side in f32; larger values are still correct to f32 precision).
pub fn squared_distance_transform(mask: &Mask) -> Vec<f32> {
    let (w, h) = (mask.width, mask.height);
    if w == 0 || h == 0 {
        return Vec::new();
    }
    // Pass 1: along rows (1D distance to the nearest set cell, squared).
    let mut rows = vec![f32::INFINITY; w * h];
    rows.par_chunks_mut(w)
        .zip(mask.data.par_chunks(w))
        .for_each(|(out, bits)| {
            let f: Vec<f32> = bits
                .iter()
                .map(|&b| if b { 0.0 } else { f32::INFINITY })
                .collect();
            let mut scratch = Scratch::new(w);
            lower_envelope(&f, out, &mut scratch);
        });
    // Pass 2: along columns, on the transpose so that each column is contiguous.
    let cols_in = transpose(&rows, w, h);
    drop(rows);
    let mut cols_out = vec![f32::INFINITY; w * h];
    cols_out
        .par_chunks_mut(h)
        .zip(cols_in.par_chunks(h))
        .for_each_init(
            || Scratch::new(h),
            |scratch, (out, f)| lower_envelope(f, out, scratch),
        );
    transpose(&cols_out, h, w)
}

/// Scratch buffers of the 1D transform, reused across rows of one thread.
struct Scratch {
    v: Vec<usize>,
    z: Vec<f64>,
}

impl Scratch {
    fn new(n: usize) -> Self {
        Self {
            v: vec![0; n],
            z: vec![0.0; n + 1],
        }
    }
}

/// 1D squared distance transform of sampled function `f` (Felzenszwalb-Huttenlocher):
/// `out[q] = min_p (q - p)² + f[p]`.
fn lower_envelope(f: &[f32], out: &mut [f32], s: &mut Scratch) {
    let n = f.len();
    if s.v.len() < n {
        *s = Scratch::new(n);
    }
    // Only finite samples take part; with none, everything stays infinite.
    let mut k: isize = -1;
    for q in 0..n {
        if !f[q].is_finite() {
            continue;
        }
        let fq = f[q] as f64;
        loop {
            if k < 0 {
                k = 0;
                s.v[0] = q;
                s.z[0] = f64::NEG_INFINITY;
                s.z[1] = f64::INFINITY;
                break;
            }
            let p = s.v[k as usize];
            let fp = f[p] as f64;
            let inter =
                ((fq + (q * q) as f64) - (fp + (p * p) as f64)) / (2.0 * (q as f64 - p as f64));
            if inter <= s.z[k as usize] {
                k -= 1;
                continue;
            }
            k += 1;
            s.v[k as usize] = q;
            s.z[k as usize] = inter;
            s.z[k as usize + 1] = f64::INFINITY;
            break;
        }
    }
    if k < 0 {
        out.iter_mut().for_each(|o| *o = f32::INFINITY);
        return;
    }
    let mut j = 0usize;
    for (q, o) in out.iter_mut().enumerate() {
        while s.z[j + 1] < q as f64 {
            j += 1;
        }
        let p = s.v[j];
        let d = q as f64 - p as f64;
        *o = (d * d + f[p] as f64) as f32;
    }
}

/// Transposes a `w`-wide, `h`-high row-major buffer (blocked, parallel over output rows).
fn transpose(src: &[f32], w: usize, h: usize) -> Vec<f32> {
    let mut dst = vec![0.0f32; w * h];
    dst.par_chunks_mut(h).enumerate().for_each(|(col, out)| {
        for (row, o) in out.iter_mut().enumerate() {
            *o = src[row * w + col];
        }
    });
    dst
}

/// Square dilation, separable: rows by a window of `half`, then columns.
fn square_dilate(mask: &Mask, half: usize) -> Mask {
    let (w, h) = (mask.width, mask.height);
    let mut rows = vec![false; w * h];
    rows.par_chunks_mut(w.max(1))
        .zip(mask.data.par_chunks(w.max(1)))
        .for_each(|(out, bits)| window_any(bits, out, half));
    // Columns: gather one column at a time per thread.
    let mut out = vec![false; w * h];
    let cols: Vec<Vec<bool>> = (0..w)
        .into_par_iter()
        .map(|c| {
            let col: Vec<bool> = (0..h).map(|r| rows[r * w + c]).collect();
            let mut res = vec![false; h];
            window_any(&col, &mut res, half);
            res
        })
        .collect();
    for (c, col) in cols.iter().enumerate() {
        for (r, &b) in col.iter().enumerate() {
            out[r * w + c] = b;
        }
    }
    Mask {
        width: w,
        height: h,
        data: out,
    }
}

/// `out[i] = any(bits[i-half ..= i+half])`, by distance to the nearest set bit each way.
fn window_any(bits: &[bool], out: &mut [bool], half: usize) {
    let n = bits.len();
    let mut last: Option<usize> = None;
    for i in 0..n {
        if bits[i] {
            last = Some(i);
        }
        out[i] = last.is_some_and(|l| i - l <= half);
    }
    let mut next: Option<usize> = None;
    for i in (0..n).rev() {
        if bits[i] {
            next = Some(i);
        }
        if next.is_some_and(|nx| nx - i <= half) {
            out[i] = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn mask_from(rows: &[&str]) -> Mask {
        // rows[0] is the top line; grid row 0 is the bottom.
        let h = rows.len();
        let w = rows[0].len();
        let mut m = Mask::new(w, h);
        for (i, line) in rows.iter().enumerate() {
            for (c, ch) in line.chars().enumerate() {
                m.set(c, h - 1 - i, ch == '#');
            }
        }
        m
    }

    /// Brute-force dilation as the definition says.
    fn brute_dilate(m: &Mask, e: Element) -> Mask {
        let mut out = Mask::new(m.width, m.height);
        let reach = match e {
            Element::Disc { radius } => radius.ceil() as isize,
            Element::Square { half } => half as isize,
        };
        for r in 0..m.height as isize {
            for c in 0..m.width as isize {
                let mut hit = false;
                for dr in -reach..=reach {
                    for dc in -reach..=reach {
                        let inside = match e {
                            Element::Disc { radius } => {
                                ((dr * dr + dc * dc) as f64) <= radius * radius + 1e-9
                            }
                            Element::Square { .. } => true,
                        };
                        if inside && m.get_or_unset(c + dc, r + dr) {
                            hit = true;
                        }
                    }
                }
                out.set(c as usize, r as usize, hit);
            }
        }
        out
    }

    fn pseudo_random_mask(w: usize, h: usize, seed: u64, density: u64) -> Mask {
        let mut m = Mask::new(w, h);
        let mut s = seed;
        for i in 0..w * h {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            m.data[i] = (s >> 33) % 100 < density;
        }
        m
    }

    #[test]
    fn dilation_matches_brute_force_for_discs_and_squares() {
        for seed in 0..4 {
            let m = pseudo_random_mask(37, 23, seed, 3);
            for e in [
                Element::Disc { radius: 1.0 },
                Element::Disc { radius: 2.5 },
                Element::Disc { radius: 4.2 },
                Element::Square { half: 0 },
                Element::Square { half: 3 },
            ] {
                assert_eq!(dilate(&m, e), brute_dilate(&m, e), "seed {seed} {e:?}");
            }
        }
    }

    #[test]
    fn distance_transform_matches_brute_force() {
        let m = pseudo_random_mask(41, 29, 7, 2);
        let dt = distance_transform(&m);
        for r in 0..29 {
            for c in 0..41 {
                let mut best = f64::INFINITY;
                for r2 in 0..29 {
                    for c2 in 0..41 {
                        if m.get(c2, r2) {
                            let d = (((c as f64 - c2 as f64).powi(2))
                                + ((r as f64 - r2 as f64).powi(2)))
                            .sqrt();
                            best = best.min(d);
                        }
                    }
                }
                assert!(
                    (dt[r * 41 + c] as f64 - best).abs() < 1e-4,
                    "({c},{r}) {} vs {best}",
                    dt[r * 41 + c]
                );
            }
        }
    }

    #[test]
    fn empty_mask_has_infinite_distances() {
        let dt = distance_transform(&Mask::new(5, 3));
        assert!(dt.iter().all(|d| d.is_infinite()));
        assert_eq!(
            dilate(&Mask::new(5, 3), Element::Disc { radius: 3.0 }).count(),
            0
        );
    }

    #[test]
    fn closing_fills_a_gap_in_a_thick_wall_and_keeps_the_rest() {
        // A 3-cell-thick wall with a 4-cell gap: a radius-3 disc cannot pass, so it is filled.
        let m = mask_from(&[
            "..............",
            "..............",
            "..............",
            "..............",
            "#####....#####",
            "#####....#####",
            "#####....#####",
            "..............",
            "..............",
            "..............",
            "..............",
        ]);
        let closed = close(&m, Element::Disc { radius: 3.0 });
        assert!(
            (5..9).all(|c| closed.get(c, 5)),
            "the middle row of the gap is not closed"
        );
        // Extensive: every original cell is still set; nothing far from the wall is set.
        assert!(m.data.iter().zip(&closed.data).all(|(&a, &b)| !a || b));
        assert!(!closed.get(6, 0) && !closed.get(6, 10));
        // A radius-1 disc passes the gap: nothing inside it is filled.
        let small = close(&m, Element::Disc { radius: 1.0 });
        assert!(!(5..9).any(|c| small.get(c, 5)));
    }

    #[test]
    fn opening_removes_thin_parts_only() {
        let m = mask_from(&[
            "#######.....",
            "#######.....",
            "#######.####",
            "#######.....",
            "#######.....",
        ]);
        let opened = open(&m, Element::Square { half: 1 });
        assert!(!opened.get(9, 2), "the 1-cell line must go");
        assert!(opened.get(3, 2), "the block must stay");
        assert!(opened.data.iter().zip(&m.data).all(|(&o, &a)| !o || a));
    }

    #[test]
    fn erosion_treats_outside_as_set() {
        let mut m = Mask::new(6, 6);
        m.data.iter_mut().for_each(|b| *b = true);
        assert_eq!(erode(&m, Element::Disc { radius: 2.0 }).count(), 36);
    }
}
