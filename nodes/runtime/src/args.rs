//! ROS 2 command-line conventions: everything between `--ros-args` and `--` (or the end).
//!
//! Supported: `-p/--param [node:]name:=value`, `-r/--remap [node:]from:=to` (including
//! `__node:=`/`__name:=` and `__ns:=`), `--params-file FILE`, `--log-level [name:=]LEVEL`,
//! `-e/--enclave X` (accepted, unused), `--enable-/--disable-{rosout,stdout}-logs`.
//! Anything else after `--ros-args` is an error naming it; arguments outside the ROS section
//! are kept in [`RosArgs::user_args`] for the node's own parser.

use std::path::PathBuf;

use bimscan_core::params::{split_assignment, Assignment, ParamSource};

use crate::error::{Result, RuntimeError};

/// One `-r from:=to` rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Remap {
    /// Node the rule is limited to (`node:from:=to`), if any.
    pub node: Option<String>,
    /// Name to replace (relative names are resolved in the node's namespace).
    pub from: String,
    /// Replacement.
    pub to: String,
}

/// The parsed command line of one node process.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct RosArgs {
    /// `-r __node:=name` (or `__name`).
    pub node_name: Option<String>,
    /// `-r __ns:=/namespace`.
    pub namespace: Option<String>,
    /// Topic/service remaps in order.
    pub remaps: Vec<Remap>,
    /// Parameter files and `-p` assignments in order.
    pub params: Vec<ParamSource>,
    /// `--log-level`: a default level and `logger:=level` pairs.
    pub log_levels: Vec<(Option<String>, String)>,
    /// `--disable-rosout-logs` given.
    pub disable_rosout: bool,
    /// `--disable-stdout-logs` given.
    pub disable_stdout: bool,
    /// The program name and every argument outside `--ros-args ... --`.
    pub user_args: Vec<String>,
}

impl RosArgs {
    /// Parses `std::env::args()`.
    pub fn from_env() -> Result<Self> {
        Self::parse(std::env::args())
    }

    /// Parses a full argument vector (element 0 is the program name).
    pub fn parse<I, S>(args: I) -> Result<Self>
    where
        I: IntoIterator<Item = S>,
        S: Into<String>,
    {
        let mut out = RosArgs::default();
        let mut it = args.into_iter().map(Into::into).peekable();
        let mut in_ros = false;
        while let Some(arg) = it.next() {
            if !in_ros {
                if arg == "--ros-args" {
                    in_ros = true;
                } else {
                    out.user_args.push(arg);
                }
                continue;
            }
            let mut value = |flag: &str| {
                it.next()
                    .ok_or_else(|| RuntimeError::Args(format!("{flag} needs a value")))
            };
            match arg.as_str() {
                "--" => in_ros = false,
                "--ros-args" => {}
                "-p" | "--param" => {
                    let v = value(&arg)?;
                    out.params
                        .extend(Assignment::parse(&v)?.into_iter().map(ParamSource::Assign));
                }
                "-r" | "--remap" => {
                    let v = value(&arg)?;
                    let (node, from, to) =
                        split_assignment(&v, "remap").map_err(RuntimeError::Args)?;
                    match from.as_str() {
                        "__node" | "__name" => out.node_name = Some(to),
                        "__ns" => out.namespace = Some(to),
                        _ => out.remaps.push(Remap { node, from, to }),
                    }
                }
                "--params-file" => out
                    .params
                    .push(ParamSource::File(PathBuf::from(value(&arg)?))),
                "--log-level" => {
                    let v = value(&arg)?;
                    match v.split_once(":=") {
                        Some((name, level)) => out
                            .log_levels
                            .push((Some(name.to_string()), level.to_string())),
                        None => out.log_levels.push((None, v)),
                    }
                }
                "-e" | "--enclave" => {
                    value(&arg)?;
                }
                "--disable-rosout-logs" => out.disable_rosout = true,
                "--enable-rosout-logs" => out.disable_rosout = false,
                "--disable-stdout-logs" => out.disable_stdout = true,
                "--enable-stdout-logs" => out.disable_stdout = false,
                "--disable-external-lib-logs" | "--enable-external-lib-logs" => {}
                other => {
                    return Err(RuntimeError::Args(format!(
                        "unknown ROS argument `{other}` (supported: -p, -r, --params-file, \
                         --log-level, -e, --enable/--disable-rosout-logs, \
                         --enable/--disable-stdout-logs)"
                    )))
                }
            }
        }
        Ok(out)
    }

    /// The log level for the node's own logger (last match wins), e.g. `info`.
    pub fn log_level_for(&self, logger: &str) -> Option<&str> {
        self.log_levels
            .iter()
            .rev()
            .find(|(name, _)| name.as_deref().is_none_or(|n| n == logger))
            .map(|(_, l)| l.as_str())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use bimscan_core::params::ParamValue;

    #[test]
    fn parses_the_ros2_conventions() {
        let a = RosArgs::parse([
            "prog",
            "--mine",
            "x",
            "--ros-args",
            "-p",
            "resolution:=0.1",
            "-r",
            "scan:=/front/scan",
            "-r",
            "__node:=mapper",
            "-r",
            "__ns:=/robot",
            "--params-file",
            "a.yaml",
            "-p",
            "mapper:names:=[a, b]",
            "--log-level",
            "debug",
            "--",
            "tail",
        ])
        .unwrap();
        assert_eq!(a.user_args, ["prog", "--mine", "x", "tail"]);
        assert_eq!(a.node_name.as_deref(), Some("mapper"));
        assert_eq!(a.namespace.as_deref(), Some("/robot"));
        assert_eq!(
            a.remaps,
            [Remap {
                node: None,
                from: "scan".into(),
                to: "/front/scan".into()
            }]
        );
        assert_eq!(a.params.len(), 3);
        assert_eq!(
            a.params[0],
            ParamSource::Assign(Assignment {
                node: None,
                name: "resolution".into(),
                value: ParamValue::Double(0.1)
            })
        );
        assert_eq!(a.params[1], ParamSource::File("a.yaml".into()));
        assert_eq!(
            a.params[2],
            ParamSource::Assign(Assignment {
                node: Some("mapper".into()),
                name: "names".into(),
                value: ParamValue::StringArray(vec!["a".into(), "b".into()])
            })
        );
        assert_eq!(a.log_level_for("mapper"), Some("debug"));
    }

    #[test]
    fn errors_name_what_is_wrong() {
        let e = RosArgs::parse(["p", "--ros-args", "--bogus"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("--bogus"), "{e}");
        let e = RosArgs::parse(["p", "--ros-args", "-p", "novalue"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("novalue"), "{e}");
        let e = RosArgs::parse(["p", "--ros-args", "-r"])
            .unwrap_err()
            .to_string();
        assert!(e.contains("-r needs a value"), "{e}");
    }

    #[test]
    fn without_ros_args_everything_is_user_args() {
        let a = RosArgs::parse(["p", "-p", "x:=1"]).unwrap();
        assert_eq!(a.user_args, ["p", "-p", "x:=1"]);
        assert!(a.params.is_empty());
    }
}
