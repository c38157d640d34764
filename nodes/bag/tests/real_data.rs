//! Bags recorded by other tools (../shared/data/mcap): every readable one opens, its counts
//! agree between index and data, and every message of a type bimscan knows decodes; every
//! malformed one gives a problem or an error that names what is wrong, never a panic.

mod common;

use bimscan_bag::{info, BagReader, MessageFilter, Problem};
use std::path::Path;

/// Reads all messages; returns (count, first error).
fn read_all(r: &BagReader) -> (u64, Option<String>) {
    let mut n = 0;
    for m in r.messages(MessageFilter::default()).unwrap() {
        match m {
            Ok(_) => n += 1,
            Err(e) => return (n, Some(e.to_string())),
        }
    }
    (n, None)
}

#[test]
fn real_derived_generated_bags_read_cleanly() {
    let data = common::mcap_data();
    let mut paths = Vec::new();
    for sub in ["real", "derived", "generated"] {
        paths.extend(common::files_with_ext(&data.join(sub), "mcap"));
    }
    // rosbag2 folders (metadata.yaml + .mcap)
    paths.push(data.join("derived/comprobo__macfirst_floor_take_2_mcap"));
    paths.push(data.join("derived/evo__tf_example_mcap"));
    let mut total = 0u64;
    for p in &paths {
        let name = p.file_name().unwrap().to_string_lossy().to_string();
        if name == "rosbag2__wrong_rmw_test_0.mcap" {
            continue; // also in bad/: checked below
        }
        let r = BagReader::open(p).unwrap_or_else(|e| panic!("{name}: {e}"));
        let (n, err) = read_all(&r);
        assert!(err.is_none(), "{name}: {err:?}");
        assert_eq!(n, r.message_count(), "{name}: index and data disagree");
        let i = info(p).unwrap();
        // Service-event topics have types bimscan does not generate, so only known types are
        // decoded; nothing known may fail.
        let errors: Vec<&Problem> = i.problems.iter().filter(|p| p.is_error()).collect();
        assert!(errors.is_empty(), "{name}: {errors:?}");
        assert!(!i.to_string().is_empty());
        total += n;
    }
    assert!(total > 10_000, "read {total} messages");
}

#[test]
fn real_messages_decode_as_bimscan_types() {
    use bimscan_msgs::{
        geometry_msgs::PoseWithCovarianceStamped, nav_msgs::Odometry, tf2_msgs::TFMessage,
    };
    let r = BagReader::open(common::mcap_data().join("real/evo__nav2_turtlebot.mcap")).unwrap();
    let tf: Vec<TFMessage> = r
        .typed::<TFMessage>("/tf")
        .unwrap()
        .map(|m| m.unwrap().1)
        .collect();
    assert_eq!(tf.len(), 5422);
    assert!(tf
        .iter()
        .flat_map(|m| &m.transforms)
        .any(|t| t.child_frame_id == "base_footprint" || t.child_frame_id == "odom"));
    for t in tf.iter().flat_map(|m| &m.transforms) {
        let q = &t.transform.rotation;
        assert!(((q.x * q.x + q.y * q.y + q.z * q.z + q.w * q.w).sqrt() - 1.0).abs() < 1e-3);
    }
    let odom: Vec<Odometry> = r
        .typed::<Odometry>("/odom")
        .unwrap()
        .map(|m| m.unwrap().1)
        .collect();
    assert_eq!(odom.len(), 2639);
    assert_eq!(odom[0].header.frame_id, "odom");
    let amcl = r
        .typed::<PoseWithCovarianceStamped>("/amcl_pose")
        .unwrap()
        .count();
    assert_eq!(amcl, 135);
    // A type mismatch is an error naming both types.
    let e = r.typed::<Odometry>("/tf").err().unwrap().to_string();
    assert!(
        e.contains("tf2_msgs/msg/TFMessage") && e.contains("nav_msgs/msg/Odometry"),
        "{e}"
    );
}

/// Our generated schema for a type equals the one a Jazzy-era rosbag2 embedded, apart from
/// comment lines (upstream edited some comments since).
#[test]
fn schemas_match_rosbag2_modulo_comments() {
    let strip = |s: &str| -> Vec<String> {
        s.lines()
            .map(str::trim_end)
            .filter(|l| !l.trim_start().starts_with('#') && !l.trim().is_empty())
            .map(String::from)
            .collect()
    };
    let r = BagReader::open(common::mcap_data().join("real/evo__nav2_turtlebot.mcap")).unwrap();
    let mut compared = 0;
    for t in r.topics() {
        let Some(ours) = bimscan_msgs::type_info(&t.type_name) else {
            continue;
        };
        assert_eq!(
            strip(&t.schema_text),
            strip((ours.schema_text)()),
            "{}",
            t.type_name
        );
        compared += 1;
    }
    assert!(compared >= 3);
}

