//! A terrestrial laser scanner in the as-built room: spherical ray pattern from each
//! station, nearest hit among wall faces (with bumps), door reveals, floor, ceiling and
//! furniture (so occlusion is real), Gaussian range noise.

use bimscan_maps::cloud::PointCloud;
use nalgebra::{Point3, Vector3};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;

use super::RoomSpec;
use crate::plane::Plane;

/// Label of a floor return.
pub const LABEL_FLOOR: u32 = 1000;
/// Label of a ceiling return.
pub const LABEL_CEILING: u32 = 1001;
/// Label of a door-reveal (jamb or head) return.
pub const LABEL_REVEAL: u32 = 1002;
/// Label of a furniture return.
pub const LABEL_CLUTTER: u32 = 1003;

/// A simulated scan: the cloud (map frame) and, per point, what it hit (wall index or one of
/// the `LABEL_*` constants) and which station saw it.
#[derive(Debug, Clone)]
pub struct SimulatedScan {
    /// Points in the map frame.
    pub cloud: PointCloud,
    /// Surface hit per point.
    pub labels: Vec<u32>,
    /// Station index per point.
    pub stations: Vec<u8>,
}

struct WallFace {
    plane: Plane,
    t: Vector3<f64>,
    a: Vector3<f64>,
    u_left: [f64; 2],
    u_right: [f64; 2],
}

/// Precomputed as-built geometry the rays are cast against.
struct Scene<'a> {
    room: &'a RoomSpec,
    walls: Vec<WallFace>,
    zf: f64,
    zc: f64,
    floor_polygon: Vec<[f64; 2]>,
    ceiling_polygon: Vec<[f64; 2]>,
}

impl<'a> Scene<'a> {
    fn new(room: &'a RoomSpec) -> Self {
        let n = room.wall_count();
        let zf = room.floor_z + room.floor_offset;
        let zc = room.floor_z + room.height + room.ceiling_offset;
        let walls = (0..n)
            .map(|i| {
                let (a, _) = room.design_edge(i);
                let (t, _) = room.wall_axes(i);
                let u = |p: Point3<f64>| room.u_of(i, &p);
                WallFace {
                    plane: room.asbuilt_plane(i),
                    t,
                    a: Vector3::new(a[0], a[1], 0.0),
                    u_left: [
                        u(room.asbuilt_corner(i, false)),
                        u(room.asbuilt_corner(i, true)),
                    ],
                    u_right: [
                        u(room.asbuilt_corner((i + 1) % n, false)),
                        u(room.asbuilt_corner((i + 1) % n, true)),
                    ],
                }
            })
            .collect();
        let polygon = |ceiling: bool| {
            (0..n)
                .map(|i| {
                    let c = room.asbuilt_corner(i, ceiling);
                    [c.x, c.y]
                })
                .collect()
        };
        Self {
            room,
            walls,
            zf,
            zc,
            floor_polygon: polygon(false),
            ceiling_polygon: polygon(true),
        }
    }

    /// Nearest hit along the ray: distance and label.
    fn cast(&self, o: &Point3<f64>, dir: &Vector3<f64>) -> Option<(f64, u32)> {
        let mut best = (f64::INFINITY, u32::MAX);
        for (i, w) in self.walls.iter().enumerate() {
            if let Some(t) = self.hit_wall(i, w, o, dir) {
                if t < best.0 {
                    best = (t, i as u32);
                }
            }
        }
        for (z, polygon, label) in [
            (self.zf, &self.floor_polygon, LABEL_FLOOR),
            (self.zc, &self.ceiling_polygon, LABEL_CEILING),
        ] {
            if dir.z.abs() > 1e-12 {
                let t = (z - o.z) / dir.z;
                if t > 0.0 && t < best.0 {
                    let p = o + dir * t;
                    if point_in_polygon(polygon, p.x, p.y) {
                        best = (t, label);
                    }
                }
            }
        }
        if let Some(t) = self.hit_reveals(o, dir) {
            if t < best.0 {
                best = (t, LABEL_REVEAL);
            }
        }
        for b in &self.room.clutter {
            if let Some(t) = ray_box(o, dir, b.min, b.max) {
                if t < best.0 {
                    best = (t, LABEL_CLUTTER);
                }
            }
        }
        best.0.is_finite().then_some(best)
    }

