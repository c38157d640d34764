//! The layering rules of the bimscan workspace, as pure functions over `cargo metadata`.
//!
//! Every workspace crate declares its kind in `[package.metadata.bimscan] kind = "..."`:
//!
//! | kind | what | may depend on (normal, build) | may dev-depend on |
//! |---|---|---|---|
//! | `interface` | `msgs` | nothing of the workspace | nothing of the workspace |
//! | `library` | maps, bim, core, formats, bag, runtime | interface, library | interface, library |
//! | `simulation` | the simulation room | interface, library | interface, library |
//! | `node` | one ROS 2 node: a library plus thin binaries | interface, library, simulation | interface, library, simulation |
//! | `cli` | the `bimscan` command | anything but tests | anything but tests |
//! | `tests` | workspace-level test support | anything | anything |
//!
//! So data flows one way (`msgs <- maps, bim <- node libraries <- node binaries and the CLI`)
//! and no node crate depends on another node crate. A second rule, checked with `cargo tree`
//! because only the resolver knows which optional dependencies are on: a node library built
//! without its `node` feature, and every interface, library and simulation crate but the DDS
//! runtime itself, has no DDS implementation in its normal dependency tree.

use serde::Deserialize;

/// The kinds a workspace crate can be.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Kind {
    /// Message definitions.
    Interface,
    /// A product library below the nodes.
    Library,
    /// The simulation room (simulated robot, scanner, known-answer scenes).
    Simulation,
    /// A ROS 2 node crate.
    Node,
    /// The command-line tool.
    Cli,
    /// Workspace test support.
    Tests,
}

impl Kind {
    fn parse(s: &str) -> Option<Kind> {
        Some(match s {
            "interface" => Kind::Interface,
            "library" => Kind::Library,
            "simulation" => Kind::Simulation,
            "node" => Kind::Node,
            "cli" => Kind::Cli,
            "tests" => Kind::Tests,
            _ => return None,
        })
    }

    /// Whether a crate of this kind may depend on a crate of kind `dep`.
    pub fn may_depend_on(self, dep: Kind) -> bool {
        use Kind::*;
        match self {
            Interface => false,
            Library | Simulation => matches!(dep, Interface | Library),
            Node => matches!(dep, Interface | Library | Simulation),
            Cli => dep != Tests,
            Tests => true,
        }
    }
}

/// The part of `cargo metadata --format-version 1 --no-deps` this check reads.
#[derive(Debug, Deserialize)]
pub struct Metadata {
    /// Workspace packages (with `--no-deps`, only those).
    pub packages: Vec<Package>,
}

/// One package.
#[derive(Debug, Deserialize)]
pub struct Package {
    /// Package name.
    pub name: String,
    /// Path of its Cargo.toml.
    pub manifest_path: String,
    /// Declared dependencies.
    pub dependencies: Vec<Dependency>,
    /// `[package.metadata]`.
    #[serde(default)]
    pub metadata: Option<serde_json::Value>,
    /// Declared features.
    #[serde(default)]
    pub features: std::collections::BTreeMap<String, Vec<String>>,
}

/// One declared dependency.
#[derive(Debug, Deserialize)]
pub struct Dependency {
    /// Crate name.
    pub name: String,
    /// `null` (normal), `"dev"` or `"build"`.
    pub kind: Option<String>,
    /// Optional (behind a feature).
    #[serde(default)]
    pub optional: bool,
}

impl Package {
    /// The declared kind, or a message saying what is missing.
    pub fn kind(&self) -> Result<Kind, String> {
        let raw = self
            .metadata
            .as_ref()
            .and_then(|m| m.get("bimscan"))
            .and_then(|b| b.get("kind"))
            .and_then(|k| k.as_str())
            .ok_or_else(|| {
                format!(
                    "{} ({}) declares no `[package.metadata.bimscan] kind`",
                    self.name, self.manifest_path
                )
            })?;
        Kind::parse(raw).ok_or_else(|| format!("{}: unknown kind `{raw}`", self.name))
    }
}

/// Every violation of the dependency rules among workspace crates, as sentences.
pub fn dependency_violations(meta: &Metadata) -> Vec<String> {
    let mut out = Vec::new();
    let mut kinds = std::collections::BTreeMap::new();
    for p in &meta.packages {
        match p.kind() {
            Ok(k) => {
                kinds.insert(p.name.as_str(), k);
            }
            Err(e) => out.push(e),
        }
    }
    for p in &meta.packages {
        let Some(&kind) = kinds.get(p.name.as_str()) else {
            continue;
        };
        for d in &p.dependencies {
            let Some(&dep_kind) = kinds.get(d.name.as_str()) else {
                continue; // not a workspace crate
            };
            if !kind.may_depend_on(dep_kind) {
                let how = d.kind.as_deref().unwrap_or("normal");
                out.push(format!(
                    "{} ({kind:?}) has a {how} dependency on {} ({dep_kind:?})",
                    p.name, d.name
                ));
            }
        }
    }
    out
}

