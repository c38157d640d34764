//! Bag reader on untrusted files: open, list, iterate every message, run the full check.
//! Seed the corpus with ../shared/data/mcap/{bad,conformance,generated}/*.mcap.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let path = std::env::temp_dir().join(format!("bimscan-bag-fuzz-{}.mcap", std::process::id()));
    std::fs::write(&path, data).expect("temp file");
    bimscan_bag::fuzz_one(&path);
});
