//! ROS 2 parameter YAML: `ros__parameters` blocks under node-name keys, `*`/`**` patterns,
//! nested keys as dotted names.

use serde_yaml::Value;

use super::value::ParamValue;
use super::ParamError;

/// Which layouts a parameter YAML text may have.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// A ROS 2 parameter file: node keys with `ros__parameters` blocks (what rcl reads).
    Ros,
    /// A ROS 2 parameter file, or the parameters themselves at the top level (a node's own
    /// parameter file, e.g. the planner's).
    RosOrPlain,
}

/// Does a YAML node key (`/ns/node`, `/**`, `node`, `/ns/*`) match a fully qualified name?
///
/// A key without a leading `/` is taken from the root, like rcl; `*` matches one name token
/// (or part of one), `**` any number of tokens.
pub fn node_pattern_matches(pattern: &str, fqn: &str) -> bool {
    fn tokens(s: &str) -> Vec<&str> {
        s.trim_start_matches('/')
            .split('/')
            .filter(|s| !s.is_empty())
            .collect()
    }
    fn rec(p: &[&str], n: &[&str]) -> bool {
        match (p.first(), n.first()) {
            (None, None) => true,
            (Some(&"**"), _) => rec(&p[1..], n) || (!n.is_empty() && rec(p, &n[1..])),
            (Some(ps), Some(ns)) => token_matches(ps, ns) && rec(&p[1..], &n[1..]),
            _ => false,
        }
    }
    rec(&tokens(pattern), &tokens(fqn))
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

/// The leaves of a YAML tree with their dotted names below `prefix`, in document order.
pub(crate) fn flatten(prefix: &str, v: &Value) -> Vec<(String, Value)> {
    fn rec(prefix: &str, v: &Value, out: &mut Vec<(String, Value)>) {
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
                    rec(&name, v, out);
                }
            }
            other => out.push((prefix.to_string(), other.clone())),
        }
    }
    let mut out = Vec::new();
    rec(prefix, v, &mut out);
    out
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

/// Parameters from a YAML text that apply to node `fqn`, in file order (later entries win
/// when applied in order). `source` labels errors.
pub fn read_yaml(
    text: &str,
    fqn: &str,
    source: &str,
    layout: Layout,
) -> Result<Vec<(String, ParamValue)>, ParamError> {
    let err = |message: String| ParamError::File {
        path: source.to_string(),
        message,
    };
    let doc: Value = serde_yaml::from_str(text).map_err(|e| err(e.to_string()))?;
    if !doc.is_mapping() {
        return Err(err("top level must be a mapping of node names".into()));
    }
    let mut blocks = Vec::new();
    node_blocks("", &doc, &mut blocks);
    if blocks.is_empty() {
        match layout {
            Layout::Ros => return Err(err("no `ros__parameters` block found".into())),
            Layout::RosOrPlain => blocks.push(("/**".to_string(), doc)),
        }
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
        for (name, v) in flatten("", &block) {
            let value = ParamValue::from_yaml(&v).map_err(|m| err(format!("`{name}`: {m}")))?;
            out.push((name, value));
        }
    }
    Ok(out)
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
        read_yaml(YAML, fqn, "t.yaml", Layout::Ros).unwrap()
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
    fn plain_files_only_where_allowed() {
        let plain = "scanner:\n  max_incidence_deg: 60\ncandidate_spacing_m: 0.75\n";
        let got = read_yaml(plain, "/station_planner", "p.yaml", Layout::RosOrPlain).unwrap();
        assert_eq!(
            got,
            [
                ("scanner.max_incidence_deg".into(), ParamValue::Integer(60)),
                ("candidate_spacing_m".into(), ParamValue::Double(0.75))
            ]
        );
        let e = read_yaml(plain, "/n", "p.yaml", Layout::Ros)
            .unwrap_err()
            .to_string();
        assert!(e.contains("ros__parameters") && e.contains("p.yaml"), "{e}");
    }

    #[test]
    fn broken_files_are_clear_errors() {
        let e = read_yaml("a: [", "/n", "bad.yaml", Layout::Ros)
            .unwrap_err()
            .to_string();
        assert!(e.contains("bad.yaml"), "{e}");
        let e = read_yaml("n:\n  x: 1\n", "/n", "b.yaml", Layout::Ros)
            .unwrap_err()
            .to_string();
        assert!(e.contains("ros__parameters"), "{e}");
        let e = read_yaml(
            "/n:\n  ros__parameters:\n    l: [1, a]\n",
            "/n",
            "c.yaml",
            Layout::Ros,
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("`l`") && e.contains("mixes"), "{e}");
    }
}
