//! ROS name resolution: relative, absolute and private (`~/x`) names, and remapping.

use crate::args::Remap;
use crate::error::{Result, RuntimeError};

fn check(name: &str) -> Result<()> {
    let bad = |message: &str| {
        Err(RuntimeError::Name {
            name: name.into(),
            message: message.into(),
        })
    };
    if name.is_empty() {
        return bad("is empty");
    }
    if name.contains("//") || name.contains("__") {
        return bad("must not contain `//` or `__`");
    }
    if name.len() > 1 && name.ends_with('/') {
        return bad("must not end with `/`");
    }
    for tok in name.trim_start_matches('/').split('/') {
        if tok.chars().next().is_some_and(|c| c.is_ascii_digit()) {
            return bad("a token must not start with a digit");
        }
        if !tok
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '~')
        {
            return bad("only letters, digits, `_` and `/` are allowed");
        }
    }
    Ok(())
}

/// Normalises a namespace: leading `/`, no trailing `/`; `""` and `/` are the root.
pub fn normalize_namespace(ns: &str) -> Result<String> {
    let ns = ns.trim();
    if ns.is_empty() || ns == "/" {
        return Ok("/".into());
    }
    let ns = format!("/{}", ns.trim_start_matches('/').trim_end_matches('/'));
    check(&ns)?;
    Ok(ns)
}

/// Checks a node base name (no slashes).
pub fn check_node_name(name: &str) -> Result<()> {
    if name.contains('/') || name.contains('~') {
        return Err(RuntimeError::Name {
            name: name.into(),
            message: "a node name has no `/`".into(),
        });
    }
    check(name)
}

/// Fully qualified node name: `/ns/name` or `/name`.
pub fn node_fqn(namespace: &str, name: &str) -> String {
    if namespace == "/" {
        format!("/{name}")
    } else {
        format!("{namespace}/{name}")
    }
}

/// Resolves a topic or service name against a node: `/abs` stays, `~/x` becomes
/// `/ns/node/x`, `rel` becomes `/ns/rel`.
pub fn resolve(name: &str, namespace: &str, node: &str) -> Result<String> {
    let full = if let Some(rest) = name.strip_prefix("~/") {
        format!("{}/{rest}", node_fqn(namespace, node))
    } else if name == "~" {
        node_fqn(namespace, node)
    } else if name.starts_with('/') {
        name.to_string()
    } else if namespace == "/" {
        format!("/{name}")
    } else {
        format!("{namespace}/{name}")
    };
    check(&full)?;
    Ok(full)
}

/// Resolves `name`, then applies the first matching remap rule (rules are resolved too).
pub fn resolve_remapped(
    name: &str,
    namespace: &str,
    node: &str,
    remaps: &[Remap],
) -> Result<String> {
    let full = resolve(name, namespace, node)?;
    for r in remaps {
        if r.node.as_deref().is_some_and(|n| n != node) {
            continue;
        }
        if resolve(&r.from, namespace, node)? == full {
            return resolve(&r.to, namespace, node);
        }
    }
    Ok(full)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn resolution() {
        assert_eq!(resolve("scan", "/", "n").unwrap(), "/scan");
        assert_eq!(resolve("scan", "/robot", "n").unwrap(), "/robot/scan");
        assert_eq!(resolve("/map", "/robot", "n").unwrap(), "/map");
        assert_eq!(
            resolve("~/gate", "/robot", "mapper").unwrap(),
            "/robot/mapper/gate"
        );
        assert!(resolve("a//b", "/", "n").is_err());
        assert!(resolve("9a", "/", "n").is_err());
        assert_eq!(normalize_namespace("robot/").unwrap(), "/robot");
        assert_eq!(normalize_namespace("").unwrap(), "/");
    }

    #[test]
    fn remapping() {
        let r = vec![
            Remap {
                node: None,
                from: "scan".into(),
                to: "/front/scan".into(),
            },
            Remap {
                node: Some("other".into()),
                from: "/map".into(),
                to: "/x".into(),
            },
        ];
        assert_eq!(
            resolve_remapped("scan", "/", "n", &r).unwrap(),
            "/front/scan"
        );
        assert_eq!(
            resolve_remapped("/scan", "/", "n", &r).unwrap(),
            "/front/scan"
        );
        assert_eq!(resolve_remapped("/map", "/", "n", &r).unwrap(), "/map");
        assert_eq!(resolve_remapped("/map", "/", "other", &r).unwrap(), "/x");
    }
}
