//! The launcher behind `bimscan launch FILE.yaml`: a launch file format close to ROS 2's YAML
//! launch format, and a supervisor that starts, prefixes, respawns and stops the node
//! processes. It never creates a DDS participant itself.
//!
//! ```yaml
//! launch:
//!   - node:
//!       exec: map_builder          # path, or a binary next to `bimscan`, or on PATH
//!       args: [--verbose]          # before --ros-args (string or list)
//!       name: map_builder          # -r __node:=
//!       namespace: /robot          # -r __ns:=
//!       param:
//!         - from: launch_configs/params/map_builder.yaml   # --params-file
//!         - name: resolution                                # -p resolution:=0.05
//!           value: 0.05
//!       remap:
//!         - {from: map, to: /bim/map}                       # -r map:=/bim/map
//!       env:
//!         - {name: RUST_LOG, value: debug}
//!       respawn: true              # restart when it exits (back-off doubles up to 30 s)
//!       respawn_delay: 1.0         # first back-off, seconds
//!       required: true             # its exit stops the whole graph
//! ```
//!
//! Discovery stays on this host unless the environment says otherwise: children get
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST` when it is unset. On the robot's network export
//! `ROS_AUTOMATIC_DISCOVERY_RANGE=SUBNET` and `BIMSCAN_ALLOW_HOST_NETWORK=1` before launching.

use std::io::{BufRead, BufReader, Write};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use serde_yaml::Value;

use crate::error::{Result, RuntimeError};
use bimscan_core::params::ParamValue;

/// One `param` entry.
#[derive(Debug, Clone, PartialEq)]
pub enum LaunchParam {
    /// `from: FILE` -> `--params-file FILE`.
    File(PathBuf),
    /// `name: N, value: V` -> `-p N:=V`.
    Value(String, String),
}

/// One node of a launch file.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeSpec {
    /// Executable as written.
    pub exec: String,
    /// Arguments before `--ros-args`.
    pub args: Vec<String>,
    /// Node name (`__node`), also the output prefix.
    pub name: Option<String>,
    /// Namespace (`__ns`).
    pub namespace: Option<String>,
    /// Parameters in order.
    pub params: Vec<LaunchParam>,
    /// Remaps `(from, to)`.
    pub remaps: Vec<(String, String)>,
    /// Extra environment.
    pub env: Vec<(String, String)>,
    /// Restart on exit.
    pub respawn: bool,
    /// First respawn back-off in seconds.
    pub respawn_delay: f64,
    /// Exit stops the graph.
    pub required: bool,
}

impl NodeSpec {
    /// The label used to prefix output.
    pub fn label(&self) -> String {
        self.name.clone().unwrap_or_else(|| {
            Path::new(&self.exec)
                .file_name()
                .map(|f| f.to_string_lossy().into_owned())
                .unwrap_or_default()
        })
    }

    /// The full argument vector after the executable.
    pub fn command_line(&self) -> Vec<String> {
        let mut a = self.args.clone();
        let mut ros = Vec::new();
        if let Some(n) = &self.name {
            ros.extend(["-r".into(), format!("__node:={n}")]);
        }
        if let Some(ns) = &self.namespace {
            ros.extend(["-r".into(), format!("__ns:={ns}")]);
        }
        for p in &self.params {
            match p {
                LaunchParam::File(f) => {
                    ros.extend(["--params-file".into(), f.display().to_string()])
                }
                LaunchParam::Value(n, v) => ros.extend(["-p".into(), format!("{n}:={v}")]),
            }
        }
        for (f, t) in &self.remaps {
            ros.extend(["-r".into(), format!("{f}:={t}")]);
        }
        if !ros.is_empty() {
            a.push("--ros-args".into());
            a.extend(ros);
        }
        a
    }
}

/// A parsed launch file.
#[derive(Debug, Clone, PartialEq)]
pub struct LaunchFile {
    /// The nodes in order.
    pub nodes: Vec<NodeSpec>,
}

fn scalar_text(v: &Value) -> Option<String> {
    match v {
        Value::String(s) => Some(s.clone()),
        Value::Bool(b) => Some(b.to_string()),
        Value::Number(n) => Some(n.to_string()),
        _ => None,
    }
}

impl LaunchFile {
    /// Reads a launch file; relative `param: from:` paths are taken relative to the current
    /// directory first, then to the launch file's directory.
    pub fn load(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| RuntimeError::ParamFile {
            path: path.into(),
            message: e.to_string(),
        })?;
        let mut lf = Self::parse(&text, path)?;
        let base = path.parent().unwrap_or(Path::new("."));
        for n in &mut lf.nodes {
            let label = n.label();
            for p in &mut n.params {
                if let LaunchParam::File(f) = p {
                    if f.is_relative() && !f.exists() && base.join(&*f).exists() {
                        *f = base.join(&*f);
                    }
                    if !f.exists() {
                        return Err(RuntimeError::ParamFile {
                            path: path.into(),
                            message: format!(
                                "node {label}: parameter file {} not found",
                                f.display()
                            ),
                        });
                    }
                }
            }
        }
        Ok(lf)
    }

    /// Parses launch-file text (`source` names it in errors).
    pub fn parse(text: &str, source: &Path) -> Result<Self> {
        let err = |m: String| RuntimeError::ParamFile {
            path: source.into(),
            message: m,
        };
        let doc: Value = serde_yaml::from_str(text).map_err(|e| err(e.to_string()))?;
        let items = doc
            .get("launch")
            .and_then(Value::as_sequence)
            .ok_or_else(|| err("top level must be `launch:` followed by a list".into()))?;
        let mut nodes = Vec::new();
        for (i, item) in items.iter().enumerate() {
            let Some(node) = item.get("node") else {
                let keys: Vec<String> = item
                    .as_mapping()
                    .map(|m| m.keys().filter_map(scalar_text).collect())
                    .unwrap_or_default();
                return Err(err(format!(
                    "entry {i}: only `node` entries are supported, found {keys:?}"
                )));
            };
            let ctx = |m: &str| err(format!("node entry {i}: {m}"));
            let known = [
                "exec",
                "pkg",
                "args",
                "name",
                "namespace",
                "param",
                "remap",
                "env",
                "respawn",
                "respawn_delay",
                "required",
                "output",
            ];
            if let Some(m) = node.as_mapping() {
                for k in m.keys().filter_map(|k| k.as_str()) {
                    if !known.contains(&k) {
                        return Err(ctx(&format!("unknown key `{k}` (known: {known:?})")));
                    }
                }
            } else {
                return Err(ctx("`node` must be a mapping"));
            }
            let exec = node
                .get("exec")
                .and_then(scalar_text)
                .ok_or_else(|| ctx("`exec` is required"))?;
            let args = match node.get("args") {
                None => vec![],
                Some(Value::String(s)) => s.split_whitespace().map(String::from).collect(),
                Some(Value::Sequence(v)) => v.iter().filter_map(scalar_text).collect(),
                Some(_) => return Err(ctx("`args` must be a string or a list")),
            };
            let text_field = |k: &str| node.get(k).and_then(scalar_text);
            let mut params = Vec::new();
            for p in node
                .get("param")
                .and_then(Value::as_sequence)
                .into_iter()
                .flatten()
            {
                if let Some(f) = p.get("from").and_then(scalar_text) {
                    params.push(LaunchParam::File(PathBuf::from(f)));
                } else {
                    let name = p
                        .get("name")
                        .and_then(scalar_text)
                        .ok_or_else(|| ctx("a `param` needs `from` or `name`"))?;
                    let value = p
                        .get("value")
                        .ok_or_else(|| ctx(&format!("param {name} has no value")))?;
                    ParamValue::from_yaml(value).map_err(|m| ctx(&format!("param {name}: {m}")))?;
                    let text = match value {
                        Value::Sequence(items) => {
                            let v: Vec<String> = items.iter().filter_map(scalar_text).collect();
                            format!("[{}]", v.join(", "))
                        }
                        other => scalar_text(other).unwrap_or_default(),
                    };
                    params.push(LaunchParam::Value(name, text));
                }
            }
            let mut remaps = Vec::new();
            for r in node
                .get("remap")
                .and_then(Value::as_sequence)
                .into_iter()
                .flatten()
            {
                let f = r
                    .get("from")
                    .and_then(scalar_text)
                    .ok_or_else(|| ctx("a `remap` needs `from`"))?;
                let t = r
                    .get("to")
                    .and_then(scalar_text)
                    .ok_or_else(|| ctx("a `remap` needs `to`"))?;
                remaps.push((f, t));
            }
            let mut env = Vec::new();
            for e in node
                .get("env")
                .and_then(Value::as_sequence)
                .into_iter()
                .flatten()
            {
                let n = e
                    .get("name")
                    .and_then(scalar_text)
                    .ok_or_else(|| ctx("an `env` needs `name`"))?;
                let v = e.get("value").and_then(scalar_text).unwrap_or_default();
                env.push((n, v));
            }
            let flag = |k: &str| -> Result<bool> {
                match node.get(k) {
                    None => Ok(false),
                    Some(Value::Bool(b)) => Ok(*b),
                    Some(Value::String(s)) if s == "true" || s == "false" => Ok(s == "true"),
                    Some(_) => Err(ctx(&format!("`{k}` must be true or false"))),
                }
            };
            let respawn_delay = match node.get("respawn_delay") {
                None => 1.0,
                Some(v) => v
                    .as_f64()
                    .filter(|d| d.is_finite() && *d >= 0.0 && *d <= 3600.0)
                    .ok_or_else(|| ctx("`respawn_delay` must be seconds in [0, 3600]"))?,
            };
            nodes.push(NodeSpec {
                exec,
                args,
                name: text_field("name"),
                namespace: text_field("namespace"),
                params,
                remaps,
                env,
                respawn: flag("respawn")?,
                respawn_delay,
                required: flag("required")?,
            });
        }
        if nodes.is_empty() {
            return Err(err("no nodes".into()));
        }
        Ok(LaunchFile { nodes })
    }
}

/// Finds an executable: a path as given, else next to the running binary, else on PATH.
pub fn resolve_executable(exec: &str) -> Result<PathBuf> {
    let p = Path::new(exec);
    if exec.contains('/') {
        return if p.exists() {
            Ok(p.to_path_buf())
        } else {
            Err(RuntimeError::Args(format!("executable {exec} not found")))
        };
    }
    if let Some(dir) = std::env::current_exe()
        .ok()
        .and_then(|e| e.parent().map(Path::to_path_buf))
    {
        let c = dir.join(exec);
        if c.is_file() {
            return Ok(c);
        }
    }
    for dir in std::env::split_paths(&std::env::var_os("PATH").unwrap_or_default()) {
        let c = dir.join(exec);
        if c.is_file() {
            return Ok(c);
        }
    }
    Err(RuntimeError::Args(format!(
        "executable `{exec}` is neither next to this binary nor on PATH (build it: cargo build --workspace)"
    )))
}

struct Running {
    spec: NodeSpec,
    path: PathBuf,
    child: Option<Child>,
    started: Instant,
    restarts: u32,
    next_start: Option<Instant>,
    last_status: Option<ExitStatus>,
}

/// How the graph ended.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LaunchOutcome {
    /// Nodes that exited with a failure (label, status text).
    pub failures: Vec<(String, String)>,
    /// Why the launcher stopped.
    pub reason: String,
}

fn print_prefixed(label: String, stream: impl std::io::Read + Send + 'static, out: Arc<Mutex<()>>) {
    std::thread::spawn(move || {
        for line in BufReader::new(stream).lines() {
            let Ok(line) = line else { break };
            let _g = out.lock();
            let mut so = std::io::stdout().lock();
            let _ = writeln!(so, "[{label}] {line}");
        }
    });
}

fn spawn(r: &mut Running, out: &Arc<Mutex<()>>) -> Result<()> {
    use std::os::unix::process::CommandExt;
    let mut cmd = Command::new(&r.path);
    cmd.args(r.spec.command_line())
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        // Own process group: a terminal's Ctrl-C reaches only the launcher, which forwards it,
        // so every child gets exactly one SIGINT and a grace period.
        .process_group(0);
    // No node outlives its launcher: if the launcher dies without stopping the children
    // (SIGKILL, or a second Ctrl-C, which exits at once), the kernel sends each SIGTERM.
    // SAFETY: prctl is async-signal-safe; children are spawned by the supervising thread,
    // which lives as long as the launcher.
    unsafe {
        cmd.pre_exec(|| {
            libc::prctl(libc::PR_SET_PDEATHSIG, libc::SIGTERM);
            Ok(())
        });
    }
    if std::env::var_os("ROS_AUTOMATIC_DISCOVERY_RANGE").is_none()
        && std::env::var_os("ROS_LOCALHOST_ONLY").is_none()
    {
        cmd.env("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST");
    }
    for (k, v) in &r.spec.env {
        cmd.env(k, v);
    }
    let mut child = cmd
        .spawn()
        .map_err(|e| RuntimeError::Args(format!("cannot start {}: {e}", r.path.display())))?;
    let label = r.spec.label();
    if let Some(o) = child.stdout.take() {
        print_prefixed(label.clone(), o, out.clone());
    }
    if let Some(e) = child.stderr.take() {
        print_prefixed(label.clone(), e, out.clone());
    }
    println!(
        "[launch] started {label} (pid {}): {} {}",
        child.id(),
        r.path.display(),
        r.spec.command_line().join(" ")
    );
    r.child = Some(child);
    r.started = Instant::now();
    r.next_start = None;
    Ok(())
}

fn signal(child: &Child, sig: libc::c_int) {
    // SAFETY: kill(2) on the pid of a child we own and have not reaped yet.
    unsafe {
        libc::kill(child.id() as libc::pid_t, sig);
    }
}

/// Runs the graph until every node has ended, a required node exits, or SIGINT/SIGTERM;
/// then stops every child: SIGINT, `grace` later SIGTERM, 2 s later SIGKILL.
pub fn run(file: &LaunchFile, grace: Duration) -> Result<LaunchOutcome> {
    crate::shutdown::install_signal_handlers();
    let out = Arc::new(Mutex::new(()));
    let mut procs = Vec::new();
    for spec in &file.nodes {
        procs.push(Running {
            path: resolve_executable(&spec.exec)?,
            spec: spec.clone(),
            child: None,
            started: Instant::now(),
            restarts: 0,
            next_start: None,
            last_status: None,
        });
    }
    let mut failures = Vec::new();
    for r in &mut procs {
        spawn(r, &out)?;
    }
    let reason;
    'supervise: loop {
        if crate::shutdown::shutdown_requested() {
            reason = "SIGINT/SIGTERM received".to_string();
            break;
        }
        for r in &mut procs {
            if let Some(c) = r.child.as_mut() {
                if let Ok(Some(status)) = c.try_wait() {
                    r.child = None;
                    r.last_status = Some(status);
                    let label = r.spec.label();
                    println!("[launch] {label} exited: {status}");
                    if !status.success() {
                        failures.push((label.clone(), status.to_string()));
                    }
                    if r.spec.required {
                        reason = format!("required node {label} exited ({status})");
                        break 'supervise;
                    }
                    if r.spec.respawn {
                        // Back-off doubles on quick crashes and resets after a minute of uptime.
                        if r.started.elapsed() > Duration::from_secs(60) {
                            r.restarts = 0;
                        }
                        let delay = (r.spec.respawn_delay * 2f64.powi(r.restarts as i32)).min(30.0);
                        r.restarts += 1;
                        println!("[launch] respawning {label} in {delay:.1} s");
                        r.next_start = Some(Instant::now() + Duration::from_secs_f64(delay));
                    }
                }
            } else if r.next_start.is_some_and(|t| Instant::now() >= t) {
                spawn(r, &out)?;
            }
        }
        if procs
            .iter()
            .all(|r| r.child.is_none() && r.next_start.is_none())
        {
            reason = "all nodes ended".to_string();
            break;
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    println!("[launch] stopping: {reason}");
    stop_all(&mut procs, grace, &mut failures);
    Ok(LaunchOutcome { failures, reason })
}

fn stop_all(procs: &mut [Running], grace: Duration, failures: &mut Vec<(String, String)>) {
    for r in procs.iter() {
        if let Some(c) = &r.child {
            signal(c, libc::SIGINT);
        }
    }
    let stages = [
        (grace, Some(libc::SIGTERM)),
        (Duration::from_secs(2), Some(libc::SIGKILL)),
        (Duration::from_secs(2), None),
    ];
    for (wait, next) in stages {
        let end = Instant::now() + wait;
        while Instant::now() < end && procs.iter().any(|r| r.child.is_some()) {
            for r in procs.iter_mut() {
                if let Some(c) = r.child.as_mut() {
                    if let Ok(Some(status)) = c.try_wait() {
                        println!("[launch] {} stopped: {status}", r.spec.label());
                        // 130 / SIGINT are the expected answers to our SIGINT.
                        let clean = status.success() || status.code() == Some(130);
                        if !clean {
                            failures.push((r.spec.label(), status.to_string()));
                        }
                        r.child = None;
                    }
                }
            }
            std::thread::sleep(Duration::from_millis(20));
        }
        if let Some(sig) = next {
            for r in procs.iter() {
                if let Some(c) = &r.child {
                    println!(
                        "[launch] {} did not stop, sending signal {sig}",
                        r.spec.label()
                    );
                    signal(c, sig);
                    failures.push((r.spec.label(), format!("needed signal {sig} to stop")));
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DEMO: &str = r#"
launch:
  - node:
      exec: runtime_demo
      args: talker
      name: talker
      namespace: /robot
      param:
        - {name: count, value: 5}
        - {name: names, value: [a, b]}
        - from: p.yaml
      remap:
        - {from: chatter, to: /chat}
      env:
        - {name: RUST_LOG, value: debug}
      respawn: true
      respawn_delay: 0.5
  - node: {exec: runtime_demo, args: [listener], required: true}
"#;

    #[test]
    fn parses_and_builds_command_lines() {
        let lf = LaunchFile::parse(DEMO, Path::new("demo.yaml")).unwrap();
        assert_eq!(lf.nodes.len(), 2);
        let t = &lf.nodes[0];
        assert_eq!(
            t.command_line(),
            [
                "talker",
                "--ros-args",
                "-r",
                "__node:=talker",
                "-r",
                "__ns:=/robot",
                "-p",
                "count:=5",
                "-p",
                "names:=[a, b]",
                "--params-file",
                "p.yaml",
                "-r",
                "chatter:=/chat"
            ]
        );
        assert!(t.respawn && !t.required && t.respawn_delay == 0.5);
        assert_eq!(t.env, [("RUST_LOG".to_string(), "debug".to_string())]);
        assert!(lf.nodes[1].required);
        assert_eq!(lf.nodes[1].label(), "runtime_demo");
    }

    #[test]
    fn errors_name_the_problem() {
        let e = LaunchFile::parse(
            "launch:\n  - node: {exec: a, respwan: true}\n",
            Path::new("x.yaml"),
        )
        .unwrap_err()
        .to_string();
        assert!(e.contains("respwan") && e.contains("x.yaml"), "{e}");
        let e = LaunchFile::parse("launch:\n  - include: b.yaml\n", Path::new("x.yaml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("include"), "{e}");
        let e = LaunchFile::parse("nodes: []\n", Path::new("x.yaml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("launch:"), "{e}");
        let e = LaunchFile::parse("launch:\n  - node: {name: a}\n", Path::new("x.yaml"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("exec"), "{e}");
    }
}
