//! Parameters the ROS 2 way: YAML files with `ros__parameters` blocks and `/**` wildcards,
//! `-p name:=value` overrides, typed reads with validation, and an error for unknown names.
//!
//! Sources apply in command-line order, later ones win (rcl does the same); inside a file the
//! blocks apply in file order. Nested keys under `ros__parameters` become dotted names
//! (`robot: {radius: 0.4}` is `robot.radius`). A node-name key is its fully qualified name
//! (`/ns/node`; a key without a leading `/` is taken from the root, like rcl), `*` matches one
//! name token and `**` any number of them, so `/**` applies to every node.
//!
//! Integers are accepted where a double is wanted (YAML `1` for `resolution`), nothing else is
//! coerced.

use std::collections::BTreeMap;
use std::path::Path;

use serde_yaml::Value;

use crate::args::{ParamSource, RosArgs};
use crate::error::{Result, RuntimeError};

/// A ROS 2 parameter value (the rcl_interfaces/ParameterValue variants).
#[derive(Debug, Clone, PartialEq)]
pub enum ParamValue {
    /// bool.
    Bool(bool),
    /// int64.
    Integer(i64),
    /// float64.
    Double(f64),
    /// string.
    String(String),
    /// bool[].
    BoolArray(Vec<bool>),
    /// int64[].
    IntegerArray(Vec<i64>),
    /// float64[].
    DoubleArray(Vec<f64>),
    /// string[].
    StringArray(Vec<String>),
}

impl ParamValue {
    /// The ROS type name of the value, for messages.
    pub fn type_name(&self) -> &'static str {
        match self {
            ParamValue::Bool(_) => "bool",
            ParamValue::Integer(_) => "integer",
            ParamValue::Double(_) => "double",
            ParamValue::String(_) => "string",
            ParamValue::BoolArray(_) => "bool array",
            ParamValue::IntegerArray(_) => "integer array",
            ParamValue::DoubleArray(_) => "double array",
            ParamValue::StringArray(_) => "string array",
        }
    }

    /// Parses a `-p name:=VALUE` value as rcl does: a YAML scalar or flow list.
    pub fn parse_cli(text: &str) -> Result<Self, String> {
        let v: Value = serde_yaml::from_str(text).unwrap_or_else(|_| Value::String(text.into()));
        match v {
            Value::Null => Ok(ParamValue::String(text.to_string())),
            other => Self::from_yaml(&other),
        }
    }

    /// Converts a YAML value (scalar or homogeneous list).
    pub fn from_yaml(v: &Value) -> Result<Self, String> {
        Ok(match v {
            Value::Bool(b) => ParamValue::Bool(*b),
            Value::Number(n) => match n.as_i64() {
                Some(i) => ParamValue::Integer(i),
                None => ParamValue::Double(n.as_f64().ok_or("number out of range")?),
            },
            Value::String(s) => ParamValue::String(s.clone()),
            Value::Sequence(items) => {
                if items.is_empty() {
                    return Ok(ParamValue::StringArray(vec![]));
                }
                if items.iter().all(|i| i.is_bool()) {
                    ParamValue::BoolArray(items.iter().filter_map(Value::as_bool).collect())
                } else if items.iter().all(|i| i.as_i64().is_some()) {
                    ParamValue::IntegerArray(items.iter().filter_map(Value::as_i64).collect())
                } else if items.iter().all(|i| i.is_number()) {
                    ParamValue::DoubleArray(items.iter().filter_map(Value::as_f64).collect())
                } else if items.iter().all(|i| i.is_string()) {
                    ParamValue::StringArray(
                        items
                            .iter()
                            .filter_map(|i| i.as_str().map(String::from))
                            .collect(),
                    )
                } else {
                    return Err(format!("list mixes types: {v:?}"));
                }
            }
            Value::Null => return Err("empty value".into()),
            Value::Mapping(_) => return Err("a mapping is not a parameter value".into()),
            Value::Tagged(t) => return Self::from_yaml(&t.value),
        })
    }

    /// Converts to ros2-client's value type (for the parameter services).
    pub fn to_ros2(&self) -> ros2_client::ParameterValue {
        use ros2_client::ParameterValue as P;
        match self.clone() {
            ParamValue::Bool(b) => P::Boolean(b),
            ParamValue::Integer(i) => P::Integer(i),
            ParamValue::Double(d) => P::Double(d),
            ParamValue::String(s) => P::String(s),
            ParamValue::BoolArray(v) => P::BooleanArray(v),
            ParamValue::IntegerArray(v) => P::IntegerArray(v),
            ParamValue::DoubleArray(v) => P::DoubleArray(v),
            ParamValue::StringArray(v) => P::StringArray(v),
        }
    }
}

