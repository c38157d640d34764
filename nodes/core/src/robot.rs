//! The robot model, read once from the URDF (`urdf-rs`): the footprint, the floor, every link's
//! pose on the base (scanner and lidar mounts), the 2D lidar, and the joints for `/tf_static`.
//!
//! The planner asks it for the footprint and the scanner height above the floor; the
//! simulated base for the footprint, the lidar mount and the static transforms.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use nalgebra::{Isometry3, Point3, Translation3, UnitQuaternion};

/// The Ridgeback URDF kept in the repository (`nodes/sim_base/urdf/ridgeback.urdf`).
pub const RIDGEBACK_URDF: &str = include_str!("../../sim_base/urdf/ridgeback.urdf");

/// Why a URDF does not give a robot model.
#[derive(Debug, thiserror::Error)]
pub enum RobotError {
    /// The file could not be read.
    #[error("URDF {path}: {source}")]
    Read {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file was read but is not a usable robot description.
    #[error("URDF {path}: {source}")]
    InFile {
        /// The file.
        path: PathBuf,
        /// What is wrong with it.
        source: Box<RobotError>,
    },
    /// Not URDF XML.
    #[error("not a valid URDF: {0}")]
    Parse(String),
    /// A link the caller named for a role is not in the URDF.
    #[error("no link named {link:?} for the {role}")]
    NoLink {
        /// The link.
        link: String,
        /// What it was asked for (`footprint`, `scanner`, `laser`, `base`).
        role: &'static str,
    },
    /// A link is not connected to the base by joints.
    #[error("link {link:?} is not below {base:?} in the URDF")]
    NotBelowBase {
        /// The link.
        link: String,
        /// The base link.
        base: String,
    },
    /// The joints loop.
    #[error("URDF joints form a cycle through link {0:?}")]
    Cycle(String),
    /// The footprint link has no collision box.
    #[error("link {0:?} has no collision box for the footprint")]
    NoFootprintBox(String),
    /// A collision box of the footprint link has a non-positive or non-finite size.
    #[error("collision box of {link:?} has a bad size {size:?}")]
    BadBox {
        /// The link.
        link: String,
        /// Its size.
        size: [f64; 3],
    },
    /// No link has geometry, so the floor is unknown.
    #[error("no link geometry to find the floor from")]
    NoGeometry,
    /// A sensor link is implausibly high or below the floor.
    #[error("{role} link {link:?} is {height:.3} m above the floor")]
    Height {
        /// The link.
        link: String,
        /// What it was asked for.
        role: &'static str,
        /// Its height above the floor (m).
        height: f64,
    },
    /// The model was built without a 2D lidar.
    #[error("the robot model has no 2D lidar")]
    NoLaser,
}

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

/// A sensor on the robot: the frame its data is stamped in and where it sits on the base.
#[derive(Debug, Clone, PartialEq)]
pub struct Mount {
    /// Frame name.
    pub frame: String,
    /// `base_T_sensor`.
    pub base_t_sensor: Isometry3<f64>,
}

/// The robot as its URDF describes it, everything in the base frame.
#[derive(Debug, Clone)]
pub struct RobotModel {
    /// Base frame (`base_link`).
    pub base_frame: String,
    /// Footprint rectangle in the base frame: `[min_x, min_y, max_x, max_y]`, the x/y extent of
    /// the footprint link's collision boxes.
    pub footprint: [f64; 4],
    /// z of the floor in the base frame: the lowest point of any visual or collision geometry
    /// (the wheels touch the floor there).
    pub floor_z: f64,
    /// Every joint (published on `/tf_static`); non-fixed joints at position 0.
    pub statics: Vec<StaticTransform>,
    /// The 2D lidar the scans are stamped in, once named with [`RobotModel::with_laser`].
    pub laser: Option<Mount>,
    /// `base_T_link` of every link below the base (the base itself included).
    links: BTreeMap<String, Isometry3<f64>>,
}

fn iso(o: &urdf_rs::Pose) -> Isometry3<f64> {
    Isometry3::from_parts(
        Translation3::new(o.xyz[0], o.xyz[1], o.xyz[2]),
        UnitQuaternion::from_euler_angles(o.rpy[0], o.rpy[1], o.rpy[2]),
    )
}

impl RobotModel {
    /// The bundled Ridgeback (base `base_link`, footprint `chassis_link`) with its front lidar
    /// named `laser_frame` (`front_laser` in the URDF; another name renames that link, as
    /// Clearpath's ROS 2 stack does).
    pub fn ridgeback(laser_frame: &str) -> Result<Self, RobotError> {
        Self::from_urdf_str(RIDGEBACK_URDF, Some("base_link"), "chassis_link")?
            .with_laser("front_laser", laser_frame)
    }

