//! The known answers of a simulated room, computed from its specification alone.

use bimscan_maps::cloud::plane::{fit_plane, PlaneFit};
use nalgebra::Point3;

use super::{distance, RoomSpec};

/// Total-least-squares plane of f64 points (given to maps' fit as f32 relative to the
/// first point, which keeps sub-micrometre precision).
fn fit(points: &[Point3<f64>]) -> Option<PlaneFit> {
    let origin = *points.first()?;
    let local: Vec<Point3<f32>> = points
        .iter()
        .map(|p| (p - origin).cast::<f32>().into())
        .collect();
    let mut fit = fit_plane(&local).ok()?;
    fit.plane.d -= fit.plane.normal.dot(&origin.coords);
    fit.centroid += origin.coords;
    Some(fit)
}

/// The best-fit plane of the true as-built surface of wall `i` (bumps included), sampled on
/// a `step` grid over the whole face without its door openings; normal into the room.
pub fn wall_fit(room: &RoomSpec, i: usize, step: f64) -> PlaneFit {
    let n = room.wall_count();
    let (c0, c1) = (
        room.asbuilt_corner(i, false),
        room.asbuilt_corner((i + 1) % n, false),
    );
    let (u0, u1) = (room.u_of(i, &c0), room.u_of(i, &c1));
    let zf = room.floor_z + room.floor_offset;
    let zc = room.floor_z + room.height + room.ceiling_offset;
    let mut pts = Vec::new();
    let mut u = u0 + step / 2.0;
    while u < u1 {
        let mut z = zf + step / 2.0;
        while z < zc {
            if !room.in_door(i, u, z) {
                pts.push(room.true_surface_point(i, u, z));
            }
            z += step;
        }
        u += step;
    }
    let mut fit = fit(&pts).expect("a wall face has area");
    if fit.plane.normal.dot(&room.asbuilt_plane(i).normal) < 0.0 {
        fit.plane = fit.plane.flipped();
    }
    fit
}

/// Length of wall `i` between its as-built floor-level corners.
pub fn wall_length(room: &RoomSpec, i: usize) -> f64 {
    let n = room.wall_count();
    (room.asbuilt_corner((i + 1) % n, false) - room.asbuilt_corner(i, false)).norm()
}

/// As-built clear height (floor and ceiling are level).
pub fn clear_height(room: &RoomSpec) -> f64 {
    room.height + room.ceiling_offset - room.floor_offset
}

/// Signed offset of the true surface's best-fit plane from the design face, evaluated at
/// the wall's mid length and mid height, positive into the room (m).
pub fn wall_offset(room: &RoomSpec, i: usize) -> f64 {
    let fit = wall_fit(room, i, 0.02);
    let n = room.wall_count();
    let (c0, c1) = (
        room.asbuilt_corner(i, false),
        room.asbuilt_corner((i + 1) % n, false),
    );
    let mut mid = Point3::from((c0.coords + c1.coords) / 2.0);
    mid.z = room.floor_z + room.floor_offset + clear_height(room) / 2.0;
    let on_face = mid - fit.plane.normal * distance(&fit.plane, &mid);
    distance(&room.design_plane(i), &on_face)
}

/// The true flatness of wall `i` over the given sample positions (points near the wall,
/// e.g. the cell centres of a measured patch): the true surface at those positions, its
/// best-fit plane, and (max |deviation|, peak-to-valley) in metres.
pub fn patch_flatness(room: &RoomSpec, i: usize, positions: &[Point3<f64>]) -> Option<(f64, f64)> {
    let surface: Vec<Point3<f64>> = positions
        .iter()
        .map(|p| room.true_surface_point(i, room.u_of(i, p), p.z))
        .collect();
    let fit = fit(&surface)?;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for p in &surface {
        let s = distance(&fit.plane, p);
        lo = lo.min(s);
        hi = hi.max(s);
    }
    Some((lo.abs().max(hi.abs()), hi - lo))
}

/// Lean of the true surface's best-fit plane of wall `i` (mm per m, positive = top into the
/// room). A bump above or below mid height leans the best fit too, so this, not the flat
/// face's `tilt_mm_per_m`, is what a scan can measure.
pub fn wall_tilt_mm_per_m(room: &RoomSpec, i: usize) -> f64 {
    let n = wall_fit(room, i, 0.02).plane.normal;
    -n.z / (n.x * n.x + n.y * n.y).sqrt().max(1e-12) * 1000.0
}
