//! rosbag2-compatible MCAP writer, reader and tools, usable without DDS.
//!
//! * [`BagWriter`]: `create(path, options)`, `add_topic(name, type, qos_yaml)`,
//!   `write(topic, recv_time_ns, send_time_ns, cdr_bytes)`, `flush()`, `finish()`.
//!   Bounded crash loss (chunks closed by size and by age, default 1 MiB / 1 s).
//! * [`BagReader`]: `open(path)` (an `.mcap` file or a rosbag2 folder), `topics()`,
//!   `messages(filter)` (seek by time through the index), `typed::<T>(topic)`, `problems()`,
//!   `check()`.
//! * [`info`] and [`convert`]: the logic of `bimscan bag info` and `bimscan bag convert`.
//! * [`qos`]: `offered_qos_profiles` YAML; [`metadata`]: rosbag2's `metadata.yaml` / record.

pub mod convert;
pub mod info;
pub mod metadata;
pub mod qos;
pub mod reader;
pub mod writer;

pub use convert::{convert, ConvertOptions, ConvertReport};
pub use info::{info, BagInfo};
pub use qos::QosProfile;
pub use reader::{
    BagMessage, BagReader, FileSummary, MessageFilter, MessageIter, Problem, TopicInfo,
};
pub use writer::{BagWriter, Compression, WriteSummary, WriterOptions};

use std::path::{Path, PathBuf};

/// Errors of the bag library.
#[derive(Debug, thiserror::Error)]
pub enum BagError {
    /// File system error on a path.
    #[error("{path}: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// Error from the MCAP library.
    #[error("{path}: MCAP: {source}")]
    Mcap {
        /// The path.
        path: PathBuf,
        /// The MCAP error.
        source: mcap::McapError,
    },
    /// Not an MCAP file at all.
    #[error("{path}: not an MCAP file: {reason}")]
    NotMcap {
        /// The path.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Damaged data hit while reading messages.
    #[error("{path}: damaged or truncated: {detail}")]
    Damaged {
        /// The file.
        path: PathBuf,
        /// What was hit.
        detail: String,
    },
    /// A topic read as a type it does not have.
    #[error("topic {topic} has type {found}, not {wanted}")]
    TypeMismatch {
        /// Topic.
        topic: String,
        /// Its type.
        found: String,
        /// The type asked for.
        wanted: String,
    },
    /// A message that does not decode.
    #[error("topic {topic}: {error}")]
    Decode {
        /// Topic.
        topic: String,
        /// CDR error.
        error: bimscan_msgs::cdr::CdrError,
    },
    /// Bad argument or state.
    #[error("{0}")]
    Invalid(String),
    /// The writer was already finished.
    #[error("the bag writer is finished")]
    Finished,
}

impl BagError {
    pub(crate) fn io(path: &Path, source: std::io::Error) -> Self {
        BagError::Io {
            path: path.to_path_buf(),
            source,
        }
    }
    pub(crate) fn mcap(path: &Path, source: mcap::McapError) -> Self {
        BagError::Mcap {
            path: path.to_path_buf(),
            source,
        }
    }
}

/// Everything a reader does with an untrusted file, for the fuzz target and the robustness
/// test: open, list topics, read every message (decoding known types), run the full check.
/// Returns the number of messages read; must never panic.
pub fn fuzz_one(path: &Path) -> u64 {
    let Ok(r) = BagReader::open(path) else {
        return 0;
    };
    let _ = r.topics();
    let _ = r.files();
    let _ = info::info(path).map(|i| i.to_string());
    let mut n = 0;
    if let Ok(it) = r.messages(MessageFilter::default()) {
        for m in it {
            let Ok(m) = m else { break };
            let _ = bimscan_msgs::check_cdr(&m.topic.type_name, &m.data);
            n += 1;
        }
    }
    let window = MessageFilter {
        start: Some(1),
        end: Some(u64::MAX / 2),
        ..MessageFilter::default()
    };
    if let Ok(it) = r.messages(window) {
        for m in it {
            if m.is_err() {
                break;
            }
        }
    }
    n
}
