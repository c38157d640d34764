//! Crafted MCAP files: offsets and lengths in the footer, the summary and every record rewritten
//! with hostile values (past the end, huge, zero, off by one). Each gives problems or an
//! error, never a panic, not even one the reader catches internally.

mod common;

use bimscan_bag::{fuzz_one, BagReader, Compression};
use std::sync::atomic::{AtomicUsize, Ordering};

/// Counts panics, including those a `catch_unwind` inside the reader swallows.
static PANICS: AtomicUsize = AtomicUsize::new(0);

fn count_panics() {
    static ONCE: std::sync::Once = std::sync::Once::new();
    ONCE.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            PANICS.fetch_add(1, Ordering::SeqCst);
            previous(info);
        }));
    });
}

/// Runs the whole reader on `bytes` and fails the test on any panic, naming the mutation.
fn assert_no_panic(path: &std::path::Path, bytes: &[u8], what: &str) {
    std::fs::write(path, bytes).unwrap();
    let before = PANICS.load(Ordering::SeqCst);
    let outcome = std::panic::catch_unwind(|| fuzz_one(path));
    let after = PANICS.load(Ordering::SeqCst);
    assert!(
        outcome.is_ok() && after == before,
        "{what}: the reader panicked ({} panics)",
        after - before
    );
}

fn good_bag(dir: &std::path::Path, compression: Compression) -> Vec<u8> {
    let types = ["sensor_msgs/msg/LaserScan", "std_msgs/msg/String"];
    common::sample_bag(dir, compression, 1024, &types, 20, 3)
}

/// Offsets of the top-level records (opcode byte), walking lengths from the magic, plus the
/// records of the summary section (the footer's `summary_start` on).
fn record_offsets(bytes: &[u8]) -> Vec<usize> {
    let mut out = Vec::new();
    let mut pos = 8;
    while pos + 9 <= bytes.len() - 8 {
        out.push(pos);
        let len = u64::from_le_bytes(bytes[pos + 1..pos + 9].try_into().unwrap()) as usize;
        pos += 9 + len;
    }
    out
}

const FOOTER_AT_END: usize = 8 + 29;

fn hostile_u64(file_len: u64) -> Vec<u64> {
    vec![
        0,
        1,
        file_len - 1,
        file_len,
        file_len + 1,
        u32::MAX as u64,
        1 << 62,
        u64::MAX,
    ]
}

#[test]
fn summary_start_past_the_end_is_reported_not_a_panic() {
    count_panics();
    let dir = tempfile::tempdir().unwrap();
    let victim = dir.path().join("summary_start.mcap");
    let good = good_bag(dir.path(), Compression::Zstd);
    let footer = good.len() - FOOTER_AT_END;
    assert_eq!(good[footer], 0x02, "footer opcode");
    for delta in 0..64u64 {
        for field in [9, 17] {
            let mut bad = good.clone();
            let v = good.len() as u64 + delta;
            bad[footer + field..footer + field + 8].copy_from_slice(&v.to_le_bytes());
            assert_no_panic(
                &victim,
                &bad,
                &format!("footer field {field} = len + {delta}"),
            );
            // `bag info` opens it and names the damage.
            let info = bimscan_bag::info(&victim).expect("a bag with a bad footer still opens");
            if field == 9 {
                assert!(
                    !info.problems.is_empty(),
                    "summary_start = len + {delta}: no problem reported"
                );
            }
        }
    }
    // The specific file from issue #16: summary_start far past the end, summary CRC kept.
    let mut bad = good.clone();
    bad[footer + 9..footer + 17].copy_from_slice(&(good.len() as u64 + 1_000_000).to_le_bytes());
    std::fs::write(&victim, &bad).unwrap();
    let r = BagReader::open(&victim).expect("opens");
    let text = r
        .problems()
        .iter()
        .map(ToString::to_string)
        .collect::<Vec<_>>()
        .join("\n");
    assert!(
        text.contains("summary_start"),
        "the problem names the field: {text}"
    );
    assert!(text.contains("summary_start.mcap"), "and the file: {text}");
    // The data section is still read linearly.
    assert_eq!(fuzz_one(&victim), 20);
}

/// Every 8-byte (and 4-byte) field in the first 64 bytes of every record, top level and
/// summary, set to each hostile value: chunk lengths, compressed and uncompressed sizes,
/// message index offsets, chunk index offsets, string and map lengths, record lengths.
#[test]
fn every_record_field_rewritten_with_hostile_values_never_panics() {
    count_panics();
    let dir = tempfile::tempdir().unwrap();
    let victim = dir.path().join("fields.mcap");
    let mut mutants = 0;
    // lz4 takes the same paths as zstd (a compressed chunk); both are cut and flipped in
    // robustness.rs.
    for compression in [Compression::None, Compression::Zstd] {
        let good = good_bag(dir.path(), compression);
        let len = good.len() as u64;
        for rec in record_offsets(&good) {
            let op = good[rec];
            for field in (1..64).filter(|f| rec + f + 8 <= good.len()) {
                // Every byte offset for the opcode's own fields; other starts only at 8-byte steps.
                if field > 9 && (field - 1) % 4 != 0 {
                    continue;
                }
                for v in hostile_u64(len) {
                    let mut bad = good.clone();
                    bad[rec + field..rec + field + 8].copy_from_slice(&v.to_le_bytes());
                    assert_no_panic(
                        &victim,
                        &bad,
                        &format!("{compression}: record op {op:#04x} at {rec}, +{field} = {v}"),
                    );
                    let mut bad = good.clone();
                    bad[rec + field..rec + field + 4].copy_from_slice(&(v as u32).to_le_bytes());
                    assert_no_panic(
                        &victim,
                        &bad,
                        &format!(
                            "{compression}: record op {op:#04x} at {rec}, +{field} = {v} as u32"
                        ),
                    );
                    mutants += 2;
                }
            }
        }
    }
    assert!(mutants > 1000, "{mutants} mutants");
}

/// Every input the MCAP fuzz target found crashing (`nodes/bag/fuzz/regressions/`, filled by
/// `maps/fuzz/run.sh`) stays fixed.
#[test]
fn fuzz_regressions_never_panic() {
    count_panics();
    let dir = tempfile::tempdir().unwrap();
    let victim = dir.path().join("regression.mcap");
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz/regressions");
    for f in std::fs::read_dir(root).into_iter().flatten().flatten() {
        let bytes = std::fs::read(f.path()).unwrap();
        assert_no_panic(&victim, &bytes, &f.path().display().to_string());
    }
}
