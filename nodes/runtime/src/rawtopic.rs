//! Topics as raw CDR bytes, for tools that only learn the type at run time (bag record/play),
//! and a view of the ROS graph (topics, types, offered QoS) from DDS discovery.

use std::time::Duration;

use ros2_client::dds::rustdds::{
    self,
    bytes::Bytes,
    no_key::{Decode, DefaultDecoder, DeserializerAdapter, SerializerAdapter},
    RepresentationIdentifier, TopicKind,
};
use ros2_client::QosProfile;

use crate::error::{Result, RuntimeError};
use crate::node::Node;

/// One sample as it was on the wire: the CDR payload with its 4-byte encapsulation header
/// (the form rosbag2 stores).
#[derive(Debug, Clone, PartialEq)]
pub struct RawSample {
    /// Encapsulation header + payload.
    pub cdr: Vec<u8>,
}

/// Adapter that keeps bytes as they are.
pub struct RawAdapter;

/// Its decoder.
#[derive(Clone)]
pub struct RawDecoder;

impl DeserializerAdapter<RawSample> for RawAdapter {
    type Error = std::io::Error;
    type Decoded = RawSample;
    fn supported_encodings() -> &'static [RepresentationIdentifier] {
        &[
            RepresentationIdentifier::CDR_LE,
            RepresentationIdentifier::CDR_BE,
        ]
    }
    fn transform_decoded(decoded: RawSample) -> RawSample {
        decoded
    }
}

impl DefaultDecoder<RawSample> for RawAdapter {
    type Decoder = RawDecoder;
    const DECODER: RawDecoder = RawDecoder;
}

impl<'de> Decode<'de, RawSample> for RawDecoder {
    type Error = std::io::Error;
    fn decode_bytes(
        self,
        input: &'de [u8],
        encoding: RepresentationIdentifier,
    ) -> std::io::Result<RawSample> {
        let mut cdr = Vec::with_capacity(input.len() + 4);
        cdr.extend_from_slice(&encoding.to_bytes());
        cdr.extend_from_slice(&[0, 0]);
        cdr.extend_from_slice(input);
        Ok(RawSample { cdr })
    }
}

impl SerializerAdapter<RawSample> for RawAdapter {
    type Error = std::io::Error;
    fn output_encoding() -> RepresentationIdentifier {
        RepresentationIdentifier::CDR_LE
    }
    fn to_bytes(value: &RawSample) -> std::io::Result<Bytes> {
        // Only little-endian CDR is republished (what every ROS 2 platform records).
        match value.cdr.get(..2) {
            Some([0x00, 0x01]) => Ok(Bytes::copy_from_slice(&value.cdr[4..])),
            _ => Err(std::io::Error::new(
                std::io::ErrorKind::InvalidData,
                "not little-endian plain CDR (encapsulation 00 01)",
            )),
        }
    }
}

/// A topic seen in the graph: ROS name, ROS type and the QoS its publishers offer.
#[derive(Debug, Clone, PartialEq)]
pub struct GraphTopic {
    /// `/map`.
    pub name: String,
    /// `nav_msgs/msg/OccupancyGrid`.
    pub type_name: String,
    /// `nav_msgs::msg::dds_::OccupancyGrid_`.
    pub dds_type_name: String,
    /// One profile per publisher.
    pub offered: Vec<QosProfile>,
}

/// `pkg::msg::dds_::Name_` -> `pkg/msg/Name`.
pub fn ros_type_from_dds(dds: &str) -> Option<String> {
    let (head, tail) = dds.split_once("::dds_::")?;
    Some(format!(
        "{}/{}",
        head.replace("::", "/"),
        tail.strip_suffix('_').unwrap_or(tail)
    ))
}

/// Topics (`rt/...` DDS topics) that have at least one publisher other than `node` itself.
pub fn graph_topics(node: &Node) -> Vec<GraphTopic> {
    let dp = node.context().domain_participant();
    let own = rustdds::RTPSEntity::guid(&dp).prefix;
    let mut out: Vec<GraphTopic> = Vec::new();
    for w in dp.discovered_writers() {
        let t = &w.publication_topic_data;
        if t.key.prefix == own {
            continue;
        }
        let Some(name) = t.topic_name.strip_prefix("rt") else {
            continue;
        };
        let Some(type_name) = ros_type_from_dds(&t.type_name) else {
            continue;
        };
        let qos: QosProfile = (&t.qos()).into();
        match out.iter_mut().find(|g| g.name == name) {
            Some(g) => g.offered.push(qos),
            None => out.push(GraphTopic {
                name: name.to_string(),
                type_name,
                dds_type_name: t.type_name.clone(),
                offered: vec![qos],
            }),
        }
    }
    out.sort_by(|a, b| a.name.cmp(&b.name));
    out
}

fn dds_topic(node: &Node, name: &str, dds_type: &str, qos: &QosProfile) -> Result<rustdds::Topic> {
    let policies: rustdds::QosPolicies = qos.into();
    node.context()
        .domain_participant()
        .create_topic(
            format!("rt{name}"),
            dds_type.to_string(),
            &policies,
            TopicKind::NoKey,
        )
        .map_err(|e| RuntimeError::create(format!("topic {name}"), e))
}

