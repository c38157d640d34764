//! rosbag2-compatible MCAP writer.
//!
//! What it writes (as rosbag2's MCAP storage plugin does, `mcap_storage.cpp`): header profile
//! `ros2`; one `ros2msg` schema per type (the schema text from bimscan-msgs, built with
//! rosbag2's algorithm); channels with message encoding `cdr` and metadata
//! `offered_qos_profiles` (Jazzy YAML) + `topic_type_hash` (RIHS01, computed for every type
//! bimscan knows); messages with log time = receive
//! time and publish time = send time; a `rosbag2` Metadata record at open and at close;
//! chunks (none/lz4/zstd), message indexes, chunk indexes, statistics and summary offsets.
//!
//! Crash safety: chunks are closed (and the file buffer flushed to the OS) when they hold
//! `chunk_size` bytes or when the oldest message in them is `chunk_max_age` old, checked on
//! every write and by a background thread, so a writer killed with SIGKILL loses at most
//! the messages of its last open chunk: at most `chunk_max_age` worth of messages or
//! `chunk_size` bytes. [`crate::BagReader`] recovers everything before it.

use crate::metadata::{
    qos_value, BagMetadata, FileInformation, Nanoseconds, StartingTime, TopicInformation,
    TopicMetadata,
};
use crate::BagError;
use std::collections::{BTreeMap, HashMap};
use std::fs::File;
use std::io::BufWriter;
use std::path::{Path, PathBuf};
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// Chunk compression.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Compression {
    /// Uncompressed chunks.
    None,
    /// LZ4 frame.
    Lz4,
    /// Zstandard (level [`WriterOptions::zstd_level`]).
    #[default]
    Zstd,
}

impl std::str::FromStr for Compression {
    type Err = BagError;
    fn from_str(s: &str) -> Result<Self, BagError> {
        match s.to_ascii_lowercase().as_str() {
            "none" | "" => Ok(Self::None),
            "lz4" => Ok(Self::Lz4),
            "zstd" => Ok(Self::Zstd),
            other => Err(BagError::Invalid(format!(
                "unknown compression `{other}` (none, lz4 or zstd)"
            ))),
        }
    }
}

impl std::fmt::Display for Compression {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            Self::None => "none",
            Self::Lz4 => "lz4",
            Self::Zstd => "zstd",
        })
    }
}

/// Writer settings.
#[derive(Debug, Clone)]
pub struct WriterOptions {
    /// Chunk compression (default zstd).
    pub compression: Compression,
    /// zstd level (default 1, rosbag2's default; the mcap crate's 3 is ~6x slower on clouds).
    pub zstd_level: u32,
    /// Close a chunk once it holds this many uncompressed bytes (default 1 MiB).
    pub chunk_size: u64,
    /// Close a chunk once its first message is this old (default 1 s): bounds crash loss.
    pub chunk_max_age: Duration,
    /// `ros_distro` in the rosbag2 metadata (default `jazzy`).
    pub ros_distro: String,
    /// Compression threads for zstd (default 0 = compress on the writing thread).
    pub compression_threads: u32,
}

impl Default for WriterOptions {
    fn default() -> Self {
        Self {
            compression: Compression::Zstd,
            zstd_level: 1,
            chunk_size: 1024 * 1024,
            chunk_max_age: Duration::from_secs(1),
            ros_distro: "jazzy".to_string(),
            compression_threads: 0,
        }
    }
}

/// What [`BagWriter::finish`] reports.
#[derive(Debug, Clone, PartialEq)]
pub struct WriteSummary {
    /// The .mcap file written.
    pub mcap_path: PathBuf,
    /// Messages written.
    pub message_count: u64,
    /// Messages per topic.
    pub topic_counts: BTreeMap<String, u64>,
    /// Earliest and latest log (receive) time, ns.
    pub time_range: Option<(u64, u64)>,
}

struct Topic {
    channel_id: u16,
    meta: TopicMetadata,
    count: u64,
}

struct State {
    mcap: Option<mcap::Writer<BufWriter<File>>>,
    topics: BTreeMap<String, Topic>,
    schemas: HashMap<String, u16>,
    chunk_opened: Option<Instant>,
    time_range: Option<(u64, u64)>,
    count: u64,
    failed: Option<String>,
    options: WriterOptions,
}

struct Shared {
    state: Mutex<State>,
    wake: Condvar,
}