fn expect_problem(path: &Path, want: &str) {
    let name = path.file_name().unwrap().to_string_lossy().to_string();
    let text = match info(path) {
        Err(e) => e.to_string(),
        Ok(i) => {
            assert!(!i.problems.is_empty(), "{name}: no problem found:\n{i}");
            i.problems
                .iter()
                .map(ToString::to_string)
                .collect::<Vec<_>>()
                .join("\n")
        }
    };
    assert!(
        text.to_lowercase().contains(want),
        "{name}: expected `{want}` in:\n{text}"
    );
}

#[test]
fn malformed_bags_are_named() {
    let bad = common::mcap_data().join("bad");
    let cases = [
        ("cratesio_mcap-0.26.0__chunk_not_closed.mcap", "truncated"),
        (
            "cratesio_mcap-0.26.0__zstd_chunk_with_padding.mcap",
            "channel",
        ),
        ("gen__bad_magic.mcap", "not an mcap file"),
        ("gen__cdr_bug_bigendian.mcap", "do not decode"),
        ("gen__cdr_bug_noalign8.mcap", "do not decode"),
        ("gen__cdr_bug_nonul.mcap", "do not decode"),
        ("gen__chunk_crc_mismatch.mcap", "crc"),
        ("gen__killed_writer_nochunk.mcap", "truncated"),
        ("gen__killed_writer_unclosed_chunk.mcap", "truncated"),
        ("gen__no_qos_metadata.mcap", "offered_qos_profiles"),
        ("gen__profile_empty.mcap", "not a ros 2 bag"),
        ("gen__summary_crc_mismatch.mcap", "summary"),
        ("gen__truncated_60pct.mcap", "truncated"),
        ("gen__truncated_tail_magic.mcap", "truncated"),
        ("rosbag2__wrong_rmw_test_0.mcap", "wrong_format"),
    ];
    let listed: Vec<_> = common::files_with_ext(&bad, "mcap");
    assert_eq!(
        listed.len(),
        cases.len(),
        "bad/ has files this test does not know"
    );
    for (file, want) in cases {
        expect_problem(&bad.join(file), want);
    }
}

/// Truncated files still give their messages: the killed-writer recordings of the staging
/// notes recover 880 and 460 messages (verify_mcap.py's count).
#[test]
fn truncated_files_recover_what_is_there() {
    let bad = common::mcap_data().join("bad");
    for (file, at_least) in [
        ("gen__killed_writer_unclosed_chunk.mcap", 880),
        ("gen__killed_writer_nochunk.mcap", 460),
        ("gen__truncated_60pct.mcap", 124),
        ("gen__truncated_tail_magic.mcap", 124),
    ] {
        let r = BagReader::open(bad.join(file)).unwrap();
        let (n, _) = read_all(&r);
        assert!(n >= at_least, "{file}: recovered {n} < {at_least}");
        assert_eq!(n, r.message_count(), "{file}");
        assert!(
            r.problems()
                .iter()
                .any(|p| matches!(p, Problem::Truncated { .. })),
            "{file}"
        );
    }
}

/// MCAP feature variants (valid files): every one opens and reads without a panic; the ones
/// with messages yield them.
#[test]
fn conformance_variants_read() {
    let files = common::files_with_ext(&common::mcap_data().join("conformance"), "mcap");
    assert!(files.len() >= 200);
    for f in files {
        let r = BagReader::open(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        let (n, err) = read_all(&r);
        let name = f.file_name().unwrap().to_string_lossy().to_string();
        assert!(err.is_none(), "{name}: {err:?}");
        if name.starts_with("OneMessage") {
            assert_eq!(n, 1, "{name}");
        } else if name.starts_with("TenMessages") {
            assert_eq!(n, 10, "{name}");
        }
    }
    for f in common::files_with_ext(&common::mcap_data().join("edge"), "mcap") {
        let r = BagReader::open(&f).unwrap();
        assert_eq!(read_all(&r).0, r.message_count());
        assert!(r
            .problems()
            .iter()
            .any(|p| matches!(p, Problem::NotRos2 { .. })));
    }
}
