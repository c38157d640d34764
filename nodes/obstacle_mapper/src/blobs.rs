//! Obstacle blobs: 8-connected groups of obstacle cells with their footprint.

use bimscan_maps::grid::GridGeometry;
use serde::{Deserialize, Serialize};

/// One obstacle found by the mapper.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Blob {
    /// Cells seen as obstacle (the surfaces the lidar hit), row-major indices.
    pub cells: Vec<usize>,
    /// Cells enclosed by the blob that the lidar cannot see into (filled as obstacle).
    pub filled: Vec<usize>,
    /// Footprint area in m² (seen + enclosed cells).
    pub area_m2: f64,
    /// Centroid `[x, y]` in the map frame.
    pub centroid: [f64; 2],
    /// Axis-aligned bounds `[min_x, min_y, max_x, max_y]` in the map frame.
    pub bounds: [f64; 4],
    /// Convex hull of the cells' corners, counter-clockwise, map frame.
    pub footprint: Vec<[f64; 2]>,
}

/// Groups `is_obstacle` cells into blobs of at least `min_cells` cells, filling enclosed holes.
pub fn extract(g: &GridGeometry, is_obstacle: &[bool], min_cells: usize) -> Vec<Blob> {
    let (w, h) = (g.width, g.height);
    let mut label = vec![u32::MAX; g.len()];
    let mut blobs = Vec::new();
    let mut stack = Vec::new();
    for start in 0..g.len() {
        if !is_obstacle[start] || label[start] != u32::MAX {
            continue;
        }
        let id = blobs.len() as u32;
        let mut cells = Vec::new();
        label[start] = id;
        stack.push(start);
        while let Some(i) = stack.pop() {
            cells.push(i);
            let (c, r) = ((i % w) as isize, (i / w) as isize);
            for dy in -1..=1 {
                for dx in -1..=1 {
                    let (nc, nr) = (c + dx, r + dy);
                    if nc < 0 || nr < 0 || nc >= w as isize || nr >= h as isize {
                        continue;
                    }
                    let j = nr as usize * w + nc as usize;
                    if is_obstacle[j] && label[j] == u32::MAX {
                        label[j] = id;
                        stack.push(j);
                    }
                }
            }
        }
        blobs.push(cells);
    }
    blobs
        .into_iter()
        .enumerate()
        .filter(|(_, cells)| cells.len() >= min_cells)
        .map(|(id, mut cells)| {
            cells.sort_unstable();
            let filled = enclosed(g, &label, id as u32, &cells);
            describe(g, cells, filled)
        })
        .collect()
}

/// Cells inside the blob's bounding box not reachable (4-connected) from outside it.
fn enclosed(g: &GridGeometry, label: &[u32], id: u32, cells: &[usize]) -> Vec<usize> {
    let w = g.width;
    let (mut c0, mut r0, mut c1, mut r1) = (usize::MAX, usize::MAX, 0, 0);
    for &i in cells {
        let (c, r) = (i % w, i / w);
        c0 = c0.min(c);
        r0 = r0.min(r);
        c1 = c1.max(c);
        r1 = r1.max(r);
    }
    // Work in the bbox grown by one cell so the outside is connected around it.
    let bw = c1 - c0 + 3;
    let bh = r1 - r0 + 3;
    let inside = |bc: usize, br: usize| -> bool {
        let (c, r) = (bc as isize + c0 as isize - 1, br as isize + r0 as isize - 1);
        if c < 0 || r < 0 || c as usize >= w || r as usize >= g.height {
            return false;
        }
        label[r as usize * w + c as usize] == id
    };
    let mut outside = vec![false; bw * bh];
    let mut stack = vec![0usize];
    outside[0] = true;
    while let Some(k) = stack.pop() {
        let (bc, br) = (k % bw, k / bw);
        let mut push = |nc: usize, nr: usize| {
            let n = nr * bw + nc;
            if !outside[n] && !inside(nc, nr) {
                outside[n] = true;
                stack.push(n);
            }
        };
        if bc > 0 {
            push(bc - 1, br);
        }
        if bc + 1 < bw {
            push(bc + 1, br);
        }
        if br > 0 {
            push(bc, br - 1);
        }
        if br + 1 < bh {
            push(bc, br + 1);
        }
    }
    let mut holes = Vec::new();
    for br in 1..bh - 1 {
        for bc in 1..bw - 1 {
            if !outside[br * bw + bc] && !inside(bc, br) {
                holes.push((br + r0 - 1) * w + (bc + c0 - 1));
            }
        }
    }
    holes
}

