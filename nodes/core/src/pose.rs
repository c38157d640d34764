//! Poses. [`Isometry3<f64>`] is the pose type at every interface (child frame → parent frame,
//! as in TF); [`Pose2`] is the planar pose of something that stays on the floor (the base, a
//! scan station on the map). Conversions live here and nowhere else.
//!
//! Files keep their compact layouts through the serde adapters: [`xyz_qxyzw`] writes an
//! isometry as `[x, y, z, qx, qy, qz, qw]` (the order of ROS `Pose`), [`row_major`] reads and
//! writes a rigid 4x4 matrix as 16 numbers.

use nalgebra::{
    Isometry3, Matrix3, Matrix4, Quaternion, Rotation3, Translation3, UnitQuaternion, Vector3,
};
use serde::{Deserialize, Serialize};

/// A planar pose in a floor frame (`map`, `odom`): position and heading.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Default)]
pub struct Pose2 {
    /// x (m).
    pub x: f64,
    /// y (m).
    pub y: f64,
    /// Heading (rad, counter-clockwise from +x).
    pub yaw: f64,
}

impl Pose2 {
    /// A pose.
    pub fn new(x: f64, y: f64, yaw: f64) -> Self {
        Self { x, y, yaw }
    }

    /// As a 3D isometry at z = 0.
    pub fn iso(&self) -> Isometry3<f64> {
        planar(self.x, self.y, self.yaw)
    }

    /// From an isometry, keeping x, y and the heading (roll, pitch and z dropped).
    pub fn from_iso(t: &Isometry3<f64>) -> Self {
        Self {
            x: t.translation.x,
            y: t.translation.y,
            yaw: yaw_of(t),
        }
    }

    /// Maps a body-frame point into this pose's parent frame.
    pub fn apply(&self, p: [f64; 2]) -> [f64; 2] {
        let (s, c) = self.yaw.sin_cos();
        [self.x + c * p[0] - s * p[1], self.y + s * p[0] + c * p[1]]
    }

    /// True when every component is finite.
    pub fn is_finite(&self) -> bool {
        self.x.is_finite() && self.y.is_finite() && self.yaw.is_finite()
    }
}

/// A planar pose `(x, y, yaw)` as a 3D isometry at z = 0.
pub fn planar(x: f64, y: f64, yaw: f64) -> Isometry3<f64> {
    // From the scaled axis (0, 0, yaw): the simulated base's recorded bags are defined by this
    // exact rounding (the Euler-angle constructor differs in the last bit).
    Isometry3::new(Vector3::new(x, y, 0.0), Vector3::new(0.0, 0.0, yaw))
}

/// The heading (rotation about z) of an isometry, ignoring roll and pitch.
pub fn yaw_of(t: &Isometry3<f64>) -> f64 {
    t.rotation.euler_angles().2
}

/// An isometry from a translation and a ROS-order quaternion `[x, y, z, w]` (normalized).
pub fn from_translation_quaternion(t: [f64; 3], q_xyzw: [f64; 4]) -> Isometry3<f64> {
    let q = Quaternion::new(q_xyzw[3], q_xyzw[0], q_xyzw[1], q_xyzw[2]);
    Isometry3::from_parts(
        Translation3::new(t[0], t[1], t[2]),
        UnitQuaternion::from_quaternion(q),
    )
}

/// `[x, y, z, qx, qy, qz, qw]` of an isometry (the ROS `Pose` order).
pub fn to_xyz_qxyzw(t: &Isometry3<f64>) -> [f64; 7] {
    let q = t.rotation.quaternion();
    let v = t.translation.vector;
    [v.x, v.y, v.z, q.i, q.j, q.k, q.w]
}

/// The isometry of `[x, y, z, qx, qy, qz, qw]`.
pub fn from_xyz_qxyzw(p: [f64; 7]) -> Isometry3<f64> {
    from_translation_quaternion([p[0], p[1], p[2]], [p[3], p[4], p[5], p[6]])
}

