//! Robot footprint and scanner height, from the URDF (`urdf-rs`) or from parameters.

use std::collections::HashMap;

use nalgebra::{Isometry3, Translation3, UnitQuaternion, Vector3};

use crate::error::PlanError;
use crate::params::PlannerParams;

/// The geometry the planner needs from the robot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotModel {
    /// Footprint length along the robot's x axis, m (padding included).
    pub length_m: f64,
    /// Footprint width along y, m (padding included).
    pub width_m: f64,
    /// Footprint centre in the robot frame (x, y), m.
    pub center_offset: [f64; 2],
    /// Scanner optical centre above the floor, m.
    pub scanner_height_m: f64,
}

impl RobotModel {
    /// Radius of the largest circle inside the footprint, m: the clearance a path needs.
    pub fn inscribed_radius_m(&self) -> f64 {
        0.5 * self.length_m.min(self.width_m)
    }
}

/// Scanner height used when neither a URDF nor `scanner.mount_height_m` says otherwise.
pub const DEFAULT_SCANNER_HEIGHT_M: f64 = 1.3;

/// Builds the robot model from `params` (reading the URDF when one is named).
pub fn robot_model(params: &PlannerParams) -> Result<RobotModel, PlanError> {
    let r = &params.robot;
    let mut model = RobotModel {
        length_m: r.length_m + 2.0 * r.padding_m,
        width_m: r.width_m + 2.0 * r.padding_m,
        center_offset: [0.0, 0.0],
        scanner_height_m: params
            .scanner
            .mount_height_m
            .unwrap_or(DEFAULT_SCANNER_HEIGHT_M),
    };
    if let Some(path) = &r.urdf {
        let text = std::fs::read_to_string(path).map_err(|e| PlanError::Urdf {
            path: path.clone(),
            reason: e.to_string(),
        })?;
        let from_urdf =
            model_from_urdf(&text, &r.footprint_link, &r.scanner_link).map_err(|reason| {
                PlanError::Urdf {
                    path: path.clone(),
                    reason,
                }
            })?;
        model.length_m = from_urdf.length_m + 2.0 * r.padding_m;
        model.width_m = from_urdf.width_m + 2.0 * r.padding_m;
        model.center_offset = from_urdf.center_offset;
        if params.scanner.mount_height_m.is_none() {
            model.scanner_height_m = from_urdf.scanner_height_m;
        }
    }
    Ok(model)
}

/// Footprint = the collision box of `footprint_link` (projected to the floor); scanner
/// height = z of `scanner_link` above the lowest point of the robot's geometry (the wheels
/// touch the floor there).
pub fn model_from_urdf(
    text: &str,
    footprint_link: &str,
    scanner_link: &str,
) -> Result<RobotModel, String> {
    let robot = urdf_rs::read_from_string(text).map_err(|e| format!("not a valid URDF: {e}"))?;
    // Pose of every link in the root link's frame, by walking the joint tree.
    let mut parent_of: HashMap<&str, &urdf_rs::Joint> = HashMap::new();
    for j in &robot.joints {
        parent_of.insert(j.child.link.as_str(), j);
    }
    let pose_of = |link: &str| -> Result<Isometry3<f64>, String> {
        let mut pose = Isometry3::identity();
        let mut cur = link.to_string();
        let mut guard = 0;
        while let Some(j) = parent_of.get(cur.as_str()) {
            pose = to_iso(&j.origin) * pose;
            cur = j.parent.link.clone();
            guard += 1;
            if guard > robot.joints.len() + 1 {
                return Err(format!("joint cycle through link {link}"));
            }
        }
        Ok(pose)
    };
    let link = robot
        .links
        .iter()
        .find(|l| l.name == footprint_link)
        .ok_or_else(|| format!("no link named {footprint_link:?} for the footprint"))?;
    let (size, origin) = link
        .collision
        .iter()
        .find_map(|c| match &c.geometry {
            urdf_rs::Geometry::Box { size } => Some((size.0, &c.origin)),
            _ => None,
        })
        .ok_or_else(|| format!("link {footprint_link:?} has no collision box"))?;
    if !size.iter().all(|v| v.is_finite() && *v > 0.0) {
        return Err(format!(
            "collision box of {footprint_link:?} has a bad size {size:?}"
        ));
    }
    let box_pose = pose_of(footprint_link)? * to_iso(origin);
    let yaw = box_pose.rotation.euler_angles().2;
    // Axis-aligned extent of the (possibly yawed) box in the robot frame.
    let (c, s) = (yaw.cos().abs(), yaw.sin().abs());
    let length = size[0] * c + size[1] * s;
    let width = size[0] * s + size[1] * c;

    // Lowest geometry point = the floor.
    let mut floor_z = f64::INFINITY;
    for l in &robot.links {
        let lp = pose_of(&l.name)?;
        let geoms = l
            .visual
            .iter()
            .map(|v| (&v.origin, &v.geometry))
            .chain(l.collision.iter().map(|c| (&c.origin, &c.geometry)));
        for (o, g) in geoms {
            let p = lp * to_iso(o);
            let z = p.translation.vector.z;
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
        return Err("no link geometry to find the floor from".into());
    }
    if !robot.links.iter().any(|l| l.name == scanner_link) {
        return Err(format!("no link named {scanner_link:?} for the scanner"));
    }
    let scanner_z = pose_of(scanner_link)?.translation.vector.z;
    let scanner_height_m = scanner_z - floor_z;
    if !(scanner_height_m > 0.0 && scanner_height_m < 10.0) {
        return Err(format!(
            "scanner link {scanner_link:?} is {scanner_height_m:.3} m above the floor"
        ));
    }
    Ok(RobotModel {
        length_m: length,
        width_m: width,
        center_offset: [box_pose.translation.vector.x, box_pose.translation.vector.y],
        scanner_height_m,
    })
}

fn to_iso(p: &urdf_rs::Pose) -> Isometry3<f64> {
    let t = Translation3::from(Vector3::new(p.xyz.0[0], p.xyz.0[1], p.xyz.0[2]));
    let r = UnitQuaternion::from_euler_angles(p.rpy.0[0], p.rpy.0[1], p.rpy.0[2]);
    Isometry3::from_parts(t, r)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ridgeback_urdf() -> String {
        let p = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../sim_base/urdf/ridgeback.urdf"
        );
        std::fs::read_to_string(p)
            .expect("the sim helper's Ridgeback URDF at nodes/sim_base/urdf/ridgeback.urdf")
    }

    #[test]
    fn ridgeback_footprint_and_scanner_height_from_the_urdf() {
        let m = model_from_urdf(&ridgeback_urdf(), "chassis_link", "faro_scanner").unwrap();
        assert!((m.length_m - 0.96).abs() < 1e-9, "{m:?}");
        assert!((m.width_m - 0.80).abs() < 1e-9, "{m:?}");
        // Floor at z = -0.0259 in base_link; the scanner sits about a metre above the deck.
        assert!(
            m.scanner_height_m > 1.0 && m.scanner_height_m < 2.0,
            "{m:?}"
        );
    }

    #[test]
    fn a_missing_link_is_named() {
        let e = model_from_urdf(&ridgeback_urdf(), "no_such_link", "faro_scanner").unwrap_err();
        assert!(e.contains("no_such_link"), "{e}");
        let e = model_from_urdf("<robot", "a", "b").unwrap_err();
        assert!(e.contains("URDF"), "{e}");
    }
}
