//! `bimscan bag info` and `bimscan bag convert` as a user runs them, on the shared bags:
//! counts against the generator's expected JSON, a filtered/recompressed rewrite read back
//! by bimscan and by the MCAP Python library, and damaged input named, never a panic.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn shared(rel: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../../../shared/data/mcap")
        .join(rel)
}

fn bimscan(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_bimscan"))
        .args(args)
        .output()
        .expect("bimscan runs")
}

fn text(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

/// `Topic: NAME | Type: T | Count: N` lines of `bag info`.
fn counts(info: &str) -> Vec<(String, u64)> {
    let mut out: Vec<(String, u64)> = info
        .lines()
        .filter_map(|l| {
            let l = l.split("Topic:").nth(1)?;
            let mut parts = l.split('|');
            let name = parts.next()?.trim().to_string();
            let count = parts
                .find_map(|p| p.trim().strip_prefix("Count:"))?
                .trim()
                .parse()
                .ok()?;
            Some((name, count))
        })
        .collect();
    out.sort();
    out
}

#[test]
fn info_reports_the_generators_counts() {
    for name in ["sample_none", "sample_lz4", "sample_zstd"] {
        let bag = shared(&format!("generated/{name}.mcap"));
        let o = bimscan(&["bag", "info", bag.to_str().unwrap()]);
        assert!(o.status.success(), "{name}: {}", text(&o));
        let expected: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(shared(&format!("generated/{name}.expected.json"))).unwrap(),
        )
        .unwrap();
        let mut want: Vec<(String, u64)> = expected["counts"]
            .as_object()
            .unwrap()
            .iter()
            .map(|(k, v)| (k.clone(), v.as_u64().unwrap()))
            .collect();
        want.sort();
        assert_eq!(counts(&text(&o)), want, "{name}");
    }
}

#[test]
fn convert_filters_recompresses_and_reads_back() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tf_only.mcap");
    let input = shared("generated/sample_zstd.mcap");
    let o = bimscan(&[
        "bag",
        "convert",
        input.to_str().unwrap(),
        "-o",
        out.to_str().unwrap(),
        "--topics",
        "/tf",
        "/map",
        "--compression",
        "lz4",
    ]);
    assert!(o.status.success(), "{}", text(&o));
    let o = bimscan(&["bag", "info", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", text(&o));
    let info = text(&o);
    assert_eq!(
        counts(&info),
        vec![("/map".to_string(), 4), ("/tf".to_string(), 100)]
    );
    assert!(info.contains("lz4"), "{info}");

    // The MCAP library reads the rewrite: same counts, every chunk lz4.
    let python = std::env::var("BIMSCAN_PYTHON").unwrap_or_else(|_| {
        concat!(env!("CARGO_MANIFEST_DIR"), "/../../.venv/bin/python").to_string()
    });
    if !Path::new(&python).exists() {
        // tests/run_all.sh names the interpreter: there a missing peer is a failure, not a skip.
        assert!(
            std::env::var_os("BIMSCAN_PYTHON").is_none(),
            "BIMSCAN_PYTHON={python} does not exist: the mcap-library cross-check cannot run"
        );
        eprintln!("SKIPPED the mcap-library cross-check: no python at {python} (tests/run_all.sh installs it)");
        return;
    }
    let script = r#"
import sys, collections
from mcap.reader import make_reader
with open(sys.argv[1], "rb") as f:
    r = make_reader(f)
    s = r.get_summary()
    n = collections.Counter(c.topic for _, c, _ in r.iter_messages())
    comp = {ci.compression for ci in s.chunk_indexes}
print(sorted(n.items()), sorted(comp))
"#;
    let o = Command::new(&python)
        .args(["-c", script, out.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", text(&o));
    assert_eq!(
        String::from_utf8_lossy(&o.stdout).trim(),
        "[('/map', 4), ('/tf', 100)] ['lz4']"
    );
}

#[test]
fn damaged_bags_are_named_not_panicked() {
    let dir = tempfile::tempdir().unwrap();
    // Container damage is repaired by a rewrite; payload damage (bad CDR inside messages)
    // is carried over byte for byte (convert never drops data) and still named after it.
    for (name, payload_damage) in [
        ("gen__bad_magic.mcap", false),
        ("gen__chunk_crc_mismatch.mcap", false),
        ("gen__truncated_60pct.mcap", false),
        ("gen__summary_crc_mismatch.mcap", false),
        ("gen__cdr_bug_nonul.mcap", true),
    ] {
        let bag = shared(&format!("bad/{name}"));
        let o = bimscan(&["bag", "info", bag.to_str().unwrap()]);
        let t = text(&o);
        assert!(!t.contains("panicked"), "{name}: {t}");
        assert!(
            !o.status.success() || t.contains("Problems:"),
            "{name}: damage neither fails nor is reported:\n{t}"
        );
        let out = dir.path().join(format!("{name}.fixed.mcap"));
        let o = bimscan(&[
            "bag",
            "convert",
            bag.to_str().unwrap(),
            "-o",
            out.to_str().unwrap(),
        ]);
        let t = text(&o);
        assert!(!t.contains("panicked"), "{name}: {t}");
        if o.status.success() {
            let o = bimscan(&["bag", "info", out.to_str().unwrap()]);
            if payload_damage {
                assert!(
                    text(&o).contains("not NUL-terminated"),
                    "{name} rewrite: {}",
                    text(&o)
                );
            } else {
                // what was recoverable is rewritten into a bag that reads clean
                assert!(o.status.success(), "{name} rewrite: {}", text(&o));
                assert!(!text(&o).contains("error:"), "{name} rewrite: {}", text(&o));
            }
        } else {
            assert!(
                t.contains("error"),
                "{name}: failure without a message: {t}"
            );
        }
    }
    let o = bimscan(&["bag", "info", "/nonexistent/bag.mcap"]);
    assert!(!o.status.success());
    assert!(text(&o).contains("/nonexistent/bag.mcap"), "{}", text(&o));
}
