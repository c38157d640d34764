//! 2D occupancy grids in ROS semantics (`nav_msgs/OccupancyGrid`).

pub mod morphology;
pub mod nav2;
pub mod preview;
pub mod raster;
pub mod raycast;
pub mod rooms;
pub mod ros;

use serde::{Deserialize, Serialize};

/// Cell value of an unknown cell.
pub const UNKNOWN: i8 = -1;
/// Cell value of a free cell.
pub const FREE: i8 = 0;
/// Cell value of an occupied cell.
pub const OCCUPIED: i8 = 100;

/// Where a grid sits in its frame and how fine it is.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct GridGeometry {
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// Cell edge in metres.
    pub resolution: f64,
    /// World position (frame `map`) of the corner of cell (0, 0); the grid is axis aligned
    /// (origin yaw 0), as bimscan writes all its maps.
    pub origin: [f64; 2],
}

impl GridGeometry {
    /// World coordinates of the centre of cell (`col`, `row`).
    pub fn cell_center(&self, col: usize, row: usize) -> [f64; 2] {
        [
            self.origin[0] + (col as f64 + 0.5) * self.resolution,
            self.origin[1] + (row as f64 + 0.5) * self.resolution,
        ]
    }

    /// The cell containing world point (`x`, `y`), or `None` outside the grid.
    pub fn cell_of(&self, x: f64, y: f64) -> Option<(usize, usize)> {
        let c = ((x - self.origin[0]) / self.resolution).floor();
        let r = ((y - self.origin[1]) / self.resolution).floor();
        if c < 0.0 || r < 0.0 || c >= self.width as f64 || r >= self.height as f64 {
            return None;
        }
        Some((c as usize, r as usize))
    }

    /// Number of cells.
    pub fn len(&self) -> usize {
        self.width * self.height
    }

    /// True for a grid without cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// An occupancy grid: row-major from cell (0, 0) at the origin, rows going +y, values
/// [`UNKNOWN`], or 0..=100 occupancy probability in percent.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct OccupancyGrid {
    /// Size, resolution and placement.
    pub geometry: GridGeometry,
    /// `width * height` cells, row-major.
    pub data: Vec<i8>,
}

impl OccupancyGrid {
    /// A grid with every cell set to `value`.
    pub fn filled(geometry: GridGeometry, value: i8) -> Self {
        Self {
            geometry,
            data: vec![value; geometry.len()],
        }
    }

    /// Index of cell (`col`, `row`) in [`Self::data`].
    pub fn index(&self, col: usize, row: usize) -> usize {
        row * self.geometry.width + col
    }

    /// Value of cell (`col`, `row`).
    pub fn get(&self, col: usize, row: usize) -> i8 {
        self.data[self.index(col, row)]
    }

    /// Sets cell (`col`, `row`).
    pub fn set(&mut self, col: usize, row: usize, value: i8) {
        let i = self.index(col, row);
        self.data[i] = value;
    }

    /// True when the cell is occupied at the Nav2 default threshold (≥ 65 %).
    pub fn is_occupied(&self, col: usize, row: usize) -> bool {
        self.get(col, row) >= 65
    }

    /// True when the cell is free at the Nav2 default threshold (0 ≤ p ≤ 25 %).
    pub fn is_free(&self, col: usize, row: usize) -> bool {
        (0..=25).contains(&self.get(col, row))
    }
}
