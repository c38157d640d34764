//! LZF decoder (PCD binary_compressed): 4-byte announced size, then compressed bytes.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| bimscan_maps::cloud::io::fuzz_lzf(data));