/// Writes a rosbag2-compatible MCAP file (or a rosbag2 folder with `metadata.yaml`).
///
/// ```no_run
/// use bimscan_bag::{BagWriter, WriterOptions, QosProfile, qos};
/// use bimscan_msgs::{RosMessage, std_msgs::String as RosString};
/// let mut w = BagWriter::create("run.mcap", WriterOptions::default())?;
/// w.add_topic("/chatter", RosString::TYPE_NAME, &qos::to_yaml(&[QosProfile::reliable(10)]))?;
/// let cdr = bimscan_msgs::encode(&RosString { data: "hi".into() })?;
/// w.write("/chatter", 1_000, 990, &cdr)?;
/// w.finish()?;
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct BagWriter {
    shared: Arc<Shared>,
    flusher: Option<std::thread::JoinHandle<()>>,
    mcap_path: PathBuf,
    folder: Option<PathBuf>,
    finished: bool,
}

impl BagWriter {
    /// Creates a bag. A path ending in `.mcap` is written as that single file; any other path
    /// becomes a rosbag2 folder `PATH/` holding `<name>_0.mcap` and, on finish, `metadata.yaml`
    /// (the layout `ros2 bag record -o PATH` produces). Existing files are not overwritten.
    pub fn create(path: impl AsRef<Path>, options: WriterOptions) -> Result<Self, BagError> {
        let path = path.as_ref();
        if options.chunk_size == 0 || options.chunk_max_age.is_zero() {
            return Err(BagError::Invalid(
                "chunk_size and chunk_max_age must be positive".into(),
            ));
        }
        let is_file = path.extension().is_some_and(|e| e == "mcap");
        let (mcap_path, folder) = if is_file {
            (path.to_path_buf(), None)
        } else {
            let name = path
                .file_name()
                .and_then(|n| n.to_str())
                .ok_or_else(|| BagError::Invalid(format!("bad bag path {}", path.display())))?;
            std::fs::create_dir_all(path).map_err(|e| BagError::io(path, e))?;
            (
                path.join(format!("{name}_0.mcap")),
                Some(path.to_path_buf()),
            )
        };
        let file = File::options()
            .write(true)
            .create_new(true)
            .open(&mcap_path)
            .map_err(|e| BagError::io(&mcap_path, e))?;
        let compression = match options.compression {
            Compression::None => None,
            Compression::Lz4 => Some(mcap::Compression::Lz4),
            Compression::Zstd => Some(mcap::Compression::Zstd),
        };
        let mut mcap = mcap::WriteOptions::new()
            .profile("ros2")
            .library(concat!(
                "bimscan-bag ",
                env!("CARGO_PKG_VERSION"),
                "; mcap-rs 0.26"
            ))
            .compression(compression)
            .compression_level(options.zstd_level)
            .compression_threads(options.compression_threads)
            .chunk_size(Some(options.chunk_size))
            .create(BufWriter::with_capacity(1 << 20, file))
            .map_err(|e| BagError::mcap(&mcap_path, e))?;
        let shared = Arc::new(Shared {
            state: Mutex::new(State {
                mcap: None,
                topics: BTreeMap::new(),
                schemas: HashMap::new(),
                chunk_opened: None,
                time_range: None,
                count: 0,
                failed: None,
                options,
            }),
            wake: Condvar::new(),
        });
        {
            let mut st = lock(&shared.state);
            let open_meta = st.bag_metadata(&mcap_path);
            write_metadata_record(&mut mcap, &open_meta)
                .map_err(|e| BagError::mcap(&mcap_path, e))?;
            st.mcap = Some(mcap);
        }
        let flusher = {
            let shared = Arc::clone(&shared);
            std::thread::Builder::new()
                .name("bag-flush".into())
                .spawn(move || flush_loop(&shared))
                .map_err(|e| BagError::io(&mcap_path, e))?
        };
        Ok(Self {
            shared,
            flusher: Some(flusher),
            mcap_path,
            folder,
            finished: false,
        })
    }

    /// The .mcap file being written.
    pub fn mcap_path(&self) -> &Path {
        &self.mcap_path
    }

    /// Adds a topic of a type bimscan-msgs knows (schema text from the generated registry).
    /// `qos_yaml` is the `offered_qos_profiles` text ([`crate::qos::to_yaml`]).
    pub fn add_topic(
        &mut self,
        name: &str,
        type_name: &str,
        qos_yaml: &str,
    ) -> Result<(), BagError> {
        let info = bimscan_msgs::type_info(type_name).ok_or_else(|| {
            BagError::Invalid(format!(
                "unknown message type `{type_name}` for topic {name}: use add_topic_with_schema"
            ))
        })?;
        let hash = bimscan_msgs::hash::type_hash(info.type_name).unwrap_or_default();
        self.add_topic_with_schema(
            name,
            info.type_name,
            "ros2msg",
            (info.schema_text)(),
            qos_yaml,
            &hash,
        )
    }

