//! The geometry the pipeline produces: cylinders, pipes, elbows and the `pipes.json` layout.

use nalgebra::{Point3, Unit, Vector3};
use serde::{Deserialize, Serialize};

/// An infinite cylinder: a point on the axis, the unit axis direction and the radius (metres).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// A point on the axis.
    pub point: Point3<f64>,
    /// Unit axis direction.
    pub axis: Unit<Vector3<f64>>,
    /// Radius.
    pub radius: f64,
}

impl Cylinder {
    /// Distance from `p` to the axis line.
    pub fn axis_distance(&self, p: &Point3<f64>) -> f64 {
        let q = p - self.point;
        (q - self.axis.into_inner() * q.dot(&self.axis)).norm()
    }

    /// Signed distance from `p` to the surface (positive outside).
    pub fn surface_distance(&self, p: &Point3<f64>) -> f64 {
        self.axis_distance(p) - self.radius
    }

    /// Position of the projection of `p` along the axis, measured from `self.point`.
    pub fn axial(&self, p: &Point3<f64>) -> f64 {
        (p - self.point).dot(&self.axis)
    }

    /// The point on the axis at axial position `t`.
    pub fn at(&self, t: f64) -> Point3<f64> {
        self.point + self.axis.into_inner() * t
    }
}

/// A straight pipe found in the cloud: a finite cylinder with its evidence.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Pipe {
    /// Stable id within one run.
    pub id: u32,
    /// Axis start point (metres, cloud frame).
    pub start: [f64; 3],
    /// Axis end point.
    pub end: [f64; 3],
    /// Outside radius in metres: the catalogue radius when snapped, else the fitted one.
    pub radius: f64,
    /// Catalogue size name (e.g. "DN100") when the fit snapped to one.
    pub nominal: Option<String>,
    /// Number of inlier points supporting the fit.
    pub inliers: usize,
    /// RMS of the unsquared surface residuals of the inliers, millimetres.
    pub rms_mm: f64,
    /// BIM object type from the GeometryToBIM rules (None before that stage).
    pub bim_type: Option<String>,
}

impl Pipe {
    /// Start point.
    pub fn start_point(&self) -> Point3<f64> {
        Point3::from(self.start)
    }
    /// End point.
    pub fn end_point(&self) -> Point3<f64> {
        Point3::from(self.end)
    }
    /// Axis length.
    pub fn length(&self) -> f64 {
        (self.end_point() - self.start_point()).norm()
    }
    /// Unit direction start -> end (x axis for a degenerate pipe).
    pub fn direction(&self) -> Unit<Vector3<f64>> {
        Unit::try_new(self.end_point() - self.start_point(), 1e-12).unwrap_or(Vector3::x_axis())
    }
}

/// An elbow joining two pipes.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Elbow {
    /// Stable id within one run.
    pub id: u32,
    /// The two pipe ids it joins.
    pub pipes: [u32; 2],
    /// Intersection of the two axes (metres).
    pub corner: [f64; 3],
    /// Deflection angle in degrees (90 for a right-angle elbow, 45 for a 45° elbow).
    pub angle_deg: f64,
    /// Outside radius of the elbow pipe (metres).
    pub radius: f64,
    /// Centre-line bend radius when it could be measured, metres.
    pub bend_radius: Option<f64>,
}

/// The `pipes.json` document: exactly `frame`, `pipes`, `elbows`.
#[derive(Debug, Clone, PartialEq, Default, Serialize, Deserialize)]
pub struct PipeNetwork {
    /// Frame of all coordinates.
    pub frame: String,
    /// Straight pipes.
    pub pipes: Vec<Pipe>,
    /// Elbows.
    pub elbows: Vec<Elbow>,
}
