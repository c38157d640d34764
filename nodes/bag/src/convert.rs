//! `bimscan bag convert`: rewrite a bag (an .mcap file or a rosbag2 folder) with bimscan's
//! writer, optionally keeping only some topics and changing the compression. Reading a
//! truncated bag recovers what is readable, so this is also the recovery tool.

use crate::reader::{BagReader, MessageFilter, Problem};
use crate::writer::{BagWriter, WriterOptions};
use crate::BagError;
use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Options of a conversion.
#[derive(Debug, Clone, Default)]
pub struct ConvertOptions {
    /// Keep only these topics (`None` = all).
    pub topics: Option<BTreeSet<String>>,
    /// Writer settings (compression etc.).
    pub writer: WriterOptions,
}

/// What a conversion did.
#[derive(Debug, Clone)]
pub struct ConvertReport {
    /// Messages written per topic.
    pub topic_counts: BTreeMap<String, u64>,
    /// Messages written.
    pub message_count: u64,
    /// Problems of the input (a truncated input is converted up to the damage).
    pub input_problems: Vec<Problem>,
    /// The error that ended reading early, if any.
    pub stopped_by: Option<String>,
}

/// Converts `input` to `output` (`.mcap` file, or a folder path for a rosbag2 folder).
pub fn convert(
    input: &Path,
    output: &Path,
    opts: &ConvertOptions,
) -> Result<ConvertReport, BagError> {
    let reader = BagReader::open(input)?;
    let topics = reader.topics();
    if let Some(want) = &opts.topics {
        let missing: Vec<&String> = want
            .iter()
            .filter(|w| !topics.iter().any(|t| &t.name == *w))
            .collect();
        if !missing.is_empty() {
            return Err(BagError::Invalid(format!(
                "{}: no such topics: {}",
                input.display(),
                missing
                    .iter()
                    .map(|s| s.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            )));
        }
    }
    let filter = MessageFilter {
        topics: opts.topics.clone(),
        ..MessageFilter::default()
    };
    let mut iter = reader.messages(filter)?;
    let mut writer = BagWriter::create(output, opts.writer.clone())?;
    for t in &topics {
        if opts.topics.as_ref().is_some_and(|w| !w.contains(&t.name)) {
            continue;
        }
        // Keep the recorded schema; fill it from bimscan-msgs when the source had none.
        let (enc, text) = match (
            t.schema_text.is_empty(),
            bimscan_msgs::type_info(&t.type_name),
        ) {
            (true, Some(info)) => ("ros2msg".to_string(), (info.schema_text)().to_string()),
            _ => (t.schema_encoding.clone(), t.schema_text.clone()),
        };
        let hash = match (
            t.type_hash.is_empty(),
            bimscan_msgs::hash::type_hash(&t.type_name),
        ) {
            (true, Some(h)) => h,
            _ => t.type_hash.clone(),
        };
        writer.add_topic_with_schema(
            &t.name,
            &t.type_name,
            &enc,
            &text,
            &t.offered_qos_profiles,
            &hash,
        )?;
    }
    let mut stopped_by = None;
    for m in iter.by_ref() {
        match m {
            Ok(m) => writer.write(&m.topic.name, m.log_time, m.publish_time, &m.data)?,
            Err(e) => {
                stopped_by = Some(e.to_string());
                break;
            }
        }
    }
    let summary = writer.finish()?;
    Ok(ConvertReport {
        topic_counts: summary.topic_counts,
        message_count: summary.message_count,
        input_problems: reader.problems(),
        stopped_by,
    })
}
