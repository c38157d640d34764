//! A bag with one topic per ROS message type bimscan knows, written by BagWriter and read back
//! field by field by bimscan's reader, PyPI mcap + mcap-ros2-support and rosbags.

mod common;

use bimscan_bag::{
    qos, BagReader, BagWriter, Compression, MessageFilter, QosProfile, WriterOptions,
};
use bimscan_msgs::sample::{sample_json, SampleRng};
use serde_json::{json, Value};
use std::collections::BTreeMap;

fn topic_of(type_name: &str) -> String {
    format!("/all/{}", type_name.replace("/msg/", "/"))
}

#[test]
fn every_message_type_round_trips_through_three_readers() {
    let dir = tempfile::tempdir().unwrap();
    let folder = dir.path().join("every_type");
    let opts = WriterOptions {
        compression: Compression::Zstd,
        chunk_size: 64 * 1024,
        ..WriterOptions::default()
    };
    let mut w = BagWriter::create(&folder, opts).unwrap();
    let mut rng = SampleRng::new(99);
    let mut expected: BTreeMap<String, Value> = BTreeMap::new();
    let types: Vec<_> = bimscan_msgs::ALL_TYPES
        .iter()
        .filter(|t| t.type_name.contains("/msg/"))
        .collect();
    let q = qos::to_yaml(&[QosProfile::reliable(10)]);
    for t in &types {
        w.add_topic(&topic_of(t.type_name), t.type_name, &q)
            .unwrap();
    }
    // Interleave topics so chunks mix channels; log times strictly increase.
    let mut time = 1_700_000_000_000_000_000u64;
    for round in 0..3 {
        for t in &types {
            let value = sample_json(t.type_name, &mut rng, round * 2).unwrap();
            let cdr = bimscan_msgs::json_to_cdr(t.type_name, &value).unwrap();
            time += 1_000_003;
            let topic = topic_of(t.type_name);
            w.write(&topic, time, time - 500, &cdr).unwrap();
            let e = expected
                .entry(topic)
                .or_insert_with(|| json!({"type": t.type_name, "messages": []}));
            e["messages"]
                .as_array_mut()
                .unwrap()
                .push(json!({"log_time": time, "publish_time": time - 500, "value": value}));
        }
    }
    let summary = w.finish().unwrap();
    assert_eq!(summary.message_count, 3 * types.len() as u64);
    let mcap_file = summary.mcap_path.clone();
    assert!(folder.join("metadata.yaml").exists());

    // bimscan's own reader, through the index.
    let r = BagReader::open(&folder).unwrap();
    assert!(r.problems().is_empty(), "{:?}", r.problems());
    assert_eq!(r.topics().len(), types.len());
    let mut n = 0;
    let mut last = 0;
    for m in r.messages(MessageFilter::default()).unwrap() {
        let m = m.unwrap();
        assert!(m.log_time > last, "index order is log-time order");
        last = m.log_time;
        let exp = &expected[&m.topic.name];
        let i = n / types.len();
        assert_eq!(m.topic.type_name, exp["type"]);
        assert_eq!(
            bimscan_msgs::cdr_to_json(&m.topic.type_name, &m.data).unwrap(),
            exp["messages"][i]["value"]
        );
        assert_eq!(m.publish_time, m.log_time - 500);
        n += 1;
    }
    assert_eq!(n, 3 * types.len());
    assert!(r.check().is_empty(), "{:?}", r.check());
    let meta = r.metadata().expect("metadata.yaml");
    assert_eq!(meta.message_count, 3 * types.len() as u64);
    assert_eq!(meta.ros_distro, "jazzy");

    // The independent readers.
    let exp_path = dir.path().join("expected.json");
    std::fs::write(&exp_path, serde_json::to_vec(&expected).unwrap()).unwrap();
    let script = common::workspace_root().join("nodes/bag/tests/peer/read_bag.py");
    let (code, out, err) = common::run_python(
        &script,
        &[
            folder.as_os_str(),
            mcap_file.as_os_str(),
            exp_path.as_os_str(),
        ],
    );
    assert_eq!(code, 0, "read_bag.py failed: {err}");
    let report: Value = serde_json::from_str(&out).unwrap_or_else(|e| panic!("{e}: {out} {err}"));
    for reader in ["mcap_ros2", "rosbags"] {
        let mism = report[reader]["mismatches"].as_array().unwrap();
        assert!(
            mism.is_empty(),
            "{reader}: {} mismatches:\n{}",
            mism.len(),
            serde_json::to_string_pretty(mism).unwrap()
        );
        assert_eq!(
            report[reader]["checked"],
            3 * types.len(),
            "{reader} read every message"
        );
    }
}
