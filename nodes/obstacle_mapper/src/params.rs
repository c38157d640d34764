//! The obstacle_mapper node's parameters: the [`MapperParams`] fields under their own names
//! (`evidence.*` nested) plus the node's topic and timing settings, read through
//! [`bimscan_core::params`].

use bimscan_core::params::{check_range, Layout, ParamError, ParamSet};
use serde::{Deserialize, Serialize};

use crate::MapperParams;

/// The node name parameter files are read for (`/**` or `obstacle_mapper:` blocks).
const NODE: &str = "/obstacle_mapper";

/// What the node needs beside the mapper's parameters.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct NodeSettings {
    /// LaserScan topic.
    pub scan_topic: String,
    /// `/map_updated` and `/obstacles` go out at most this often, s.
    pub publish_period_s: f64,
    /// How long a scan waits for its transform, s.
    pub tf_max_wait_s: f64,
    /// How far past the newest transform a scan may be placed, s.
    pub tf_extrapolation_s: f64,
}

impl Default for NodeSettings {
    fn default() -> Self {
        NodeSettings {
            scan_topic: "/scan".into(),
            publish_period_s: 1.0,
            tf_max_wait_s: 0.2,
            tf_extrapolation_s: 0.1,
        }
    }
}

impl NodeSettings {
    /// Refuses values out of range, naming the parameter.
    pub fn validate(&self) -> Result<(), ParamError> {
        check_range("publish_period_s", self.publish_period_s, 0.05, 60.0)?;
        check_range("tf_max_wait_s", self.tf_max_wait_s, 0.0, 5.0)?;
        check_range("tf_extrapolation_s", self.tf_extrapolation_s, 0.0, 1.0)
    }
}

/// Every parameter of the node, read from one parameter set.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeParams {
    /// The mapper's.
    pub mapper: MapperParams,
    /// The node's own.
    pub settings: NodeSettings,
}

impl NodeParams {
    /// Reads both parts from `set` and refuses unknown names and values out of range.
    pub fn from_set(mut set: ParamSet) -> Result<Self, ParamError> {
        let mapper: MapperParams = set.read()?;
        let settings: NodeSettings = set.read()?;
        set.finish()?;
        let p = NodeParams { mapper, settings };
        p.validate()?;
        Ok(p)
    }

    /// Reads a parameter file: the node's ROS 2 parameter file (as in
    /// `launch_configs/params/obstacle_mapper.yaml`) or the same keys at the top level.
    pub fn from_yaml(text: &str, source: &str) -> Result<Self, ParamError> {
        let mut set = ParamSet::new(NODE);
        set.apply_yaml(text, source, Layout::RosOrPlain)?;
        Self::from_set(set)
    }

    /// Checks both parts.
    pub fn validate(&self) -> Result<(), ParamError> {
        self.mapper.validate().map_err(|e| ParamError::Struct {
            node: NODE.into(),
            message: e.to_string(),
        })?;
        self.settings.validate()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::GateBand;

    #[test]
    fn the_shipped_file_is_the_defaults() {
        let text = include_str!("../../../launch_configs/params/obstacle_mapper.yaml");
        let p = NodeParams::from_yaml(text, "obstacle_mapper.yaml").unwrap();
        assert_eq!(p.mapper, MapperParams::default());
        assert_eq!(p.settings, NodeSettings::default());
    }

    #[test]
    fn nested_evidence_enums_and_errors() {
        let mut set = ParamSet::new(NODE);
        set.apply_assignments(
            &[
                "evidence.hit:=1",
                "gate_band:=dilated",
                "scan_topic:=/front/scan",
            ],
            "-p",
        )
        .unwrap();
        let p = NodeParams::from_set(set).unwrap();
        assert_eq!(p.mapper.evidence.hit, 1.0);
        assert_eq!(
            p.mapper.evidence.miss,
            MapperParams::default().evidence.miss
        );
        assert_eq!(p.mapper.gate_band, GateBand::Dilated);
        assert_eq!(p.settings.scan_topic, "/front/scan");
        for (bad, named) in [
            ("gate_band:=thick", "gate_band"),
            ("publish_period_s:=0", "publish_period_s"),
            ("gate_threshold:=2", "gate_threshold"),
            ("evidence.hitt:=1", "evidence.hitt"),
        ] {
            let mut set = ParamSet::new(NODE);
            set.apply_assignments(&[bad], "-p").unwrap();
            let e = NodeParams::from_set(set).unwrap_err().to_string();
            assert!(e.contains(named), "{bad}: {e}");
        }
    }
}