    /// Adds a topic with an explicit schema (for types bimscan does not know, e.g. when
    /// converting a bag). `type_hash` is the `RIHS01_...` hash or empty.
    pub fn add_topic_with_schema(
        &mut self,
        name: &str,
        type_name: &str,
        schema_encoding: &str,
        schema_text: &str,
        qos_yaml: &str,
        type_hash: &str,
    ) -> Result<(), BagError> {
        let mut st = lock(&self.shared.state);
        st.check()?;
        if let Some(t) = st.topics.get(name) {
            if t.meta.type_name != type_name {
                return Err(BagError::Invalid(format!(
                    "topic {name} already has type {}, not {type_name}",
                    t.meta.type_name
                )));
            }
            return Ok(());
        }
        let st = &mut *st;
        let mcap = st.mcap.as_mut().ok_or(BagError::Finished)?;
        let schema_id = match st.schemas.get(type_name) {
            Some(&id) => id,
            None => {
                let id = mcap
                    .add_schema(type_name, schema_encoding, schema_text.as_bytes())
                    .map_err(|e| BagError::mcap(&self.mcap_path, e))?;
                st.schemas.insert(type_name.to_string(), id);
                id
            }
        };
        let mut md = BTreeMap::new();
        md.insert("offered_qos_profiles".to_string(), qos_yaml.to_string());
        md.insert("topic_type_hash".to_string(), type_hash.to_string());
        let channel_id = mcap
            .add_channel(schema_id, name, "cdr", &md)
            .map_err(|e| BagError::mcap(&self.mcap_path, e))?;
        st.topics.insert(
            name.to_string(),
            Topic {
                channel_id,
                meta: TopicMetadata {
                    name: name.to_string(),
                    type_name: type_name.to_string(),
                    serialization_format: "cdr".into(),
                    offered_qos_profiles: qos_value(qos_yaml),
                    type_description_hash: type_hash.to_string(),
                },
                count: 0,
            },
        );
        Ok(())
    }

    /// Writes one CDR message (with its encapsulation header): `recv_time_ns` becomes the log
    /// time, `send_time_ns` the publish time.
    pub fn write(
        &mut self,
        topic: &str,
        recv_time_ns: u64,
        send_time_ns: u64,
        cdr: &[u8],
    ) -> Result<(), BagError> {
        let mut st = lock(&self.shared.state);
        st.check()?;
        let max_age = st.options.chunk_max_age;
        if st.chunk_opened.is_some_and(|t| t.elapsed() >= max_age) {
            st.close_chunk();
            st.check()?;
        }
        let st = &mut *st;
        let t = st
            .topics
            .get_mut(topic)
            .ok_or_else(|| BagError::Invalid(format!("topic {topic} was not added")))?;
        let header = mcap::records::MessageHeader {
            channel_id: t.channel_id,
            sequence: 0,
            log_time: recv_time_ns,
            publish_time: send_time_ns,
        };
        let mcap = st.mcap.as_mut().ok_or(BagError::Finished)?;
        if let Err(e) = mcap.write_to_known_channel(&header, cdr) {
            let e = BagError::mcap(&self.mcap_path, e);
            st.failed = Some(e.to_string());
            return Err(e);
        }
        t.count += 1;
        st.count += 1;
        st.time_range = Some(match st.time_range {
            None => (recv_time_ns, recv_time_ns),
            Some((a, b)) => (a.min(recv_time_ns), b.max(recv_time_ns)),
        });
        if st.chunk_opened.is_none() {
            st.chunk_opened = Some(Instant::now());
            self.shared.wake.notify_one();
        }
        Ok(())
    }

    /// Encodes and writes a typed message; adds the topic (reliable, depth 10) if needed.
    pub fn write_message<T: bimscan_msgs::RosMessage>(
        &mut self,
        topic: &str,
        recv_time_ns: u64,
        send_time_ns: u64,
        msg: &T,
    ) -> Result<(), BagError> {
        let known = lock(&self.shared.state).topics.contains_key(topic);
        if !known {
            let qos = crate::qos::to_yaml(&[crate::qos::QosProfile::reliable(10)]);
            let hash = bimscan_msgs::hash::type_hash(T::TYPE_NAME).unwrap_or_default();
            self.add_topic_with_schema(
                topic,
                T::TYPE_NAME,
                "ros2msg",
                T::schema_text(),
                &qos,
                &hash,
            )?;
        }
        let cdr =
            bimscan_msgs::encode(msg).map_err(|e| BagError::Invalid(format!("{topic}: {e}")))?;
        self.write(topic, recv_time_ns, send_time_ns, &cdr)
    }

    /// Closes the open chunk and hands the bytes to the OS now.
    pub fn flush(&mut self) -> Result<(), BagError> {
        let mut st = lock(&self.shared.state);
        st.close_chunk();
        st.check()
    }

    /// Writes the final `rosbag2` metadata record, the summary and footer (and
    /// `metadata.yaml` for a folder), and syncs the file to disk.
    pub fn finish(mut self) -> Result<WriteSummary, BagError> {
        self.finish_inner()
    }

