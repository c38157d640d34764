//! A terrestrial-scanner simulator for known-answer scenes.
//!
//! Rays are cast from scanner stations on a regular azimuth/elevation grid (a FARO-style
//! spherical scan) against pipes (finite cylinders), elbows (torus sections), and boxes (walls,
//! slabs, beams, cable trays, via parry3d). The first hit along each ray is kept, so occlusion
//! is real: a pipe behind another or behind a wall is only partly seen. Range noise is Gaussian
//! along the ray. Every point carries the id of the object it hit, so the truth is exact.

use crate::model::Cylinder;
use nalgebra::{Isometry3, Point3, Unit, Vector3};
use parry3d::query::{Ray, RayCast};
use parry3d::shape::Cuboid;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

/// A straight pipe of the truth.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TruePipe {
    /// Axis start.
    pub start: [f64; 3],
    /// Axis end.
    pub end: [f64; 3],
    /// Outside radius.
    pub radius: f64,
}

/// An elbow of the truth: a torus section joining two straight pipes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TrueElbow {
    /// Indices of the two pipes in [`Scene::pipes`].
    pub pipes: [usize; 2],
    /// Intersection of the two pipe axes.
    pub corner: [f64; 3],
    /// Deflection angle (degrees).
    pub angle_deg: f64,
    /// Tube outside radius.
    pub radius: f64,
    /// Centre-line bend radius.
    pub bend_radius: f64,
    /// Bend centre.
    pub center: [f64; 3],
    /// Unit vector from the centre to the start of the arc.
    pub u: [f64; 3],
    /// Unit vector in the bend plane, perpendicular to `u`, towards the end of the arc.
    pub v: [f64; 3],
}

/// An oriented box obstacle (wall, slab, beam, cable tray).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Obstacle {
    /// What it is, for reports.
    pub kind: String,
    /// Box centre.
    pub center: [f64; 3],
    /// Half extents along the box axes.
    pub half_extents: [f64; 3],
    /// Rotation about z (radians).
    pub yaw: f64,
}

/// The known-answer scene.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
pub struct Scene {
    /// Straight pipes.
    pub pipes: Vec<TruePipe>,
    /// Elbows.
    pub elbows: Vec<TrueElbow>,
    /// Boxes.
    pub obstacles: Vec<Obstacle>,
}

/// What each simulated point hit.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum Hit {
    /// Straight pipe index.
    Pipe(usize),
    /// Elbow index.
    Elbow(usize),
    /// Obstacle index.
    Obstacle(usize),
}

/// Scanner settings.
#[derive(Debug, Clone, PartialEq)]
pub struct ScanSettings {
    /// Station positions (scanner centre).
    pub stations: Vec<[f64; 3]>,
    /// Angular step (radians) in azimuth and elevation.
    pub angular_step: f64,
    /// Lowest elevation (radians), e.g. -60° for a FARO Focus.
    pub min_elevation: f64,
    /// Highest elevation (radians).
    pub max_elevation: f64,
    /// Maximum range (m).
    pub max_range: f64,
    /// Range noise standard deviation (m).
    pub sigma: f64,
    /// Noise seed.
    pub seed: u64,
}

impl Default for ScanSettings {
    fn default() -> Self {
        Self {
            stations: vec![[0.0, 0.0, 1.5]],
            angular_step: 0.002,
            min_elevation: -60f64.to_radians(),
            max_elevation: 90f64.to_radians(),
            max_range: 30.0,
            sigma: 0.002,
            seed: 1,
        }
    }
}

/// A simulated scan.
#[derive(Debug, Clone, Default)]
pub struct Scan {
    /// Measured points.
    pub points: Vec<Point3<f32>>,
    /// What each point hit.
    pub hits: Vec<Hit>,
}

impl TruePipe {
    fn cylinder(&self) -> (Cylinder, f64) {
        let s = Point3::from(self.start);
        let d = Point3::from(self.end) - s;
        let len = d.norm();
        (
            Cylinder {
                point: s,
                axis: Unit::new_normalize(d),
                radius: self.radius,
            },
            len,
        )
    }
}

