//! The known-answer plant room: straight pipes (finite cylinders), elbows (torus sections) and
//! boxes (walls, slabs, beams, cable trays), scanned by [`crate::scanner`] from several
//! stations with real occlusion. Every point carries what it hit, so the truth is exact; the
//! truth types here are the simulator's own, independent of any extractor's model.

pub mod score;

use nalgebra::{Isometry3, Point3};
use serde::{Deserialize, Serialize};

use crate::scanner::{self, BoxShape, Cylinder, Frame, NoiseModel, Pattern, Scanner, TorusSection};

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
    /// Indices of the two pipes in [`PipeScene::pipes`].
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
pub struct PipeScene {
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

impl PipeScene {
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

    /// The scanner scene: pipes, then elbows, then boxes; the label of a surface is its
    /// position in that order (see [`PipeScene::hit_of_label`]).
    pub fn scanner_scene(&self) -> scanner::Scene {
        let mut scene = scanner::Scene::new();
        let mut label = 0u32;
        let mut next = || {
            label += 1;
            label - 1
        };
        for p in &self.pipes {
            scene.push(Cylinder::new(p.start, p.end, p.radius), next());
        }
        for e in &self.elbows {
            scene.push(
                TorusSection::new(
                    e.center,
                    e.u,
                    e.v,
                    e.angle_deg.to_radians(),
                    e.bend_radius,
                    e.radius,
                ),
                next(),
            );
        }
        for o in &self.obstacles {
            scene.push(BoxShape::new(o.center, o.half_extents, o.yaw), next());
        }
        scene
    }

    /// What a surface label of [`PipeScene::scanner_scene`] stands for.
    pub fn hit_of_label(&self, label: u32) -> Hit {
        let (np, ne) = (self.pipes.len(), self.elbows.len());
        match label as usize {
            i if i < np => Hit::Pipe(i),
            i if i < np + ne => Hit::Elbow(i - np),
            i => Hit::Obstacle(i - np - ne),
        }
    }

    /// Scans the scene from every station: rows of even density (fewer azimuth steps near
    /// the poles), range noise of `sigma` along the ray.
    pub fn scan(&self, s: &ScanSettings) -> Scan {
        let scanner = Scanner {
            pattern: Pattern::EvenDensity {
                columns: (std::f64::consts::TAU / s.angular_step).ceil() as usize,
                rows: ((s.max_elevation - s.min_elevation) / s.angular_step).ceil() as usize + 1,
                step: s.angular_step,
                elevation_min: s.min_elevation,
            },
            noise: NoiseModel::constant(s.sigma.max(0.0)),
            range_min: 0.0,
            range_max: s.max_range,
            frame: Frame::Scene,
            intensity: false,
            line_stride: 1,
        };
        let stations: Vec<Isometry3<f64>> = s
            .stations
            .iter()
            .map(|c| Isometry3::translation(c[0], c[1], c[2]))
            .collect();
        let scan = scanner
            .scan(&self.scanner_scene(), &stations, s.seed, None)
            .expect("a scan without a cancel flag and with finite noise completes");
        Scan {
            hits: scan.labels.iter().map(|&l| self.hit_of_label(l)).collect(),
            points: scan.points,
        }
    }

    /// The standard known-answer plant room: walls, floor and ceiling slabs, two beams, a
    /// cable tray, a rack of horizontal pipes (radii 10-150 mm, 5-20 cm gaps), risers with 90°
    /// elbows, a 45° offset, a large header, and pipes running through a wall.
    pub fn plant_room() -> Self {
        let mut s = PipeScene::default();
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

    /// Stations for [`PipeScene::plant_room`]: three set-ups on a walk through the room.
    pub fn plant_room_stations() -> Vec<[f64; 3]> {
        vec![[-2.0, 0.3, 1.6], [3.5, 0.0, 1.5], [-1.5, -3.0, 1.4]]
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use nalgebra::Vector3;

    /// First hit along a ray and what it is.
    fn cast(s: &PipeScene, o: Point3<f64>, dir: Vector3<f64>) -> Option<(f64, Hit)> {
        s.scanner_scene()
            .cast(&o, &dir, 10.0)
            .map(|(h, l)| (h.range, s.hit_of_label(l)))
    }

    #[test]
    fn ray_hits_the_near_side_of_a_pipe() {
        let mut s = PipeScene::default();
        s.add_pipe([2.0, -1.0, 0.0], [2.0, 1.0, 0.0], 0.1);
        let (t, h) = cast(&s, Point3::origin(), Vector3::x()).unwrap();
        assert_eq!(h, Hit::Pipe(0));
        assert!((t - 1.9).abs() < 1e-9);
    }

    #[test]
    fn a_wall_occludes_the_pipe_behind_it() {
        let mut s = PipeScene::default();
        s.add_pipe([2.0, -1.0, 0.0], [2.0, 1.0, 0.0], 0.1);
        s.add_box("wall", [1.0, -2.0, -2.0], [1.2, 2.0, 2.0]);
        let (t, h) = cast(&s, Point3::origin(), Vector3::x()).unwrap();
        assert_eq!(h, Hit::Obstacle(0));
        assert!((t - 1.0).abs() < 1e-5);
    }

    #[test]
    fn elbow_surface_is_where_the_torus_is() {
        let mut s = PipeScene::default();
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
        let (t, h) = cast(&s, mid + Vector3::z() * 2.0, -Vector3::z()).unwrap();
        assert_eq!(h, Hit::Elbow(0));
        assert!((t - 1.95).abs() < 1e-5, "{t}");
        // Pipes end at the tangent points.
        assert!((Point3::from(s.pipes[0].end) - Point3::new(0.85, 0.0, 0.0)).norm() < 1e-9);
    }

    #[test]
    fn a_45_degree_elbow_reports_45() {
        let mut s = PipeScene::default();
        s.add_route(
            &[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [2.0, 1.0, 0.0]],
            0.05,
            0.15,
        );
        assert!((s.elbows[0].angle_deg - 45.0).abs() < 1e-9);
    }
}