impl std::fmt::Display for ParamValue {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ParamValue::Bool(v) => write!(f, "{v}"),
            ParamValue::Integer(v) => write!(f, "{v}"),
            ParamValue::Double(v) => write!(f, "{v}"),
            ParamValue::String(v) => write!(f, "{v:?}"),
            ParamValue::BoolArray(v) => write!(f, "{v:?}"),
            ParamValue::IntegerArray(v) => write!(f, "{v:?}"),
            ParamValue::DoubleArray(v) => write!(f, "{v:?}"),
            ParamValue::StringArray(v) => write!(f, "{v:?}"),
        }
    }
}

/// A Rust type a parameter can be read as.
pub trait FromParam: Sized {
    /// Converts, or says which type was expected.
    fn from_param(v: &ParamValue) -> Result<Self, String>;
    /// The value as a parameter (for defaults and the parameter services).
    fn to_param(&self) -> ParamValue;
}

fn wrong(expected: &str, v: &ParamValue) -> String {
    format!("expected {expected}, got {} {v}", v.type_name())
}

impl FromParam for bool {
    fn from_param(v: &ParamValue) -> Result<Self, String> {
        match v {
            ParamValue::Bool(b) => Ok(*b),
            _ => Err(wrong("a bool", v)),
        }
    }
    fn to_param(&self) -> ParamValue {
        ParamValue::Bool(*self)
    }
}

impl FromParam for f64 {
    fn from_param(v: &ParamValue) -> Result<Self, String> {
        match v {
            ParamValue::Double(d) => Ok(*d),
            ParamValue::Integer(i) => Ok(*i as f64),
            _ => Err(wrong("a double", v)),
        }
    }
    fn to_param(&self) -> ParamValue {
        ParamValue::Double(*self)
    }
}

impl FromParam for f32 {
    fn from_param(v: &ParamValue) -> Result<Self, String> {
        let d = f64::from_param(v)?;
        if d.is_finite() && d.abs() > f32::MAX as f64 {
            return Err(format!("{d} does not fit a float32"));
        }
        Ok(d as f32)
    }
    fn to_param(&self) -> ParamValue {
        ParamValue::Double(*self as f64)
    }
}

macro_rules! int_param {
    ($($t:ty),*) => {$(
        impl FromParam for $t {
            fn from_param(v: &ParamValue) -> Result<Self, String> {
                match v {
                    ParamValue::Integer(i) => <$t>::try_from(*i)
                        .map_err(|_| format!("{i} is out of range for {}", stringify!($t))),
                    _ => Err(wrong("an integer", v)),
                }
            }
            fn to_param(&self) -> ParamValue {
                ParamValue::Integer(*self as i64)
            }
        }
    )*};
}
int_param!(i64, i32, u32, u16, u8, usize, u64);

impl FromParam for String {
    fn from_param(v: &ParamValue) -> Result<Self, String> {
        match v {
            ParamValue::String(s) => Ok(s.clone()),
            _ => Err(wrong("a string", v)),
        }
    }
    fn to_param(&self) -> ParamValue {
        ParamValue::String(self.clone())
    }
}

impl FromParam for std::path::PathBuf {
    fn from_param(v: &ParamValue) -> Result<Self, String> {
        String::from_param(v).map(Into::into)
    }
    fn to_param(&self) -> ParamValue {
        ParamValue::String(self.display().to_string())
    }
}

