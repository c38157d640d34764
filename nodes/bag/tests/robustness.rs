//! The reader on damaged copies of a good bag (cuts at every kind of offset, bit flips in
//! every section) and on every shared bad/ file: errors or problems, never a panic. This is
//! the fuzz target's body (`bimscan_bag::fuzz_one`) run on a fixed corpus.

mod common;

use bimscan_bag::{fuzz_one, Compression};
use bimscan_msgs::sample::SampleRng;

fn good_bag(dir: &std::path::Path, compression: Compression) -> Vec<u8> {
    let types = [
        "sensor_msgs/msg/LaserScan",
        "tf2_msgs/msg/TFMessage",
        "std_msgs/msg/String",
    ];
    common::sample_bag(dir, compression, 2048, &types, 60, 4)
}

#[test]
fn damaged_copies_never_panic() {
    let dir = tempfile::tempdir().unwrap();
    let victim = dir.path().join("victim.mcap");
    let mut rng = SampleRng::new(11);
    for compression in [Compression::None, Compression::Lz4, Compression::Zstd] {
        let good = good_bag(dir.path(), compression);
        std::fs::write(&victim, &good).unwrap();
        assert_eq!(fuzz_one(&victim), 60);
        // Cuts: every offset near the start and end, and spread through the middle.
        let mut cuts: Vec<usize> = (0..64).chain(good.len() - 64..good.len()).collect();
        cuts.extend((0..100).map(|i| i * good.len() / 100));
        for cut in cuts {
            std::fs::write(&victim, &good[..cut]).unwrap();
            fuzz_one(&victim);
        }
        // Flips: random bytes anywhere, a few at a time.
        for _ in 0..300 {
            let mut bad = good.clone();
            for _ in 0..1 + rng.next_u64() % 4 {
                let i = (rng.next_u64() as usize) % bad.len();
                bad[i] ^= (rng.next_u64() as u8) | 1;
            }
            std::fs::write(&victim, &bad).unwrap();
            fuzz_one(&victim);
        }
    }
    for f in common::files_with_ext(&common::mcap_data().join("bad"), "mcap") {
        fuzz_one(&f);
    }
}
