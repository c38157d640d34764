//! Time windows are served through the index, and typed reading, folders and options work.

mod common;

use bimscan_bag::{
    qos, BagReader, BagWriter, Compression, MessageFilter, QosProfile, WriterOptions,
};
use bimscan_msgs::std_msgs::{String as RosString, UInt32};

#[test]
fn time_window_reads_exactly_its_messages() {
    for compression in [Compression::None, Compression::Lz4, Compression::Zstd] {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("seek.mcap");
        let opts = WriterOptions {
            compression,
            chunk_size: 4096,
            ..WriterOptions::default()
        };
        let mut w = BagWriter::create(&path, opts).unwrap();
        w.add_topic(
            "/a",
            "std_msgs/msg/UInt32",
            &qos::to_yaml(&[QosProfile::reliable(10)]),
        )
        .unwrap();
        w.add_topic(
            "/b",
            "std_msgs/String",
            &qos::to_yaml(&[QosProfile::latched()]),
        )
        .unwrap();
        for i in 0..2000u32 {
            let t = u64::from(i) * 10_000_000; // 100 Hz for 20 s
            w.write_message("/a", t, t, &UInt32 { data: i }).unwrap();
            if i % 100 == 0 {
                w.write_message(
                    "/b",
                    t + 1,
                    t,
                    &RosString {
                        data: format!("s{i}"),
                    },
                )
                .unwrap();
            }
        }
        let s = w.finish().unwrap();
        assert_eq!(s.topic_counts["/a"], 2000);
        let r = BagReader::open(&path).unwrap();
        let f = &r.files()[0];
        assert!(f.indexed && f.chunk_count > 10, "{f:?}");
        assert_eq!(
            f.compression.iter().next().unwrap(),
            &compression.to_string()
        );
        let filter = MessageFilter {
            topics: Some(["/a".to_string()].into()),
            start: Some(3_000_000_000),
            end: Some(4_000_000_000),
        };
        let got: Vec<u32> = r
            .messages(filter)
            .unwrap()
            .map(|m| m.unwrap().decode::<UInt32>().unwrap().data)
            .collect();
        assert_eq!(got, (300..400).collect::<Vec<_>>(), "{compression}");
        let b: Vec<String> = r
            .typed::<RosString>("/b")
            .unwrap()
            .map(|m| m.unwrap().1.data)
            .collect();
        assert_eq!(b.len(), 20);
        assert_eq!(b[3], "s300");
        let qos_b = r
            .topics()
            .into_iter()
            .find(|t| t.name == "/b")
            .unwrap()
            .offered_qos_profiles;
        assert_eq!(
            qos::parse_yaml(&qos_b).unwrap(),
            vec![QosProfile::latched()]
        );
    }
}

#[test]
fn writer_refuses_bad_use() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("x.mcap");
    let mut w = BagWriter::create(&path, WriterOptions::default()).unwrap();
    assert!(w
        .write("/nope", 0, 0, &[0, 1, 0, 0, 0])
        .unwrap_err()
        .to_string()
        .contains("not added"));
    assert!(w
        .add_topic("/t", "no_such/msg/Type", "")
        .unwrap_err()
        .to_string()
        .contains("unknown message type"));
    w.add_topic("/t", "std_msgs/msg/Empty", "").unwrap();
    assert!(w
        .add_topic("/t", "std_msgs/msg/String", "")
        .unwrap_err()
        .to_string()
        .contains("already has type"));
    drop(w); // a dropped writer still finishes the file
    assert!(BagReader::open(&path).unwrap().files()[0].indexed);
    assert!(
        BagWriter::create(&path, WriterOptions::default()).is_err(),
        "never overwrites"
    );
    assert!("bzip".parse::<Compression>().is_err());
}