impl FromParam for Vec<f64> {
    fn from_param(v: &ParamValue) -> Result<Self, String> {
        match v {
            ParamValue::DoubleArray(a) => Ok(a.clone()),
            ParamValue::IntegerArray(a) => Ok(a.iter().map(|i| *i as f64).collect()),
            ParamValue::StringArray(a) if a.is_empty() => Ok(vec![]),
            _ => Err(wrong("a double array", v)),
        }
    }
    fn to_param(&self) -> ParamValue {
        ParamValue::DoubleArray(self.clone())
    }
}

impl FromParam for Vec<i64> {
    fn from_param(v: &ParamValue) -> Result<Self, String> {
        match v {
            ParamValue::IntegerArray(a) => Ok(a.clone()),
            ParamValue::StringArray(a) if a.is_empty() => Ok(vec![]),
            _ => Err(wrong("an integer array", v)),
        }
    }
    fn to_param(&self) -> ParamValue {
        ParamValue::IntegerArray(self.clone())
    }
}

impl FromParam for Vec<String> {
    fn from_param(v: &ParamValue) -> Result<Self, String> {
        match v {
            ParamValue::StringArray(a) => Ok(a.clone()),
            _ => Err(wrong("a string array", v)),
        }
    }
    fn to_param(&self) -> ParamValue {
        ParamValue::StringArray(self.clone())
    }
}

impl FromParam for Vec<bool> {
    fn from_param(v: &ParamValue) -> Result<Self, String> {
        match v {
            ParamValue::BoolArray(a) => Ok(a.clone()),
            ParamValue::StringArray(a) if a.is_empty() => Ok(vec![]),
            _ => Err(wrong("a bool array", v)),
        }
    }
    fn to_param(&self) -> ParamValue {
        ParamValue::BoolArray(self.clone())
    }
}

/// A typed parameter struct: reads (and validates) all of a node's parameters at once.
///
/// ```
/// use bimscan_runtime::{NodeParams, Params, Result};
/// struct MapperParams { resolution: f64, frame_id: String }
/// impl NodeParams for MapperParams {
///     fn read(p: &mut Params) -> Result<Self> {
///         Ok(MapperParams {
///             resolution: p.get_in_range("resolution", 0.05, 0.005, 1.0)?,
///             frame_id: p.get("frame_id", "map".to_string())?,
///         })
///     }
/// }
/// ```
pub trait NodeParams: Sized {
    /// Reads every parameter through `p`; [`Params::finish`] runs afterwards.
    fn read(p: &mut Params) -> Result<Self>;
}

/// Does a YAML node key (`/ns/node`, `/**`, `node`, `/ns/*`) match a fully qualified name?
pub fn node_pattern_matches(pattern: &str, fqn: &str) -> bool {
    let pat: Vec<&str> = pattern
        .trim_start_matches('/')
        .split('/')
        .filter(|s| !s.is_empty())
        .collect();
    let name: Vec<&str> = fqn
        .trim_start_matches('/')
        .split('/')
        .filter(|s| !s.is_empty())
        .collect();
    fn rec(p: &[&str], n: &[&str]) -> bool {
        match (p.first(), n.first()) {
            (None, None) => true,
            (Some(&"**"), _) => rec(&p[1..], n) || (!n.is_empty() && rec(p, &n[1..])),
            (Some(ps), Some(ns)) => token_matches(ps, ns) && rec(&p[1..], &n[1..]),
            _ => false,
        }
    }
    rec(&pat, &name)
}

/// `*` inside a token matches any run of characters.
fn token_matches(pattern: &str, token: &str) -> bool {
    if !pattern.contains('*') {
        return pattern == token;
    }
    let parts: Vec<&str> = pattern.split('*').collect();
    let mut rest = token;
    for (i, part) in parts.iter().enumerate() {
        if i == 0 {
            match rest.strip_prefix(part) {
                Some(r) => rest = r,
                None => return false,
            }
        } else if i == parts.len() - 1 {
            return rest.ends_with(part);
        } else {
            match rest.find(part) {
                Some(pos) => rest = &rest[pos + part.len()..],
                None => return false,
            }
        }
    }
    true
}

