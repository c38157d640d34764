//! Offline bag reader: a single `.mcap` file or a rosbag2 folder (`metadata.yaml` + files).
//!
//! Files with a valid summary are read through the index (messages in log-time order, time
//! windows read only the chunks they need). Files without one (a writer that was killed, a
//! cut copy, a stream-written file) are scanned linearly: everything up to the damage is
//! recovered (in file order) and the damage is reported as a [`Problem`].

use crate::metadata::BagMetadata;
use crate::BagError;
use mcap::read::Options;
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A topic of the bag.
#[derive(Debug, Clone, PartialEq)]
pub struct TopicInfo {
    /// Topic name.
    pub name: String,
    /// ROS type, `pkg/msg/Type`.
    pub type_name: String,
    /// `cdr` for ROS 2.
    pub message_encoding: String,
    /// `ros2msg`, `ros2idl` or empty.
    pub schema_encoding: String,
    /// Schema text as stored.
    pub schema_text: String,
    /// `offered_qos_profiles` YAML as stored (empty if absent).
    pub offered_qos_profiles: String,
    /// `topic_type_hash` (`RIHS01_...`) or empty.
    pub type_hash: String,
    /// Messages on this topic.
    pub message_count: u64,
}

/// Something wrong with a bag. [`Problem::is_error`] tells damage from a remark.
#[derive(Debug, Clone, PartialEq)]
pub enum Problem {
    /// The file ends early (no footer or an unfinished record): data before it is readable.
    Truncated {
        /// The file.
        file: PathBuf,
        /// What the reader hit.
        detail: String,
        /// Messages recovered before it.
        recovered: u64,
    },
    /// Damaged data: CRC mismatch, bad records, dangling references.
    Corrupt {
        /// The file.
        file: PathBuf,
        /// What is wrong.
        detail: String,
    },
    /// Header profile is not `ros2`.
    NotRos2 {
        /// The file.
        file: PathBuf,
        /// The profile found.
        profile: String,
    },
    /// A channel whose messages are not CDR.
    Encoding {
        /// Topic.
        topic: String,
        /// Its message encoding.
        encoding: String,
    },
    /// A channel without `offered_qos_profiles` (rosbag2 requires it; play uses defaults).
    NoQos {
        /// Topic.
        topic: String,
    },
    /// Messages of a known type that do not decode.
    Decode {
        /// Topic.
        topic: String,
        /// How many failed.
        failed: u64,
        /// The first error.
        first_error: String,
    },
    /// The summary lacks records the spec requires (e.g. schemas or channels of indexed
    /// chunks): the file is read linearly instead.
    IncompleteIndex {
        /// The file.
        file: PathBuf,
        /// What is missing.
        detail: String,
    },
    /// Storage bimscan cannot read (sqlite3 `.db3`).
    Unsupported {
        /// What.
        detail: String,
    },
}

impl Problem {
    /// True for damage (the bag is not what it claims); false for a truncated-but-recovered
    /// file or a missing QoS entry.
    pub fn is_error(&self) -> bool {
        !matches!(
            self,
            Problem::Truncated { .. }
                | Problem::NoQos { .. }
                | Problem::Unsupported { .. }
                | Problem::IncompleteIndex { .. }
        )
    }
}

impl std::fmt::Display for Problem {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Problem::Truncated {
                file,
                detail,
                recovered,
            } => write!(
                f,
                "{}: truncated ({detail}); {recovered} messages before the damage were recovered",
                file.display()
            ),
            Problem::Corrupt { file, detail } => write!(f, "{}: corrupt: {detail}", file.display()),
            Problem::NotRos2 { file, profile } => {
                write!(
                    f,
                    "{}: header profile is `{profile}`, not `ros2`: not a ROS 2 bag",
                    file.display()
                )
            }
            Problem::Encoding { topic, encoding } => {
                write!(f, "topic {topic}: message encoding `{encoding}`, not `cdr`")
            }
            Problem::NoQos { topic } => {
                write!(f, "topic {topic}: no offered_qos_profiles metadata")
            }
            Problem::Decode {
                topic,
                failed,
                first_error,
            } => {
                write!(f, "topic {topic}: {failed} messages do not decode as their type (first: {first_error})")
            }
            Problem::IncompleteIndex { file, detail } => {
                write!(
                    f,
                    "{}: incomplete summary ({detail}); read linearly",
                    file.display()
                )
            }
            Problem::Unsupported { detail } => write!(f, "{detail}"),
        }
    }
}

/// One message read from a bag.
#[derive(Debug, Clone)]
pub struct BagMessage {
    /// Its topic.
    pub topic: Arc<TopicInfo>,
    /// Log time = receive time, ns.
    pub log_time: u64,
    /// Publish time = send time, ns.
    pub publish_time: u64,
    /// CDR bytes with the encapsulation header.
    pub data: Vec<u8>,
}