/// The workspace crates whose normal dependency tree must be free of DDS, and the features to
/// build them with: node crates without default features (their `node` feature brings DDS),
/// and every interface, library and simulation crate but the runtime, as they are.
pub fn dds_free_builds(meta: &Metadata, runtime: &str) -> Vec<(String, bool)> {
    let mut out = Vec::new();
    for p in &meta.packages {
        match p.kind() {
            Ok(Kind::Node) => out.push((p.name.clone(), true)),
            Ok(Kind::Interface | Kind::Library | Kind::Simulation) if p.name != runtime => {
                out.push((p.name.clone(), false))
            }
            _ => {}
        }
    }
    out
}

/// Node crates whose DDS runtime dependency is not optional behind a `node` feature.
pub fn node_feature_violations(meta: &Metadata, runtime: &str) -> Vec<String> {
    let mut out = Vec::new();
    for p in &meta.packages {
        if p.kind() != Ok(Kind::Node) {
            continue;
        }
        for d in p
            .dependencies
            .iter()
            .filter(|d| d.name == runtime && d.kind.is_none())
        {
            let gated = d.optional
                && p.features
                    .get("node")
                    .is_some_and(|f| f.iter().any(|x| x == &format!("dep:{runtime}")));
            if !gated {
                out.push(format!(
                    "{}: {runtime} must be optional and enabled only by the `node` feature",
                    p.name
                ));
            }
        }
    }
    out
}

/// The DDS crates found in a `cargo tree --prefix none` listing.
pub fn dds_crates_in_tree(tree: &str) -> Vec<String> {
    let mut found: Vec<String> = tree
        .lines()
        .filter_map(|l| l.split_whitespace().next())
        .filter(|name| matches!(*name, "rustdds" | "ros2-client" | "cyclonedds-sys"))
        .map(str::to_string)
        .collect();
    found.sort();
    found.dedup();
    found
}

#[cfg(test)]
mod tests {
    use super::*;

    fn meta(json: &str) -> Metadata {
        serde_json::from_str(json).unwrap()
    }

    #[test]
    fn a_node_depending_on_a_node_is_a_violation_and_a_library_is_not() {
        let m = meta(
            r#"{"packages":[
            {"name":"a","manifest_path":"a/Cargo.toml","metadata":{"bimscan":{"kind":"node"}},
             "dependencies":[{"name":"b","kind":null},{"name":"lib","kind":"dev"},{"name":"serde","kind":null}]},
            {"name":"b","manifest_path":"b/Cargo.toml","metadata":{"bimscan":{"kind":"node"}},"dependencies":[]},
            {"name":"lib","manifest_path":"l/Cargo.toml","metadata":{"bimscan":{"kind":"library"}},
             "dependencies":[{"name":"b","kind":"dev"}]},
            {"name":"x","manifest_path":"x/Cargo.toml","metadata":null,"dependencies":[]}
        ]}"#,
        );
        let v = dependency_violations(&m);
        assert_eq!(v.len(), 3, "{v:#?}");
        assert!(v[0].contains("x (x/Cargo.toml) declares no"));
        assert!(v[1].contains("a (Node) has a normal dependency on b (Node)"));
        assert!(v[2].contains("lib (Library) has a dev dependency on b (Node)"));
    }

    #[test]
    fn runtime_must_sit_behind_the_node_feature() {
        let m = meta(
            r#"{"packages":[
            {"name":"n1","manifest_path":"-","metadata":{"bimscan":{"kind":"node"}},
             "dependencies":[{"name":"rt","kind":null,"optional":false}],"features":{}},
            {"name":"n2","manifest_path":"-","metadata":{"bimscan":{"kind":"node"}},
             "dependencies":[{"name":"rt","kind":null,"optional":true}],"features":{"node":["dep:rt"]}}
        ]}"#,
        );
        assert_eq!(node_feature_violations(&m, "rt").len(), 1);
    }

    #[test]
    fn dds_crates_are_found_in_a_tree_listing() {
        let tree = "bimscan-x v0.1.0 (/w/x)\nrustdds v0.15.1\nserde v1.0.0\nros2-client v0.12.1\nrustdds v0.15.1\n";
        assert_eq!(dds_crates_in_tree(tree), vec!["ros2-client", "rustdds"]);
        assert!(dds_crates_in_tree("serde v1\n").is_empty());
    }
}
