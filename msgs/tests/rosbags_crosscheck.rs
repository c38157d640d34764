//! Every generated type, encoded by bimscan and by the pinned `rosbags` serializer: the bytes
//! must be identical, and each side must decode the other's bytes to the same values.

mod common;

use bimscan_msgs::sample::{sample_json, SampleRng};
use bimscan_msgs::{cdr_to_json, json_to_cdr, ALL_TYPES};
use serde_json::{json, Value};

#[test]
fn every_type_matches_rosbags_both_ways() {
    let mut rng = SampleRng::new(2026);
    let mut cases = Vec::new();
    for info in ALL_TYPES {
        // Three values per type: empty sequences, short ones, longer ones.
        for max_len in [0usize, 2, 5] {
            let value = sample_json(info.type_name, &mut rng, max_len).expect("known type");
            let cdr = json_to_cdr(info.type_name, &value).unwrap_or_else(|e| panic!("{e}"));
            cases.push(json!({
                "type": info.type_name,
                "schema": (info.schema_text)(),
                "value": value,
                "cdr": common::hex(&cdr),
            }));
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let input = dir.path().join("cases.json");
    let output = dir.path().join("out.json");
    std::fs::write(&input, serde_json::to_vec(&cases).unwrap()).unwrap();
    let script = common::workspace_root().join("msgs/tests/peer/rosbags_cdr.py");
    common::run_python(&script, &[input.as_os_str(), output.as_os_str()]);
    let results: Vec<Value> = serde_json::from_slice(&std::fs::read(&output).unwrap()).unwrap();
    assert_eq!(results.len(), cases.len());
    let mut failures = Vec::new();
    for (case, res) in cases.iter().zip(&results) {
        let t = case["type"].as_str().unwrap();
        if res["cdr"] != case["cdr"] {
            failures.push(format!(
                "{t}: bytes differ\n  ours   {}\n  rosbags {}",
                case["cdr"], res["cdr"]
            ));
            continue;
        }
        if res["decoded"] != case["value"] {
            failures.push(format!(
                "{t}: rosbags decodes our bytes to {}\n  expected {}",
                res["decoded"], case["value"]
            ));
        }
        let theirs = common::unhex(res["cdr"].as_str().unwrap());
        let back = cdr_to_json(t, &theirs).unwrap_or_else(|e| panic!("{e}"));
        if back != case["value"] {
            failures.push(format!("{t}: we decode rosbags' bytes to {back}"));
        }
    }
    assert!(
        failures.is_empty(),
        "{} of {} cases differ:\n{}",
        failures.len(),
        cases.len(),
        failures.join("\n")
    );
    // The check must have covered every type.
    assert!(cases.len() >= 3 * ALL_TYPES.len());
}
