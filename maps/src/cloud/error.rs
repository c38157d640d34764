//! The one error type of the cloud module.

use std::path::PathBuf;

/// What went wrong reading, writing or processing a point cloud.
///
/// Readers name the source (a file path, or a label for in-memory data) so the message alone
/// tells the user which input is broken and how.
#[derive(Debug, thiserror::Error)]
pub enum CloudError {
    /// The operating system refused a read or write.
    #[error("{path}: {source}")]
    Io {
        /// File concerned.
        path: PathBuf,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// The header is missing, malformed or describes something unsupported.
    #[error("{source_name}: bad header: {message}")]
    BadHeader {
        /// File path or label of the input.
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// The body holds fewer bytes or records than the header announces.
    #[error("{source_name}: short data: header announces {expected} points, body holds {found}")]
    ShortData {
        /// File path or label of the input.
        source_name: String,
        /// Points announced.
        expected: usize,
        /// Complete points present.
        found: usize,
    },
    /// A record of the body cannot be parsed.
    #[error("{source_name}: bad data in record {record}: {message}")]
    BadData {
        /// File path or label of the input.
        source_name: String,
        /// Zero-based record (point or line) number.
        record: usize,
        /// What is wrong.
        message: String,
    },
    /// The file extension or content names a format this module does not read.
    #[error("{0}: unsupported point-cloud format (expected .ply, .pcd, .e57, .las, .laz, .xyz, .txt, .pts)")]
    UnsupportedFormat(PathBuf),
    /// A library the format relies on reported an error.
    #[error("{source_name}: {message}")]
    Format {
        /// File path or label of the input.
        source_name: String,
        /// The library's message.
        message: String,
    },
    /// A parameter is out of its meaningful range.
    #[error("invalid parameter `{name}`: {message}")]
    InvalidParameter {
        /// Parameter name as the caller knows it.
        name: &'static str,
        /// Why it is rejected.
        message: String,
    },
    /// Attribute arrays do not have one entry per point.
    #[error("attribute `{name}` has {found} entries for {points} points")]
    AttributeLength {
        /// Attribute name.
        name: &'static str,
        /// Entries found.
        found: usize,
        /// Points in the cloud.
        points: usize,
    },
}

impl CloudError {
    pub(crate) fn header(source_name: &str, message: impl Into<String>) -> Self {
        Self::BadHeader {
            source_name: source_name.to_owned(),
            message: message.into(),
        }
    }

    pub(crate) fn data(source_name: &str, record: usize, message: impl Into<String>) -> Self {
        Self::BadData {
            source_name: source_name.to_owned(),
            record,
            message: message.into(),
        }
    }

    pub(crate) fn param(name: &'static str, message: impl Into<String>) -> Self {
        Self::InvalidParameter {
            name,
            message: message.into(),
        }
    }

    pub(crate) fn io(path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            path: path.into(),
            source,
        }
    }
}

/// Result alias of the cloud module.
pub type CloudResult<T> = Result<T, CloudError>;
