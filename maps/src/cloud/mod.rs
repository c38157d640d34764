//! Point clouds: the in-memory type and the primitives built on it.

use nalgebra::Point3;

/// An unorganised point cloud in one frame, structure of arrays.
///
/// Coordinates are `f32` metres in a local frame (a station or site frame): 89 M points are
/// about 1 GB as xyz. Optional attributes, when present, have exactly one entry per point.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct PointCloud {
    /// Point positions.
    pub points: Vec<Point3<f32>>,
    /// Return intensity per point, when the source has it (scanner units, usually 0..1).
    pub intensity: Option<Vec<f32>>,
    /// Colour per point, when the source has it.
    pub rgb: Option<Vec<[u8; 3]>>,
}

impl PointCloud {
    /// A cloud of bare positions.
    pub fn from_points(points: Vec<Point3<f32>>) -> Self {
        Self { points, intensity: None, rgb: None }
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.points.len()
    }

    /// True when the cloud holds no points.
    pub fn is_empty(&self) -> bool {
        self.points.is_empty()
    }
}