    fn hit_wall(&self, i: usize, w: &WallFace, o: &Point3<f64>, dir: &Vector3<f64>) -> Option<f64> {
        let denom = w.plane.normal.dot(dir);
        if denom > -1e-9 {
            return None; // only the room side of a face is seen
        }
        let mut t = -w.plane.signed_distance(o) / denom;
        if t <= 0.0 {
            return None;
        }
        let p = o + dir * t;
        if p.z < self.zf || p.z > self.zc {
            return None;
        }
        let f = (p.z - self.zf) / (self.zc - self.zf);
        let u = w.t.dot(&(p.coords - w.a));
        let ul = w.u_left[0] + f * (w.u_left[1] - w.u_left[0]);
        let ur = w.u_right[0] + f * (w.u_right[1] - w.u_right[0]);
        if u < ul || u > ur || self.room.in_door(i, u, p.z) {
            return None;
        }
        // The bumped surface n·x + d = b(u, z): a few fixed-point steps (bumps are smooth).
        for _ in 0..3 {
            let q = o + dir * t;
            let b = self.room.bump_at(i, w.t.dot(&(q.coords - w.a)), q.z);
            t = (b - w.plane.signed_distance(o)) / denom;
        }
        Some(t)
    }

    fn hit_reveals(&self, o: &Point3<f64>, dir: &Vector3<f64>) -> Option<f64> {
        let mut best: Option<f64> = None;
        let thickness = self.room.wall_thickness;
        for door in &self.room.doors {
            let w = &self.walls[door.wall];
            let in_depth = |p: &Point3<f64>| {
                let s = w.plane.signed_distance(p);
                (-thickness..=0.0).contains(&s)
            };
            // Jambs: planes t·(x - a) = u.
            for u in [door.u, door.u + door.width] {
                let denom = w.t.dot(dir);
                if denom.abs() < 1e-12 {
                    continue;
                }
                let t = (u - w.t.dot(&(o.coords - w.a))) / denom;
                if t <= 0.0 {
                    continue;
                }
                let p = o + dir * t;
                if in_depth(&p) && p.z > self.zf && p.z < self.zf + door.height {
                    best = Some(best.map_or(t, |b: f64| b.min(t)));
                }
            }
            // Head: z = floor + height.
            if dir.z.abs() > 1e-12 {
                let t = (self.zf + door.height - o.z) / dir.z;
                if t > 0.0 {
                    let p = o + dir * t;
                    let u = w.t.dot(&(p.coords - w.a));
                    if in_depth(&p) && u > door.u && u < door.u + door.width {
                        best = Some(best.map_or(t, |b: f64| b.min(t)));
                    }
                }
            }
        }
        best
    }
}

fn point_in_polygon(poly: &[[f64; 2]], x: f64, y: f64) -> bool {
    let mut inside = false;
    let mut j = poly.len() - 1;
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[j]);
        if (a[1] > y) != (b[1] > y) && x < (b[0] - a[0]) * (y - a[1]) / (b[1] - a[1]) + a[0] {
            inside = !inside;
        }
        j = i;
    }
    inside
}

fn ray_box(o: &Point3<f64>, dir: &Vector3<f64>, min: [f64; 3], max: [f64; 3]) -> Option<f64> {
    let (mut t0, mut t1) = (0.0f64, f64::INFINITY);
    for k in 0..3 {
        if dir[k].abs() < 1e-15 {
            if o[k] < min[k] || o[k] > max[k] {
                return None;
            }
            continue;
        }
        let (a, b) = ((min[k] - o[k]) / dir[k], (max[k] - o[k]) / dir[k]);
        let (lo, hi) = if a < b { (a, b) } else { (b, a) };
        t0 = t0.max(lo);
        t1 = t1.min(hi);
        if t0 > t1 {
            return None;
        }
    }
    (t0 > 0.0).then_some(t0)
}