fn flatten(prefix: &str, v: &Value, out: &mut Vec<(String, Value)>) {
    match v {
        Value::Mapping(m) => {
            for (k, v) in m {
                let key = match k {
                    Value::String(s) => s.clone(),
                    other => serde_yaml::to_string(other)
                        .unwrap_or_default()
                        .trim()
                        .to_string(),
                };
                let name = if prefix.is_empty() {
                    key
                } else {
                    format!("{prefix}.{key}")
                };
                flatten(&name, v, out);
            }
        }
        other => out.push((prefix.to_string(), other.clone())),
    }
}

/// Collects `(node pattern, parameters)` blocks of a ROS 2 parameter YAML document.
fn node_blocks(path_key: &str, v: &Value, out: &mut Vec<(String, Value)>) {
    let Value::Mapping(m) = v else { return };
    for (k, child) in m {
        let Some(key) = k.as_str() else { continue };
        if key == "ros__parameters" {
            out.push((path_key.to_string(), child.clone()));
        } else {
            let joined = format!(
                "{}/{}",
                path_key.trim_end_matches('/'),
                key.trim_start_matches('/')
            );
            node_blocks(&joined, child, out);
        }
    }
}

/// Parameters from a YAML text that apply to node `fqn`, in file order.
pub fn params_from_yaml(text: &str, fqn: &str, source: &Path) -> Result<Vec<(String, ParamValue)>> {
    let err = |message: String| RuntimeError::ParamFile {
        path: source.to_path_buf(),
        message,
    };
    let doc: Value = serde_yaml::from_str(text).map_err(|e| err(e.to_string()))?;
    if !doc.is_mapping() {
        return Err(err("top level must be a mapping of node names".into()));
    }
    let mut blocks = Vec::new();
    node_blocks("", &doc, &mut blocks);
    if blocks.is_empty() {
        return Err(err("no `ros__parameters` block found".into()));
    }
    let mut out = Vec::new();
    for (pattern, block) in blocks {
        if !node_pattern_matches(&pattern, fqn) {
            continue;
        }
        if !block.is_mapping() {
            return Err(err(format!(
                "`{pattern}: ros__parameters` must be a mapping"
            )));
        }
        let mut flat = Vec::new();
        flatten("", &block, &mut flat);
        for (name, v) in flat {
            let value = ParamValue::from_yaml(&v).map_err(|m| err(format!("`{name}`: {m}")))?;
            out.push((name, value));
        }
    }
    Ok(out)
}

/// The parameter values given to one node, and what it read of them.
#[derive(Debug, Clone)]
pub struct Params {
    node_fqn: String,
    given: BTreeMap<String, (ParamValue, String)>,
    declared: BTreeMap<String, ParamValue>,
}

impl Params {
    /// Collects the values for node `fqn` (base name `base`) from the files and overrides.
    pub fn load(args: &RosArgs, fqn: &str, base: &str) -> Result<Self> {
        let mut given = BTreeMap::new();
        for src in &args.params {
            match src {
                ParamSource::File(path) => {
                    let text =
                        std::fs::read_to_string(path).map_err(|e| RuntimeError::ParamFile {
                            path: path.clone(),
                            message: e.to_string(),
                        })?;
                    for (name, v) in params_from_yaml(&text, fqn, path)? {
                        given.insert(name, (v, path.display().to_string()));
                    }
                }
                ParamSource::Override { node, name, value } => {
                    let applies = node
                        .as_deref()
                        .is_none_or(|n| n == base || node_pattern_matches(n, fqn));
                    if applies {
                        given.insert(name.clone(), (value.clone(), "--ros-args -p".to_string()));
                    }
                }
            }
        }
        Ok(Params {
            node_fqn: fqn.to_string(),
            given,
            declared: BTreeMap::new(),
        })
    }