/// Linear translation / slerp rotation between two poses, `s` in 0..=1.
pub fn interpolate(a: &Isometry3<f64>, b: &Isometry3<f64>, s: f64) -> Isometry3<f64> {
    let t = a.translation.vector.lerp(&b.translation.vector, s);
    let r = a
        .rotation
        .try_slerp(&b.rotation, s, 1e-9)
        .unwrap_or(if s < 0.5 { a.rotation } else { b.rotation });
    Isometry3::from_parts(Translation3::from(t), r)
}

/// Translation (m) and rotation angle (degrees) of the relative motion from `a` to `b`.
pub fn difference(a: &Isometry3<f64>, b: &Isometry3<f64>) -> (f64, f64) {
    let d = a.inverse() * b;
    (d.translation.vector.norm(), d.rotation.angle().to_degrees())
}

/// Why 16 numbers are not a rigid transform.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RigidMatrixError {
    /// Not 16 finite numbers.
    #[error("needs 16 finite numbers (row-major 4x4), got {0}")]
    Shape(usize),
    /// The 3x3 block scales, shears or mirrors.
    #[error("the 3x3 part is not a rotation (scaling and mirroring are not allowed)")]
    NotARotation,
    /// The last row is not `0 0 0 1`.
    #[error("the last row must be 0 0 0 1")]
    Projective,
}

/// A rigid transform from the 16 row-major numbers of a 4x4 matrix; scaling, mirroring and a
/// projective last row are refused.
pub fn rigid_from_row_major(m: &[f64]) -> Result<Isometry3<f64>, RigidMatrixError> {
    if m.len() != 16 || m.iter().any(|x| !x.is_finite()) {
        return Err(RigidMatrixError::Shape(m.len()));
    }
    let m = Matrix4::from_row_slice(m);
    let r: Matrix3<f64> = m.fixed_view::<3, 3>(0, 0).into_owned();
    if (r.transpose() * r - Matrix3::identity()).abs().max() > 1e-6 || r.determinant() < 0.0 {
        return Err(RigidMatrixError::NotARotation);
    }
    if (m[(3, 0)], m[(3, 1)], m[(3, 2)], m[(3, 3)]) != (0.0, 0.0, 0.0, 1.0) {
        return Err(RigidMatrixError::Projective);
    }
    let rot = UnitQuaternion::from_rotation_matrix(&Rotation3::from_matrix_unchecked(r));
    Ok(Isometry3::from_parts(
        Translation3::new(m[(0, 3)], m[(1, 3)], m[(2, 3)]),
        rot,
    ))
}

/// The 16 row-major numbers of an isometry's 4x4 matrix.
pub fn to_row_major(t: &Isometry3<f64>) -> [f64; 16] {
    let m = t.to_homogeneous();
    let mut out = [0.0; 16];
    for r in 0..4 {
        for c in 0..4 {
            out[r * 4 + c] = m[(r, c)];
        }
    }
    out
}

/// A point moved by an isometry, in f64.
pub fn transform_point(t: &Isometry3<f64>, p: [f64; 3]) -> [f64; 3] {
    let q = t * nalgebra::Point3::new(p[0], p[1], p[2]);
    [q.x, q.y, q.z]
}

/// The unit vector of a heading.
pub fn heading(yaw: f64) -> Vector3<f64> {
    Vector3::new(yaw.cos(), yaw.sin(), 0.0)
}

/// Serde adapter: an [`Isometry3<f64>`] as `[x, y, z, qx, qy, qz, qw]`
/// (`#[serde(with = "bimscan_core::pose::xyz_qxyzw")]`). A non-finite or zero quaternion is
/// refused when reading.
pub mod xyz_qxyzw {
    use super::*;
    use serde::{de::Error, Deserializer, Serializer};

    /// Writes the 7 numbers.
    pub fn serialize<S: Serializer>(t: &Isometry3<f64>, s: S) -> Result<S::Ok, S::Error> {
        to_xyz_qxyzw(t).serialize(s)
    }

