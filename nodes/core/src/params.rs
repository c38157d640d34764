//! The one bridge from ROS 2 parameters into a node's params struct, without DDS.
//!
//! Sources are what rcl reads: parameter YAML files (`ros__parameters` blocks under node
//! keys; `/ns/node`, a bare `node` from the root, `*` for one name token, `/**` for every
//! node; nested keys are dotted names, `robot: {radius: 0.4}` is `robot.radius`) and
//! assignments in the one override syntax `[node:]name:=value` (rcl's `-p`; `name=value` is
//! the same assignment, see [`assign`]). They apply in order, later ones win; a file's
//! blocks apply in file order.
//!
//! A [`ParamSet`] then reads into any `serde::Deserialize` struct: dotted names are nested
//! fields, integers are accepted for doubles, nothing else is coerced. Errors name the
//! parameter and where its value came from; names no read used are reported together by
//! [`ParamSet::finish`] (so structs need not say `deny_unknown_fields`, and a node may read
//! its parameters into more than one struct). Ranges stay with each params struct (its
//! `validate()`).
//!
//! ```
//! use bimscan_core::params::{Layout, ParamSet};
//! #[derive(serde::Deserialize, Default)]
//! #[serde(default)]
//! struct Robot { radius: f64, names: Vec<String> }
//! #[derive(serde::Deserialize, Default)]
//! #[serde(default)]
//! struct MapperParams { resolution: f64, robot: Robot }
//!
//! let mut set = ParamSet::new("/map_builder");
//! set.apply_yaml("/**:\n  ros__parameters:\n    resolution: 1\n", "a.yaml", Layout::Ros).unwrap();
//! set.apply_assignments(&["robot.radius:=0.4", "robot.names=[a, b]"], "-p").unwrap();
//! let p: MapperParams = set.into_params().unwrap();
//! assert_eq!((p.resolution, p.robot.radius, p.robot.names.len()), (1.0, 0.4, 2));
//! ```

pub mod assign;
mod de;
pub mod file;
mod set;
pub mod value;

use std::path::PathBuf;

pub use assign::{split_assignment, Assignment};
pub use file::{node_pattern_matches, read_yaml, Layout};
pub use set::{to_param_value, ParamSet};
pub use value::ParamValue;

/// A parameter source of a node's command line, in order.
#[derive(Debug, Clone, PartialEq)]
pub enum ParamSource {
    /// `--params-file FILE`.
    File(PathBuf),
    /// `-p [node:]name:=value`.
    Assign(Assignment),
}

/// A given value and where it came from (a file, `--ros-args -p`, a request).
#[derive(Debug, Clone, PartialEq)]
struct Given {
    value: ParamValue,
    source: String,
}

/// What can be wrong with parameters; every variant names what it is about.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum ParamError {
    /// A parameter file could not be read or parsed.
    #[error("parameter file {path}: {message}")]
    File {
        /// The file (or another label of the text).
        path: String,
        /// What is wrong.
        message: String,
    },
    /// An assignment is not of the form `name:=value`.
    #[error("bad parameter assignment `{text}`: {message}")]
    Assignment {
        /// The assignment as given.
        text: String,
        /// What is wrong.
        message: String,
    },
    /// A parameter has the wrong type or an absurd value.
    #[error("parameter `{name}`: {message}")]
    Param {
        /// Parameter name (dotted).
        name: String,
        /// What is wrong.
        message: String,
    },
    /// The parameters as a whole do not make the node's struct.
    #[error("parameters of node {node}: {message}")]
    Struct {
        /// Fully qualified node name.
        node: String,
        /// What is wrong.
        message: String,
    },
    /// Parameters were given that the node does not know.
    #[error("unknown parameter(s) for node {node}: {names:?} (known: {known:?})")]
    Unknown {
        /// Fully qualified node name.
        node: String,
        /// The unknown names.
        names: Vec<String>,
        /// The names the node's reads declared.
        known: Vec<String>,
    },
}

