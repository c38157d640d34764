//! PNG previews of occupancy grids (row 0 of the image is the top, max y, as the PGM).

use std::path::Path;

use super::OccupancyGrid;

/// Errors writing a preview.
#[derive(Debug, thiserror::Error)]
pub enum PreviewError {
    /// Encoding or writing failed.
    #[error("cannot write preview {path}: {reason}")]
    Write {
        /// The file.
        path: std::path::PathBuf,
        /// Why.
        reason: String,
    },
}

/// Writes an 8-bit grey PNG: occupied black, free white, unknown grey (205), as map_server
/// images look.
pub fn write_png(grid: &OccupancyGrid, path: &Path) -> Result<(), PreviewError> {
    let g = grid.geometry;
    let mut pixels = Vec::with_capacity(g.len());
    for row_img in 0..g.height {
        let row = g.height - 1 - row_img;
        for col in 0..g.width {
            pixels.push(match grid.get(col, row) {
                v if v < 0 => 205u8,
                v if v >= 65 => 0,
                v if v <= 25 => 254,
                _ => 205,
            });
        }
    }
    image::save_buffer(
        path,
        &pixels,
        g.width as u32,
        g.height as u32,
        image::ExtendedColorType::L8,
    )
    .map_err(|e| PreviewError::Write {
        path: path.to_path_buf(),
        reason: e.to_string(),
    })
}
