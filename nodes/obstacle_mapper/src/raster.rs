//! Grid primitives the mapper needs: the wall band and ray traversal.

use bimscan_maps::grid::morphology::{dilate, Element, Mask};
use bimscan_maps::grid::raycast::GridRay;
use bimscan_maps::grid::{GridGeometry, OccupancyGrid};

/// Cells within `radius_m` (Euclidean, cell centres) of an occupied map cell, occupied cells
/// included: the paper's "corrosion" of the map, where returns count as wall hits.
pub fn wall_band(map: &OccupancyGrid, radius_m: f64) -> Vec<bool> {
    dilate(
        &Mask::occupied(map),
        Element::disc_m(radius_m, map.geometry.resolution),
    )
    .data
}

/// Cells within `radius_m` of the wall surface: the dilated walls minus wall cells deeper
/// than `radius_m` inside a wall. A lidar return cannot come from inside a wall, so a return
/// that lands there means the scan is misplaced, not that it hit a wall.
pub fn wall_surface_band(map: &OccupancyGrid, radius_m: f64) -> Vec<bool> {
    let occupied = Mask::occupied(map);
    let element = Element::disc_m(radius_m, map.geometry.resolution);
    let near_wall = dilate(&occupied, element);
    let near_open = dilate(&occupied.not(), element);
    near_wall
        .data
        .iter()
        .zip(&near_open.data)
        .map(|(&a, &b)| a && b)
        .collect()
}

/// Visits the cells a segment from `(x0, y0)` to `(x1, y1)` (world metres) crosses, in order,
/// from the start cell up to but excluding the end cell. Calls `visit` with the cell index;
/// stops early when it returns `false` or the ray leaves the grid.
pub fn traverse(
    g: &GridGeometry,
    x0: f64,
    y0: f64,
    x1: f64,
    y1: f64,
    mut visit: impl FnMut(usize) -> bool,
) {
    let end = g.cell_of(x1, y1);
    for cell in GridRay::world(g, [x0, y0], [x1, y1]) {
        if Some((cell.col, cell.row)) == end || !visit(cell.row * g.width + cell.col) {
            return;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bimscan_maps::grid::{FREE, OCCUPIED};

    fn geom(w: usize, h: usize) -> GridGeometry {
        GridGeometry {
            width: w,
            height: h,
            resolution: 0.1,
            origin: [0.0, 0.0],
        }
    }

    #[test]
    fn band_covers_radius_around_walls() {
        let mut m = OccupancyGrid::filled(geom(20, 20), FREE);
        for r in 0..20 {
            m.set(10, r, OCCUPIED);
        }
        let band = wall_band(&m, 0.2);
        let row = 5 * 20;
        let marked: Vec<usize> = (0..20).filter(|&c| band[row + c]).collect();
        assert_eq!(marked, vec![8, 9, 10, 11, 12]);
        assert!(wall_band(&m, 0.0)[row + 10] && !wall_band(&m, 0.0)[row + 9]);
        // A 5-cell-thick wall: its core is not surface.
        for r in 0..20 {
            for c in 10..15 {
                m.set(c, r, OCCUPIED);
            }
        }
        let surface = wall_surface_band(&m, 0.1);
        let marked: Vec<usize> = (0..20).filter(|&c| surface[row + c]).collect();
        assert_eq!(marked, vec![9, 10, 14, 15]);
    }

    #[test]
    fn traversal_visits_cells_in_order_excluding_end() {
        let g = geom(10, 10);
        let mut cells = vec![];
        traverse(&g, 0.05, 0.05, 0.55, 0.05, |i| {
            cells.push(i);
            true
        });
        assert_eq!(cells, vec![0, 1, 2, 3, 4]);
        let mut diag = vec![];
        traverse(&g, 0.05, 0.05, 0.36, 0.26, |i| {
            diag.push((i % 10, i / 10));
            true
        });
        // 4-connected staircase from (0,0) towards (3,2).
        assert_eq!(diag.first(), Some(&(0, 0)));
        for w in diag.windows(2) {
            let d = (w[0].0 as isize - w[1].0 as isize).abs()
                + (w[0].1 as isize - w[1].1 as isize).abs();
            assert_eq!(d, 1);
        }
        assert!(!diag.contains(&(3, 2)));
        // A ray leaving the grid stops at the edge.
        let mut n = 0;
        traverse(&g, 0.55, 0.55, 5.0, 0.55, |_| {
            n += 1;
            true
        });
        assert_eq!(n, 5);
    }
}
