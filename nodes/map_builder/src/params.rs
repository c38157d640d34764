//! The map_builder node's parameters (read through [`bimscan_core::params`]).

use serde::{Deserialize, Serialize};

use bimscan_core::params::{check_range, ParamError};

use crate::MapParams;

/// Every parameter of the map_builder node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NodeParams {
    /// Path of the IFC file (required).
    pub model: String,
    /// Storey to map: name or index in elevation order; "" = the lowest storey with walls.
    pub storey: String,
    /// Cell size, m.
    pub resolution: f64,
    /// Lower end of the band above the storey elevation, m.
    pub band_min: f64,
    /// Upper end of the band, m.
    pub band_max: f64,
    /// Door treatment: `open` or `closed`.
    pub doors: String,
    /// Frame of the published map.
    pub frame_id: String,
    /// Name of the Nav2-style GetMap service.
    pub get_map_service: String,
}

impl Default for NodeParams {
    fn default() -> Self {
        let d = MapParams::default();
        NodeParams {
            model: String::new(),
            storey: String::new(),
            resolution: d.resolution,
            band_min: d.band[0],
            band_max: d.band[1],
            doors: "open".into(),
            frame_id: "map".into(),
            get_map_service: "/map_server/map".into(),
        }
    }
}

impl NodeParams {
    /// Checks the parameters and makes the map parameters from them.
    pub fn map_params(&self) -> Result<MapParams, ParamError> {
        let bad = |name: &str, message: String| ParamError::Param {
            name: name.into(),
            message,
        };
        if self.model.is_empty() {
            return Err(bad("model", "(path of the IFC file) is required".into()));
        }
        check_range("resolution", self.resolution, 0.001, 10.0)?;
        check_range("band_min", self.band_min, -10.0, 100.0)?;
        check_range("band_max", self.band_max, -10.0, 100.0)?;
        let params = MapParams {
            resolution: self.resolution,
            band: [self.band_min, self.band_max],
            doors: self
                .doors
                .parse()
                .map_err(|e: crate::MapBuildError| bad("doors", e.to_string()))?,
            ..MapParams::default()
        };
        params
            .validate()
            .map_err(|e| bad("map parameters", e.to_string()))?;
        Ok(params)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bimscan_core::params::ParamSet;

    fn read(assignments: &[&str]) -> Result<MapParams, ParamError> {
        let mut set = ParamSet::new("/map_builder");
        set.apply_assignments(assignments, "-p")?;
        set.into_params::<NodeParams>()?.map_params()
    }

    #[test]
    fn defaults_checks_and_unknown_names() {
        let p = read(&["model:=a.ifc", "resolution:=0.1", "doors:=closed"]).unwrap();
        assert_eq!(p.resolution, 0.1);
        assert_eq!(p.band, [0.2, 1.8]);
        assert_eq!(p.doors, crate::DoorMode::Closed);
        let e = read(&[]).unwrap_err().to_string();
        assert!(e.contains("`model`") && e.contains("required"), "{e}");
        let e = read(&["model:=a.ifc", "resolution:=20"])
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`resolution`") && e.contains("[0.001, 10]"),
            "{e}"
        );
        let e = read(&["model:=a.ifc", "doors:=ajar"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("`doors`") && e.contains("ajar"), "{e}");
        let e = read(&["model:=a.ifc", "band_max:=0.1"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("band"), "{e}");
        let e = read(&["model:=a.ifc", "resolutoin:=0.1"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("resolutoin"), "{e}");
    }
}
