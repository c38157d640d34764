//! Errors and warnings of IFC reading.

use std::fmt;
use std::path::PathBuf;

use serde::{Deserialize, Serialize};

/// Why a model could not be read at all.
#[derive(Debug, thiserror::Error)]
pub enum BimError {
    /// The file could not be read.
    #[error("cannot read {path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The file is not an ISO 10303-21 (STEP) physical file.
    #[error("{path} is not an IFC STEP file: {reason}")]
    NotStep {
        /// The file.
        path: PathBuf,
        /// What is missing.
        reason: String,
    },
    /// The file is STEP but holds nothing usable (no entity, no project).
    #[error("{path}: {reason}")]
    Empty {
        /// The file.
        path: PathBuf,
        /// What is missing.
        reason: String,
    },
    /// A parameter is out of its valid range.
    #[error("invalid parameter {name}: {reason}")]
    InvalidParameter {
        /// The parameter.
        name: &'static str,
        /// Why.
        reason: String,
    },
}

/// What a warning is about, so callers can group or filter them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WarningKind {
    /// The file ends before `END-ISO-10303-21;`.
    Truncated,
    /// A record could not be decoded (syntax).
    Malformed,
    /// An entity keyword the schema does not know.
    UnknownEntity,
    /// An abstract entity was instantiated.
    AbstractEntity,
    /// An attribute points at an entity that does not exist or has the wrong type.
    DanglingReference,
    /// A placement chain could not be resolved (cyclic, broken).
    Placement,
    /// An element's geometry could not be meshed; the element is kept without mesh.
    Geometry,
    /// A relationship is inconsistent (e.g. a door filling no opening).
    Relationship,
    /// A storey attribute is odd (no elevation, placement and elevation disagree).
    Storey,
}

/// A problem that did not stop reading; names the entity and the line it is written on.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Warning {
    /// The category.
    pub kind: WarningKind,
    /// STEP id (`#id`) of the entity concerned, if any.
    pub entity: Option<u32>,
    /// 1-based line of the entity's record in the file, if known.
    pub line: Option<usize>,
    /// Entity keyword (e.g. `IFCWALL`), if known.
    pub class: Option<String>,
    /// Human readable detail.
    pub message: String,
}

impl fmt::Display for Warning {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        if let Some(id) = self.entity {
            write!(f, "#{id}")?;
        }
        match (&self.class, self.line) {
            (Some(c), Some(l)) => write!(f, " ({c}, line {l})")?,
            (Some(c), None) => write!(f, " ({c})")?,
            (None, Some(l)) => write!(f, " (line {l})")?,
            (None, None) => {}
        }
        if self.entity.is_some() || self.line.is_some() || self.class.is_some() {
            write!(f, ": ")?;
        }
        write!(f, "{}", self.message)
    }
}
