//! Errors of the pipe pipeline.

use std::path::PathBuf;

/// What went wrong in a pipeline component.
#[derive(Debug, thiserror::Error)]
pub enum PipeError {
    /// A parameter out of its meaningful range.
    #[error("parameter {name} = {value}: {why}")]
    BadParameter {
        /// Dotted parameter name, e.g. `ransac.tolerance`.
        name: String,
        /// The value as given.
        value: String,
        /// What is wrong with it.
        why: String,
    },
    /// A pipeline file that cannot be used.
    #[error("pipeline {path}: {why}")]
    BadPipeline {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// An intermediate or input file with wrong content.
    #[error("{path}: {why}")]
    BadFile {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// Input cloud problems (from the cloud library).
    #[error("cloud: {0}")]
    Cloud(String),
    /// IFC writing failed.
    #[error("IFC: {0}")]
    Ifc(String),
    /// Rule file problems.
    #[error("rules: {0}")]
    Rules(String),
    /// The input has no usable points.
    #[error("no usable points: {0}")]
    Empty(String),
}

impl PipeError {
    /// A [`PipeError::BadParameter`].
    pub fn param(name: &str, value: impl std::fmt::Display, why: &str) -> Self {
        PipeError::BadParameter {
            name: name.into(),
            value: value.to_string(),
            why: why.into(),
        }
    }
    /// An [`PipeError::Io`] for `path`.
    pub fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        PipeError::Io {
            path: path.into(),
            source,
        }
    }
}

/// Result alias.
pub type Result<T, E = PipeError> = std::result::Result<T, E>;