/// Refuses `value` outside `[min, max]` (NaN included), naming the parameter: the usual
/// check of a params struct's `validate()`.
pub fn check_range<T: PartialOrd + std::fmt::Display>(
    name: &str,
    value: T,
    min: T,
    max: T,
) -> Result<(), ParamError> {
    if value >= min && value <= max {
        Ok(())
    } else {
        Err(ParamError::Param {
            name: name.to_string(),
            message: format!("must be in [{min}, {max}] (value {value})"),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::{Deserialize, Serialize};

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(rename_all = "lowercase")]
    enum Band {
        Surface,
        Dilated,
    }

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(default)]
    struct Evidence {
        hit: f32,
        min_persistence_s: f64,
    }

    impl Default for Evidence {
        fn default() -> Self {
            Evidence {
                hit: 0.85,
                min_persistence_s: 1.0,
            }
        }
    }

    #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
    #[serde(default)]
    struct Node {
        frame: String,
        resolution: f64,
        count: u8,
        band: Band,
        mount: Option<f64>,
        corner: [f64; 2],
        evidence: Evidence,
    }

    impl Default for Node {
        fn default() -> Self {
            Node {
                frame: "map".into(),
                resolution: 0.05,
                count: 3,
                band: Band::Surface,
                mount: None,
                corner: [0.0, 0.0],
                evidence: Evidence::default(),
            }
        }
    }

    fn set(assignments: &[&str]) -> ParamSet {
        let mut s = ParamSet::new("/n");
        s.apply_assignments(assignments, "-p").unwrap();
        s
    }

    #[test]
    fn nested_names_enums_options_and_ints_for_doubles() {
        let p: Node = set(&[
            "resolution:=1",
            "band:=dilated",
            "mount:=1.3",
            "corner:=[1, 2.5]",
            "evidence.hit:=2",
        ])
        .into_params()
        .unwrap();
        assert_eq!(p.resolution, 1.0);
        assert_eq!(p.band, Band::Dilated);
        assert_eq!(p.mount, Some(1.3));
        assert_eq!(p.corner, [1.0, 2.5]);
        assert_eq!(p.evidence.hit, 2.0);
        assert_eq!(p.evidence.min_persistence_s, 1.0, "default kept");
        assert_eq!(p.frame, "map");
    }

    #[test]
    fn errors_name_the_parameter_and_its_source() {
        let e = set(&["frame:=3"])
            .into_params::<Node>()
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("`frame`") && e.contains("-p") && e.contains("string"),
            "{e}"
        );
        let e = set(&["count:=300"])
            .into_params::<Node>()
            .unwrap_err()
            .to_string();
        assert!(e.contains("`count`") && e.contains("300"), "{e}");
        let e = set(&["evidence.hit:=x"])
            .into_params::<Node>()
            .unwrap_err()
            .to_string();
        assert!(e.contains("`evidence.hit`"), "{e}");
        let e = set(&["corner:=[1, 2, 3]"])
            .into_params::<Node>()
            .unwrap_err()
            .to_string();
        assert!(e.contains("`corner`"), "{e}");
        let e = set(&["band:=thick"])
            .into_params::<Node>()
            .unwrap_err()
            .to_string();
        assert!(e.contains("`band`") && e.contains("thick"), "{e}");
        let e = set(&["evidence:=1"])
            .into_params::<Node>()
            .unwrap_err()
            .to_string();
        assert!(e.contains("`evidence`") && e.contains("group"), "{e}");
        let e = set(&["a:=1", "a.b:=2"])
            .into_params::<Node>()
            .unwrap_err()
            .to_string();
        assert!(e.contains("both"), "{e}");
    }

    #[test]
    fn unknown_names_are_all_reported_after_every_read() {
        let e = set(&["resolutio:=1", "evidence.hitt:=1", "frame:=odom"])
            .into_params::<Node>()
            .unwrap_err();
        match &e {
            ParamError::Unknown { names, known, .. } => {
                assert_eq!(names, &["evidence.hitt", "resolutio"]);
                assert!(known.contains(&"resolution".to_string()), "{known:?}");
            }
            other => panic!("{other}"),
        }
        // Two structs share the node's names; only names neither reads are unknown.
        #[derive(Deserialize, Default)]
        #[serde(default)]
        struct Extra {
            scan_topic: String,
        }
        let mut s = set(&["scan_topic:=/front/scan", "frame:=odom"]);
        let n: Node = s.read().unwrap();
        let x: Extra = s.read().unwrap();
        s.finish().unwrap();
        assert_eq!(
            (n.frame.as_str(), x.scan_topic.as_str()),
            ("odom", "/front/scan")
        );
        // deny_unknown_fields still works and names the full parameter
        #[derive(Debug, Deserialize, Default)]
        #[serde(default, deny_unknown_fields)]
        struct Strict {
            inner: Evidence2,
        }
        #[derive(Debug, Deserialize, Default)]
        #[serde(default, deny_unknown_fields)]
        struct Evidence2 {
            hit: f64,
        }
        let e = set(&["inner.hitt:=1"])
            .into_params::<Strict>()
            .unwrap_err()
            .to_string();
        assert!(e.contains("`inner.hitt`") && e.contains("hit"), "{e}");
    }

    #[test]
    fn structs_round_trip_through_a_set() {
        let d = Node {
            mount: Some(1.2),
            ..Node::default()
        };
        let mut s = ParamSet::from_struct("/n", &d).unwrap();
        assert_eq!(
            s.get("evidence.hit"),
            Some(&ParamValue::Double(0.85f32 as f64))
        );
        s.apply_assignments(&["count=9"], "request").unwrap();
        let p: Node = s.into_params().unwrap();
        assert_eq!(p, Node { count: 9, ..d });
    }

    #[test]
    fn sources_apply_in_order_and_respect_node_prefixes() {
        let dir = std::env::temp_dir().join(format!("bimscan_params_{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let f = dir.join("p.yaml");
        std::fs::write(&f, "/**:\n  ros__parameters:\n    a: 1\n    b: x\n").unwrap();
        let mut sources = vec![ParamSource::Assign(
            Assignment::parse("a:=5").unwrap().remove(0),
        )];
        sources.push(ParamSource::File(f.clone()));
        for text in ["b:=y", "other:b:=z", "n:c:=1"] {
            sources.extend(
                Assignment::parse(text)
                    .unwrap()
                    .into_iter()
                    .map(ParamSource::Assign),
            );
        }
        let s = ParamSet::load(&sources, "/n", "n").unwrap();
        assert_eq!(s.get("a"), Some(&ParamValue::Integer(1)));
        assert_eq!(s.get("b"), Some(&ParamValue::String("y".into())));
        assert_eq!(s.get("c"), Some(&ParamValue::Integer(1)));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
