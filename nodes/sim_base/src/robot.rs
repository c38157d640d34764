//! The robot description: footprint, laser mount and the static transforms, from the URDF.

use std::path::Path;

use nalgebra::{Isometry3, Translation3, UnitQuaternion};

use crate::SimError;

/// The URDF kept in the repository (`nodes/sim_base/urdf/ridgeback.urdf`).
pub const RIDGEBACK_URDF: &str = include_str!("../urdf/ridgeback.urdf");

/// A fixed transform between two links.
#[derive(Debug, Clone, PartialEq)]
pub struct StaticTransform {
    /// Parent link.
    pub parent: String,
    /// Child link.
    pub child: String,
    /// `parent_T_child`.
    pub transform: Isometry3<f64>,
}

/// What the simulator needs from the robot description.
#[derive(Debug, Clone)]
pub struct RobotModel {
    /// Base frame (`base_link`).
    pub base_frame: String,
    /// Laser frame the scans are stamped in.
    pub laser_frame: String,
    /// `base_T_laser`.
    pub base_t_laser: Isometry3<f64>,
    /// Footprint rectangle in the base frame: `[min_x, min_y, max_x, max_y]`.
    pub footprint: [f64; 4],
    /// Every fixed joint (published on `/tf_static`); non-fixed joints at position 0.
    pub statics: Vec<StaticTransform>,
}

fn iso(o: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(o.xyz[0], o.xyz[1], o.xyz[2]),
        UnitQuaternion::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]),
    )
}

impl RobotModel {
    /// The bundled Ridgeback with its front laser named `laser_frame` (`front_laser` in the
    /// URDF; another name renames that link, as Clearpath's ROS 2 stack does).
    pub fn ridgeback(laser_frame: &str) -> Result<Self, SimError> {
        Self::from_urdf_str(
            RIDGEBACK_URDF,
            "base_link",
            "front_laser",
            "chassis_link",
            laser_frame,
        )
    }

    /// Reads a URDF file.
    pub fn from_urdf_file(
        path: &Path,
        base: &str,
        laser_link: &str,
        footprint_link: &str,
    ) -> Result<Self, SimError> {
        let text = std::fs::read_to_string(path)
            .map_err(|e| SimError::Robot(format!("{}: {e}", path.display())))?;
        Self::from_urdf_str(&text, base, laser_link, footprint_link, laser_link)
    }

    /// Parses a URDF: the laser pose is the chain of joints from `base` to `laser_link`;
    /// the footprint is the x/y extent of `footprint_link`'s collision boxes in `base`.
    pub fn from_urdf_str(
        text: &str,
        base: &str,
        laser_link: &str,
        footprint_link: &str,
        laser_frame: &str,
    ) -> Result<Self, SimError> {
        let robot =
            urdf_rs::read_from_string(text).map_err(|e| SimError::Robot(format!("URDF: {e}")))?;
        let rename = |name: &str| {
            if name == laser_link {
                laser_frame.to_string()
            } else {
                name.to_string()
            }
        };
        let statics: Vec<StaticTransform> = robot
            .joints
            .iter()
            .map(|j| StaticTransform {
                parent: rename(&j.parent.link),
                child: rename(&j.child.link),
                transform: iso(&j.origin),
            })
            .collect();
        let chain_to = |link: &str| -> Result<Isometry3<f64>, SimError> {
            let mut t = Isometry3::identity();
            let mut cur = link.to_string();
            let mut guard = 0;
            while cur != base {
                let j = robot
                    .joints
                    .iter()
                    .find(|j| j.child.link == cur)
                    .ok_or_else(|| {
                        SimError::Robot(format!("link '{link}' is not below '{base}' in the URDF"))
                    })?;
                t = iso(&j.origin) * t;
                cur = j.parent.link.clone();
                guard += 1;
                if guard > robot.joints.len() {
                    return Err(SimError::Robot("URDF joints form a cycle".into()));
                }
            }
            Ok(t)
        };
        let base_t_laser = chain_to(laser_link)?;
        let fl = robot
            .links
            .iter()
            .find(|l| l.name == footprint_link)
            .ok_or_else(|| {
                SimError::Robot(format!("footprint link '{footprint_link}' not in the URDF"))
            })?;
        let base_t_fl = chain_to(footprint_link)?;
        let mut fp = [
            f64::INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NEG_INFINITY,
        ];
        for c in &fl.collision {
            if let urdf_rs::Geometry::Box { size } = &c.geometry {
                let t = base_t_fl * iso(&c.origin);
                for sx in [-0.5, 0.5] {
                    for sy in [-0.5, 0.5] {
                        let p = t * nalgebra::Point3::new(sx * size[0], sy * size[1], 0.0);
                        fp = [
                            fp[0].min(p.x),
                            fp[1].min(p.y),
                            fp[2].max(p.x),
                            fp[3].max(p.y),
                        ];
                    }
                }
            }
        }
        if !fp.iter().all(|v| v.is_finite()) {
            return Err(SimError::Robot(format!(
                "link '{footprint_link}' has no collision box for the footprint"
            )));
        }
        Ok(Self {
            base_frame: base.into(),
            laser_frame: laser_frame.into(),
            base_t_laser,
            footprint: fp,
            statics,
        })
    }

    /// Footprint corners (counter-clockwise) in the base frame.
    pub fn footprint_polygon(&self) -> [[f64; 2]; 4] {
        let [x0, y0, x1, y1] = self.footprint;
        [[x0, y0], [x1, y0], [x1, y1], [x0, y1]]
    }

    /// Radius of the smallest circle about the base origin holding the footprint: the room
    /// the base needs to turn in place.
    pub fn circumscribed_radius(&self) -> f64 {
        let [x0, y0, x1, y1] = self.footprint;
        x0.abs().max(x1.abs()).hypot(y0.abs().max(y1.abs()))
    }

    /// Radius of the largest circle inside the footprint, about the base origin.
    pub fn inscribed_radius(&self) -> f64 {
        self.footprint
            .iter()
            .map(|v| v.abs())
            .fold(f64::INFINITY, f64::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ridgeback_urdf_gives_laser_mount_and_footprint() {
        let m = RobotModel::ridgeback("front_laser").unwrap();
        let t = m.base_t_laser.translation.vector;
        assert!((t.x - 0.3932).abs() < 1e-9 && t.y.abs() < 1e-9 && (t.z - 0.233).abs() < 1e-9);
        assert_eq!(m.footprint, [-0.48, -0.4, 0.48, 0.4]);
        assert!((m.inscribed_radius() - 0.4).abs() < 1e-12);
        assert!(m
            .statics
            .iter()
            .any(|s| s.child == "front_laser" && s.parent == "chassis_link"));
        let renamed = RobotModel::ridgeback("lidar2d_0_laser").unwrap();
        assert!(renamed.statics.iter().any(|s| s.child == "lidar2d_0_laser"));
        assert!(!renamed.statics.iter().any(|s| s.child == "front_laser"));
    }

    #[test]
    fn broken_urdf_is_an_error() {
        assert!(RobotModel::from_urdf_str(
            "<robot",
            "base_link",
            "front_laser",
            "chassis_link",
            "front_laser"
        )
        .is_err());
        let e =
            RobotModel::from_urdf_str(RIDGEBACK_URDF, "base_link", "no_such", "chassis_link", "x")
                .unwrap_err();
        assert!(e.to_string().contains("no_such"), "{e}");
    }
}
