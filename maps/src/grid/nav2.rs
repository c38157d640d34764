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

/// Default of [`MapLimits::max_cells`]: 2^28 cells (16384 x 16384, 820 m square at 5 cm).
pub const DEFAULT_MAX_CELLS: usize = 1 << 28;

/// What [`read_map_with_limits`] accepts from an untrusted map.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct MapLimits {
    /// Most cells (image width x height) a map may have.
    pub max_cells: usize,
}

impl Default for MapLimits {
    fn default() -> Self {
        Self {
            max_cells: DEFAULT_MAX_CELLS,
        }
    }
}

/// Reads a Nav2 map (YAML and its PGM/PNG image).
pub fn read_map(yaml_path: &Path) -> Result<OccupancyGrid, MapIoError> {
    read_map_with_limits(yaml_path, &MapLimits::default())
}

/// Checks the numbers of a parsed map YAML: each error names the field.
fn check_yaml(meta: &MapYaml) -> Result<(), String> {
    if meta.origin.len() != 3 {
        return Err(format!(
            "origin must have 3 elements [x, y, yaw], got {}",
            meta.origin.len()
        ));
    }
    if !(meta.resolution.is_finite() && meta.resolution > 0.0) {
        return Err(format!(
            "resolution must be a positive number, got {}",
            meta.resolution
        ));
    }
    for (name, v) in ["origin x", "origin y", "origin yaw"]
        .iter()
        .zip(&meta.origin)
    {
        if !v.is_finite() {
            return Err(format!("{name} must be a finite number, got {v}"));
        }
    }
    for (name, v) in [
        ("occupied_thresh", meta.occupied_thresh),
        ("free_thresh", meta.free_thresh),
    ] {
        if !(0.0..=1.0).contains(&v) {
            return Err(format!("{name} must be a number in 0..1, got {v}"));
        }
    }
    if meta.origin[2].abs() > 1e-9 {
        return Err(format!(
            "origin yaw {} is not supported: bimscan grids are axis aligned (yaw 0)",
            meta.origin[2]
        ));
    }
    Ok(())
}

/// [`read_map`] with explicit limits.
pub fn read_map_with_limits(
    yaml_path: &Path,
    limits: &MapLimits,
) -> Result<OccupancyGrid, MapIoError> {
    let text = std::fs::read_to_string(yaml_path).map_err(|source| MapIoError::Io {
        path: yaml_path.into(),
        source,
    })?;
    let bad = |reason: String| MapIoError::Yaml {
        path: yaml_path.into(),
        reason,
    };
    let meta: MapYaml = serde_yaml::from_str(&text).map_err(|e| bad(e.to_string()))?;
    check_yaml(&meta).map_err(bad)?;
    let image_path = {
        let p = Path::new(&meta.image);
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            yaml_path.parent().unwrap_or(Path::new(".")).join(p)
        }
    };
    let img = image_decode(&image_path, limits)?;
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