    /// An empty set for node `fqn` (tests, tools).
    pub fn empty(fqn: &str) -> Self {
        Params {
            node_fqn: fqn.into(),
            given: BTreeMap::new(),
            declared: BTreeMap::new(),
        }
    }

    /// Sets a value as if given on the command line.
    pub fn set(&mut self, name: &str, value: ParamValue) {
        self.given.insert(name.into(), (value, "set".into()));
    }

    /// Reads `name` as `T`, `default` when not given.
    pub fn get<T: FromParam>(&mut self, name: &str, default: T) -> Result<T> {
        self.get_checked(name, default, |_| Ok(()))
    }

    /// Reads `name` and refuses values `check` rejects (its message says why).
    pub fn get_checked<T: FromParam>(
        &mut self,
        name: &str,
        default: T,
        check: impl FnOnce(&T) -> Result<(), String>,
    ) -> Result<T> {
        let (value, source) = match self.given.get(name) {
            Some((v, src)) => (
                T::from_param(v).map_err(|message| RuntimeError::Param {
                    name: name.into(),
                    message: format!("{message} (from {src})"),
                })?,
                src.clone(),
            ),
            None => (default, "default".to_string()),
        };
        // Known even when refused, so `finish` does not also call it unknown.
        self.declared.insert(name.into(), value.to_param());
        check(&value).map_err(|message| RuntimeError::Param {
            name: name.into(),
            message: format!("{message} (value {} from {source})", value.to_param()),
        })?;
        Ok(value)
    }

    /// Reads a number that must lie in `[min, max]` and be finite.
    pub fn get_in_range<T>(&mut self, name: &str, default: T, min: T, max: T) -> Result<T>
    where
        T: FromParam + PartialOrd + std::fmt::Display + Copy,
    {
        self.get_checked(name, default, |v| {
            if *v >= min && *v <= max {
                Ok(())
            } else {
                Err(format!("must be in [{min}, {max}]"))
            }
        })
    }

    /// Reads a parameter that has no sensible default.
    pub fn require<T: FromParam>(&mut self, name: &str) -> Result<T> {
        let Some((v, src)) = self.given.get(name) else {
            return Err(RuntimeError::Param {
                name: name.into(),
                message: "is required but was not given".into(),
            });
        };
        let value = T::from_param(v).map_err(|message| RuntimeError::Param {
            name: name.into(),
            message: format!("{message} (from {src})"),
        })?;
        self.declared.insert(name.into(), v.clone());
        Ok(value)
    }

    /// Was `name` given (file or command line)?
    pub fn is_given(&self, name: &str) -> bool {
        self.given.contains_key(name)
    }

    /// Fails naming every given parameter that was never read.
    pub fn finish(&self) -> Result<()> {
        let unknown: Vec<String> = self
            .given
            .keys()
            .filter(|k| !self.declared.contains_key(*k))
            .cloned()
            .collect();
        if unknown.is_empty() {
            Ok(())
        } else {
            Err(RuntimeError::UnknownParams {
                node: self.node_fqn.clone(),
                names: unknown,
                known: self.declared.keys().cloned().collect(),
            })
        }
    }

