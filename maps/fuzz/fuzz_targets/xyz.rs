//! XYZ reader on untrusted bytes: errors, never a panic or an unbounded allocation.
#![no_main]

use bimscan_maps::cloud::io::{fuzz_cloud, CloudFormat};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| fuzz_cloud(CloudFormat::Xyz, data));