/// Scans `room` from every station of `spec`. Deterministic for a given seed.
pub fn scan(room: &RoomSpec, spec: &super::ScanSpec) -> SimulatedScan {
    let scene = Scene::new(room);
    let step = spec.step_deg.to_radians();
    let columns = (std::f64::consts::TAU / step).round().max(1.0) as usize;
    let min_el = spec.min_elevation_deg.to_radians();
    let rows = ((std::f64::consts::FRAC_PI_2 - min_el) / step).floor() as usize + 1;
    let noise = Normal::new(0.0, spec.noise_sigma.max(0.0)).expect("finite sigma");
    let jobs: Vec<(usize, usize)> = (0..spec.stations.len())
        .flat_map(|s| (0..columns).map(move |c| (s, c)))
        .collect();
    let parts: Vec<Vec<([f32; 3], u32, u8)>> = jobs
        .par_iter()
        .map(|&(s, c)| {
            let mut rng = ChaCha8Rng::seed_from_u64(
                spec.seed ^ ((s as u64) << 40) ^ (c as u64).wrapping_mul(0x9E37_79B9),
            );
            let o = Point3::from(spec.stations[s]);
            let az = c as f64 * step;
            let mut out = Vec::with_capacity(rows);
            for r in 0..rows {
                let el = min_el + r as f64 * step;
                let dir = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
                if let Some((t, label)) = scene.cast(&o, &dir) {
                    let range = t + noise.sample(&mut rng);
                    let p = o + dir * range;
                    out.push(([p.x as f32, p.y as f32, p.z as f32], label, s as u8));
                }
            }
            out
        })
        .collect();
    let total = parts.iter().map(Vec::len).sum();
    let mut points = Vec::with_capacity(total);
    let mut labels = Vec::with_capacity(total);
    let mut stations = Vec::with_capacity(total);
    for part in parts {
        for (p, l, s) in part {
            points.push(Point3::from(p));
            labels.push(l);
            stations.push(s);
        }
    }
    SimulatedScan {
        cloud: PointCloud::from_points(points),
        labels,
        stations,
    }
}

/// The angular step that gives close to `points` returns of `room` from `stations`: a
/// coarse pilot scan measures how many rays hit (open doors and the tripod cone lose some,
/// several stations overlap), and the count scales with 1/step².
pub fn step_for_count(room: &RoomSpec, stations: &[[f64; 3]], points: usize) -> f64 {
    let guess = super::ScanSpec::step_for_points(stations.len(), -60.0, points);
    let pilot_points = points.min(200_000);
    let pilot_step = super::ScanSpec::step_for_points(stations.len(), -60.0, pilot_points);
    let pilot = scan(room, &super::ScanSpec::new(stations.to_vec(), pilot_step));
    if pilot.cloud.is_empty() {
        return guess;
    }
    pilot_step * (pilot.cloud.len() as f64 / points as f64).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::{rectangular_room, ScanSpec};

    #[test]
    fn rays_hit_the_bumped_surface_and_nothing_leaks_through_walls() {
        let room = rectangular_room();
        let spec = ScanSpec {
            noise_sigma: 0.0,
            ..ScanSpec::new(vec![[2.5, 2.0, 1.5]], 1.0)
        };
        let s = scan(&room, &spec);
        assert!(s.cloud.len() > 10_000);
        let mut walls_seen = [0usize; 4];
        for (p, &l) in s.cloud.points.iter().zip(&s.labels) {
            let p = p.cast::<f64>();
            if l < 4 {
                let i = l as usize;
                walls_seen[i] += 1;
                let u = room.u_of(i, &p);
                let expected = room.asbuilt_plane(i).signed_distance(&p);
                let bump = room.bump_at(i, u, p.z);
                assert!(
                    (expected - bump).abs() < 2e-5,
                    "wall {i}: {expected} vs {bump}"
                );
            }
            // Nothing lies outside the outer wall faces except through the door.
            if l != LABEL_REVEAL {
                assert!(
                    p.x > -0.05 && p.x < 5.05 && p.y > -0.05 && p.y < 4.05,
                    "{p}"
                );
            }
        }
        assert!(walls_seen.iter().all(|&c| c > 1000), "{walls_seen:?}");
        assert!(s.labels.contains(&LABEL_REVEAL));
        assert!(s.labels.contains(&LABEL_CLUTTER));
    }
}
