//! The DDS side of parameters: a node's [`ParamSet`] (loaded from its `--ros-args` through
//! the bridge in [`bimscan_core::params`]), what the node read of it, and the values the
//! rcl_interfaces parameter services report.

use std::collections::BTreeMap;

use bimscan_core::params::{check_range, to_param_value, ParamError, ParamSet, ParamValue};
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::args::RosArgs;
use crate::error::{Result, RuntimeError};

/// Converts a parameter value to ros2-client's type (for the parameter services).
pub fn to_ros2(value: &ParamValue) -> ros2_client::ParameterValue {
    use ros2_client::ParameterValue as P;
    match value.clone() {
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

/// The parameter values given to one node, and the effective values of what it read.
#[derive(Debug, Clone)]
pub struct Params {
    set: ParamSet,
    declared: BTreeMap<String, ParamValue>,
}

impl Params {
    /// Collects the values for node `fqn` (base name `base`) from the files and overrides.
    pub fn load(args: &RosArgs, fqn: &str, base: &str) -> Result<Self> {
        Ok(Params {
            set: ParamSet::load(&args.params, fqn, base)?,
            declared: BTreeMap::new(),
        })
    }

    /// Reads the parameters `P` knows (see [`ParamSet::read`]); all of `P`'s fields, given
    /// or default, become declared parameters.
    pub fn read<P: DeserializeOwned + Serialize>(&mut self) -> Result<P> {
        let p: P = self.set.read()?;
        let effective = ParamSet::from_struct(self.set.node(), &p)?;
        for (name, v) in effective.values() {
            self.declared.insert(name.to_string(), v.clone());
        }
        Ok(p)
    }

    /// Reads `name` as `T`, `default` when not given.
    pub fn get<T: DeserializeOwned + Serialize>(&mut self, name: &str, default: T) -> Result<T> {
        self.get_checked(name, default, |_| Ok(()))
    }

    /// Reads `name` and refuses values `check` rejects (its message says why).
    pub fn get_checked<T: DeserializeOwned + Serialize>(
        &mut self,
        name: &str,
        default: T,
        check: impl FnOnce(&T) -> Result<(), String>,
    ) -> Result<T> {
        let given = self.set.take::<T>(name)?;
        let source = self.set.source(name).unwrap_or("default").to_string();
        let value = given.unwrap_or(default);
        let effective = to_param_value(&value);
        // Known even when refused, so `finish` does not also call it unknown.
        if let Some(v) = &effective {
            self.declared.insert(name.into(), v.clone());
        }
        check(&value).map_err(|message| RuntimeError::Param {
            name: name.into(),
            message: match effective {
                Some(v) => format!("{message} (value {v} from {source})"),
                None => message,
            },
        })?;
        Ok(value)
    }

    /// Reads a number that must lie in `[min, max]`.
    pub fn get_in_range<T>(&mut self, name: &str, default: T, min: T, max: T) -> Result<T>
    where
        T: DeserializeOwned + Serialize + PartialOrd + std::fmt::Display + Copy,
    {
        self.get_checked(name, default, |v| {
            check_range(name, *v, min, max).map_err(|e| match e {
                ParamError::Param { message, .. } => message,
                other => other.to_string(),
            })
        })
    }

    /// Was `name` given (file or command line)?
    pub fn is_given(&self, name: &str) -> bool {
        self.set.get(name).is_some()
    }

    /// Fails naming every given parameter that was never read (and, as known names, every
    /// declared one with its full dotted name).
    pub fn finish(&self) -> Result<(), ParamError> {
        self.set.finish().map_err(|e| match e {
            ParamError::Unknown { node, names, .. } => ParamError::Unknown {
                node,
                names,
                known: self.declared.keys().cloned().collect(),
            },
            other => other,
        })
    }

    /// Every parameter read so far with its effective value.
    pub fn declared(&self) -> &BTreeMap<String, ParamValue> {
        &self.declared
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
        assert!(
            e.contains("count") && e.contains("expected a string"),
            "{e}"
        );
        assert_eq!(p.get("absent", 7i64).unwrap(), 7);
        let e = p.finish().unwrap_err().to_string();
        assert!(e.contains("[\"typo\"]"), "{e}");
        let args = RosArgs::parse(["p", "--ros-args", "-p", "count:=300"]).unwrap();
        let mut p = Params::load(&args, "/n", "n").unwrap();
        let e = p.get::<u8>("count", 0).unwrap_err().to_string();
        assert!(e.contains("count") && e.contains("300"), "{e}");
    }

    #[test]
    fn struct_reads_declare_every_field() {
        #[derive(serde::Serialize, serde::Deserialize, Default)]
        #[serde(default)]
        struct Robot {
            radius: f64,
        }
        #[derive(serde::Serialize, serde::Deserialize, Default)]
        #[serde(default)]
        struct P {
            frame_id: String,
            robot: Robot,
        }
        let args = RosArgs::parse(["p", "--ros-args", "-p", "robot.radius:=1"]).unwrap();
        let mut p = Params::load(&args, "/n", "n").unwrap();
        let got: P = p.read().unwrap();
        p.finish().unwrap();
        assert_eq!(got.robot.radius, 1.0);
        assert_eq!(
            p.declared().get("robot.radius"),
            Some(&ParamValue::Double(1.0))
        );
        assert_eq!(
            p.declared().get("frame_id"),
            Some(&ParamValue::String(String::new()))
        );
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
}