impl BagMessage {
    /// Decodes the message as `T`; fails if the topic has another type.
    pub fn decode<T: bimscan_msgs::RosMessage>(&self) -> Result<T, BagError> {
        let want = bimscan_msgs::normalize_type_name(T::TYPE_NAME);
        if bimscan_msgs::normalize_type_name(&self.topic.type_name) != want {
            return Err(BagError::TypeMismatch {
                topic: self.topic.name.clone(),
                found: self.topic.type_name.clone(),
                wanted: T::TYPE_NAME.to_string(),
            });
        }
        bimscan_msgs::decode(&self.data).map_err(|e| BagError::Decode {
            topic: self.topic.name.clone(),
            error: e,
        })
    }
}

/// Which messages to read.
#[derive(Debug, Clone, Default)]
pub struct MessageFilter {
    /// Only these topics (`None` = all).
    pub topics: Option<BTreeSet<String>>,
    /// Log time >= start, ns.
    pub start: Option<u64>,
    /// Log time < end, ns.
    pub end: Option<u64>,
}

impl MessageFilter {
    /// All messages of one topic.
    pub fn topic(name: &str) -> Self {
        Self {
            topics: Some(std::iter::once(name.to_string()).collect()),
            ..Self::default()
        }
    }
    fn accepts(&self, topic: &str, t: u64) -> bool {
        self.topics.as_ref().is_none_or(|s| s.contains(topic))
            && self.start.is_none_or(|s| t >= s)
            && self.end.is_none_or(|e| t < e)
    }
}

/// Per-file facts for `bag info`.
#[derive(Debug, Clone)]
pub struct FileSummary {
    /// Path.
    pub path: PathBuf,
    /// Size in bytes.
    pub size: u64,
    /// Header profile.
    pub profile: String,
    /// Header library.
    pub library: String,
    /// Chunk compressions used (`none`, `lz4`, `zstd`).
    pub compression: BTreeSet<String>,
    /// Number of chunks in the index (0 when unindexed).
    pub chunk_count: usize,
    /// Read through the summary index.
    pub indexed: bool,
    /// Messages.
    pub message_count: u64,
    /// First and last log time.
    pub time_range: Option<(u64, u64)>,
}

struct McapFile {
    path: PathBuf,
    map: memmap2::Mmap,
    /// Bytes that are safe to hand to the mcap crate: up to the first chunk whose header
    /// claims an impossible size (the crate would try to allocate it and abort).
    safe_len: usize,
    /// Largest record the linear reader accepts: the file size or the largest (plausible)
    /// uncompressed chunk, so a corrupt length inside a chunk cannot make it allocate more.
    record_limit: usize,
    profile: String,
    library: String,
    summary: Option<mcap::Summary>,
    topics: BTreeMap<u16, Arc<TopicInfo>>,
    counts: BTreeMap<u16, u64>,
    time_range: Option<(u64, u64)>,
    compression: BTreeSet<String>,
    rosbag2: Option<BagMetadata>,
    problems: Vec<Problem>,
}

/// An opened bag.
pub struct BagReader {
    path: PathBuf,
    files: Vec<McapFile>,
    metadata: Option<BagMetadata>,
    problems: Vec<Problem>,
}

impl std::fmt::Debug for BagReader {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("BagReader")
            .field("path", &self.path)
            .field("files", &self.files.len())
            .finish()
    }
}

const MAGIC: &[u8] = b"\x89MCAP0\r\n";

impl BagReader {
    /// Opens an `.mcap` file or a rosbag2 folder. Fails only when nothing can be read
    /// (missing path, not MCAP); damage that still leaves data is reported in [`Self::problems`].
    pub fn open(path: impl AsRef<Path>) -> Result<Self, BagError> {
        let path = path.as_ref().to_path_buf();
        let meta = std::fs::metadata(&path).map_err(|e| BagError::io(&path, e))?;
        let mut reader = BagReader {
            path: path.clone(),
            files: Vec::new(),
            metadata: None,
            problems: Vec::new(),
        };
        if meta.is_dir() {
            let yaml_path = path.join("metadata.yaml");
            let files: Vec<PathBuf> = if yaml_path.exists() {
                let text =
                    std::fs::read_to_string(&yaml_path).map_err(|e| BagError::io(&yaml_path, e))?;
                let m = BagMetadata::from_metadata_yaml(&text)
                    .map_err(|e| BagError::Invalid(format!("{}: {e}", yaml_path.display())))?;
                let files = m.relative_file_paths.iter().map(|p| path.join(p)).collect();
                if m.storage_identifier != "mcap" {
                    reader.problems.push(Problem::Unsupported {
                        detail: format!(
                            "storage `{}` cannot be read by bimscan (only mcap); topics and counts come from metadata.yaml",
                            m.storage_identifier
                        ),
                    });
                    reader.metadata = Some(m);
                    return Ok(reader);
                }
                reader.metadata = Some(m);
                files
            } else {
                let mut v: Vec<PathBuf> = std::fs::read_dir(&path)
                    .map_err(|e| BagError::io(&path, e))?
                    .filter_map(|e| e.ok().map(|e| e.path()))
                    .filter(|p| p.extension().is_some_and(|x| x == "mcap"))
                    .collect();
                v.sort();
                if v.is_empty() {
                    return Err(BagError::Invalid(format!(
                        "{}: no metadata.yaml and no .mcap files",
                        path.display()
                    )));
                }
                v
            };
            for f in files {
                reader.files.push(McapFile::open(&f)?);
            }
        } else {
            reader.files.push(McapFile::open(&path)?);
        }
        if reader.metadata.is_none() {
            reader.metadata = reader.files.iter().rev().find_map(|f| f.rosbag2.clone());
        }
        Ok(reader)
    }