/// First intersection of a ray with the outer surface of a finite open cylinder.
fn ray_pipe(o: &Point3<f64>, dir: &Vector3<f64>, pipe: &TruePipe) -> Option<f64> {
    let (c, len) = pipe.cylinder();
    let a = c.axis.into_inner();
    let oc = o - c.point;
    let dp = dir - a * dir.dot(&a);
    let op = oc - a * oc.dot(&a);
    let qa = dp.dot(&dp);
    if qa < 1e-14 {
        return None;
    }
    let qb = 2.0 * dp.dot(&op);
    let qc = op.dot(&op) - c.radius * c.radius;
    let disc = qb * qb - 4.0 * qa * qc;
    if disc < 0.0 {
        return None;
    }
    let t = (-qb - disc.sqrt()) / (2.0 * qa);
    if t <= 1e-6 {
        return None;
    }
    let axial = (oc + dir * t).dot(&a);
    (0.0..=len).contains(&axial).then_some(t)
}

impl TrueElbow {
    fn arc_angle(&self) -> f64 {
        self.angle_deg.to_radians()
    }
    /// Signed distance from `p` to the elbow surface (tube around the arc).
    fn sdf(&self, p: &Point3<f64>) -> f64 {
        let c = Point3::from(self.center);
        let (u, v) = (Vector3::from(self.u), Vector3::from(self.v));
        let q = p - c;
        let phi = q.dot(&v).atan2(q.dot(&u));
        let phi = phi.clamp(0.0, self.arc_angle());
        let on_arc = c + (u * phi.cos() + v * phi.sin()) * self.bend_radius;
        (p - on_arc).norm() - self.radius
    }
    fn ray(&self, o: &Point3<f64>, dir: &Vector3<f64>, max_range: f64) -> Option<f64> {
        // Bounding sphere, then sphere tracing on the exact distance function.
        let c = Point3::from(self.center);
        let bound = self.bend_radius + self.radius + 1e-3;
        let oc = o - c;
        let b = oc.dot(dir);
        let disc = b * b - (oc.dot(&oc) - bound * bound);
        if disc < 0.0 {
            return None;
        }
        let (t0, t1) = (-b - disc.sqrt(), -b + disc.sqrt());
        if t1 < 0.0 {
            return None;
        }
        let mut t = t0.max(0.0);
        for _ in 0..400 {
            let d = self.sdf(&(o + dir * t));
            if d < 2e-6 {
                return (t < max_range).then_some(t);
            }
            t += d;
            if t > t1 {
                return None;
            }
        }
        None
    }
}

impl Obstacle {
    fn shape(&self) -> (Isometry3<f32>, Cuboid) {
        let c = self.center;
        let iso = Isometry3::new(
            Vector3::new(c[0] as f32, c[1] as f32, c[2] as f32),
            Vector3::z() * self.yaw as f32,
        );
        let h = self.half_extents;
        (
            iso,
            Cuboid::new(Vector3::new(h[0] as f32, h[1] as f32, h[2] as f32)),
        )
    }
}

impl Scene {
    /// Adds a route: a polyline of axis corners with one radius, straight pipes between the
    /// bends and a torus elbow of centre-line radius `bend_radius` at each inner corner.
    /// Returns the indices of the new pipes.
    pub fn add_route(&mut self, corners: &[[f64; 3]], radius: f64, bend_radius: f64) -> Vec<usize> {
        let pts: Vec<Point3<f64>> = corners.iter().map(|c| Point3::from(*c)).collect();
        let mut starts = vec![pts[0]];
        let mut ends = Vec::new();
        let mut elbow_geo = Vec::new();
        for k in 1..pts.len() - 1 {
            let d1 = (pts[k] - pts[k - 1]).normalize();
            let d2 = (pts[k + 1] - pts[k]).normalize();
            let theta = d1.dot(&d2).clamp(-1.0, 1.0).acos();
            let tangent = bend_radius * (theta / 2.0).tan();
            let t1 = pts[k] - d1 * tangent;
            let t2 = pts[k] + d2 * tangent;
            let inward = (d2 - d1 * d2.dot(&d1)).normalize();
            let center = t1 + inward * bend_radius;
            let u = (t1 - center).normalize();
            let v = d1; // at the arc start the tangent is d1
            ends.push(t1);
            starts.push(t2);
            elbow_geo.push((pts[k], theta.to_degrees(), center, u, v));
        }
        ends.push(*pts.last().unwrap());
        let first = self.pipes.len();
        for (s, e) in starts.iter().zip(&ends) {
            self.pipes.push(TruePipe {
                start: s.coords.into(),
                end: e.coords.into(),
                radius,
            });
        }
        for (k, (corner, angle, center, u, v)) in elbow_geo.into_iter().enumerate() {
            self.elbows.push(TrueElbow {
                pipes: [first + k, first + k + 1],
                corner: corner.coords.into(),
                angle_deg: angle,
                radius,
                bend_radius,
                center: center.coords.into(),
                u: u.into(),
                v: v.into(),
            });
        }
        (first..self.pipes.len()).collect()
    }

