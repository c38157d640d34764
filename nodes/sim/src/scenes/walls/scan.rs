//! The as-built room as scanner surfaces: wall faces (with bumps), door reveals, floor,
//! ceiling and furniture (so occlusion is real), scanned by [`crate::scanner`] on a regular
//! grid with Gaussian range noise.

use std::sync::Arc;

use bimscan_maps::cloud::plane::Plane;
use bimscan_maps::cloud::PointCloud;
use nalgebra::{Isometry3, Point3, Vector3};

use super::{distance, RoomSpec};
use crate::scanner::{self, BoxShape, Frame, NoiseModel, Pattern, RayHit, Scanner, Surface};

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

/// The as-built face of wall `i`: its flat plane plus bumps, between its as-built corners,
/// without its door openings; seen from the room side only.
struct WallFace {
    room: Arc<RoomSpec>,
    index: usize,
    plane: Plane,
    t: Vector3<f64>,
    a: Vector3<f64>,
    u_left: [f64; 2],
    u_right: [f64; 2],
    zf: f64,
    zc: f64,
}

impl WallFace {
    fn new(room: &Arc<RoomSpec>, i: usize) -> Self {
        let n = room.wall_count();
        let (a, _) = room.design_edge(i);
        let (t, _) = room.wall_axes(i);
        let u = |p: Point3<f64>| room.u_of(i, &p);
        Self {
            room: Arc::clone(room),
            index: i,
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
            zf: room.floor_z + room.floor_offset,
            zc: room.floor_z + room.height + room.ceiling_offset,
        }
    }
}

impl Surface for WallFace {
    fn cast(&self, o: &Point3<f64>, dir: &Vector3<f64>, _max_range: f64) -> Option<RayHit> {
        let denom = self.plane.normal.dot(dir);
        if denom > -1e-9 {
            return None; // only the room side of a face is seen
        }
        let mut t = -distance(&self.plane, o) / denom;
        if t <= 0.0 {
            return None;
        }
        let p = o + dir * t;
        if p.z < self.zf || p.z > self.zc {
            return None;
        }
        let f = (p.z - self.zf) / (self.zc - self.zf);
        let u = self.t.dot(&(p.coords - self.a));
        let ul = self.u_left[0] + f * (self.u_left[1] - self.u_left[0]);
        let ur = self.u_right[0] + f * (self.u_right[1] - self.u_right[0]);
        if u < ul || u > ur || self.room.in_door(self.index, u, p.z) {
            return None;
        }
        // The bumped surface n·x + d = b(u, z): a few fixed-point steps (bumps are smooth).
        for _ in 0..3 {
            let q = o + dir * t;
            let b = self
                .room
                .bump_at(self.index, self.t.dot(&(q.coords - self.a)), q.z);
            t = (b - distance(&self.plane, o)) / denom;
        }
        Some(RayHit {
            range: t,
            normal: self.plane.normal,
        })
    }
}

/// A level floor or ceiling over the as-built corner polygon.
struct Level {
    z: f64,
    polygon: Vec<[f64; 2]>,
}

impl Surface for Level {
    fn cast(&self, o: &Point3<f64>, dir: &Vector3<f64>, _max_range: f64) -> Option<RayHit> {
        if dir.z.abs() <= 1e-12 {
            return None;
        }
        let t = (self.z - o.z) / dir.z;
        if t <= 0.0 {
            return None;
        }
        let p = o + dir * t;
        point_in_polygon(&self.polygon, p.x, p.y).then_some(RayHit {
            range: t,
            normal: Vector3::z(),
        })
    }
}

/// The jambs and heads of every door opening, through the wall's thickness.
struct Reveals {
    room: Arc<RoomSpec>,
    walls: Vec<WallFace>,
}

impl Surface for Reveals {
    fn cast(&self, o: &Point3<f64>, dir: &Vector3<f64>, _max_range: f64) -> Option<RayHit> {
        let mut best: Option<RayHit> = None;
        let mut keep = |t: f64, normal: Vector3<f64>| {
            if best.is_none_or(|b| t < b.range) {
                best = Some(RayHit { range: t, normal });
            }
        };
        let thickness = self.room.wall_thickness;
        for door in &self.room.doors {
            let w = &self.walls[door.wall];
            let in_depth = |p: &Point3<f64>| {
                let s = distance(&w.plane, p);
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
                if in_depth(&p) && p.z > w.zf && p.z < w.zf + door.height {
                    keep(t, w.t);
                }
            }
            // Head: z = floor + height.
            if dir.z.abs() > 1e-12 {
                let t = (w.zf + door.height - o.z) / dir.z;
                if t > 0.0 {
                    let p = o + dir * t;
                    let u = w.t.dot(&(p.coords - w.a));
                    if in_depth(&p) && u > door.u && u < door.u + door.width {
                        keep(t, Vector3::z());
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

/// The as-built room as a scanner scene: wall `i` carries label `i`, the rest the `LABEL_*`
/// constants.
pub fn scene(room: &RoomSpec) -> scanner::Scene {
    let room = Arc::new(room.clone());
    let n = room.wall_count();
    let mut scene = scanner::Scene::new();
    for i in 0..n {
        scene.push(WallFace::new(&room, i), i as u32);
    }
    let polygon = |ceiling: bool| {
        (0..n)
            .map(|i| {
                let c = room.asbuilt_corner(i, ceiling);
                [c.x, c.y]
            })
            .collect()
    };
    scene.push(
        Level {
            z: room.floor_z + room.floor_offset,
            polygon: polygon(false),
        },
        LABEL_FLOOR,
    );
    scene.push(
        Level {
            z: room.floor_z + room.height + room.ceiling_offset,
            polygon: polygon(true),
        },
        LABEL_CEILING,
    );
    scene.push(
        Reveals {
            room: Arc::clone(&room),
            walls: (0..n).map(|i| WallFace::new(&room, i)).collect(),
        },
        LABEL_REVEAL,
    );
    for b in &room.clutter {
        scene.push(BoxShape::aabb(b.min, b.max), LABEL_CLUTTER);
    }
    scene
}

/// Scans `room` from every station of `spec`. Deterministic for a given seed.
pub fn scan(room: &RoomSpec, spec: &super::ScanSpec) -> SimulatedScan {
    let step = spec.step_deg.to_radians();
    let elevation_min = spec.min_elevation_deg.to_radians();
    let scanner = Scanner {
        pattern: Pattern::Grid {
            columns: (std::f64::consts::TAU / step).round().max(1.0) as usize,
            rows: ((std::f64::consts::FRAC_PI_2 - elevation_min) / step).floor() as usize + 1,
            step,
            elevation_min,
        },
        noise: NoiseModel::constant(spec.noise_sigma.max(0.0)),
        range_min: 0.0,
        range_max: f64::INFINITY,
        frame: Frame::Scene,
        intensity: false,
        line_stride: 0x9E37_79B9,
    };
    let stations: Vec<Isometry3<f64>> = spec
        .stations
        .iter()
        .map(|c| Isometry3::translation(c[0], c[1], c[2]))
        .collect();
    let scan = scanner
        .scan(&scene(room), &stations, spec.seed, None)
        .expect("a scan without a cancel flag and with finite noise completes");
    SimulatedScan {
        cloud: PointCloud::from_points(scan.points),
        labels: scan.labels,
        stations: scan.stations,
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
    use crate::scenes::walls::{rectangular_room, ScanSpec};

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
                let expected = distance(&room.asbuilt_plane(i), &p);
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