    /// The path opened.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// rosbag2 metadata: `metadata.yaml` of a folder, else the file's last `rosbag2` record.
    pub fn metadata(&self) -> Option<&BagMetadata> {
        self.metadata.as_ref()
    }

    /// Problems found while opening (truncation, damaged index, missing QoS, ...).
    pub fn problems(&self) -> Vec<Problem> {
        let mut v = self.problems.clone();
        v.extend(self.files.iter().flat_map(|f| f.problems.iter().cloned()));
        v
    }

    /// The storage files.
    pub fn files(&self) -> Vec<FileSummary> {
        self.files
            .iter()
            .map(|f| FileSummary {
                path: f.path.clone(),
                size: f.map.len() as u64,
                profile: f.profile.clone(),
                library: f.library.clone(),
                compression: f.compression.clone(),
                chunk_count: f.summary.as_ref().map_or(0, |s| s.chunk_indexes.len()),
                indexed: f.summary.is_some(),
                message_count: saturating_total(f.counts.values().copied()),
                time_range: f.time_range,
            })
            .collect()
    }

    /// Topics, merged over the files, sorted by name.
    pub fn topics(&self) -> Vec<TopicInfo> {
        let mut by_name: BTreeMap<String, TopicInfo> = BTreeMap::new();
        if self.files.is_empty() {
            if let Some(m) = &self.metadata {
                for t in &m.topics_with_message_count {
                    let tm = &t.topic_metadata;
                    let qos = match &tm.offered_qos_profiles {
                        serde_yaml::Value::String(s) => s.clone(),
                        v => tm
                            .qos()
                            .map(|p| crate::qos::to_yaml(&p))
                            .unwrap_or_else(|_| serde_yaml::to_string(v).unwrap_or_default()),
                    };
                    by_name.insert(
                        tm.name.clone(),
                        TopicInfo {
                            name: tm.name.clone(),
                            type_name: tm.type_name.clone(),
                            message_encoding: tm.serialization_format.clone(),
                            schema_encoding: String::new(),
                            schema_text: String::new(),
                            offered_qos_profiles: qos,
                            type_hash: tm.type_description_hash.clone(),
                            message_count: t.message_count,
                        },
                    );
                }
            }
        }
        for f in &self.files {
            for (id, t) in &f.topics {
                let n = f.counts.get(id).copied().unwrap_or(0);
                by_name
                    .entry(t.name.clone())
                    .and_modify(|e| e.message_count = e.message_count.saturating_add(n))
                    .or_insert_with(|| TopicInfo {
                        message_count: n,
                        ..(**t).clone()
                    });
            }
        }
        by_name.into_values().collect()
    }

    /// Total messages.
    pub fn message_count(&self) -> u64 {
        saturating_total(self.topics().iter().map(|t| t.message_count))
    }

    /// First and last log time over all files, ns.
    pub fn time_range(&self) -> Option<(u64, u64)> {
        let r = self
            .files
            .iter()
            .filter_map(|f| f.time_range)
            .reduce(|a, b| (a.0.min(b.0), a.1.max(b.1)));
        r.or_else(|| {
            let m = self.metadata.as_ref()?;
            let s = m.starting_time.nanoseconds_since_epoch;
            (m.message_count > 0).then_some((s, s.saturating_add(m.duration.nanoseconds)))
        })
    }

