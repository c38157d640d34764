//! Nav2 map_server map files: a YAML description plus a PGM/PNG image.
//!
//! Reading follows `nav2_map_server/src/map_io.cpp` (`loadMapYaml`, `loadMapFromFile`):
//! p = (255 − v) / 255 (or v / 255 when `negate`), p ≥ `occupied_thresh` → 100,
//! p ≤ `free_thresh` → 0, otherwise −1 in trinary mode or scaled in `scale` mode, raw value
//! in `raw` mode; image row 0 is the top of the map. Writing is trinary as `map_saver` does:
//! 254 free, 0 occupied, 205 unknown, with `free_thresh: 0.196` so that 205 loads back as
//! unknown (Nav2's default 0.25 would read it as free).

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};

use super::{GridGeometry, OccupancyGrid, FREE, OCCUPIED, UNKNOWN};

/// What can go wrong with a Nav2 map.
#[derive(Debug, thiserror::Error)]
pub enum MapIoError {
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// The YAML is not a valid Nav2 map description.
    #[error("{path}: invalid map YAML: {reason}")]
    Yaml {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
    /// The image is missing, unreadable or of the wrong kind.
    #[error("{path}: invalid map image: {reason}")]
    Image {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        reason: String,
    },
}

/// How image values become cell values (Nav2's `mode`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "lowercase")]
pub enum MapMode {
    /// Free, occupied or unknown.
    #[default]
    Trinary,
    /// Occupancy scaled between the thresholds.
    Scale,
    /// The pixel value is the cell value.
    Raw,
}

/// The keys of a Nav2 map YAML file, with their Nav2 defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct MapYaml {
    /// Image path, relative to the YAML file's folder unless absolute.
    pub image: String,
    /// Metres per cell.
    pub resolution: f64,
    /// `[x, y, yaw]` of the lower-left pixel.
    pub origin: Vec<f64>,
    /// Pixels whose occupancy is above this are occupied.
    #[serde(default = "default_occupied")]
    pub occupied_thresh: f64,
    /// Pixels whose occupancy is below this are free.
    #[serde(default = "default_free")]
    pub free_thresh: f64,
    /// Invert the image's meaning (Nav2 accepts 0/1 or a bool).
    #[serde(default, deserialize_with = "bool_or_int")]
    pub negate: bool,
    /// Value interpretation.
    #[serde(default)]
    pub mode: MapMode,
}

fn default_occupied() -> f64 {
    0.65
}
fn default_free() -> f64 {
    0.25
}

fn bool_or_int<'de, D: serde::Deserializer<'de>>(d: D) -> Result<bool, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum B {
        Bool(bool),
        Int(i64),
    }
    Ok(match B::deserialize(d)? {
        B::Bool(b) => b,
        B::Int(i) => i != 0,
    })
}

/// Reads a Nav2 map (YAML and its PGM/PNG image).
pub fn read_map(yaml_path: &Path) -> Result<OccupancyGrid, MapIoError> {
    let text = std::fs::read_to_string(yaml_path).map_err(|source| MapIoError::Io {
        path: yaml_path.into(),
        source,
    })?;
    let bad = |reason: String| MapIoError::Yaml {
        path: yaml_path.into(),
        reason,
    };
    let meta: MapYaml = serde_yaml::from_str(&text).map_err(|e| bad(e.to_string()))?;
    if meta.origin.len() != 3 {
        return Err(bad(format!(
            "origin must have 3 elements [x, y, yaw], got {}",
            meta.origin.len()
        )));
    }
    if !(meta.resolution.is_finite() && meta.resolution > 0.0) {
        return Err(bad(format!(
            "resolution must be a positive number, got {}",
            meta.resolution
        )));
    }
    if meta.origin[2].abs() > 1e-9 {
        return Err(bad(format!(
            "origin yaw {} is not supported: bimscan grids are axis aligned (yaw 0)",
            meta.origin[2]
        )));
    }
    let image_path = {
        let p = Path::new(&meta.image);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            yaml_path.parent().unwrap_or(Path::new(".")).join(p)
        }
    };
    let img = image_decode(&image_path)?;
    let geometry = GridGeometry {
        width: img.width,
        height: img.height,
        resolution: meta.resolution,
        origin: [meta.origin[0], meta.origin[1]],
    };
    let mut grid = OccupancyGrid::filled(geometry, UNKNOWN);
    for row_img in 0..img.height {
        // Image row 0 is the top of the map; grid row 0 is the bottom.
        let row = img.height - 1 - row_img;
        for col in 0..img.width {
            let (v, alpha) = img.pixel(col, row_img);
            let value = if meta.mode == MapMode::Raw {
                v as i8
            } else if alpha < 255 {
                UNKNOWN
            } else {
                let p = if meta.negate {
                    v as f64 / 255.0
                } else {
                    (255.0 - v as f64) / 255.0
                };
                if p > meta.occupied_thresh {
                    OCCUPIED
                } else if p < meta.free_thresh {
                    FREE
                } else if meta.mode == MapMode::Scale {
                    (99.0 * (p - meta.free_thresh) / (meta.occupied_thresh - meta.free_thresh))
                        .round() as i8
                } else {
                    UNKNOWN
                }
            };
            grid.set(col, row, value);
        }
    }
    Ok(grid)
}