    /// Adds a straight pipe; returns its index.
    pub fn add_pipe(&mut self, start: [f64; 3], end: [f64; 3], radius: f64) -> usize {
        self.pipes.push(TruePipe { start, end, radius });
        self.pipes.len() - 1
    }

    /// Adds an axis-aligned (up to `yaw`) box.
    pub fn add_box(&mut self, kind: &str, min: [f64; 3], max: [f64; 3]) {
        self.obstacles.push(Obstacle {
            kind: kind.into(),
            center: [
                (min[0] + max[0]) / 2.0,
                (min[1] + max[1]) / 2.0,
                (min[2] + max[2]) / 2.0,
            ],
            half_extents: [
                (max[0] - min[0]) / 2.0,
                (max[1] - min[1]) / 2.0,
                (max[2] - min[2]) / 2.0,
            ],
            yaw: 0.0,
        });
    }

    /// First hit along a unit-direction ray within `max_range`.
    pub fn cast(
        &self,
        o: &Point3<f64>,
        dir: &Vector3<f64>,
        max_range: f64,
        boxes: &[(Isometry3<f32>, Cuboid)],
    ) -> Option<(f64, Hit)> {
        let mut best: Option<(f64, Hit)> = None;
        let consider = |best: &mut Option<(f64, Hit)>, t: f64, h: Hit| {
            if t < max_range && best.is_none_or(|b| t < b.0) {
                *best = Some((t, h));
            }
        };
        for (i, p) in self.pipes.iter().enumerate() {
            if let Some(t) = ray_pipe(o, dir, p) {
                consider(&mut best, t, Hit::Pipe(i));
            }
        }
        for (i, e) in self.elbows.iter().enumerate() {
            if let Some(t) = e.ray(o, dir, max_range) {
                consider(&mut best, t, Hit::Elbow(i));
            }
        }
        let ray = Ray::new(
            Point3::new(o.x as f32, o.y as f32, o.z as f32),
            Vector3::new(dir.x as f32, dir.y as f32, dir.z as f32),
        );
        let limit = best.map_or(max_range, |b| b.0) as f32;
        for (i, (iso, cub)) in boxes.iter().enumerate() {
            if let Some(t) = cub.cast_ray(iso, &ray, limit, true) {
                consider(&mut best, f64::from(t), Hit::Obstacle(i));
            }
        }
        best
    }