    /// Every parameter read so far with its effective value.
    pub fn declared(&self) -> &BTreeMap<String, ParamValue> {
        &self.declared
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const YAML: &str = r#"
/**:
  ros__parameters:
    use_sim_time: true
    resolution: 0.1
map_builder:
  ros__parameters:
    resolution: 0.05
    robot:
      radius: 0.4
      names: [a, b]
robot:
  station_planner:
    ros__parameters:
      max_range: 30
/robot/*_planner:
  ros__parameters:
    min_range: 0.6
"#;

    fn get(fqn: &str) -> Vec<(String, ParamValue)> {
        params_from_yaml(YAML, fqn, Path::new("t.yaml")).unwrap()
    }

    #[test]
    fn wildcards_nested_keys_and_namespaces() {
        let m = get("/map_builder");
        assert!(m.contains(&("use_sim_time".into(), ParamValue::Bool(true))));
        assert_eq!(
            m.iter().rev().find(|(n, _)| n == "resolution").unwrap().1,
            ParamValue::Double(0.05)
        );
        assert!(m.contains(&("robot.radius".into(), ParamValue::Double(0.4))));
        assert!(m.contains(&(
            "robot.names".into(),
            ParamValue::StringArray(vec!["a".into(), "b".into()])
        )));
        let p = get("/robot/station_planner");
        assert!(p.contains(&("max_range".into(), ParamValue::Integer(30))));
        assert!(p.contains(&("min_range".into(), ParamValue::Double(0.6))));
        assert!(!p.iter().any(|(n, _)| n == "robot.radius"));
        // the bare key `map_builder` is the root-namespace node only
        assert!(!get("/robot/map_builder")
            .iter()
            .any(|(n, _)| n == "robot.radius"));
    }

    #[test]
    fn patterns() {
        assert!(node_pattern_matches("/**", "/a/b/c"));
        assert!(node_pattern_matches("/**", "/a"));
        assert!(node_pattern_matches("/a/**/c", "/a/c"));
        assert!(node_pattern_matches("/a/**/c", "/a/x/y/c"));
        assert!(!node_pattern_matches("/a/*", "/a/b/c"));
        assert!(node_pattern_matches("/a/*", "/a/b"));
        assert!(node_pattern_matches("/*_planner", "/station_planner"));
        assert!(!node_pattern_matches("node", "/ns/node"));
    }

    #[test]
    fn typed_reads_validation_and_unknowns() {
        let args = RosArgs::parse([
            "p",
            "--ros-args",
            "-p",
            "resolution:=2.0",
            "-p",
            "count:=3",
            "-p",
            "typo:=1",
        ])
        .unwrap();
        let mut p = Params::load(&args, "/n", "n").unwrap();
        let e = p
            .get_in_range("resolution", 0.05, 0.001, 1.0)
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("resolution") && e.contains("[0.001, 1]") && e.contains("2"),
            "{e}"
        );
        assert_eq!(p.get::<u32>("count", 1).unwrap(), 3);
        let e = p
            .get::<String>("count", "x".into())
            .unwrap_err()
            .to_string();
        assert!(e.contains("expected a string"), "{e}");
        assert_eq!(p.get("absent", 7i64).unwrap(), 7);
        let e = p.finish().unwrap_err().to_string();
        assert!(e.contains("[\"typo\"]"), "{e}");
        p.set("count", ParamValue::Integer(300));
        let e = p.get::<u8>("count", 0).unwrap_err().to_string();
        assert!(e.contains("out of range"), "{e}");
    }

    #[test]
    fn later_sources_override_earlier_ones() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("p.yaml");
        std::fs::write(&f, "/**:\n  ros__parameters:\n    a: 1\n    b: x\n").unwrap();
        let fs = f.display().to_string();
        let args = RosArgs::parse([
            "p",
            "--ros-args",
            "-p",
            "a:=5",
            "--params-file",
            &fs,
            "-p",
            "b:=y",
        ])
        .unwrap();
        let mut p = Params::load(&args, "/n", "n").unwrap();
        assert_eq!(p.get::<i64>("a", 0).unwrap(), 1);
        assert_eq!(p.get::<String>("b", String::new()).unwrap(), "y");
        p.finish().unwrap();
    }

    #[test]
    fn broken_files_are_clear_errors() {
        let e = params_from_yaml("a: [", "/n", Path::new("bad.yaml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.yaml"), "{e}");
        let e = params_from_yaml("n:\n  x: 1\n", "/n", Path::new("b.yaml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("ros__parameters"), "{e}");
        let e = params_from_yaml(
            "/n:\n  ros__parameters:\n    l: [1, a]\n",
            "/n",
            Path::new("c.yaml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("`l`") && e.contains("mixes"), "{e}");
    }
}
