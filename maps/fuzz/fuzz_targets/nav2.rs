//! Nav2 map YAML + PGM/PNG on untrusted bytes: YAML text, a NUL byte, the image file.
#![no_main]

use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| bimscan_maps::grid::nav2::fuzz_map(data));