    /// Messages matching `filter`: per file in log-time order when the file is indexed, in file
    /// order otherwise. A damaged file ends its part with one `Err` item.
    pub fn messages(&self, filter: MessageFilter) -> Result<MessageIter<'_>, BagError> {
        if self.files.is_empty() {
            let detail = self
                .problems
                .first()
                .map_or_else(|| "no readable files".to_string(), ToString::to_string);
            return Err(BagError::Invalid(format!(
                "{}: {detail}",
                self.path.display()
            )));
        }
        Ok(MessageIter {
            files: &self.files,
            next_file: 0,
            current: None,
            filter,
        })
    }

    /// All messages of `topic` decoded as `T`.
    pub fn typed<T: bimscan_msgs::RosMessage>(
        &self,
        topic: &str,
    ) -> Result<impl Iterator<Item = Result<(BagMessage, T), BagError>> + '_, BagError> {
        let info = self
            .topics()
            .into_iter()
            .find(|t| t.name == topic)
            .ok_or_else(|| {
                BagError::Invalid(format!("{}: no topic {topic}", self.path.display()))
            })?;
        if bimscan_msgs::normalize_type_name(&info.type_name)
            != bimscan_msgs::normalize_type_name(T::TYPE_NAME)
        {
            return Err(BagError::TypeMismatch {
                topic: topic.into(),
                found: info.type_name,
                wanted: T::TYPE_NAME.into(),
            });
        }
        Ok(self.messages(MessageFilter::topic(topic))?.map(|m| {
            let m = m?;
            let v = m.decode::<T>()?;
            Ok((m, v))
        }))
    }

    /// Reads every record linearly with chunk CRCs checked and decodes every message of a type
    /// bimscan knows: the full integrity check `bag info` runs. Returns all problems
    /// (including those found at open).
    pub fn check(&self) -> Vec<Problem> {
        let mut problems = self.problems();
        let mut decode_fail: BTreeMap<String, (u64, String)> = BTreeMap::new();
        for f in &self.files {
            if let Some(detail) = data_crc_problem(&f.map) {
                problems.push(Problem::Corrupt {
                    file: f.path.clone(),
                    detail,
                });
            }
            if f.summary.is_none() {
                // Already scanned linearly at open; its problems are in `problems`.
                continue;
            }
            let mut n = 0u64;
            match Ok::<_, mcap::McapError>(f.linear(true)) {
                Err(e) => problems.push(Problem::Corrupt {
                    file: f.path.clone(),
                    detail: e.to_string(),
                }),
                Ok(stream) => {
                    for m in stream {
                        match m {
                            Ok(m) => {
                                n += 1;
                                check_decode(&m.channel, &m.data, &mut decode_fail);
                            }
                            Err(e) => {
                                problems.push(Problem::Corrupt {
                                    file: f.path.clone(),
                                    detail: format!("{} (after {n} messages)", describe(&e)),
                                });
                                break;
                            }
                        }
                    }
                }
            }
            let expected = saturating_total(f.counts.values().copied());
            if n != expected
                && !problems
                    .iter()
                    .any(|p| matches!(p, Problem::Corrupt { file, .. } if file == &f.path))
            {
                problems.push(Problem::Corrupt {
                    file: f.path.clone(),
                    detail: format!(
                        "summary counts {expected} messages, the data section holds {n}"
                    ),
                });
            }
        }
        for f in self.files.iter().filter(|f| f.summary.is_none()) {
            {
                let stream = f.linear(false);
                for m in stream.map_while(Result::ok) {
                    check_decode(&m.channel, &m.data, &mut decode_fail);
                }
            }
        }
        for (topic, (failed, first_error)) in decode_fail {
            problems.push(Problem::Decode {
                topic,
                failed,
                first_error,
            });
        }
        problems
    }
}

fn check_decode(ch: &mcap::Channel, data: &[u8], fails: &mut BTreeMap<String, (u64, String)>) {
    let Some(schema) = ch.schema.as_ref() else {
        return;
    };
    if ch.message_encoding != "cdr" {
        return;
    }
    if let Some(Err(e)) = bimscan_msgs::check_cdr(&schema.name, data) {
        let entry = fails.entry(ch.topic.clone()).or_insert((0, e.to_string()));
        entry.0 += 1;
    }
}

/// Sum of counts that come from the file (a Statistics record can claim anything): saturates
/// instead of overflowing.
fn saturating_total(counts: impl Iterator<Item = u64>) -> u64 {
    counts.fold(0, u64::saturating_add)
}

fn describe(e: &mcap::McapError) -> String {
    match e {
        mcap::McapError::Parse(p) => format!("record parse failed: {p}"),
        other => other.to_string(),
    }
}

fn topic_info(ch: &mcap::Channel) -> TopicInfo {
    let (type_name, schema_encoding, schema_text) = match &ch.schema {
        Some(s) => (
            s.name.clone(),
            s.encoding.clone(),
            String::from_utf8_lossy(&s.data).into_owned(),
        ),
        None => (String::new(), String::new(), String::new()),
    };
    TopicInfo {
        name: ch.topic.clone(),
        type_name,
        message_encoding: ch.message_encoding.clone(),
        schema_encoding,
        schema_text,
        offered_qos_profiles: ch
            .metadata
            .get("offered_qos_profiles")
            .cloned()
            .unwrap_or_default(),
        type_hash: ch
            .metadata
            .get("topic_type_hash")
            .cloned()
            .unwrap_or_default(),
        message_count: 0,
    }
}