    /// Scans the scene from every station (in parallel over elevation rows).
    pub fn scan(&self, s: &ScanSettings) -> Scan {
        use rayon::prelude::*;
        let boxes: Vec<_> = self.obstacles.iter().map(Obstacle::shape).collect();
        let n_az = (std::f64::consts::TAU / s.angular_step).ceil() as usize;
        let n_el = ((s.max_elevation - s.min_elevation) / s.angular_step).ceil() as usize + 1;
        let mut out = Scan::default();
        for (si, station) in s.stations.iter().enumerate() {
            let o = Point3::from(*station);
            let rows: Vec<(Vec<Point3<f32>>, Vec<Hit>)> = (0..n_el)
                .into_par_iter()
                .map(|ie| {
                    let el = s.min_elevation + ie as f64 * s.angular_step;
                    let mut rng =
                        ChaCha8Rng::seed_from_u64(s.seed ^ ((si as u64) << 40) ^ ie as u64);
                    let noise = Normal::new(0.0, s.sigma.max(0.0)).expect("sigma is finite");
                    // Fewer azimuth steps near the poles keep the density even.
                    let n_row = ((n_az as f64 * el.cos()).ceil() as usize).max(1);
                    let offset: f64 = rng.gen_range(0.0..1.0);
                    let mut pts = Vec::new();
                    let mut hits = Vec::new();
                    for ia in 0..n_row {
                        let az = (ia as f64 + offset) * std::f64::consts::TAU / n_row as f64;
                        let dir = Vector3::new(el.cos() * az.cos(), el.cos() * az.sin(), el.sin());
                        if let Some((t, h)) = self.cast(&o, &dir, s.max_range, &boxes) {
                            let r = t + noise.sample(&mut rng);
                            let p = o + dir * r;
                            pts.push(Point3::new(p.x as f32, p.y as f32, p.z as f32));
                            hits.push(h);
                        }
                    }
                    (pts, hits)
                })
                .collect();
            for (p, h) in rows {
                out.points.extend(p);
                out.hits.extend(h);
            }
        }
        out
    }

    /// The standard known-answer plant room: walls, floor and ceiling slabs, two beams, a
    /// cable tray, a rack of horizontal pipes (radii 10-150 mm, 5-20 cm gaps), risers with 90°
    /// elbows, a 45° offset, a large header, and pipes running through a wall.
    pub fn plant_room() -> Self {
        let mut s = Scene::default();
        // Room 12 x 8 x 4.2 m with 0.2 m walls; slabs.
        s.add_box("slab", [-6.5, -4.5, -0.3], [6.5, 4.5, 0.0]);
        s.add_box("slab", [-6.5, -4.5, 4.2], [6.5, 4.5, 4.5]);
        s.add_box("wall", [-6.5, -4.5, 0.0], [6.5, -4.3, 4.2]);
        s.add_box("wall", [-6.5, 4.3, 0.0], [6.5, 4.5, 4.2]);
        s.add_box("wall", [-6.5, -4.3, 0.0], [-6.3, 4.3, 4.2]);
        s.add_box("wall", [6.3, -4.3, 0.0], [6.5, 4.3, 4.2]);
        // An interior partition wall at x = 2 with the rack running through it.
        s.add_box("wall", [2.0, -4.3, 0.0], [2.2, 1.0, 4.2]);
        // Beams under the ceiling and a cable tray beside the rack.
        s.add_box("beam", [-6.3, -2.6, 3.8], [6.3, -2.3, 4.2]);
        s.add_box("beam", [-6.3, 2.3, 3.8], [6.3, 2.6, 4.2]);
        s.add_box("cable_tray", [-5.0, 1.3, 3.05], [5.0, 1.7, 3.12]);
        // Rack: horizontal pipes along x at z = 3.0 (centre lines), various radii, gaps 5-20 cm.
        // Outside radii of ASME B36.10 sizes DN50, DN100, DN150, DN32, DN200, DN80, DN250.
        let radii = [0.03015, 0.05715, 0.08415, 0.0211, 0.10955, 0.04445, 0.1365];
        let gaps = [0.06, 0.10, 0.05, 0.15, 0.08, 0.20];
        let mut y = -1.9;
        for (k, r) in radii.iter().enumerate() {
            if k > 0 {
                y += radii[k - 1] + gaps[k - 1] + r;
            }
            s.add_pipe([-5.5, y, 3.0], [5.5, y, 3.0], *r);
        }
        // Risers with 90° elbows: floor-level run -> up -> along y near the ceiling.
        s.add_route(
            &[
                [-5.0, 2.5, 0.5],
                [-3.5, 2.5, 0.5],
                [-3.5, 2.5, 2.5],
                [-3.5, 3.8, 2.5],
            ],
            0.05715,
            0.05715 * 3.0,
        );
        s.add_route(
            &[[4.0, -3.8, 0.6], [4.0, -3.8, 2.2], [5.8, -3.8, 2.2]],
            0.08415,
            0.08415 * 3.0,
        );
        // 45° offset run on the floor.
        s.add_route(
            &[
                [-5.0, -3.5, 0.4],
                [-3.0, -3.5, 0.4],
                [-2.0, -2.5, 0.4],
                [0.5, -2.5, 0.4],
            ],
            0.04445,
            0.04445 * 3.0,
        );
        // A large header low on the wall and a small vertical drain.
        s.add_pipe([-5.8, 3.9, 1.2], [1.5, 3.9, 1.2], 0.1778); // DN350
        s.add_pipe([0.5, 3.0, 0.05], [0.5, 3.0, 2.8], 0.0167); // DN25
                                                               // A second 90° elbow pair in the rack plane: turns down from the header line.
        s.add_route(
            &[[3.0, 2.8, 3.6], [5.2, 2.8, 3.6], [5.2, 2.8, 0.6]],
            0.03015,
            0.03015 * 3.0,
        );
        s
    }

