//! E57 reader on untrusted bytes. The page CRCs are recomputed after mutation so the input
//! reaches the XML and binary parsers instead of stopping at the first page check.
#![no_main]

use bimscan_maps::cloud::io::{e57::fix_page_crcs, fuzz_cloud, CloudFormat};
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let mut bytes = data.to_vec();
    fix_page_crcs(&mut bytes);
    fuzz_cloud(CloudFormat::E57, &bytes);
});