impl McapFile {
    fn open(path: &Path) -> Result<Self, BagError> {
        let file = std::fs::File::open(path).map_err(|e| BagError::io(path, e))?;
        // SAFETY: the map is read-only; a file changed by another process while we read it
        // can only give wrong bytes, which every parser below treats as untrusted input.
        let map = unsafe { memmap2::Mmap::map(&file) }.map_err(|e| BagError::io(path, e))?;
        if map.len() < MAGIC.len() || &map[..MAGIC.len()] != MAGIC {
            return Err(BagError::NotMcap {
                path: path.to_path_buf(),
                reason: "the file does not start with the MCAP magic".into(),
            });
        }
        let mut f = McapFile {
            path: path.to_path_buf(),
            safe_len: map.len(),
            record_limit: map.len(),
            map,
            profile: String::new(),
            library: String::new(),
            summary: None,
            topics: BTreeMap::new(),
            counts: BTreeMap::new(),
            time_range: None,
            compression: BTreeSet::new(),
            rosbag2: None,
            problems: Vec::new(),
        };
        let mut max_chunk = 0u64;
        let bad_chunk = first_implausible_chunk(&f.map, &mut max_chunk);
        f.record_limit = f
            .map
            .len()
            .max(usize::try_from(max_chunk).unwrap_or(usize::MAX));
        if let Some((offset, detail)) = bad_chunk {
            f.safe_len = offset;
            f.problems.push(Problem::Corrupt {
                file: f.path.clone(),
                detail: format!("{detail}; data from offset {offset} on is ignored"),
            });
        }
        f.scan_top_level();
        if let Some(detail) = footer_offsets_problem(&f.map) {
            f.problems.push(Problem::Corrupt {
                file: f.path.clone(),
                detail,
            });
        }
        if let Some(detail) = summary_crc_problem(&f.map) {
            f.problems.push(Problem::Corrupt {
                file: f.path.clone(),
                detail,
            });
        }
        let summary = guard(|| mcap::Summary::read(f.data()));
        match summary {
            // Without Statistics the counts are unknown (and rosbag2 refuses such files):
            // scan instead.
            Ok(Some(s)) if s.stats.is_some() && chunk_indexes_plausible(&s, f.map.len()) => {
                let stats_ids = s
                    .stats
                    .iter()
                    .flat_map(|st| st.channel_message_counts.keys().copied());
                let missing: BTreeSet<u16> = s
                    .chunk_indexes
                    .iter()
                    .flat_map(|c| c.message_index_offsets.keys().copied())
                    .chain(stats_ids)
                    .filter(|id| !s.channels.contains_key(id))
                    .collect();
                let no_channels = s.channels.is_empty()
                    && s.stats.as_ref().is_some_and(|st| st.message_count > 0);
                if missing.is_empty() && !no_channels {
                    f.use_summary(s);
                } else {
                    f.problems.push(Problem::IncompleteIndex {
                        file: f.path.clone(),
                        detail: format!(
                            "channels {missing:?} of indexed chunks are not in the summary"
                        ),
                    });
                    f.scan_messages(false);
                }
            }
            Ok(Some(_)) | Ok(None) => f.scan_messages(false),
            Err(e @ (mcap::McapError::UnknownSchema(..) | mcap::McapError::UnknownChannel(..))) => {
                f.problems.push(Problem::IncompleteIndex {
                    file: f.path.clone(),
                    detail: describe(&e),
                });
                f.scan_messages(false);
            }
            Err(e) => {
                let footer_ok = f.safe_len == f.map.len()
                    && f.map.len() >= 16
                    && &f.map[f.map.len() - 8..] == MAGIC;
                if footer_ok {
                    f.problems.push(Problem::Corrupt {
                        file: f.path.clone(),
                        detail: format!(
                            "summary section unreadable ({}); read linearly",
                            describe(&e)
                        ),
                    });
                }
                f.scan_messages(!footer_ok);
            }
        }
        for t in f.topics.values() {
            if t.message_encoding != "cdr" {
                f.problems.push(Problem::Encoding {
                    topic: t.name.clone(),
                    encoding: t.message_encoding.clone(),
                });
            }
            if t.offered_qos_profiles.is_empty() {
                f.problems.push(Problem::NoQos {
                    topic: t.name.clone(),
                });
            }
        }
        if f.profile != "ros2" {
            f.problems.push(Problem::NotRos2 {
                file: f.path.clone(),
                profile: f.profile.clone(),
            });
        }
        Ok(f)
    }

