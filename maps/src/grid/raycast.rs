//! Grid ray traversal (Amanatides and Woo 1987, "A Fast Voxel Traversal Algorithm"):
//! every cell a segment passes through, in order, without allocating.
//!
//! Coordinates are in *cell units*: cell (`col`, `row`) spans `[col, col+1) × [row, row+1)`;
//! [`GridRay::world`] converts from frame coordinates with a [`GridGeometry`]. When a ray
//! passes exactly through a cell corner it steps along x first, so the cells visited always
//! form a 4-connected chain: a diagonal (8-connected) wall cannot be slipped through.

use super::GridGeometry;

/// One cell visited by a ray.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RayCell {
    /// Column.
    pub col: usize,
    /// Row.
    pub row: usize,
    /// Distance along the ray, in cells, at which the ray enters this cell (0 for the
    /// start cell).
    pub entry: f64,
}

/// Iterator over the cells from a start point towards an end point (both included), or
/// until the ray leaves the grid.
#[derive(Debug, Clone)]
pub struct GridRay {
    width: i64,
    height: i64,
    col: i64,
    row: i64,
    step_col: i64,
    step_row: i64,
    /// Ray parameter (distance in cells) at which the next x / y cell boundary is crossed.
    t_max_col: f64,
    t_max_row: f64,
    t_delta_col: f64,
    t_delta_row: f64,
    /// Distance at which the current cell was entered.
    entry: f64,
    length: f64,
    done: bool,
    /// True once the ray has stepped out of the grid (or started outside it).
    left_grid: bool,
    /// Start point and unit direction, for [`GridRay::skip_to`].
    start: [f64; 2],
    dir: [f64; 2],
}

/// One axis of a traversal: from coordinate `pos` in cell `cell`, moving `u` per unit of
/// ray length, the cell step (-1, 0 or 1), the ray length to the first cell boundary and the
/// length between boundaries (both infinite when `u` is 0).
#[inline]
pub fn axis_crossing(pos: f64, cell: i64, u: f64) -> (i64, f64, f64) {
    if u > 0.0 {
        (1, ((cell + 1) as f64 - pos) / u, 1.0 / u)
    } else if u < 0.0 {
        (-1, (pos - cell as f64) / -u, -1.0 / u)
    } else {
        (0, f64::INFINITY, f64::INFINITY)
    }
}

impl GridRay {
    /// A ray in cell units on a `width` × `height` grid from `start` to `end`. A start
    /// outside the grid yields nothing (clip first if you need that case).
    pub fn new(width: usize, height: usize, start: [f64; 2], end: [f64; 2]) -> Self {
        let dx = end[0] - start[0];
        let dy = end[1] - start[1];
        let length = (dx * dx + dy * dy).sqrt();
        let finite = start.iter().chain(end.iter()).all(|v| v.is_finite());
        let col = floor_i64(start[0]);
        let row = floor_i64(start[1]);
        let (ux, uy) = if length > 0.0 {
            (dx / length, dy / length)
        } else {
            (0.0, 0.0)
        };
        let (step_col, t_max_col, t_delta_col) = axis_crossing(start[0], col, ux);
        let (step_row, t_max_row, t_delta_row) = axis_crossing(start[1], row, uy);
        let inside = col >= 0 && row >= 0 && col < width as i64 && row < height as i64;
        Self {
            width: width as i64,
            height: height as i64,
            col,
            row,
            step_col,
            step_row,
            t_max_col,
            t_max_row,
            t_delta_col,
            t_delta_row,
            entry: 0.0,
            length,
            done: !(finite && inside),
            left_grid: !(finite && inside),
            start,
            dir: [ux, uy],
        }
    }

    /// Moves the ray on to distance `t` (cells from the start) without visiting the cells
    /// in between: the next cell yielded is the one holding the point at `t`, with `entry`
    /// = `t`. Callers that know a stretch holds nothing of interest (from a distance
    /// transform, say) skip it this way. Distances at or behind the current cell's entry
    /// change nothing; beyond the end the ray is done.
    pub fn skip_to(&mut self, t: f64) {
        if self.done || t <= self.entry {
            return;
        }
        if t > self.length {
            self.done = true;
            return;
        }
        let p = [
            self.start[0] + t * self.dir[0],
            self.start[1] + t * self.dir[1],
        ];
        self.col = floor_i64(p[0]);
        self.row = floor_i64(p[1]);
        // t_delta = 1 / |u| (infinite along an axis the ray does not move on).
        let axis = |pos: f64, cell: i64, step: i64, delta: f64| -> f64 {
            match step {
                1 => t + ((cell + 1) as f64 - pos) * delta,
                -1 => t + (pos - cell as f64) * delta,
                _ => f64::INFINITY,
            }
        };
        self.t_max_col = axis(p[0], self.col, self.step_col, self.t_delta_col);
        self.t_max_row = axis(p[1], self.row, self.step_row, self.t_delta_row);
        self.entry = t;
        if self.col < 0 || self.row < 0 || self.col >= self.width || self.row >= self.height {
            self.done = true;
            self.left_grid = true;
        }
    }

