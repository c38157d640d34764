//! rosbag2's bag metadata: the `metadata.yaml` of a bag folder and the `rosbag2` Metadata
//! record (key `serialized_metadata`) inside an MCAP file: the same YAML without the
//! top-level `rosbag2_bagfile_information:` key (rosbag2_storage `yaml.hpp`, version 9).

use crate::qos::{self, QosProfile};
use serde::{Deserialize, Serialize};
use serde_yaml::Value;

/// `duration: {nanoseconds: N}`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct Nanoseconds {
    /// Nanoseconds.
    pub nanoseconds: u64,
}

/// `starting_time: {nanoseconds_since_epoch: N}`.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct StartingTime {
    /// Nanoseconds since the epoch.
    pub nanoseconds_since_epoch: u64,
}

/// One topic of the bag.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicMetadata {
    /// Topic name.
    pub name: String,
    /// `pkg/msg/Type`.
    #[serde(rename = "type")]
    pub type_name: String,
    /// `cdr`.
    pub serialization_format: String,
    /// Version 9: a YAML sequence; version <= 8: a YAML string. Kept as YAML.
    #[serde(default)]
    pub offered_qos_profiles: Value,
    /// `RIHS01_<sha256>` or empty.
    #[serde(default)]
    pub type_description_hash: String,
}

impl TopicMetadata {
    /// The offered QoS profiles, whichever style the file uses.
    pub fn qos(&self) -> Result<Vec<QosProfile>, qos::QosError> {
        qos::parse_value(&self.offered_qos_profiles)
    }
}

/// A topic with its message count.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TopicInformation {
    /// The topic.
    pub topic_metadata: TopicMetadata,
    /// Messages recorded on it.
    pub message_count: u64,
}

/// One storage file of the bag.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FileInformation {
    /// Relative path.
    pub path: String,
    /// First message time.
    pub starting_time: StartingTime,
    /// Span.
    pub duration: Nanoseconds,
    /// Messages in the file.
    pub message_count: u64,
}

/// rosbag2 `BagMetadata`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BagMetadata {
    /// Format version (bimscan writes 9, as Jazzy).
    pub version: u32,
    /// `mcap` or `sqlite3`.
    pub storage_identifier: String,
    /// Time span of all messages.
    pub duration: Nanoseconds,
    /// First message time.
    pub starting_time: StartingTime,
    /// Total messages.
    pub message_count: u64,
    /// Topics with counts.
    #[serde(default)]
    pub topics_with_message_count: Vec<TopicInformation>,
    /// rosbag2 file/message compression (always empty for MCAP: it compresses chunks).
    #[serde(default)]
    pub compression_format: String,
    /// See `compression_format`.
    #[serde(default)]
    pub compression_mode: String,
    /// Storage files, relative to the bag folder.
    #[serde(default)]
    pub relative_file_paths: Vec<String>,
    /// Per-file details (version >= 5).
    #[serde(default)]
    pub files: Vec<FileInformation>,
    /// Free key/value data.
    #[serde(default)]
    pub custom_data: Value,
    /// e.g. `jazzy`.
    #[serde(default)]
    pub ros_distro: String,
}

/// A metadata file that cannot be read.
#[derive(Debug, thiserror::Error)]
pub enum MetadataError {
    /// Not YAML, or YAML of the wrong shape.
    #[error("rosbag2 metadata: {0}")]
    Yaml(#[from] serde_yaml::Error),
    /// metadata.yaml without its top-level key.
    #[error("metadata.yaml has no `rosbag2_bagfile_information` key")]
    MissingKey,
}

#[derive(Serialize, Deserialize)]
struct MetadataFile {
    rosbag2_bagfile_information: Option<BagMetadata>,
}

impl BagMetadata {
    /// Parses the `serialized_metadata` value of a `rosbag2` Metadata record.
    pub fn from_record_yaml(text: &str) -> Result<Self, MetadataError> {
        Ok(serde_yaml::from_str(text)?)
    }
    /// The record's YAML.
    pub fn to_record_yaml(&self) -> String {
        serde_yaml::to_string(self).unwrap_or_default()
    }
    /// Parses a `metadata.yaml` file's text.
    pub fn from_metadata_yaml(text: &str) -> Result<Self, MetadataError> {
        let f: MetadataFile = serde_yaml::from_str(text)?;
        f.rosbag2_bagfile_information
            .ok_or(MetadataError::MissingKey)
    }
    /// A `metadata.yaml` file's text.
    pub fn to_metadata_yaml(&self) -> String {
        serde_yaml::to_string(&MetadataFile {
            rosbag2_bagfile_information: Some(self.clone()),
        })
        .unwrap_or_default()
    }
}

/// Turns the channel's QoS YAML string into the version-9 nested form.
pub(crate) fn qos_value(yaml: &str) -> Value {
    serde_yaml::from_str(yaml).unwrap_or(Value::String(yaml.to_string()))
}