    fn finish_inner(&mut self) -> Result<WriteSummary, BagError> {
        self.finished = true;
        self.stop_flusher();
        let mut st = lock(&self.shared.state);
        st.check()?;
        let meta = st.bag_metadata(&self.mcap_path);
        let mut mcap = st.mcap.take().ok_or(BagError::Finished)?;
        write_metadata_record(&mut mcap, &meta).map_err(|e| BagError::mcap(&self.mcap_path, e))?;
        mcap.finish()
            .map_err(|e| BagError::mcap(&self.mcap_path, e))?;
        let buf = mcap.into_inner();
        let file = buf
            .into_inner()
            .map_err(|e| BagError::io(&self.mcap_path, e.into_error()))?;
        file.sync_all()
            .map_err(|e| BagError::io(&self.mcap_path, e))?;
        if let Some(dir) = &self.folder {
            let p = dir.join("metadata.yaml");
            std::fs::write(&p, meta.to_metadata_yaml()).map_err(|e| BagError::io(&p, e))?;
        }
        Ok(WriteSummary {
            mcap_path: self.mcap_path.clone(),
            message_count: st.count,
            topic_counts: st
                .topics
                .iter()
                .map(|(k, t)| (k.clone(), t.count))
                .collect(),
            time_range: st.time_range,
        })
    }

    fn stop_flusher(&mut self) {
        if let Some(h) = self.flusher.take() {
            lock(&self.shared.state).options.chunk_max_age = Duration::ZERO;
            self.shared.wake.notify_all();
            let _ = h.join();
        }
    }
}

impl Drop for BagWriter {
    fn drop(&mut self) {
        if !self.finished {
            // Best effort: a dropped writer still leaves a complete, indexed file.
            let _ = self.finish_inner();
        }
        self.stop_flusher();
    }
}

fn lock(m: &Mutex<State>) -> MutexGuard<'_, State> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

/// Background thread: closes a chunk once it is `chunk_max_age` old even when no further
/// message arrives. Stops when `chunk_max_age` is set to zero.
fn flush_loop(shared: &Shared) {
    let mut st = lock(&shared.state);
    loop {
        let max_age = st.options.chunk_max_age;
        if max_age.is_zero() || st.mcap.is_none() {
            return;
        }
        let wait = match st.chunk_opened {
            None => max_age,
            Some(t) if t.elapsed() >= max_age => {
                st.close_chunk();
                continue;
            }
            Some(t) => max_age - t.elapsed(),
        };
        st = shared
            .wake
            .wait_timeout(st, wait)
            .unwrap_or_else(std::sync::PoisonError::into_inner)
            .0;
    }
}

impl State {
    fn check(&self) -> Result<(), BagError> {
        match &self.failed {
            Some(e) => Err(BagError::Invalid(format!("the writer failed earlier: {e}"))),
            None if self.mcap.is_none() => Err(BagError::Finished),
            None => Ok(()),
        }
    }

    fn close_chunk(&mut self) {
        self.chunk_opened = None;
        if let Some(m) = self.mcap.as_mut() {
            if let Err(e) = m.flush() {
                self.failed = Some(e.to_string());
            }
        }
    }

    fn bag_metadata(&self, mcap_path: &Path) -> BagMetadata {
        let (start, end) = self.time_range.unwrap_or((0, 0));
        let file_name = mcap_path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or("bag.mcap")
            .to_string();
        BagMetadata {
            version: 9,
            storage_identifier: "mcap".into(),
            duration: Nanoseconds {
                nanoseconds: end - start,
            },
            starting_time: StartingTime {
                nanoseconds_since_epoch: start,
            },
            message_count: self.count,
            topics_with_message_count: self
                .topics
                .values()
                .map(|t| TopicInformation {
                    topic_metadata: t.meta.clone(),
                    message_count: t.count,
                })
                .collect(),
            compression_format: String::new(),
            compression_mode: String::new(),
            relative_file_paths: vec![file_name.clone()],
            files: vec![FileInformation {
                path: file_name,
                starting_time: StartingTime {
                    nanoseconds_since_epoch: start,
                },
                duration: Nanoseconds {
                    nanoseconds: end - start,
                },
                message_count: self.count,
            }],
            custom_data: serde_yaml::Value::Null,
            ros_distro: self.options.ros_distro.clone(),
        }
    }
}

fn write_metadata_record(
    w: &mut mcap::Writer<BufWriter<File>>,
    meta: &BagMetadata,
) -> mcap::McapResult<()> {
    let mut md = BTreeMap::new();
    md.insert("serialized_metadata".to_string(), meta.to_record_yaml());
    w.write_metadata(&mcap::records::Metadata {
        name: "rosbag2".into(),
        metadata: md,
    })
}
