//! CDR decoder on untrusted bytes: the first byte picks one of the generated types, the rest
//! is the sample. Decoding must never panic, and whatever decodes must re-encode to bytes
//! that decode to the same encoding again.
#![no_main]

use bimscan_msgs::sensor_msgs::PointCloud2;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let Some((&sel, rest)) = data.split_first() else { return };
    let t = &bimscan_msgs::ALL_TYPES[usize::from(sel) % bimscan_msgs::ALL_TYPES.len()];
    let _ = bimscan_msgs::cdr_to_json(t.type_name, rest);
    let _ = bimscan_msgs::check_cdr(t.type_name, rest);
    if let Ok(pc) = bimscan_msgs::decode::<PointCloud2>(rest) {
        let once = bimscan_msgs::encode(&pc).expect("a decoded cloud re-encodes");
        let again: PointCloud2 = bimscan_msgs::decode(&once).expect("re-encoded bytes decode");
        assert_eq!(bimscan_msgs::encode(&again).unwrap(), once);
        let _ = bimscan_msgs::pointcloud::PointCloud2Reader::new(&pc).map(|r| r.to_columns());
    }
});
