//! Synthetic floors with a known layout, for tests and benchmarks: an `nx` × `ny` grid of
//! rectangular rooms inside an outer wall, interior walls `wall_m` thick, every room joined
//! to its east and north neighbours by a door of `door_m`, and a square pillar in every
//! third room. Outside the building is unknown, as in maps made from a BIM.

use bimscan_maps::grid::{GridGeometry, OccupancyGrid, FREE, OCCUPIED, UNKNOWN};

/// A synthetic floor of `size_m` × `size_m` at `resolution`.
pub fn floor(
    size_m: f64,
    nx: usize,
    ny: usize,
    door_m: f64,
    wall_m: f64,
    resolution: f64,
) -> OccupancyGrid {
    let margin = 1.0;
    let n = ((size_m + 2.0 * margin) / resolution).round() as usize;
    let geometry = GridGeometry {
        width: n,
        height: n,
        resolution,
        origin: [-margin, -margin],
    };
    let mut g = OccupancyGrid::filled(geometry, UNKNOWN);
    let cell = |m: f64| ((m + margin) / resolution).round() as usize;
    let t = ((wall_m / resolution).round() as usize).max(1);
    let (x0, x1) = (cell(0.0), cell(size_m));
    for r in x0..x1 {
        for c in x0..x1 {
            g.set(c, r, FREE);
        }
    }
    let wall_rect = |c0: usize, c1: usize, r0: usize, r1: usize, v: i8, g: &mut OccupancyGrid| {
        for r in r0..r1.min(n) {
            for c in c0..c1.min(n) {
                g.set(c, r, v);
            }
        }
    };
    // Outer walls.
    wall_rect(x0, x1, x0, x0 + t, OCCUPIED, &mut g);
    wall_rect(x0, x1, x1 - t, x1, OCCUPIED, &mut g);
    wall_rect(x0, x0 + t, x0, x1, OCCUPIED, &mut g);
    wall_rect(x1 - t, x1, x0, x1, OCCUPIED, &mut g);
    let (sx, sy) = (size_m / nx as f64, size_m / ny as f64);
    let door = (door_m / resolution).round() as usize;
    for i in 1..nx {
        let c = cell(i as f64 * sx);
        wall_rect(c, c + t, x0, x1, OCCUPIED, &mut g);
    }
    for j in 1..ny {
        let r = cell(j as f64 * sy);
        wall_rect(x0, x1, r, r + t, OCCUPIED, &mut g);
    }
    for i in 0..nx {
        for j in 0..ny {
            // Door to the east neighbour, a quarter up the shared wall.
            if i + 1 < nx {
                let c = cell((i + 1) as f64 * sx);
                let r = cell(j as f64 * sy + 0.25 * sy);
                wall_rect(c, c + t, r, r + door, FREE, &mut g);
            }
            // Door to the north neighbour, a third along.
            if j + 1 < ny {
                let r = cell((j + 1) as f64 * sy);
                let c = cell(i as f64 * sx + 0.33 * sx);
                wall_rect(c, c + door, r, r + t, FREE, &mut g);
            }
            if (i + 2 * j) % 3 == 0 {
                let (cx, cy) = (cell((i as f64 + 0.6) * sx), cell((j as f64 + 0.6) * sy));
                let p = (0.4 / resolution).round() as usize;
                wall_rect(cx, cx + p, cy, cy + p, OCCUPIED, &mut g);
            }
        }
    }
    g
}