/// A raw subscription.
pub struct RawReader {
    reader: rustdds::no_key::DataReader<RawSample, RawAdapter>,
    name: String,
}

impl RawReader {
    /// Subscribes `name` (absolute) of DDS type `dds_type` with `qos`.
    pub fn new(node: &Node, name: &str, dds_type: &str, qos: &QosProfile) -> Result<Self> {
        let topic = dds_topic(node, name, dds_type, qos)?;
        let policies: rustdds::QosPolicies = qos.into();
        let sub = node
            .context()
            .domain_participant()
            .create_subscriber(&policies)
            .map_err(|e| RuntimeError::create(format!("subscriber {name}"), e))?;
        let reader = sub
            .create_datareader_no_key::<RawSample, RawAdapter>(&topic, Some(policies))
            .map_err(|e| RuntimeError::create(format!("raw reader {name}"), e))?;
        Ok(RawReader {
            reader,
            name: name.into(),
        })
    }

    /// Takes one sample: bytes and the source timestamp (ns since the epoch) if the writer
    /// sent one.
    pub fn take(&mut self) -> Result<Option<(RawSample, Option<u64>)>> {
        match self.reader.take_next_sample() {
            Ok(Some(s)) => {
                let ts = s.sample_info().source_timestamp().map(|t| {
                    let ticks = t.to_ticks();
                    (ticks >> 32) * 1_000_000_000 + (((ticks & 0xffff_ffff) * 1_000_000_000) >> 32)
                });
                Ok(Some((s.into_value(), ts)))
            }
            Ok(None) => Ok(None),
            Err(e) => Err(RuntimeError::Read {
                topic: self.name.clone(),
                message: format!("{e:?}"),
            }),
        }
    }
}

/// A raw publisher.
pub struct RawWriter {
    writer: rustdds::no_key::DataWriter<RawSample, RawAdapter>,
    name: String,
}

impl RawWriter {
    /// Publishes on `name` (absolute) with DDS type `dds_type` and `qos`.
    pub fn new(node: &Node, name: &str, dds_type: &str, qos: &QosProfile) -> Result<Self> {
        let topic = dds_topic(node, name, dds_type, qos)?;
        let policies: rustdds::QosPolicies = qos.into();
        let publisher = node
            .context()
            .domain_participant()
            .create_publisher(&policies)
            .map_err(|e| RuntimeError::create(format!("publisher {name}"), e))?;
        let writer = publisher
            .create_datawriter_no_key::<RawSample, RawAdapter>(&topic, Some(policies))
            .map_err(|e| RuntimeError::create(format!("raw writer {name}"), e))?;
        Ok(RawWriter {
            writer,
            name: name.into(),
        })
    }

    /// Publishes one sample (CDR with encapsulation header).
    pub fn write(&self, sample: RawSample) -> Result<()> {
        self.writer
            .write(sample, None)
            .map_err(|e| RuntimeError::Write {
                topic: self.name.clone(),
                message: e.to_string(),
            })
    }

    /// Waits up to `timeout` until discovery knows at least `n` remote readers of the topic
    /// (RustDDS's matched-subscription query is a placeholder that panics, so count them
    /// from discovery instead).
    pub fn wait_for_readers(&self, node: &Node, n: usize, timeout: Duration) -> bool {
        let dds_name = format!("rt{}", self.name);
        let end = std::time::Instant::now() + timeout;
        loop {
            let dp = node.context().domain_participant();
            let own = rustdds::RTPSEntity::guid(&dp).prefix;
            let readers = dp
                .discovered_readers()
                .iter()
                .filter(|r| {
                    r.subscription_topic_data.topic_name() == &dds_name
                        && r.subscription_topic_data.key().prefix != own
                })
                .count();
            if readers >= n {
                return true;
            }
            if std::time::Instant::now() >= end || crate::shutdown::shutdown_requested() {
                return false;
            }
            std::thread::sleep(Duration::from_millis(20));
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn type_names_from_dds() {
        assert_eq!(
            ros_type_from_dds("nav_msgs::msg::dds_::OccupancyGrid_").as_deref(),
            Some("nav_msgs/msg/OccupancyGrid")
        );
        assert_eq!(ros_type_from_dds("foo"), None);
    }

    #[test]
    fn raw_round_trip_keeps_bytes() {
        let bytes = [1u8, 2, 3, 4, 5];
        let s = RawDecoder
            .decode_bytes(&bytes, RepresentationIdentifier::CDR_LE)
            .unwrap();
        assert_eq!(s.cdr, [0, 1, 0, 0, 1, 2, 3, 4, 5]);
        assert_eq!(&RawAdapter::to_bytes(&s).unwrap()[..], &bytes);
        let be = RawDecoder
            .decode_bytes(&bytes, RepresentationIdentifier::CDR_BE)
            .unwrap();
        assert!(RawAdapter::to_bytes(&be).is_err());
    }
}