    /// Distance (cells) at which the cell the ray is in was entered.
    pub fn entry(&self) -> f64 {
        self.entry
    }

    /// A ray between two points of the grid's frame (metres).
    pub fn world(geometry: &GridGeometry, from: [f64; 2], to: [f64; 2]) -> Self {
        let s = |p: [f64; 2]| {
            [
                (p[0] - geometry.origin[0]) / geometry.resolution,
                (p[1] - geometry.origin[1]) / geometry.resolution,
            ]
        };
        Self::new(geometry.width, geometry.height, s(from), s(to))
    }

    /// A ray in cell units from `start` along the angle `angle` (radians from +x) for
    /// `length` cells.
    pub fn polar(width: usize, height: usize, start: [f64; 2], angle: f64, length: f64) -> Self {
        let end = [
            start[0] + length * angle.cos(),
            start[1] + length * angle.sin(),
        ];
        Self::new(width, height, start, end)
    }

    /// Length of the whole segment in cells.
    pub fn length(&self) -> f64 {
        self.length
    }
}

impl Iterator for GridRay {
    type Item = RayCell;

    #[inline]
    fn next(&mut self) -> Option<RayCell> {
        if self.done {
            return None;
        }
        let here = RayCell {
            col: self.col as usize,
            row: self.row as usize,
            entry: self.entry,
        };
        // Advance to the next cell, x first on ties (see the module comment).
        let (t_next, is_col) = if self.t_max_col <= self.t_max_row {
            (self.t_max_col, true)
        } else {
            (self.t_max_row, false)
        };
        if t_next > self.length {
            self.done = true;
        } else {
            if is_col {
                self.col += self.step_col;
                self.t_max_col += self.t_delta_col;
            } else {
                self.row += self.step_row;
                self.t_max_row += self.t_delta_row;
            }
            self.entry = t_next;
            if self.col < 0 || self.row < 0 || self.col >= self.width || self.row >= self.height {
                self.done = true;
                self.left_grid = true;
            }
        }
        Some(here)
    }
}

/// `x.floor() as i64` without the libm call (`floor` is not inlined on baseline x86-64).
#[inline]
fn floor_i64(x: f64) -> i64 {
    let t = x as i64;
    t - i64::from((t as f64) > x)
}

/// What stopped a ray in [`cast`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum RayEnd {
    /// `blocked` returned true for this cell (included in the visit).
    Blocked(RayCell),
    /// The ray reached its end point.
    Reached,
    /// The ray left the grid.
    LeftGrid,
}