    /// Stations for [`Scene::plant_room`]: three set-ups on a walk through the room.
    pub fn plant_room_stations() -> Vec<[f64; 3]> {
        vec![[-2.0, 0.3, 1.6], [3.5, 0.0, 1.5], [-1.5, -3.0, 1.4]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ray_hits_the_near_side_of_a_pipe() {
        let mut s = Scene::default();
        s.add_pipe([2.0, -1.0, 0.0], [2.0, 1.0, 0.0], 0.1);
        let (t, h) = s.cast(&Point3::origin(), &Vector3::x(), 10.0, &[]).unwrap();
        assert_eq!(h, Hit::Pipe(0));
        assert!((t - 1.9).abs() < 1e-9);
    }

    #[test]
    fn a_wall_occludes_the_pipe_behind_it() {
        let mut s = Scene::default();
        s.add_pipe([2.0, -1.0, 0.0], [2.0, 1.0, 0.0], 0.1);
        s.add_box("wall", [1.0, -2.0, -2.0], [1.2, 2.0, 2.0]);
        let boxes: Vec<_> = s.obstacles.iter().map(Obstacle::shape).collect();
        let (t, h) = s
            .cast(&Point3::origin(), &Vector3::x(), 10.0, &boxes)
            .unwrap();
        assert_eq!(h, Hit::Obstacle(0));
        assert!((t - 1.0).abs() < 1e-5);
    }

    #[test]
    fn elbow_surface_is_where_the_torus_is() {
        let mut s = Scene::default();
        s.add_route(
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [1.0, 1.0, 0.0]],
            0.05,
            0.15,
        );
        assert_eq!(s.pipes.len(), 2);
        assert_eq!(s.elbows.len(), 1);
        let e = &s.elbows[0];
        assert!((e.angle_deg - 90.0).abs() < 1e-9);
        // Arc midpoint lies on the bisector, bend radius from the centre.
        let c = Point3::from(e.center);
        assert!((c - Point3::new(0.85, 0.15, 0.0)).norm() < 1e-9);
        // A ray from above the arc midpoint hits its top at z = +0.05.
        let mid = c + (Vector3::new(1.0, -1.0, 0.0).normalize()) * 0.15;
        let (t, h) = s
            .cast(&(mid + Vector3::z() * 2.0), &(-Vector3::z()), 10.0, &[])
            .unwrap();
        assert_eq!(h, Hit::Elbow(0));
        assert!((t - 1.95).abs() < 1e-5, "{t}");
        // Pipes end at the tangent points.
        assert!((Point3::from(s.pipes[0].end) - Point3::new(0.85, 0.0, 0.0)).norm() < 1e-9);
    }

    #[test]
    fn a_45_degree_elbow_reports_45() {
        let mut s = Scene::default();
        s.add_route(
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 1.0, 0.0]],
            0.05,
            0.15,
        );
        assert!((s.elbows[0].angle_deg - 45.0).abs() < 1e-9);
    }
}
