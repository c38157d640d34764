//! nav_msgs/OccupancyGrid helpers: validation, cell indexing, world <-> cell.
//!
//! Layout (nav_msgs/OccupancyGrid.msg): row-major from cell (0, 0), the cell whose corner is
//! `info.origin`; column index along the origin's x axis, row index along its y axis;
//! values -1 (unknown) or 0..=100 (occupancy probability in percent).

use crate::nav_msgs::OccupancyGrid;

/// An OccupancyGrid that cannot be used as is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum GridError {
    /// `data.len() != width * height`.
    #[error(
        "OccupancyGrid data has {len} cells, width {width} x height {height} needs {expected}"
    )]
    DataLength {
        /// Cells present.
        len: usize,
        /// info.width.
        width: u32,
        /// info.height.
        height: u32,
        /// width * height.
        expected: u64,
    },
    /// Resolution zero, negative or not finite.
    #[error("OccupancyGrid resolution {0} is not a positive finite number")]
    Resolution(f32),
    /// The origin orientation is not a rotation.
    #[error("OccupancyGrid origin orientation is not a rotation (zero or non-finite quaternion)")]
    Orientation,
    /// A value outside -1..=100.
    #[error("OccupancyGrid cell {index} holds {value}, outside -1..=100")]
    Value {
        /// Cell index.
        index: usize,
        /// The value.
        value: i8,
    },
}

impl OccupancyGrid {
    /// Checks size, resolution, origin and cell values.
    pub fn validate(&self) -> Result<(), GridError> {
        let (w, h) = (self.info.width, self.info.height);
        let expected = u64::from(w) * u64::from(h);
        if self.data.len() as u64 != expected {
            return Err(GridError::DataLength {
                len: self.data.len(),
                width: w,
                height: h,
                expected,
            });
        }
        let r = self.info.resolution;
        if !(r.is_finite() && r > 0.0) {
            return Err(GridError::Resolution(r));
        }
        if self.info.origin.orientation.to_unit().is_none() {
            return Err(GridError::Orientation);
        }
        if let Some((index, &value)) = self
            .data
            .iter()
            .enumerate()
            .find(|(_, v)| !(-1..=100).contains(*v))
        {
            return Err(GridError::Value { index, value });
        }
        Ok(())
    }

    /// Index into `data` of cell (col, row), `None` outside the grid.
    pub fn index(&self, col: u32, row: u32) -> Option<usize> {
        (col < self.info.width && row < self.info.height)
            .then(|| row as usize * self.info.width as usize + col as usize)
    }

    /// Value of cell (col, row), `None` outside the grid (or if `data` is short).
    pub fn get(&self, col: u32, row: u32) -> Option<i8> {
        self.index(col, row).and_then(|i| self.data.get(i).copied())
    }

    /// (col, row) of an index into `data`.
    pub fn cell_of_index(&self, index: usize) -> Option<(u32, u32)> {
        let w = self.info.width as usize;
        (w > 0 && index < w * self.info.height as usize)
            .then(|| ((index % w) as u32, (index / w) as u32))
    }

    /// World (frame_id) coordinates of the centre of cell (col, row), honouring the origin's
    /// position and yaw.
    pub fn cell_center(&self, col: u32, row: u32) -> [f64; 2] {
        let r = f64::from(self.info.resolution);
        let (lx, ly) = ((f64::from(col) + 0.5) * r, (f64::from(row) + 0.5) * r);
        let o = &self.info.origin;
        let yaw = o.orientation.yaw().unwrap_or(0.0);
        let (s, c) = yaw.sin_cos();
        [
            o.position.x + c * lx - s * ly,
            o.position.y + s * lx + c * ly,
        ]
    }

    /// The cell containing world point (x, y), `None` outside the grid.
    pub fn cell_at(&self, x: f64, y: f64) -> Option<(u32, u32)> {
        let r = f64::from(self.info.resolution);
        if !(r.is_finite() && r > 0.0) {
            return None;
        }
        let o = &self.info.origin;
        let yaw = o.orientation.yaw().unwrap_or(0.0);
        let (s, c) = yaw.sin_cos();
        let (dx, dy) = (x - o.position.x, y - o.position.y);
        let (lx, ly) = (c * dx + s * dy, -s * dx + c * dy);
        let (col, row) = ((lx / r).floor(), (ly / r).floor());
        let inside = col >= 0.0
            && row >= 0.0
            && col < f64::from(self.info.width)
            && row < f64::from(self.info.height);
        inside.then_some((col as u32, row as u32))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry_msgs::{Point, Pose, Quaternion};

    fn grid(yaw: f64) -> OccupancyGrid {
        let mut g = OccupancyGrid::default();
        g.info.width = 4;
        g.info.height = 3;
        g.info.resolution = 0.5;
        g.info.origin = Pose {
            position: Point {
                x: 10.0,
                y: -2.0,
                z: 0.0,
            },
            orientation: Quaternion::from_yaw(yaw),
        };
        g.data = (0..12).map(|i| if i == 5 { 100 } else { 0 }).collect();
        g
    }

    #[test]
    fn cell_centres_map_back_to_their_cells() {
        for yaw in [0.0, 0.7, -2.5] {
            let g = grid(yaw);
            g.validate().unwrap();
            for row in 0..3 {
                for col in 0..4 {
                    let [x, y] = g.cell_center(col, row);
                    assert_eq!(g.cell_at(x, y), Some((col, row)));
                }
            }
        }
        let g = grid(0.0);
        assert_eq!(g.cell_center(0, 0), [10.25, -1.75]);
        assert_eq!(g.cell_at(9.99, -1.0), None);
        assert_eq!(g.get(1, 1), Some(100));
        assert_eq!(g.index(4, 0), None);
        assert_eq!(g.cell_of_index(5), Some((1, 1)));
    }

    #[test]
    fn bad_grids_are_named() {
        let mut g = grid(0.0);
        g.data.pop();
        assert!(matches!(
            g.validate(),
            Err(GridError::DataLength { len: 11, .. })
        ));
        let mut g = grid(0.0);
        g.data[3] = 101;
        assert_eq!(
            g.validate(),
            Err(GridError::Value {
                index: 3,
                value: 101
            })
        );
        let mut g = grid(0.0);
        g.info.resolution = f32::NAN;
        assert!(matches!(g.validate(), Err(GridError::Resolution(_))));
    }
}