    fn data(&self) -> &[u8] {
        &self.map[..self.safe_len]
    }

    fn linear(&self, validate_crcs: bool) -> Linear<'_> {
        linear_reader(self.data(), self.record_limit, validate_crcs)
    }

    /// Header, top-level Metadata records (the `rosbag2` one) and chunk compressions.
    fn scan_top_level(&mut self) {
        let Ok(reader) = mcap::read::LinearReader::new_with_options(
            &self.map[..self.safe_len],
            Options::IgnoreEndMagic.into(),
        ) else {
            return;
        };
        for rec in reader {
            let Ok(rec) = rec else { break };
            match rec {
                mcap::records::Record::Header(h) => {
                    self.profile = h.profile;
                    self.library = h.library;
                }
                mcap::records::Record::Metadata(m) if m.name == "rosbag2" => {
                    if let Some(text) = m.metadata.get("serialized_metadata") {
                        if let Ok(b) = BagMetadata::from_record_yaml(text) {
                            self.rosbag2 = Some(b);
                        }
                    }
                }
                mcap::records::Record::Chunk { header, .. } => {
                    let c = if header.compression.is_empty() {
                        "none".to_string()
                    } else {
                        header.compression.clone()
                    };
                    self.compression.insert(c);
                }
                _ => {}
            }
        }
    }

    fn use_summary(&mut self, s: mcap::Summary) {
        for (id, ch) in &s.channels {
            self.topics.insert(*id, Arc::new(topic_info(ch)));
        }
        if let Some(st) = &s.stats {
            self.counts = st.channel_message_counts.clone();
            if st.message_count > 0 {
                self.time_range = Some((st.message_start_time, st.message_end_time));
            }
        }
        for ci in &s.chunk_indexes {
            let c = if ci.compression.is_empty() {
                "none".to_string()
            } else {
                ci.compression.clone()
            };
            self.compression.insert(c);
        }
        self.summary = Some(s);
    }

    /// Linear scan of a file without a usable summary: channels, counts, times, damage.
    fn scan_messages(&mut self, truncated: bool) {
        let stream = linear_reader(&self.map[..self.safe_len], self.record_limit, false);
        let mut n = 0u64;
        let mut result = None;
        for m in stream {
            match m {
                Ok(m) => {
                    n += 1;
                    let id = m.channel.id;
                    self.topics
                        .entry(id)
                        .or_insert_with(|| Arc::new(topic_info(&m.channel)));
                    *self.counts.entry(id).or_insert(0) += 1;
                    let t = m.log_time;
                    self.time_range = Some(
                        self.time_range
                            .map_or((t, t), |(a, b)| (a.min(t), b.max(t))),
                    );
                }
                Err(e) => {
                    result = Some(e);
                    break;
                }
            }
        }
        match (result, truncated) {
            (Some(e), true) => self.problems.push(Problem::Truncated {
                file: self.path.clone(),
                detail: describe(&e),
                recovered: n,
            }),
            (None, true) => self.problems.push(Problem::Truncated {
                file: self.path.clone(),
                detail: "no summary and footer at the end".into(),
                recovered: n,
            }),
            (Some(e), false) => self.problems.push(Problem::Corrupt {
                file: self.path.clone(),
                detail: format!("{} (after {n} messages)", describe(&e)),
            }),
            (None, false) => {}
        }
    }
}

/// Footer layout: opcode, u64 length, summary_start u64, summary_offset_start u64,
/// summary_crc u32, then the 8 magic bytes.
const FOOTER_LEN: usize = 1 + 8 + 8 + 8 + 4;

fn footer_fields(map: &[u8]) -> Option<(usize, u64, u32)> {
    if map.len() < MAGIC.len() * 2 + FOOTER_LEN || &map[map.len() - 8..] != MAGIC {
        return None;
    }
    let at = map.len() - 8 - FOOTER_LEN;
    if map[at] != 0x02 {
        return None;
    }
    let summary_start = u64::from_le_bytes(map[at + 9..at + 17].try_into().ok()?);
    let crc = u32::from_le_bytes(map[at + 25..at + 29].try_into().ok()?);
    Some((at, summary_start, crc))
}

/// Checks the footer's offsets: `summary_start` and `summary_offset_start` must be zero
/// (absent) or point inside the file, after the magic and before the footer, in that order.
fn footer_offsets_problem(map: &[u8]) -> Option<String> {
    let (at, summary_start, _) = footer_fields(map)?;
    let summary_offset_start = u64::from_le_bytes(map.get(at + 17..at + 25)?.try_into().ok()?);
    let (at64, len) = (at as u64, map.len());
    let check = |name: &str, v: u64, min: u64| {
        (v != 0 && (v < min || v > at64)).then(|| {
            format!(
                "footer {name} {v} is outside the file's records ({min}..={at64}; the footer is at {at64} of {len} bytes)"
            )
        })
    };
    check("summary_start", summary_start, MAGIC.len() as u64).or_else(|| {
        check(
            "summary_offset_start",
            summary_offset_start,
            summary_start.max(MAGIC.len() as u64),
        )
    })
}

