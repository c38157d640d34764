//! geometry_msgs <-> nalgebra: quaternions, poses, transforms, yaw.

use crate::geometry_msgs::{Point, Pose, Quaternion, Transform, Vector3};
use nalgebra as na;

impl Quaternion {
    /// The rotation, normalised; `None` when the quaternion is zero or not finite
    /// (the all-zero quaternion some publishers send is not a rotation).
    pub fn to_unit(&self) -> Option<na::UnitQuaternion<f64>> {
        let q = na::Quaternion::new(self.w, self.x, self.y, self.z);
        let n = q.norm();
        (n.is_finite() && n > 1e-12).then(|| na::UnitQuaternion::new_normalize(q))
    }
    /// Rotation about z by `yaw` radians.
    pub fn from_yaw(yaw: f64) -> Self {
        na::UnitQuaternion::from_euler_angles(0.0, 0.0, yaw).into()
    }
    /// Heading (rotation about z) in radians, (-pi, pi]; `None` if not a rotation.
    pub fn yaw(&self) -> Option<f64> {
        self.to_unit().map(|q| q.euler_angles().2)
    }
}

impl From<na::UnitQuaternion<f64>> for Quaternion {
    fn from(q: na::UnitQuaternion<f64>) -> Self {
        let q = q.quaternion();
        Self {
            x: q.i,
            y: q.j,
            z: q.k,
            w: q.w,
        }
    }
}

impl From<na::Point3<f64>> for Point {
    fn from(p: na::Point3<f64>) -> Self {
        Self {
            x: p.x,
            y: p.y,
            z: p.z,
        }
    }
}

impl From<&Point> for na::Point3<f64> {
    fn from(p: &Point) -> Self {
        na::Point3::new(p.x, p.y, p.z)
    }
}

impl From<na::Vector3<f64>> for Vector3 {
    fn from(v: na::Vector3<f64>) -> Self {
        Self {
            x: v.x,
            y: v.y,
            z: v.z,
        }
    }
}

impl From<&Vector3> for na::Vector3<f64> {
    fn from(v: &Vector3) -> Self {
        na::Vector3::new(v.x, v.y, v.z)
    }
}

impl Pose {
    /// The pose as a rigid transform; `None` if the orientation is not a rotation.
    pub fn to_isometry(&self) -> Option<na::Isometry3<f64>> {
        let t = na::Translation3::new(self.position.x, self.position.y, self.position.z);
        Some(na::Isometry3::from_parts(t, self.orientation.to_unit()?))
    }
    /// A planar pose: position (x, y, 0) and heading `yaw`.
    pub fn from_xy_yaw(x: f64, y: f64, yaw: f64) -> Self {
        Self {
            position: Point { x, y, z: 0.0 },
            orientation: Quaternion::from_yaw(yaw),
        }
    }
}

impl From<&na::Isometry3<f64>> for Pose {
    fn from(iso: &na::Isometry3<f64>) -> Self {
        Self {
            position: na::Point3::from(iso.translation.vector).into(),
            orientation: iso.rotation.into(),
        }
    }
}

impl Transform {
    /// The transform as an isometry; `None` if the rotation is not a rotation.
    pub fn to_isometry(&self) -> Option<na::Isometry3<f64>> {
        let t = na::Translation3::new(self.translation.x, self.translation.y, self.translation.z);
        Some(na::Isometry3::from_parts(t, self.rotation.to_unit()?))
    }
}

impl From<&na::Isometry3<f64>> for Transform {
    fn from(iso: &na::Isometry3<f64>) -> Self {
        Self {
            translation: iso.translation.vector.into(),
            rotation: iso.rotation.into(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn yaw_and_isometry_round_trip() {
        for yaw in [0.0, 0.3, -2.0, std::f64::consts::PI - 1e-9] {
            let q = Quaternion::from_yaw(yaw);
            assert!((q.yaw().unwrap() - yaw).abs() < 1e-9);
        }
        let iso = na::Isometry3::new(
            na::Vector3::new(1.0, -2.0, 0.5),
            na::Vector3::new(0.1, 0.2, 0.3),
        );
        let pose = Pose::from(&iso);
        let back = pose.to_isometry().unwrap();
        assert!((back.to_homogeneous() - iso.to_homogeneous()).abs().max() < 1e-12);
        let tf = Transform::from(&iso);
        assert!(
            (tf.to_isometry().unwrap().to_homogeneous() - iso.to_homogeneous())
                .abs()
                .max()
                < 1e-12
        );
        assert_eq!(
            Quaternion {
                x: 0.0,
                y: 0.0,
                z: 0.0,
                w: 0.0
            }
            .to_unit(),
            None
        );
        assert_eq!(Quaternion::default().yaw(), Some(0.0));
    }
}
