//! The shapes a scene is made of: triangle meshes and boxes through parry3d, and the
//! analytic surfaces known-answer scenes need exactly (finite cylinders, torus sections),
//! intersected in f64.

use nalgebra::{Isometry3, Point3, Unit, Vector3};
use parry3d::query::{Ray, RayCast};
use parry3d::shape::{Cuboid, TriMesh};

use super::{RayHit, ScanError, Surface};

fn parry_ray(origin: &Point3<f64>, dir: &Vector3<f64>) -> Ray {
    Ray::new(origin.cast::<f32>(), dir.cast::<f32>())
}

/// A triangle mesh (an IFC model, obstacles), hit from either side.
pub struct MeshShape {
    mesh: TriMesh,
}

impl MeshShape {
    /// A mesh from triangles in scene coordinates (metres). Degenerate triangles are
    /// dropped; non-finite vertices are an error naming the triangle.
    pub fn from_triangles(triangles: &[[Point3<f64>; 3]]) -> Result<Self, ScanError> {
        let mut vertices = Vec::with_capacity(triangles.len() * 3);
        let mut indices = Vec::with_capacity(triangles.len());
        for (index, tri) in triangles.iter().enumerate() {
            if tri.iter().any(|p| !p.coords.iter().all(|c| c.is_finite())) {
                return Err(ScanError::NonFiniteTriangle { index });
            }
            let area2 = (tri[1] - tri[0]).cross(&(tri[2] - tri[0])).norm();
            if area2 < 1e-12 {
                continue;
            }
            let base = vertices.len() as u32;
            vertices.extend(tri.iter().map(|p| p.cast::<f32>()));
            indices.push([base, base + 1, base + 2]);
        }
        if indices.is_empty() {
            return Err(ScanError::EmptyScene(format!(
                "{} triangles given, none with area",
                triangles.len()
            )));
        }
        let mesh =
            TriMesh::new(vertices, indices).map_err(|e| ScanError::EmptyScene(format!("{e:?}")))?;
        Ok(Self { mesh })
    }

    /// Number of triangles.
    pub fn triangle_count(&self) -> usize {
        self.mesh.num_triangles()
    }
}

impl Surface for MeshShape {
    fn cast(&self, origin: &Point3<f64>, dir: &Vector3<f64>, max_range: f64) -> Option<RayHit> {
        self.mesh
            .cast_local_ray_and_get_normal(&parry_ray(origin, dir), max_range as f32, false)
            .map(|hit| RayHit {
                range: f64::from(hit.time_of_impact),
                normal: hit.normal.cast::<f64>(),
            })
    }
}

/// A solid box: `half_extents` about `center`, turned by `yaw` about z.
pub struct BoxShape {
    pose: Isometry3<f32>,
    cuboid: Cuboid,
}

impl BoxShape {
    /// The box centred at `center` with `half_extents`, turned by `yaw` (radians) about z.
    pub fn new(center: [f64; 3], half_extents: [f64; 3], yaw: f64) -> Self {
        let c = center;
        let h = half_extents;
        Self {
            pose: Isometry3::new(
                Vector3::new(c[0] as f32, c[1] as f32, c[2] as f32),
                Vector3::z() * yaw as f32,
            ),
            cuboid: Cuboid::new(Vector3::new(h[0] as f32, h[1] as f32, h[2] as f32)),
        }
    }

    /// The axis-aligned box between `min` and `max`.
    pub fn aabb(min: [f64; 3], max: [f64; 3]) -> Self {
        let mid = |k: usize| (min[k] + max[k]) / 2.0;
        let half = |k: usize| (max[k] - min[k]) / 2.0;
        Self::new([mid(0), mid(1), mid(2)], [half(0), half(1), half(2)], 0.0)
    }
}

impl Surface for BoxShape {
    fn cast(&self, origin: &Point3<f64>, dir: &Vector3<f64>, max_range: f64) -> Option<RayHit> {
        self.cuboid
            .cast_ray_and_get_normal(&self.pose, &parry_ray(origin, dir), max_range as f32, true)
            .map(|hit| RayHit {
                range: f64::from(hit.time_of_impact),
                normal: hit.normal.cast::<f64>(),
            })
    }
}