fn describe(g: &GridGeometry, cells: Vec<usize>, filled: Vec<usize>) -> Blob {
    let res = g.resolution;
    let mut sum = [0.0; 2];
    let mut bounds = [
        f64::INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::NEG_INFINITY,
    ];
    let mut corners = Vec::with_capacity(cells.len() * 4);
    for &i in cells.iter().chain(filled.iter()) {
        let [x, y] = g.cell_center(i % g.width, i / g.width);
        sum[0] += x;
        sum[1] += y;
        bounds = [
            bounds[0].min(x - res / 2.0),
            bounds[1].min(y - res / 2.0),
            bounds[2].max(x + res / 2.0),
            bounds[3].max(y + res / 2.0),
        ];
        for (dx, dy) in [(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5)] {
            corners.push([x + dx * res, y + dy * res]);
        }
    }
    let n = (cells.len() + filled.len()) as f64;
    Blob {
        area_m2: n * res * res,
        centroid: [sum[0] / n, sum[1] / n],
        bounds,
        footprint: convex_hull(corners),
        cells,
        filled,
    }
}

/// Andrew's monotone chain; counter-clockwise, no repeated first point.
pub fn convex_hull(mut pts: Vec<[f64; 2]>) -> Vec<[f64; 2]> {
    pts.sort_by(|a, b| a[0].total_cmp(&b[0]).then(a[1].total_cmp(&b[1])));
    pts.dedup();
    if pts.len() < 3 {
        return pts;
    }
    let cross = |o: [f64; 2], a: [f64; 2], b: [f64; 2]| {
        (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])
    };
    let mut hull: Vec<[f64; 2]> = Vec::with_capacity(pts.len() * 2);
    for pass in 0..2 {
        let start = hull.len();
        let iter: Box<dyn Iterator<Item = &[f64; 2]>> = if pass == 0 {
            Box::new(pts.iter())
        } else {
            Box::new(pts.iter().rev())
        };
        for &p in iter {
            while hull.len() >= start + 2
                && cross(hull[hull.len() - 2], hull[hull.len() - 1], p) <= 0.0
            {
                hull.pop();
            }
            hull.push(p);
        }
        hull.pop();
    }
    hull
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ring_is_filled_and_small_blobs_dropped() {
        let g = GridGeometry {
            width: 12,
            height: 12,
            resolution: 0.1,
            origin: [0.0, 0.0],
        };
        let mut occ = vec![false; g.len()];
        // A 5x5 ring at cols/rows 2..=6 and a single stray cell.
        for k in 2..=6 {
            for (c, r) in [(k, 2), (k, 6), (2, k), (6, k)] {
                occ[r * 12 + c] = true;
            }
        }
        occ[10 * 12 + 10] = true;
        let blobs = extract(&g, &occ, 2);
        assert_eq!(blobs.len(), 1);
        let b = &blobs[0];
        assert_eq!(b.cells.len(), 16);
        assert_eq!(b.filled.len(), 9);
        assert!((b.area_m2 - 0.25).abs() < 1e-9);
        assert!((b.centroid[0] - 0.45).abs() < 1e-9 && (b.centroid[1] - 0.45).abs() < 1e-9);
        assert_eq!(b.footprint.len(), 4);
        for (got, want) in b.bounds.iter().zip([0.2, 0.2, 0.7, 0.7]) {
            assert!((got - want).abs() < 1e-9, "{:?}", b.bounds);
        }
    }

    #[test]
    fn hull_of_square_points() {
        let h = convex_hull(vec![
            [0.0, 0.0],
            [1.0, 0.0],
            [1.0, 1.0],
            [0.0, 1.0],
            [0.5, 0.5],
        ]);
        assert_eq!(h, vec![[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]]);
    }
}