    /// Reads a URDF file (see [`RobotModel::from_urdf_str`]); errors name the file.
    pub fn from_urdf_file(
        path: &Path,
        base: Option<&str>,
        footprint_link: &str,
    ) -> Result<Self, RobotError> {
        let text = std::fs::read_to_string(path).map_err(|source| RobotError::Read {
            path: path.to_path_buf(),
            source,
        })?;
        Self::from_urdf_str(&text, base, footprint_link).map_err(|e| RobotError::InFile {
            path: path.to_path_buf(),
            source: Box::new(e),
        })
    }

    /// Parses a URDF. `base` is the link everything is expressed in (the URDF's root link when
    /// `None`); link poses are the chains of joints (at position 0) from it. The footprint is
    /// the x/y extent of `footprint_link`'s collision boxes.
    pub fn from_urdf_str(
        text: &str,
        base: Option<&str>,
        footprint_link: &str,
    ) -> Result<Self, RobotError> {
        let robot =
            urdf_rs::read_from_string(text).map_err(|e| RobotError::Parse(e.to_string()))?;
        let base = match base {
            Some(b) => {
                if !robot.links.iter().any(|l| l.name == b) {
                    return Err(RobotError::NoLink {
                        link: b.into(),
                        role: "base",
                    });
                }
                b.to_string()
            }
            None => root_link(&robot)?,
        };
        let chain_to = |link: &str| -> Result<Isometry3<f64>, RobotError> {
            let mut t = Isometry3::identity();
            let mut cur = link.to_string();
            let mut hops = 0;
            while cur != base {
                let j = robot
                    .joints
                    .iter()
                    .find(|j| j.child.link == cur)
                    .ok_or_else(|| RobotError::NotBelowBase {
                        link: link.into(),
                        base: base.clone(),
                    })?;
                t = iso(&j.origin) * t;
                cur = j.parent.link.clone();
                hops += 1;
                if hops > robot.joints.len() {
                    return Err(RobotError::Cycle(link.into()));
                }
            }
            Ok(t)
        };
        let mut links = BTreeMap::new();
        for l in &robot.links {
            match chain_to(&l.name) {
                Ok(t) => {
                    links.insert(l.name.clone(), t);
                }
                Err(RobotError::NotBelowBase { .. }) => {}
                Err(e) => return Err(e),
            }
        }

        let fl = robot
            .links
            .iter()
            .find(|l| l.name == footprint_link)
            .ok_or_else(|| RobotError::NoLink {
                link: footprint_link.into(),
                role: "footprint",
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
                if !size.iter().all(|v| v.is_finite() && *v > 0.0) {
                    return Err(RobotError::BadBox {
                        link: footprint_link.into(),
                        size: size.0,
                    });
                }
                let t = base_t_fl * iso(&c.origin);
                for sx in [-0.5, 0.5] {
                    for sy in [-0.5, 0.5] {
                        let p = t * Point3::new(sx * size[0], sy * size[1], 0.0);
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
            return Err(RobotError::NoFootprintBox(footprint_link.into()));
        }

        let mut floor_z = f64::INFINITY;
        for l in &robot.links {
            let Some(lp) = links.get(&l.name) else {
                continue;
            };
            let geoms = l
                .visual
                .iter()
                .map(|v| (&v.origin, &v.geometry))
                .chain(l.collision.iter().map(|c| (&c.origin, &c.geometry)));
            for (o, g) in geoms {
                let z = (lp * iso(o)).translation.vector.z;
                let half_z = match g {
                    urdf_rs::Geometry::Box { size } => 0.5 * size.0[2],
                    urdf_rs::Geometry::Cylinder { radius, .. } => *radius,
                    urdf_rs::Geometry::Sphere { radius } => *radius,
                    _ => continue,
                };
                floor_z = floor_z.min(z - half_z);
            }
        }
        if !floor_z.is_finite() {
            return Err(RobotError::NoGeometry);
        }

        let statics = robot
            .joints
            .iter()
            .map(|j| StaticTransform {
                parent: j.parent.link.clone(),
                child: j.child.link.clone(),
                transform: iso(&j.origin),
            })
            .collect();
        Ok(Self {
            base_frame: base,
            footprint: fp,
            floor_z,
            statics,
            laser: None,
            links,
        })
    }

    /// Names `laser_link` the 2D lidar and renames that link `laser_frame` (in the static
    /// transforms and link poses too).
    pub fn with_laser(mut self, laser_link: &str, laser_frame: &str) -> Result<Self, RobotError> {
        let base_t_sensor = self.link_pose(laser_link, "laser")?;
        if laser_link != laser_frame {
            self.links.remove(laser_link);
            self.links.insert(laser_frame.into(), base_t_sensor);
            for s in &mut self.statics {
                for name in [&mut s.parent, &mut s.child] {
                    if name == laser_link {
                        *name = laser_frame.into();
                    }
                }
            }
        }
        self.laser = Some(Mount {
            frame: laser_frame.into(),
            base_t_sensor,
        });
        Ok(self)
    }

    /// The 2D lidar (see [`RobotModel::with_laser`]).
    pub fn laser(&self) -> Result<&Mount, RobotError> {
        self.laser.as_ref().ok_or(RobotError::NoLaser)
    }

    /// `base_T_link`; `role` names what the link is asked for in the error.
    pub fn link_pose(&self, link: &str, role: &'static str) -> Result<Isometry3<f64>, RobotError> {
        self.links
            .get(link)
            .copied()
            .ok_or_else(|| RobotError::NoLink {
                link: link.into(),
                role,
            })
    }

    /// Height of `link`'s origin above the floor (m), checked to be within (0, 10) m; `role`
    /// names what the link is (`scanner`) in the error.
    pub fn height_above_floor(&self, link: &str, role: &'static str) -> Result<f64, RobotError> {
        let height = self.link_pose(link, role)?.translation.vector.z - self.floor_z;
        if !(height > 0.0 && height < 10.0) {
            return Err(RobotError::Height {
                link: link.into(),
                role,
                height,
            });
        }
        Ok(height)
    }

    /// Footprint length (along x) and width (along y), m.
    pub fn footprint_size(&self) -> [f64; 2] {
        let [x0, y0, x1, y1] = self.footprint;
        [x1 - x0, y1 - y0]
    }

    /// Footprint centre in the base frame (x, y), m.
    pub fn footprint_center(&self) -> [f64; 2] {
        let [x0, y0, x1, y1] = self.footprint;
        [0.5 * (x0 + x1), 0.5 * (y0 + y1)]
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

/// The one link that is no joint's child.
fn root_link(robot: &urdf_rs::Robot) -> Result<String, RobotError> {
    robot
        .links
        .iter()
        .find(|l| !robot.joints.iter().any(|j| j.child.link == l.name))
        .map(|l| l.name.clone())
        .ok_or_else(|| {
            RobotError::Cycle(
                robot
                    .links
                    .first()
                    .map_or(String::new(), |l| l.name.clone()),
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ridgeback_urdf_gives_laser_mount_and_footprint() {
        let m = RobotModel::ridgeback("front_laser").unwrap();
        let t = m.laser().unwrap().base_t_sensor.translation.vector;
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
        assert_eq!(renamed.laser().unwrap().frame, "lidar2d_0_laser");
    }

    #[test]
    fn ridgeback_footprint_and_scanner_height_from_the_urdf() {
        let m = RobotModel::from_urdf_str(RIDGEBACK_URDF, None, "chassis_link").unwrap();
        assert_eq!(m.base_frame, "base_link");
        let [length, width] = m.footprint_size();
        assert!((length - 0.96).abs() < 1e-9, "{m:?}");
        assert!((width - 0.80).abs() < 1e-9, "{m:?}");
        assert_eq!(m.footprint_center(), [0.0, 0.0]);
        // Floor at z = -0.0259 in base_link; the scanner sits about a metre above the deck.
        assert!((m.floor_z + 0.0259).abs() < 1e-9, "{m:?}");
        let h = m.height_above_floor("faro_scanner", "scanner").unwrap();
        assert!(h > 1.0 && h < 2.0, "{h}");
    }

    #[test]
    fn broken_urdf_is_an_error() {
        let e = RobotModel::from_urdf_str("<robot", Some("base_link"), "chassis_link").unwrap_err();
        assert!(e.to_string().contains("URDF"), "{e}");
        let e = RobotModel::ridgeback("x")
            .unwrap()
            .link_pose("no_such", "laser")
            .unwrap_err();
        assert!(e.to_string().contains("no_such"), "{e}");
        let e = RobotModel::from_urdf_str(RIDGEBACK_URDF, Some("base_link"), "chassis_link")
            .unwrap()
            .with_laser("no_such", "x")
            .unwrap_err();
        assert!(e.to_string().contains("no_such"), "{e}");
    }

    #[test]
    fn a_missing_link_is_named() {
        let e = RobotModel::from_urdf_str(RIDGEBACK_URDF, None, "no_such_link").unwrap_err();
        assert!(e.to_string().contains("no_such_link"), "{e}");
        let m = RobotModel::from_urdf_str(RIDGEBACK_URDF, None, "chassis_link").unwrap();
        let e = m.height_above_floor("no_scanner", "scanner").unwrap_err();
        assert!(e.to_string().contains("no_scanner"), "{e}");
    }

    #[test]
    fn a_missing_or_broken_file_is_named() {
        let dir = std::env::temp_dir().join(format!("bimscan-core-robot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let missing = dir.join("missing.urdf");
        let e = RobotModel::from_urdf_file(&missing, None, "chassis_link").unwrap_err();
        assert!(e.to_string().contains("missing.urdf"), "{e}");
        let broken = dir.join("broken.urdf");
        std::fs::write(&broken, "<robot").unwrap();
        let e = RobotModel::from_urdf_file(&broken, None, "chassis_link").unwrap_err();
        let s = e.to_string();
        assert!(
            s.contains("broken.urdf") && s.contains("not a valid URDF"),
            "{s}"
        );
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
