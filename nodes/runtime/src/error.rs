//! The runtime's error type.

use std::path::PathBuf;

/// Everything that can go wrong while building or running a node.
#[derive(Debug, thiserror::Error)]
pub enum RuntimeError {
    /// The process is not in a private loopback-only network namespace.
    #[error(
        "refusing to start DDS: network interfaces {interfaces:?} are visible, but only `lo` is \
         allowed (run inside `tests/netns.sh` / `unshare -n`, or set \
         BIMSCAN_ALLOW_HOST_NETWORK=1 on a deployed robot)"
    )]
    NotInPrivateNetns {
        /// The interfaces found in /proc/net/dev.
        interfaces: Vec<String>,
    },
    /// /proc/net/dev could not be read.
    #[error("cannot read /proc/net/dev to check the network namespace: {0}")]
    NetnsCheck(#[source] std::io::Error),
    /// A `--ros-args` command line is malformed.
    #[error("bad --ros-args: {0}")]
    Args(String),
    /// A parameter file could not be read or parsed.
    #[error("parameter file {path}: {message}")]
    ParamFile {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A parameter has the wrong type or an absurd value.
    #[error("parameter `{name}`: {message}")]
    Param {
        /// Parameter name.
        name: String,
        /// What is wrong.
        message: String,
    },
    /// Parameters are malformed, of the wrong type or unknown to the node.
    #[error(transparent)]
    Params(#[from] bimscan_core::params::ParamError),
    /// A node, topic or service name is invalid.
    #[error("bad ROS name `{name}`: {message}")]
    Name {
        /// The offending name.
        name: String,
        /// Why it is invalid.
        message: String,
    },
    /// An environment variable has a value the runtime does not understand.
    #[error("environment variable {var}={value:?}: {message}")]
    Env {
        /// Variable name.
        var: &'static str,
        /// Its value.
        value: String,
        /// What is wrong.
        message: String,
    },
    /// A message type's DDS name does not have the expected form.
    #[error("type `{type_name}`: {message}")]
    TypeName {
        /// The DDS type name.
        type_name: String,
        /// What is wrong.
        message: String,
    },
    /// DDS entity creation failed.
    #[error("DDS: cannot create {what}: {message}")]
    Create {
        /// What was being created.
        what: String,
        /// The middleware's message.
        message: String,
    },
    /// Writing a sample failed.
    #[error("DDS: publish on {topic} failed: {message}")]
    Write {
        /// Topic name.
        topic: String,
        /// The middleware's message.
        message: String,
    },
    /// Reading a sample failed.
    #[error("DDS: read on {topic} failed: {message}")]
    Read {
        /// Topic name.
        topic: String,
        /// The middleware's message.
        message: String,
    },
    /// A service call or action step did not complete in time.
    #[error("{what} timed out after {seconds:.1} s")]
    Timeout {
        /// What timed out.
        what: String,
        /// The timeout.
        seconds: f64,
    },
    /// A service or action failed.
    #[error("{what}: {message}")]
    Service {
        /// Which service or action.
        what: String,
        /// What happened.
        message: String,
    },
    /// A TF lookup failed.
    #[error("TF: {0}")]
    Tf(String),
    /// The node is shutting down (SIGINT/SIGTERM received).
    #[error("shutdown requested")]
    Shutdown,
}

/// Result alias of the runtime.
pub type Result<T, E = RuntimeError> = std::result::Result<T, E>;

impl RuntimeError {
    pub(crate) fn create(what: impl Into<String>, e: impl std::fmt::Debug) -> Self {
        RuntimeError::Create {
            what: what.into(),
            message: format!("{e:?}"),
        }
    }
}