/// The outer surface of a finite open cylinder (a straight pipe), seen from outside.
#[derive(Debug, Clone, PartialEq)]
pub struct Cylinder {
    start: Point3<f64>,
    axis: Unit<Vector3<f64>>,
    length: f64,
    radius: f64,
}

impl Cylinder {
    /// The cylinder of `radius` around the axis from `start` to `end`.
    pub fn new(start: [f64; 3], end: [f64; 3], radius: f64) -> Self {
        let start = Point3::from(start);
        let d = Point3::from(end) - start;
        Self {
            start,
            axis: Unit::new_normalize(d),
            length: d.norm(),
            radius,
        }
    }
}

impl Surface for Cylinder {
    fn cast(&self, o: &Point3<f64>, dir: &Vector3<f64>, max_range: f64) -> Option<RayHit> {
        let a = self.axis.into_inner();
        let oc = o - self.start;
        let dp = dir - a * dir.dot(&a);
        let op = oc - a * oc.dot(&a);
        let qa = dp.dot(&dp);
        if qa < 1e-14 {
            return None;
        }
        let qb = 2.0 * dp.dot(&op);
        let qc = op.dot(&op) - self.radius * self.radius;
        let disc = qb * qb - 4.0 * qa * qc;
        if disc < 0.0 {
            return None;
        }
        let t = (-qb - disc.sqrt()) / (2.0 * qa);
        if t <= 1e-6 || t >= max_range {
            return None;
        }
        let along = oc + dir * t;
        let axial = along.dot(&a);
        if !(0.0..=self.length).contains(&axial) {
            return None;
        }
        let radial = along - a * axial;
        Some(RayHit {
            range: t,
            normal: radial / self.radius,
        })
    }
}

/// A torus section (a pipe elbow): a tube of `radius` around the arc of `bend_radius` about
/// `center` from the direction `u` through `angle` towards `v`.
#[derive(Debug, Clone, PartialEq)]
pub struct TorusSection {
    center: Point3<f64>,
    u: Vector3<f64>,
    v: Vector3<f64>,
    angle: f64,
    bend_radius: f64,
    radius: f64,
}

impl TorusSection {
    /// The section; `u` and `v` are orthonormal, `angle` in radians.
    pub fn new(
        center: [f64; 3],
        u: [f64; 3],
        v: [f64; 3],
        angle: f64,
        bend_radius: f64,
        radius: f64,
    ) -> Self {
        Self {
            center: Point3::from(center),
            u: Vector3::from(u),
            v: Vector3::from(v),
            angle,
            bend_radius,
            radius,
        }
    }

    /// The nearest point of the centre-line arc to `p`.
    fn nearest_on_arc(&self, p: &Point3<f64>) -> Point3<f64> {
        let q = p - self.center;
        let phi = q.dot(&self.v).atan2(q.dot(&self.u)).clamp(0.0, self.angle);
        self.center + (self.u * phi.cos() + self.v * phi.sin()) * self.bend_radius
    }

    /// Signed distance from `p` to the tube surface.
    fn sdf(&self, p: &Point3<f64>) -> f64 {
        (p - self.nearest_on_arc(p)).norm() - self.radius
    }
}

impl Surface for TorusSection {
    fn cast(&self, o: &Point3<f64>, dir: &Vector3<f64>, max_range: f64) -> Option<RayHit> {
        // Bounding sphere, then sphere tracing on the exact distance function.
        let bound = self.bend_radius + self.radius + 1e-3;
        let oc = o - self.center;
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
            let p = o + dir * t;
            let d = self.sdf(&p);
            if d < 2e-6 {
                if t >= max_range {
                    return None;
                }
                let normal = (p - self.nearest_on_arc(&p)).normalize();
                return Some(RayHit { range: t, normal });
            }
            t += d;
            if t > t1 {
                return None;
            }
        }
        None
    }
}
