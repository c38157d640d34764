//! Grid primitives the mapper needs: the wall band and ray traversal.

use bimscan_maps::grid::morphology::{dilate, distance_transform, Element, Mask};
use bimscan_maps::grid::raycast::GridRay;
use bimscan_maps::grid::{GridGeometry, OccupancyGrid};
use nalgebra::Matrix3;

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

/// Per cell within `radius_m` of a wall surface (either side), the unit normal of the
/// nearest wall surface pointing into free space; `None` elsewhere. From the gradient of the
/// signed distance (distance to the walls outside them, minus the distance to free space
/// inside them): a return near a wall constrains the pose along this normal only.
pub fn wall_normals(map: &OccupancyGrid, radius_m: f64) -> Vec<Option<[f32; 2]>> {
    let g = map.geometry;
    let occupied = Mask::occupied(map);
    let out = distance_transform(&occupied);
    let inside = distance_transform(&occupied.not());
    let sdf: Vec<f32> = out.iter().zip(&inside).map(|(a, b)| a - b).collect();
    let r = (radius_m / g.resolution) as f32;
    let (w, h) = (g.width, g.height);
    (0..g.len())
        .map(|i| {
            // NaN-safe: an unset distance (no wall at all) is not near one.
            use std::cmp::Ordering::{Equal, Less};
            if !matches!(sdf[i].abs().partial_cmp(&(r + 0.5)), Some(Less | Equal)) {
                return None;
            }
            let (c, row) = (i % w, i / w);
            let at = |c: usize, r: usize| sdf[r * w + c];
            // Central differences, one-sided at the grid edge.
            let gx = at((c + 1).min(w - 1), row) - at(c.saturating_sub(1), row);
            let gy = at(c, (row + 1).min(h - 1)) - at(c, row.saturating_sub(1));
            let n = gx.hypot(gy);
            (n.is_finite() && n > 1e-6).then(|| [gx / n, gy / n])
        })
        .collect()
}

/// How well returns with normals summed into `near = Σ n nᵀ` (and `on`, the same over the
/// returns on the wall band) pin the pose: the smallest eigenvalue of `near` (returns'
/// worth of constraint in the weakest direction) and the smallest ratio `uᵀ on u / uᵀ near u`
/// over directions `u` (the wall-hit ratio of the weakest direction).
pub fn weakest_direction(near: [f64; 3], on: [f64; 3]) -> (f64, f64) {
    let [a, b, c] = near; // [[a, b], [b, c]]
    let tr = a + c;
    let det = a * c - b * b;
    let lambda_min = 0.5 * (tr - (tr * tr - 4.0 * det).max(0.0).sqrt());
    if det.is_nan() || det <= 1e-9 {
        return (lambda_min.max(0.0), 0.0);
    }
    // det(on - μ near) = 0: det(near) μ² - t μ + det(on) = 0.
    let [p, q, r] = on;
    let t = p * c + r * a - 2.0 * q * b;
    let det_on = p * r - q * q;
    let disc = (t * t - 4.0 * det * det_on).max(0.0).sqrt();
    let mu_min = (t - disc) / (2.0 * det);
    (lambda_min, mu_min.clamp(0.0, 1.0))
}

/// The smallest ratio `uᵀ on u / uᵀ near u` over pose directions `u` (x, y, heading) for
/// `near = Σ J Jᵀ` over returns near walls and `on` over those on the band, with
/// `J = [nx, ny, lever × n]` how a pose change moves a return across its wall. Invariant to
/// the units of the heading. 0 when `near` is singular (some direction is not seen at all).
pub fn weakest_pose_direction(near: &Matrix3<f64>, on: &Matrix3<f64>) -> f64 {
    let Some(chol) = near.cholesky() else {
        return 0.0;
    };
    let l_inv = match chol.l().try_inverse() {
        Some(m) => m,
        None => return 0.0,
    };
    let m = l_inv * on * l_inv.transpose();
    let m = 0.5 * (m + m.transpose());
    m.symmetric_eigenvalues().min().clamp(0.0, 1.0)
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
    fn normals_point_into_free_space_and_weak_directions_are_found() {
        let mut m = OccupancyGrid::filled(geom(20, 20), FREE);
        for r in 0..20 {
            for c in 10..13 {
                m.set(c, r, OCCUPIED);
            }
        }
        let n = wall_normals(&m, 0.2);
        // Left of the wall the normal points to -x, right of it to +x, far away: none.
        let left = n[5 * 20 + 8].unwrap();
        assert!(
            (left[0] + 1.0).abs() < 1e-6 && left[1].abs() < 1e-6,
            "{left:?}"
        );
        let right = n[5 * 20 + 14].unwrap();
        assert!((right[0] - 1.0).abs() < 1e-6, "{right:?}");
        assert!(n[5 * 20 + 2].is_none());
        // 100 returns on walls facing x, 40 facing y: the y direction is the weakest.
        let near = [100.0, 0.0, 40.0];
        let (l, mu) = weakest_direction(near, near);
        assert!((l - 40.0).abs() < 1e-9 && (mu - 1.0).abs() < 1e-9);
        // A shift along y takes the y-facing returns off the band: that direction's ratio
        // drops to 10 %, while the overall ratio is still (90 + 4) / 140 = 67 %.
        let (_, mu) = weakest_direction(near, [90.0, 0.0, 4.0]);
        assert!((mu - 0.1).abs() < 1e-9, "{mu}");
        // With the heading: walls facing x at lever 0..2 m and y at lever 1 m; a turn moves
        // the far returns off the band, which the translations alone do not see.
        let mut near3 = Matrix3::zeros();
        let mut on3 = Matrix3::zeros();
        for k in 0..40 {
            let lever = k as f64 * 0.05;
            for (j, far_off) in [
                (nalgebra::Vector3::new(1.0, 0.0, lever), lever > 1.0),
                (nalgebra::Vector3::new(0.0, 1.0, -1.0), false),
            ] {
                near3 += j * j.transpose();
                if !far_off {
                    on3 += j * j.transpose();
                }
            }
        }
        assert!((weakest_pose_direction(&near3, &near3) - 1.0).abs() < 1e-9);
        let mu = weakest_pose_direction(&near3, &on3);
        assert!(mu < 0.3, "{mu}");
        assert_eq!(weakest_pose_direction(&Matrix3::zeros(), &on3), 0.0);
        // Only one wall direction: no constraint across it.
        let (l, mu) = weakest_direction([100.0, 0.0, 0.0], [100.0, 0.0, 0.0]);
        assert!(l.abs() < 1e-9 && mu == 0.0);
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
