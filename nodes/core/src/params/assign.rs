//! The one override syntax: rcl's `-p [node:]name:=value`, the value read as YAML.
//!
//! `name=value` (the spelling of older bimscan command lines and service requests) is the
//! same assignment: the first `=` separates name and value unless it is part of `:=`.

use serde_yaml::Value;

use super::value::ParamValue;
use super::ParamError;

/// One parameter assignment from a command line or a request.
#[derive(Debug, Clone, PartialEq)]
pub struct Assignment {
    /// Node the assignment is limited to (`node:name:=value`), if any.
    pub node: Option<String>,
    /// Parameter name (dots for nesting).
    pub name: String,
    /// The value.
    pub value: ParamValue,
}

/// Splits `[node:]lhs:=rhs` (or `[node:]lhs=rhs`) into its parts; `what` names the kind of
/// rule in errors. A leading `/` is part of a topic name, not a node prefix.
pub fn split_assignment(
    text: &str,
    what: &str,
) -> Result<(Option<String>, String, String), String> {
    let eq = text
        .find('=')
        .ok_or_else(|| format!("{what} `{text}` is not of the form name:=value"))?;
    let (lhs, rhs) = if eq > 0 && text.as_bytes()[eq - 1] == b':' {
        (&text[..eq - 1], &text[eq + 1..])
    } else {
        (&text[..eq], &text[eq + 1..])
    };
    let lhs = lhs.trim();
    if lhs.is_empty() {
        return Err(format!("{what} `{text}` has an empty name"));
    }
    match lhs.split_once(':') {
        Some((node, name)) if !node.is_empty() && !name.is_empty() => {
            Ok((Some(node.to_string()), name.to_string(), rhs.to_string()))
        }
        Some(_) => Err(format!("{what} `{text}` has an empty node or name")),
        None => Ok((None, lhs.to_string(), rhs.to_string())),
    }
}

/// Reads an assignment's value as rcl does: a YAML scalar or flow list; text that is not
/// YAML, or is empty, is a string. A flow mapping (`{k: 8, std_mul: 2.0}`) assigns each of
/// its keys below `name`, as nested keys do in a parameter file.
pub fn parse_value(name: &str, text: &str) -> Result<Vec<(String, ParamValue)>, ParamError> {
    let v: Value = serde_yaml::from_str(text).unwrap_or_else(|_| Value::String(text.into()));
    let mut out = Vec::new();
    match v {
        Value::Null => out.push((name.to_string(), ParamValue::String(text.to_string()))),
        Value::Mapping(_) => {
            for (sub, v) in super::file::flatten(name, &v) {
                let value = ParamValue::from_yaml(&v).map_err(|message| ParamError::Param {
                    name: sub.clone(),
                    message,
                })?;
                out.push((sub, value));
            }
        }
        other => out.push((
            name.to_string(),
            ParamValue::from_yaml(&other).map_err(|message| ParamError::Param {
                name: name.to_string(),
                message,
            })?,
        )),
    }
    Ok(out)
}

impl Assignment {
    /// Parses `[node:]name:=value` (or `name=value`); see [`parse_value`] for the value.
    pub fn parse(text: &str) -> Result<Vec<Assignment>, ParamError> {
        let (node, name, raw) =
            split_assignment(text, "parameter").map_err(|message| ParamError::Assignment {
                text: text.to_string(),
                message,
            })?;
        Ok(parse_value(&name, raw.trim())?
            .into_iter()
            .map(|(name, value)| Assignment {
                node: node.clone(),
                name,
                value,
            })
            .collect())
    }

    /// Parses every assignment of a list (e.g. a request's `parameters` field), in order.
    pub fn parse_all<S: AsRef<str>>(texts: &[S]) -> Result<Vec<Assignment>, ParamError> {
        let mut out = Vec::new();
        for t in texts {
            out.extend(Self::parse(t.as_ref())?);
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn one(text: &str) -> Assignment {
        let mut a = Assignment::parse(text).unwrap();
        assert_eq!(a.len(), 1, "{a:?}");
        a.remove(0)
    }

    #[test]
    fn both_spellings_are_one_assignment() {
        for text in ["resolution:=0.1", "resolution=0.1", " resolution = 0.1"] {
            let a = one(text);
            assert_eq!((a.node, a.name.as_str()), (None, "resolution"), "{text}");
            assert_eq!(a.value, ParamValue::Double(0.1));
        }
        let a = one("mapper:names:=[a, b]");
        assert_eq!(a.node.as_deref(), Some("mapper"));
        assert_eq!(
            a.value,
            ParamValue::StringArray(vec!["a".into(), "b".into()])
        );
        // `=` inside the value of a `:=` assignment, and `:=` inside a `=` value
        assert_eq!(one("k:=a=b").value, ParamValue::String("a=b".into()));
        assert_eq!(one("k=a:=b").value, ParamValue::String("a:=b".into()));
        assert_eq!(one("frame:=").value, ParamValue::String(String::new()));
        assert_eq!(one("n:=3").value, ParamValue::Integer(3));
        assert_eq!(one("on:=true").value, ParamValue::Bool(true));
    }

    #[test]
    fn a_mapping_assigns_its_nested_keys() {
        let a = Assignment::parse("filtering.statistical={k: 8, std_mul: 2.0}").unwrap();
        let got: Vec<(&str, &ParamValue)> = a.iter().map(|a| (a.name.as_str(), &a.value)).collect();
        assert_eq!(
            got,
            [
                ("filtering.statistical.k", &ParamValue::Integer(8)),
                ("filtering.statistical.std_mul", &ParamValue::Double(2.0))
            ]
        );
    }

    #[test]
    fn malformed_assignments_are_named() {
        for bad in ["novalue", "=3", ":x:=1", "n::=1"] {
            let e = Assignment::parse(bad).unwrap_err().to_string();
            assert!(e.contains(bad), "{bad}: {e}");
        }
        let e = Assignment::parse("l:=[1, a]").unwrap_err().to_string();
        assert!(e.contains("`l`") && e.contains("mixes"), "{e}");
    }
}