fn image_decode(path: &Path, limits: &MapLimits) -> Result<GreyImage, MapIoError> {
    let bytes = std::fs::read(path).map_err(|source| MapIoError::Io {
        path: path.into(),
        source,
    })?;
    let bad = |reason: String| MapIoError::Image {
        path: path.into(),
        reason,
    };
    if bytes.starts_with(b"P5") || bytes.starts_with(b"P2") {
        return parse_pgm(&bytes, limits).map_err(bad);
    }
    let reader = image::ImageReader::new(std::io::Cursor::new(&bytes))
        .with_guessed_format()
        .map_err(|e| bad(e.to_string()))?;
    let (w, h) = reader.into_dimensions().map_err(|e| bad(e.to_string()))?;
    check_cells(w as usize, h as usize, limits).map_err(bad)?;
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

/// `width x height` cells within the limit, or why not.
fn check_cells(width: usize, height: usize, limits: &MapLimits) -> Result<usize, String> {
    width
        .checked_mul(height)
        .filter(|&n| n <= limits.max_cells)
        .ok_or_else(|| {
            format!(
                "image of {width}x{height} pixels exceeds the limit of {} cells (MapLimits::max_cells)",
                limits.max_cells
            )
        })
}

/// Parses binary (P5) or ASCII (P2) PGM with maxval ≤ 255; values are rescaled to 0..255.
fn parse_pgm(bytes: &[u8], limits: &MapLimits) -> Result<GreyImage, String> {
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
    if width == 0 || height == 0 {
        return Err(format!("PGM width {width} x height {height}: empty image"));
    }
    if !(1..=255).contains(&maxval) {
        return Err(format!("PGM maxval {maxval} is not in 1..=255"));
    }
    let n = check_cells(width, height, limits)?;
    let scale = |v: usize| ((v * 255 + maxval / 2) / maxval).min(255) as u8;
    let grey = if binary {
        pos += 1; // the single whitespace after maxval
        let data = bytes.get(pos..pos.saturating_add(n)).ok_or_else(|| {
            format!(
                "PGM data is short: {} bytes for {width}x{height}",
                bytes.len().saturating_sub(pos)
            )
        })?;
        if let Some(v) = data.iter().find(|&&v| v as usize > maxval) {
            return Err(format!("PGM value {v} is above maxval {maxval}"));
        }
        data.iter().map(|&v| scale(v as usize)).collect()
    } else {
        let text = std::str::from_utf8(&bytes[pos..]).map_err(|_| "PGM text is not ASCII")?;
        let vals: Vec<u8> = text
            .split_ascii_whitespace()
            .take(n)
            .map(|t| match t.parse::<usize>() {
                Ok(v) if v <= maxval => Ok(scale(v)),
                Ok(v) => Err(format!("PGM value {v} is above maxval {maxval}")),
                Err(_) => Err(format!("bad PGM value {t:?}")),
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

/// Limits the fuzz entry point uses.
#[doc(hidden)]
pub const FUZZ_LIMITS: MapLimits = MapLimits { max_cells: 1 << 22 };

/// A Nav2 map from untrusted bytes, for the fuzz target and the regression tests: the input
/// is the YAML text, a NUL byte, then the image file (PGM or PNG; `image:` is replaced by the
/// image's temporary name). Must never panic.
#[doc(hidden)]
pub fn fuzz_map(bytes: &[u8]) {
    let (yaml, image) = match bytes.iter().position(|&b| b == 0) {
        Some(i) => (&bytes[..i], &bytes[i + 1..]),
        None => (bytes, &[][..]),
    };
    let dir = std::env::temp_dir().join(format!(
        "bimscan-nav2-fuzz-{}-{:?}",
        std::process::id(),
        std::thread::current().id()
    ));
    if std::fs::create_dir_all(&dir).is_err() {
        return;
    }
    let yaml = String::from_utf8_lossy(yaml);
    let yaml: String = yaml
        .lines()
        .map(|l| {
            if l.trim_start().starts_with("image:") {
                "image: map.pgm\n".to_string()
            } else {
                format!("{l}\n")
            }
        })
        .collect();
    let yaml_path = dir.join("map.yaml");
    if std::fs::write(&yaml_path, yaml).is_ok()
        && std::fs::write(dir.join("map.pgm"), image).is_ok()
    {
        let _ = read_map_with_limits(&yaml_path, &FUZZ_LIMITS);
    }
    let _ = std::fs::remove_dir_all(&dir);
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
        let err = parse_pgm(b"P5\n4 4\n255\n\x00\x00", &MapLimits::default()).unwrap_err();
        assert!(err.contains("short"), "{err}");
    }

    fn read_yaml(yaml: &str, pgm: &[u8]) -> Result<OccupancyGrid, MapIoError> {
        let dir = tempfile::tempdir().unwrap();
        std::fs::write(dir.path().join("m.pgm"), pgm).unwrap();
        let path = dir.path().join("hostile.yaml");
        std::fs::write(&path, yaml).unwrap();
        read_map(&path)
    }

    #[test]
    fn non_finite_origin_resolution_or_thresholds_are_refused_naming_the_field() {
        let pgm = b"P5\n2 2\n255\n\x00\x00\xfe\xfe";
        let ok = "image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, 0.0]\n";
        assert!(read_yaml(ok, pgm).is_ok());
        for (yaml, field) in [
            (
                "image: m.pgm\nresolution: .nan\norigin: [0.0, 0.0, 0.0]\n",
                "resolution",
            ),
            (
                "image: m.pgm\nresolution: .inf\norigin: [0.0, 0.0, 0.0]\n",
                "resolution",
            ),
            (
                "image: m.pgm\nresolution: 0.05\norigin: [.nan, 0.0, 0.0]\n",
                "origin x",
            ),
            (
                "image: m.pgm\nresolution: 0.05\norigin: [0.0, -.inf, 0.0]\n",
                "origin y",
            ),
            (
                "image: m.pgm\nresolution: 0.05\norigin: [0.0, 0.0, .nan]\n",
                "origin yaw",
            ),
            (
                "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\noccupied_thresh: .nan\n",
                "occupied_thresh",
            ),
            (
                "image: m.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nfree_thresh: 7\n",
                "free_thresh",
            ),
        ] {
            let err = read_yaml(yaml, pgm).unwrap_err().to_string();
            assert!(
                err.contains(field) && err.contains("hostile.yaml"),
                "{field}: {err}"
            );
        }
    }

    #[test]
    fn pgm_header_arithmetic_is_checked() {
        let limits = MapLimits::default();
        for (pgm, want) in [
            (
                &b"P5\n4294967296 4294967296\n255\n"[..],
                "exceeds the limit",
            ),
            (b"P5\n18446744073709551615 2\n255\n", "exceeds the limit"),
            (b"P5\n100000 100000\n255\n", "exceeds the limit"),
            (b"P5\n0 5\n255\n", "empty image"),
            (b"P5\n2 1\n0\n\x00\x00", "maxval 0"),
            (b"P5\n2 1\n65535\n\x00\x00", "maxval 65535"),
            (b"P5\n2 1\n100\n\x00\xff", "above maxval"),
            // v * 255 used to overflow for a huge ascii value.
            (b"P2\n2 1\n255\n1 99999999999999999\n", "above maxval"),
        ] {
            let err = parse_pgm(pgm, &limits).unwrap_err();
            assert!(err.contains(want), "{want}: {err}");
        }
        let small = MapLimits { max_cells: 3 };
        let err = parse_pgm(b"P5\n2 2\n255\n\x00\x00\x00\x00", &small).unwrap_err();
        assert!(err.contains("max_cells"), "{err}");
    }
}