/// Walks `ray`, calling `visit` on each cell until `blocked` says a cell stops it.
pub fn cast(
    mut ray: GridRay,
    mut blocked: impl FnMut(usize, usize) -> bool,
    mut visit: impl FnMut(RayCell),
) -> RayEnd {
    for cell in ray.by_ref() {
        visit(cell);
        if blocked(cell.col, cell.row) {
            return RayEnd::Blocked(cell);
        }
    }
    if ray.left_grid {
        RayEnd::LeftGrid
    } else {
        RayEnd::Reached
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn cells(ray: GridRay) -> Vec<(usize, usize)> {
        ray.map(|c| (c.col, c.row)).collect()
    }

    #[test]
    fn horizontal_and_vertical_rays_visit_every_cell() {
        assert_eq!(
            cells(GridRay::new(10, 10, [0.5, 2.5], [4.5, 2.5])),
            vec![(0, 2), (1, 2), (2, 2), (3, 2), (4, 2)]
        );
        assert_eq!(
            cells(GridRay::new(10, 10, [3.5, 4.5], [3.5, 1.5])),
            vec![(3, 4), (3, 3), (3, 2), (3, 1)]
        );
    }

    #[test]
    fn diagonal_through_corners_is_four_connected() {
        let v = cells(GridRay::new(10, 10, [0.0, 0.0], [3.0, 3.0]));
        assert_eq!(v.first(), Some(&(0, 0)));
        for pair in v.windows(2) {
            let (a, b) = (pair[0], pair[1]);
            let step = (a.0 as i64 - b.0 as i64).abs() + (a.1 as i64 - b.1 as i64).abs();
            assert_eq!(step, 1, "{a:?} -> {b:?} is not a 4-neighbour step");
        }
        assert!(v.contains(&(3, 3)));
    }

    #[test]
    fn visits_exactly_the_cells_the_segment_crosses() {
        // Compare against dense sampling of the segment (cells touched by sample points).
        let (w, h) = (40, 30);
        let mut s = 12345u64;
        for _ in 0..200 {
            let mut rnd = || {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            };
            let a = [rnd() * 39.0 + 0.5, rnd() * 29.0 + 0.5];
            let b = [rnd() * 39.0 + 0.5, rnd() * 29.0 + 0.5];
            let got = cells(GridRay::new(w, h, a, b));
            let mut expect = Vec::new();
            let n = 20000;
            for i in 0..=n {
                let t = i as f64 / n as f64;
                let p = (
                    (a[0] + t * (b[0] - a[0])).floor() as usize,
                    (a[1] + t * (b[1] - a[1])).floor() as usize,
                );
                if expect.last() != Some(&p) {
                    expect.push(p);
                }
            }
            // Sampling can skip a cell the segment only clips at a corner; every sampled
            // cell must be visited, in order, and the traversal must end in b's cell.
            let mut it = got.iter();
            for e in &expect {
                assert!(
                    it.any(|g| g == e),
                    "{a:?}->{b:?}: sampled cell {e:?} missing from {got:?}"
                );
            }
            assert_eq!(got.last(), expect.last());
            assert!(got.len() <= expect.len() + expect.len() / 2 + 2);
        }
    }

    #[test]
    fn stops_at_the_grid_border_and_rejects_outside_starts() {
        let v = cells(GridRay::new(5, 5, [2.5, 2.5], [20.5, 2.5]));
        assert_eq!(v.last(), Some(&(4, 2)));
        assert!(cells(GridRay::new(5, 5, [-1.0, 2.0], [3.0, 2.0])).is_empty());
        assert!(cells(GridRay::new(5, 5, [f64::NAN, 2.0], [3.0, 2.0])).is_empty());
    }

    #[test]
    fn entry_distance_grows_and_cast_reports_blocks() {
        let ray = GridRay::new(10, 10, [0.5, 0.5], [8.5, 0.5]);
        let entries: Vec<f64> = ray.clone().map(|c| c.entry).collect();
        assert!(entries.windows(2).all(|w| w[1] > w[0]));
        assert!((entries[1] - 0.5).abs() < 1e-12);
        let mut seen = 0;
        let end = cast(ray.clone(), |c, _| c == 4, |_| seen += 1);
        assert!(matches!(
            end,
            RayEnd::Blocked(RayCell { col: 4, row: 0, .. })
        ));
        assert_eq!(seen, 5);
        assert_eq!(cast(ray, |_, _| false, |_| {}), RayEnd::Reached);
        let out = GridRay::new(5, 5, [2.5, 2.5], [20.5, 2.5]);
        assert_eq!(cast(out, |_, _| false, |_| {}), RayEnd::LeftGrid);
    }

    #[test]
    fn skip_to_resumes_on_the_same_line() {
        let a = [0.3, 0.7];
        let b = [37.9, 21.2];
        let all = cells(GridRay::new(40, 30, a, b));
        let mut ray = GridRay::new(40, 30, a, b);
        ray.next();
        ray.skip_to(20.0);
        let rest = cells(ray);
        // The cells after the jump are a tail of the full traversal.
        assert!(rest.len() < all.len() && !rest.is_empty());
        assert_eq!(&all[all.len() - rest.len()..], &rest[..]);
        let mut ray = GridRay::new(40, 30, a, b);
        ray.skip_to(1e9);
        assert_eq!(ray.next(), None);
    }

    #[test]
    fn world_rays_use_the_grid_origin() {
        let g = GridGeometry {
            width: 20,
            height: 20,
            resolution: 0.05,
            origin: [-0.5, -0.5],
        };
        let v = cells(GridRay::world(&g, [-0.475, -0.475], [-0.275, -0.475]));
        assert_eq!(v, vec![(0, 0), (1, 0), (2, 0), (3, 0), (4, 0)]);
    }
}
