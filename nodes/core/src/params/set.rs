//! The parameters given to one node, in the order rcl applies them, and their reading into
//! the node's params struct.

use std::cell::RefCell;
use std::collections::BTreeMap;
use std::path::Path;

use serde::de::DeserializeOwned;
use serde::Serialize;

use super::assign::Assignment;
use super::de::{DeError, GroupDe, Seen, Tree, ValueDe};
use super::file::{flatten, node_pattern_matches, read_yaml, Layout};
use super::value::ParamValue;
use super::{Given, ParamError, ParamSource};

/// The parameter values given to one node (later sources win), and what was read of them.
#[derive(Debug, Clone, Default)]
pub struct ParamSet {
    node_fqn: String,
    given: BTreeMap<String, Given>,
    read: std::collections::BTreeSet<String>,
    known: std::collections::BTreeSet<String>,
}

impl ParamSet {
    /// An empty set for node `fqn` (e.g. `/station_planner`).
    pub fn new(fqn: &str) -> Self {
        ParamSet {
            node_fqn: fqn.to_string(),
            ..Default::default()
        }
    }

    /// Collects the values for node `fqn` (base name `base`) from files and assignments in
    /// order, as rcl does for `--params-file` and `-p`.
    pub fn load(sources: &[ParamSource], fqn: &str, base: &str) -> Result<Self, ParamError> {
        let mut set = ParamSet::new(fqn);
        for src in sources {
            match src {
                ParamSource::File(path) => set.apply_file(path, Layout::Ros)?,
                ParamSource::Assign(a) => {
                    let applies = a
                        .node
                        .as_deref()
                        .is_none_or(|n| n == base || node_pattern_matches(n, fqn));
                    if applies {
                        set.set(&a.name, a.value.clone(), "--ros-args -p");
                    }
                }
            }
        }
        Ok(set)
    }

    /// The node's parameters as `value` holds them (defaults of a params struct, say):
    /// nested fields become dotted names, `None` fields are left out.
    pub fn from_struct<P: Serialize>(fqn: &str, value: &P) -> Result<Self, ParamError> {
        let tree = serde_yaml::to_value(value).map_err(|e| ParamError::Struct {
            node: fqn.to_string(),
            message: e.to_string(),
        })?;
        let mut set = ParamSet::new(fqn);
        for (name, v) in flatten("", &tree) {
            if v.is_null() {
                continue;
            }
            let value = ParamValue::from_yaml(&v).map_err(|message| ParamError::Param {
                name: name.clone(),
                message,
            })?;
            set.set(&name, value, "default");
        }
        Ok(set)
    }

    /// Reads a parameter file (its blocks that match this node, in file order).
    pub fn apply_file(&mut self, path: &Path, layout: Layout) -> Result<(), ParamError> {
        let label = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|e| ParamError::File {
            path: label.clone(),
            message: e.to_string(),
        })?;
        self.apply_yaml(&text, &label, layout)
    }

    /// Reads parameter YAML text; `source` labels errors and values.
    pub fn apply_yaml(
        &mut self,
        text: &str,
        source: &str,
        layout: Layout,
    ) -> Result<(), ParamError> {
        for (name, v) in read_yaml(text, &self.node_fqn, source, layout)? {
            self.set(&name, v, source);
        }
        Ok(())
    }

    /// Applies `name:=value` (or `name=value`) assignments in order; `source` labels them.
    pub fn apply_assignments<S: AsRef<str>>(
        &mut self,
        texts: &[S],
        source: &str,
    ) -> Result<(), ParamError> {
        for a in Assignment::parse_all(texts)? {
            self.set(&a.name, a.value, source);
        }
        Ok(())
    }

    /// Sets one value; `source` says where it came from (for messages).
    pub fn set(&mut self, name: &str, value: ParamValue, source: &str) {
        self.given.insert(
            name.to_string(),
            Given {
                value,
                source: source.to_string(),
            },
        );
    }

    /// The node's fully qualified name.
    pub fn node(&self) -> &str {
        &self.node_fqn
    }

    /// The given value of `name`, if any.
    pub fn get(&self, name: &str) -> Option<&ParamValue> {
        self.given.get(name).map(|g| &g.value)
    }

    /// Where the given value of `name` came from (a file, `--ros-args -p`, a request).
    pub fn source(&self, name: &str) -> Option<&str> {
        self.given.get(name).map(|g| g.source.as_str())
    }

    /// Every given parameter with its value, by name.
    pub fn values(&self) -> impl Iterator<Item = (&str, &ParamValue)> {
        self.given.iter().map(|(k, g)| (k.as_str(), &g.value))
    }

    /// Reads the parameters `P` knows into `P` (missing ones keep `P`'s serde defaults) and
    /// marks them read; names `P` does not know stay for another read or [`ParamSet::finish`].
    pub fn read<P: DeserializeOwned>(&mut self) -> Result<P, ParamError> {
        let tree = Tree::build(&self.given).map_err(|e| self.error(e))?;
        let Tree::Group(map) = &tree else {
            unreachable!("the root is a group")
        };
        let seen = RefCell::new(Seen::default());
        let out = P::deserialize(GroupDe {
            map,
            path: String::new(),
            seen: &seen,
        });
        let seen = seen.into_inner();
        self.known.extend(seen.known);
        let out = out.map_err(|e| self.error(e))?;
        self.read.extend(seen.read);
        Ok(out)
    }

    /// Reads one parameter as `T`; `None` when it was not given.
    pub fn take<T: DeserializeOwned>(&mut self, name: &str) -> Result<Option<T>, ParamError> {
        self.known.insert(name.to_string());
        let Some(g) = self.given.get(name) else {
            return Ok(None);
        };
        let seen = RefCell::new(Seen::default());
        let out = T::deserialize(ValueDe {
            value: &g.value,
            given: Some(g),
            path: name.to_string(),
            seen: &seen,
        })
        .map_err(|e| self.error(e))?;
        self.read.insert(name.to_string());
        Ok(Some(out))
    }

    /// Fails naming every given parameter that no read used.
    pub fn finish(&self) -> Result<(), ParamError> {
        let names: Vec<String> = self
            .given
            .keys()
            .filter(|k| !self.read.contains(*k))
            .cloned()
            .collect();
        if names.is_empty() {
            return Ok(());
        }
        Err(ParamError::Unknown {
            node: self.node_fqn.clone(),
            names,
            known: self.known.iter().cloned().collect(),
        })
    }

    /// Reads `P` from the whole set: every given name must be one of `P`'s.
    pub fn into_params<P: DeserializeOwned>(mut self) -> Result<P, ParamError> {
        let p = self.read()?;
        self.finish()?;
        Ok(p)
    }

    fn error(&self, e: DeError) -> ParamError {
        match e.name {
            Some(name) => ParamError::Param {
                name,
                message: e.message,
            },
            None => ParamError::Struct {
                node: self.node_fqn.clone(),
                message: e.message,
            },
        }
    }
}

/// A single value as a parameter (for reporting the effective value of a typed read).
pub fn to_param_value<T: Serialize>(value: &T) -> Option<ParamValue> {
    serde_yaml::to_value(value)
        .ok()
        .and_then(|v| ParamValue::from_yaml(&v).ok())
}
