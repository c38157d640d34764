//! `stations.json`, the station plan (written by `bimscan plan` and the station_planner node,
//! read by `bimscan scan`, `bimscan demo` and the tour driver):
//! `{"frame":"map","stations":[{"id","x","y","yaw","room","order"}],"coverage":{"wall":ratio,"floor":ratio},"uncovered":[[x,y],...],"rooms":N}`.

use std::path::Path;

use serde::{Deserialize, Deserializer, Serialize};

use crate::error::{read_text, FormatError};

/// The file's top level.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StationsFile {
    /// Always `map`.
    pub frame: String,
    /// Stations in tour order.
    pub stations: Vec<StationEntry>,
    /// Coverage ratios.
    pub coverage: CoverageEntry,
    /// Wall points no station sees, `[x, y]` m.
    pub uncovered: Vec<[f64; 2]>,
    /// Number of rooms.
    pub rooms: usize,
}

/// One station.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StationEntry {
    /// Id (`s01`, ...); a bare number in a hand-written file reads as its text.
    #[serde(deserialize_with = "text_or_number")]
    pub id: String,
    /// Position, m.
    pub x: f64,
    /// Position, m.
    pub y: f64,
    /// Heading, rad.
    pub yaw: f64,
    /// Room label.
    pub room: u32,
    /// Tour position, 0-based.
    pub order: usize,
}

/// Coverage ratios, 0..1.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CoverageEntry {
    /// Coverable wall surface seen.
    pub wall: f64,
    /// Floor seen.
    pub floor: f64,
}

/// An id written as text or as a number.
fn text_or_number<'de, D: Deserializer<'de>>(d: D) -> Result<String, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Id {
        Text(String),
        Number(serde_json::Number),
    }
    Ok(match Id::deserialize(d)? {
        Id::Text(s) => s,
        Id::Number(n) => n.to_string(),
    })
}

impl StationsFile {
    /// Parses the file's text and checks it ([`StationsFile::validate`]).
    pub fn from_json(text: &str) -> Result<Self, FormatError> {
        let file: Self =
            serde_json::from_str(text).map_err(|e| FormatError::Invalid(e.to_string()))?;
        file.validate()?;
        Ok(file)
    }

    /// Reads and checks a `stations.json`.
    pub fn read(path: &Path) -> Result<Self, FormatError> {
        Self::from_json(&read_text(path)?).map_err(|e| match e {
            FormatError::Invalid(m) => FormatError::Parse {
                path: path.to_path_buf(),
                message: m,
            },
            other => other,
        })
    }

    /// Writes the file (pretty JSON and a final newline).
    pub fn write(&self, path: &Path) -> Result<(), FormatError> {
        let json = serde_json::to_string_pretty(self).map_err(|e| FormatError::parse(path, e))?;
        std::fs::write(path, json + "\n").map_err(|e| FormatError::io(path, e))
    }

    /// Checks that every station pose is finite.
    pub fn validate(&self) -> Result<(), FormatError> {
        for (k, s) in self.stations.iter().enumerate() {
            for (key, v) in [("x", s.x), ("y", s.y), ("yaw", s.yaw)] {
                if !v.is_finite() {
                    return Err(FormatError::Invalid(format!(
                        "station {k}: \"{key}\" is not a finite number"
                    )));
                }
            }
        }
        Ok(())
    }

    /// The stations in tour order.
    pub fn tour(&self) -> Vec<StationEntry> {
        let mut out = self.stations.clone();
        out.sort_by_key(|s| s.order);
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file() -> StationsFile {
        StationsFile {
            frame: "map".into(),
            stations: vec![
                StationEntry {
                    id: "s02".into(),
                    x: 3.0,
                    y: 1.0,
                    yaw: 0.5,
                    room: 2,
                    order: 1,
                },
                StationEntry {
                    id: "s01".into(),
                    x: 1.0,
                    y: 1.0,
                    yaw: 0.0,
                    room: 1,
                    order: 0,
                },
            ],
            coverage: CoverageEntry {
                wall: 1.0,
                floor: 0.9,
            },
            uncovered: vec![[0.5, 0.25]],
            rooms: 2,
        }
    }

    #[test]
    fn written_files_read_back_in_tour_order() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("stations.json");
        file().write(&p).unwrap();
        let back = StationsFile::read(&p).unwrap();
        assert_eq!(back, file());
        let ids: Vec<_> = back.tour().into_iter().map(|s| s.id).collect();
        assert_eq!(ids, ["s01", "s02"]);
        let text = std::fs::read_to_string(&p).unwrap();
        assert!(text.ends_with("}\n") && text.contains("\"uncovered\""));
    }

    #[test]
    fn bad_files_are_refused_by_name() {
        let numeric = r#"{"frame":"map","stations":[{"id":7,"x":1,"y":2,"yaw":0,"room":1,"order":0}],"coverage":{"wall":1,"floor":1},"uncovered":[],"rooms":1}"#;
        assert_eq!(
            StationsFile::from_json(numeric).unwrap().stations[0].id,
            "7"
        );
        let e = StationsFile::from_json(&numeric.replace("\"x\":1", "\"x\":\"a\""));
        assert!(e.is_err());
        let e = StationsFile::from_json(&numeric.replace("\"rooms\":1", "\"room_count\":1"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("room_count"), "{e}");
        let mut f = file();
        f.stations[1].yaw = f64::NAN;
        let e = f.validate().unwrap_err().to_string();
        assert!(e.contains("station 1") && e.contains("yaw"), "{e}");
    }
}