/// Writes a trinary Nav2 map: `<stem>.yaml` and `<stem>.pgm` (P5) next to it.
pub fn write_map(grid: &OccupancyGrid, yaml_path: &Path) -> Result<(), MapIoError> {
    let pgm_path = yaml_path.with_extension("pgm");
    let g = grid.geometry;
    let mut pgm = format!("P5\n# bimscan map\n{} {}\n255\n", g.width, g.height).into_bytes();
    pgm.reserve(g.len());
    for row_img in 0..g.height {
        let row = g.height - 1 - row_img;
        for col in 0..g.width {
            let v = grid.get(col, row);
            pgm.push(match v {
                v if v < 0 => 205,
                v if v >= 65 => 0,
                v if v <= 25 => 254,
                _ => 205,
            });
        }
    }
    std::fs::write(&pgm_path, pgm).map_err(|source| MapIoError::Io {
        path: pgm_path.clone(),
        source,
    })?;
    let image = pgm_path
        .file_name()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_default();
    let yaml = format!(
        "image: {image}\nmode: trinary\nresolution: {}\norigin: [{}, {}, 0.0]\nnegate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\n",
        g.resolution, g.origin[0], g.origin[1]
    );
    std::fs::write(yaml_path, yaml).map_err(|source| MapIoError::Io {
        path: yaml_path.into(),
        source,
    })
}

/// A decoded grey image with optional alpha.
#[derive(Debug)]
struct GreyImage {
    width: usize,
    height: usize,
    grey: Vec<u8>,
    alpha: Option<Vec<u8>>,
}

impl GreyImage {
    fn pixel(&self, col: usize, row: usize) -> (u8, u8) {
        let i = row * self.width + col;
        (self.grey[i], self.alpha.as_ref().map_or(255, |a| a[i]))
    }
}

fn image_decode(path: &Path) -> Result<GreyImage, MapIoError> {
    let bytes = std::fs::read(path).map_err(|source| MapIoError::Io {
        path: path.into(),
        source,
    })?;
    let bad = |reason: String| MapIoError::Image {
        path: path.into(),
        reason,
    };
    if bytes.starts_with(b"P5") || bytes.starts_with(b"P2") {
        return parse_pgm(&bytes).map_err(bad);
    }
    let img = image::load_from_memory(&bytes).map_err(|e| bad(e.to_string()))?;
    let has_alpha = img.color().has_alpha();
    let la = img.to_luma_alpha8();
    let (w, h) = (la.width() as usize, la.height() as usize);
    let raw = la.into_raw();
    let grey = raw.iter().step_by(2).copied().collect();
    let alpha = has_alpha.then(|| raw.iter().skip(1).step_by(2).copied().collect());
    Ok(GreyImage {
        width: w,
        height: h,
        grey,
        alpha,
    })
}

/// Parses binary (P5) or ASCII (P2) PGM with maxval ≤ 255; values are rescaled to 0..255.
fn parse_pgm(bytes: &[u8]) -> Result<GreyImage, String> {
    let binary = bytes.starts_with(b"P5");
    let mut pos = 2;
    let mut header = [0usize; 3];
    for slot in header.iter_mut() {
        loop {
            while pos < bytes.len() && bytes[pos].is_ascii_whitespace() {
                pos += 1;
            }
            if pos < bytes.len() && bytes[pos] == b'#' {
                while pos < bytes.len() && bytes[pos] != b'\n' {
                    pos += 1;
                }
            } else {
                break;
            }
        }
        let start = pos;
        while pos < bytes.len() && bytes[pos].is_ascii_digit() {
            pos += 1;
        }
        *slot = std::str::from_utf8(&bytes[start..pos])
            .ok()
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| "PGM header is truncated or not numeric".to_string())?;
    }
    let [width, height, maxval] = header;
    if width == 0 || height == 0 || !(1..=255).contains(&maxval) {
        return Err(format!("unsupported PGM {width}x{height} maxval {maxval}"));
    }
    let n = width.checked_mul(height).ok_or("PGM size overflows")?;
    let scale = |v: usize| ((v * 255 + maxval / 2) / maxval).min(255) as u8;
    let grey = if binary {
        pos += 1; // the single whitespace after maxval
        let data = bytes.get(pos..pos + n).ok_or_else(|| {
            format!(
                "PGM data is short: {} bytes for {width}x{height}",
                bytes.len().saturating_sub(pos)
            )
        })?;
        data.iter().map(|&v| scale(v as usize)).collect()
    } else {
        let text = std::str::from_utf8(&bytes[pos..]).map_err(|_| "PGM text is not ASCII")?;
        let vals: Vec<u8> = text
            .split_ascii_whitespace()
            .take(n)
            .map(|t| {
                t.parse::<usize>()
                    .map(scale)
                    .map_err(|_| format!("bad PGM value {t:?}"))
            })
            .collect::<Result<_, _>>()?;
        if vals.len() != n {
            return Err(format!("PGM data is short: {} of {n} values", vals.len()));
        }
        vals
    };
    Ok(GreyImage {
        width,
        height,
        grey,
        alpha: None,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_keeps_cells_and_origin() {
        let geometry = GridGeometry {
            width: 7,
            height: 5,
            resolution: 0.05,
            origin: [-1.25, 2.5],
        };
        let mut grid = OccupancyGrid::filled(geometry, FREE);
        grid.set(0, 0, OCCUPIED);
        grid.set(6, 4, UNKNOWN);
        grid.set(3, 1, OCCUPIED);
        let dir = std::env::temp_dir().join(format!("bimscan-nav2-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let yaml = dir.join("map.yaml");
        write_map(&grid, &yaml).unwrap();
        let back = read_map(&yaml).unwrap();
        assert_eq!(back, grid);
        std::fs::remove_dir_all(dir).ok();
    }

    #[test]
    fn short_pgm_is_a_clear_error() {
        let err = parse_pgm(b"P5\n4 4\n255\n\x00\x00").unwrap_err();
        assert!(err.contains("short"), "{err}");
    }
}