/// Checks the footer's summary CRC (the mcap crate does not): it covers the summary and
/// summary-offset sections and the footer up to the CRC field.
fn summary_crc_problem(map: &[u8]) -> Option<String> {
    let (at, summary_start, saved) = footer_fields(map)?;
    let start = usize::try_from(summary_start).ok()?;
    if saved == 0 || start == 0 || start > at {
        return None;
    }
    let calc = crc32fast::hash(&map[start..at + 25]);
    (calc != saved)
        .then(|| format!("summary section CRC mismatch (stored {saved:08x}, computed {calc:08x})"))
}

/// Checks the DataEnd record's data-section CRC (everything before DataEnd).
fn data_crc_problem(map: &[u8]) -> Option<String> {
    let (at, summary_start, _) = footer_fields(map)?;
    let end = if summary_start == 0 {
        at
    } else {
        usize::try_from(summary_start).ok()?
    };
    let de = end.checked_sub(1 + 8 + 4)?;
    if map.get(de) != Some(&0x0F) {
        return None;
    }
    let saved = u32::from_le_bytes(map.get(de + 9..de + 13)?.try_into().ok()?);
    if saved == 0 {
        return None;
    }
    let calc = crc32fast::hash(&map[..de]);
    (calc != saved)
        .then(|| format!("data section CRC mismatch (stored {saved:08x}, computed {calc:08x})"))
}

/// Largest decompressed size a chunk may claim for its compressed size: zstd's format
/// bounds the ratio far below this; anything larger is a corrupt header.
fn plausible_chunk(compression: &str, compressed: u64, uncompressed: u64) -> bool {
    const MAX_CHUNK: u64 = 8 << 30;
    match compression {
        "" => uncompressed == compressed,
        _ => {
            uncompressed <= MAX_CHUNK
                && uncompressed <= compressed.saturating_mul(1 << 16).saturating_add(1 << 20)
        }
    }
}

/// Walks the top-level records (without decompressing) and returns the offset and a
/// description of the first chunk whose header is impossible.
fn first_implausible_chunk(map: &[u8], max_chunk: &mut u64) -> Option<(usize, String)> {
    let rd = |at: usize| -> Option<u64> {
        Some(u64::from_le_bytes(map.get(at..at + 8)?.try_into().ok()?))
    };
    let mut pos = MAGIC.len();
    while pos + 9 <= map.len() {
        let op = map[pos];
        let len = usize::try_from(rd(pos + 1)?).ok()?;
        let body = pos + 9;
        let end = body.checked_add(len)?;
        if op == 0x06 {
            // start u64, end u64, uncompressed_size u64, crc u32, compression string, records u64
            let uncompressed = rd(body + 16)?;
            let clen = u32::from_le_bytes(map.get(body + 28..body + 32)?.try_into().ok()?) as usize;
            let comp = std::str::from_utf8(map.get(body + 32..body + 32 + clen)?).ok()?;
            let compressed = rd(body + 32 + clen)?;
            *max_chunk = (*max_chunk).max(uncompressed);
            if !plausible_chunk(comp, compressed, uncompressed) {
                return Some((pos, format!("chunk at offset {pos} claims {uncompressed} bytes from {compressed} `{comp}` bytes")));
            }
        }
        if end > map.len() {
            return None;
        }
        pos = end;
    }
    None
}

fn chunk_indexes_plausible(s: &mcap::Summary, file_len: usize) -> bool {
    s.chunk_indexes.iter().all(|c| {
        plausible_chunk(&c.compression, c.compressed_size, c.uncompressed_size)
            && c.chunk_start_offset
                .checked_add(c.chunk_length)
                .is_some_and(|e| e <= file_len as u64)
    })
}

type Linear<'a> = mcap::io::MessageReader<std::io::Cursor<&'a [u8]>>;

/// Linear message reader with record lengths bounded by `limit` (`mcap::MessageStream` does
/// not bound lengths inside chunks: a corrupt one makes it allocate petabytes and abort).
fn linear_reader(data: &[u8], limit: usize, validate_crcs: bool) -> Linear<'_> {
    let opts = mcap::sans_io::LinearReaderOptions::default()
        .with_skip_end_magic(true)
        .with_validate_chunk_crcs(validate_crcs)
        .with_record_length_limit(limit);
    mcap::io::MessageReader::new_with_options(std::io::Cursor::new(data), opts)
}

