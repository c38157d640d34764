//! Known-answer scenes and their truth: rooms of walls, a pipe plant room, synthetic floors,
//! and the scene of a site (IFC model plus hidden obstacles).

pub mod floors;
pub mod pipes;
pub mod site;
pub mod walls;

use nalgebra::Point3;

/// An axis-aligned box room between `min` and `max` as triangles (floor, ceiling, four walls),
/// for scanner tests.
pub fn box_room(min: [f64; 3], max: [f64; 3]) -> Vec<[Point3<f64>; 3]> {
    let c = |x: usize, y: usize, z: usize| {
        Point3::new(
            [min[0], max[0]][x],
            [min[1], max[1]][y],
            [min[2], max[2]][z],
        )
    };
    let quads = [
        [c(0, 0, 0), c(1, 0, 0), c(1, 1, 0), c(0, 1, 0)],
        [c(0, 0, 1), c(1, 0, 1), c(1, 1, 1), c(0, 1, 1)],
        [c(0, 0, 0), c(1, 0, 0), c(1, 0, 1), c(0, 0, 1)],
        [c(0, 1, 0), c(1, 1, 0), c(1, 1, 1), c(0, 1, 1)],
        [c(0, 0, 0), c(0, 1, 0), c(0, 1, 1), c(0, 0, 1)],
        [c(1, 0, 0), c(1, 1, 0), c(1, 1, 1), c(1, 0, 1)],
    ];
    quads
        .iter()
        .flat_map(|q| [[q[0], q[1], q[2]], [q[0], q[2], q[3]]])
        .collect()
}