    /// Reads the 7 numbers.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Isometry3<f64>, D::Error> {
        let p = <[f64; 7]>::deserialize(d)?;
        let qn = (p[3] * p[3] + p[4] * p[4] + p[5] * p[5] + p[6] * p[6]).sqrt();
        if p.iter().any(|v| !v.is_finite()) || qn < 1e-9 {
            return Err(D::Error::custom(format!(
                "pose {p:?}: needs 7 finite numbers x, y, z, qx, qy, qz, qw with a non-zero quaternion"
            )));
        }
        Ok(from_xyz_qxyzw(p))
    }
}

/// Serde adapter: a rigid [`Isometry3<f64>`] as 16 row-major numbers of its 4x4 matrix.
pub mod row_major {
    use super::*;
    use serde::{de::Error, Deserializer, Serializer};

    /// Writes the 16 numbers.
    pub fn serialize<S: Serializer>(t: &Isometry3<f64>, s: S) -> Result<S::Ok, S::Error> {
        to_row_major(t).to_vec().serialize(s)
    }

    /// Reads 16 numbers and checks they are rigid.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<Isometry3<f64>, D::Error> {
        let m = Vec::<f64>::deserialize(d)?;
        rigid_from_row_major(&m).map_err(D::Error::custom)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planar_round_trip_and_apply() {
        let p = Pose2::new(1.0, -2.0, 0.7);
        let q = Pose2::from_iso(&p.iso());
        assert!((q.x - 1.0).abs() < 1e-12 && (q.y + 2.0).abs() < 1e-12);
        assert!((q.yaw - 0.7).abs() < 1e-12);
        let a = p.apply([1.0, 0.0]);
        let b = transform_point(&p.iso(), [1.0, 0.0, 0.0]);
        assert!((a[0] - b[0]).abs() < 1e-12 && (a[1] - b[1]).abs() < 1e-12);
    }

    #[test]
    fn seven_numbers_and_row_major_round_trip() {
        let t = Isometry3::new(Vector3::new(1.0, 2.0, 3.0), Vector3::new(0.1, -0.2, 0.3));
        let back = from_xyz_qxyzw(to_xyz_qxyzw(&t));
        assert!(difference(&t, &back).0 < 1e-12 && difference(&t, &back).1 < 1e-9);
        let back = rigid_from_row_major(&to_row_major(&t)).unwrap();
        assert!(difference(&t, &back).0 < 1e-12 && difference(&t, &back).1 < 1e-6);
    }

    #[test]
    fn rigid_matrix_refuses_scaling_mirroring_and_bad_shapes() {
        let mut m = to_row_major(&Isometry3::identity());
        assert_eq!(
            rigid_from_row_major(&m[..12]),
            Err(RigidMatrixError::Shape(12))
        );
        m[0] = 2.0;
        assert_eq!(
            rigid_from_row_major(&m),
            Err(RigidMatrixError::NotARotation)
        );
        m[0] = -1.0;
        assert_eq!(
            rigid_from_row_major(&m),
            Err(RigidMatrixError::NotARotation)
        );
        let mut m = to_row_major(&Isometry3::identity());
        m[12] = 0.5;
        assert_eq!(rigid_from_row_major(&m), Err(RigidMatrixError::Projective));
        m[12] = f64::NAN;
        assert_eq!(rigid_from_row_major(&m), Err(RigidMatrixError::Shape(16)));
    }

    #[derive(Serialize, Deserialize)]
    struct Rec {
        #[serde(with = "xyz_qxyzw")]
        pose: Isometry3<f64>,
    }

    #[test]
    fn serde_adapter_keeps_the_seven_number_layout_and_refuses_nan() {
        let r = Rec {
            pose: planar(1.0, 2.0, 0.5),
        };
        let s = serde_json::to_string(&r).unwrap();
        let v: serde_json::Value = serde_json::from_str(&s).unwrap();
        assert_eq!(v["pose"].as_array().unwrap().len(), 7);
        let back: Rec = serde_json::from_str(&s).unwrap();
        assert!(difference(&r.pose, &back.pose).0 < 1e-12);
        let bad = r#"{"pose":[0,0,0,0,0,0,0]}"#;
        assert!(serde_json::from_str::<Rec>(bad).is_err());
    }
}