/// Runs an mcap-crate call, turning a panic inside it into an error: malformed input must
/// never take the process down.
fn guard<T>(f: impl FnOnce() -> mcap::McapResult<T>) -> mcap::McapResult<T> {
    std::panic::catch_unwind(std::panic::AssertUnwindSafe(f)).unwrap_or_else(|_| {
        Err(mcap::McapError::Io(std::io::Error::other(
            "mcap parser panicked on malformed input",
        )))
    })
}

/// Iterator over the messages of a bag.
pub struct MessageIter<'a> {
    files: &'a [McapFile],
    next_file: usize,
    current: Option<FileIter<'a>>,
    filter: MessageFilter,
}

enum FileIter<'a> {
    Indexed {
        file: &'a McapFile,
        reader: mcap::sans_io::IndexedReader,
    },
    Linear {
        file: &'a McapFile,
        stream: Linear<'a>,
    },
    Done,
}

impl Iterator for MessageIter<'_> {
    type Item = Result<BagMessage, BagError>;

    fn next(&mut self) -> Option<Self::Item> {
        loop {
            if self.current.is_none() {
                let file = self.files.get(self.next_file)?;
                self.next_file += 1;
                self.current = Some(open_iter(file, &self.filter));
            }
            let cur = self.current.as_mut()?;
            match next_in_file(cur, &self.filter) {
                Some(item) => return Some(item),
                None => self.current = None,
            }
        }
    }
}

fn open_iter<'a>(file: &'a McapFile, filter: &MessageFilter) -> FileIter<'a> {
    if let Some(s) = file
        .summary
        .as_ref()
        .filter(|s| !s.chunk_indexes.is_empty())
    {
        let mut opts = mcap::sans_io::IndexedReaderOptions::new();
        if let Some(t) = &filter.topics {
            opts = opts.include_topics(t.iter().cloned());
        }
        if let Some(start) = filter.start {
            opts = opts.starting_at(start);
        }
        if let Some(end) = filter.end {
            opts = opts.ending_before(end);
        }
        if let Ok(reader) = mcap::sans_io::IndexedReader::new_with_options(s, opts) {
            return FileIter::Indexed { file, reader };
        }
    }
    FileIter::Linear {
        file,
        stream: file.linear(false),
    }
}

fn next_in_file(
    it: &mut FileIter<'_>,
    filter: &MessageFilter,
) -> Option<Result<BagMessage, BagError>> {
    match it {
        FileIter::Done => None,
        FileIter::Linear { file, stream } => loop {
            match stream.next()? {
                Ok(m) => {
                    if !filter.accepts(&m.channel.topic, m.log_time) {
                        continue;
                    }
                    let topic = file
                        .topics
                        .get(&m.channel.id)
                        .cloned()
                        .unwrap_or_else(|| Arc::new(topic_info(&m.channel)));
                    return Some(Ok(BagMessage {
                        topic,
                        log_time: m.log_time,
                        publish_time: m.publish_time,
                        data: m.data.into_owned(),
                    }));
                }
                Err(e) => {
                    let path = file.path.clone();
                    *it = FileIter::Done;
                    return Some(Err(BagError::Damaged {
                        path,
                        detail: describe(&e),
                    }));
                }
            }
        },
        FileIter::Indexed { file, reader } => loop {
            let ev = match reader.next_event()? {
                Ok(ev) => ev,
                Err(e) => {
                    let path = file.path.clone();
                    *it = FileIter::Done;
                    return Some(Err(BagError::Damaged {
                        path,
                        detail: describe(&e),
                    }));
                }
            };
            match ev {
                mcap::sans_io::IndexedReadEvent::ReadChunkRequest { offset, length } => {
                    let end = usize::try_from(offset)
                        .ok()
                        .and_then(|o| o.checked_add(length));
                    let res = match end.filter(|&e| e <= file.map.len()) {
                        Some(end) => {
                            reader.insert_chunk_record_data(offset, &file.map[offset as usize..end])
                        }
                        None => Err(mcap::McapError::BadChunkStartOffset(offset)),
                    };
                    if let Err(e) = res {
                        let path = file.path.clone();
                        *it = FileIter::Done;
                        return Some(Err(BagError::Damaged {
                            path,
                            detail: describe(&e),
                        }));
                    }
                }
                mcap::sans_io::IndexedReadEvent::Message { header, data } => {
                    let Some(topic) = file.topics.get(&header.channel_id).cloned() else {
                        let (path, id) = (file.path.clone(), header.channel_id);
                        *it = FileIter::Done;
                        return Some(Err(BagError::Damaged {
                            path,
                            detail: format!("message on unknown channel {id}"),
                        }));
                    };
                    return Some(Ok(BagMessage {
                        topic,
                        log_time: header.log_time,
                        publish_time: header.publish_time,
                        data: data.to_vec(),
                    }));
                }
            }
        },
    }
}
