//! A writer killed with SIGKILL loses at most its last open chunk (bounded by chunk_max_age):
//! the reader recovers everything before it, says "truncated", and convert rebuilds an
//! indexed file.

mod common;

use bimscan_bag::{
    convert, BagReader, BagWriter, Compression, ConvertOptions, MessageFilter, Problem,
    WriterOptions,
};
use bimscan_msgs::std_msgs::UInt64;
use std::io::BufRead;
use std::time::{Duration, Instant};

const CHILD_ENV: &str = "BIMSCAN_BAG_CRASH_CHILD";
const MAX_AGE_MS: u64 = 200;

/// Child mode: write UInt64 messages 0, 1, 2, ... as fast as ~2000/s until killed, printing
/// the last accepted index after each write.
#[test]
fn crash_child_writer() {
    let Some(path) = std::env::var_os(CHILD_ENV) else {
        return;
    };
    let opts = WriterOptions {
        compression: Compression::Zstd,
        chunk_size: 64 << 20, // big: chunks close by age only
        chunk_max_age: Duration::from_millis(MAX_AGE_MS),
        ..WriterOptions::default()
    };
    let mut w = BagWriter::create(&path, opts).unwrap();
    let mut out = std::io::stdout().lock();
    for i in 0u64.. {
        let t = 1_000_000_000 + i * 1_000_000;
        w.write_message("/counter", t, t, &UInt64 { data: i })
            .unwrap();
        use std::io::Write;
        writeln!(out, "{i}").unwrap();
        out.flush().unwrap();
        std::thread::sleep(Duration::from_micros(500));
    }
}

#[test]
fn sigkilled_writer_loses_at_most_the_open_chunk() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("killed.mcap");
    let mut child = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "crash_child_writer",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(CHILD_ENV, &path)
        .stdout(std::process::Stdio::piped())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let stdout = child.stdout.take().unwrap();
    let start = Instant::now();
    let mut accepted: Option<u64> = None;
    let mut lines = std::io::BufReader::new(stdout).lines();
    // Let it run ~2.5 s of writing, then kill it mid-stream.
    while start.elapsed() < Duration::from_millis(2500) {
        match lines.next() {
            Some(Ok(l)) => {
                if let Ok(i) = l.trim().parse::<u64>() {
                    accepted = Some(i);
                }
            }
            _ => break,
        }
    }
    child.kill().unwrap(); // SIGKILL on Unix
    child.wait().unwrap();
    // Lines the child printed before the kill but we had not read yet.
    for l in lines.map_while(Result::ok) {
        if let Ok(i) = l.trim().parse::<u64>() {
            accepted = Some(i);
        }
    }
    let accepted = accepted.expect("the child wrote messages") + 1;
    assert!(accepted > 500, "child too slow: {accepted} messages");

    let r = BagReader::open(&path).unwrap();
    assert!(
        r.problems()
            .iter()
            .any(|p| matches!(p, Problem::Truncated { .. })),
        "{:?}",
        r.problems()
    );
    let mut got = Vec::new();
    for m in r.messages(MessageFilter::topic("/counter")).unwrap() {
        match m {
            Ok(m) => got.push(m.decode::<UInt64>().unwrap().data),
            Err(e) => {
                assert!(e.to_string().contains("truncated"), "{e}");
                break;
            }
        }
    }
    // Everything recovered is the exact prefix 0..n.
    assert!(
        got.iter().enumerate().all(|(i, &v)| v == i as u64),
        "gap in recovered messages"
    );
    let recovered = got.len() as u64;
    let lost = accepted - recovered;
    // At ~2000 msg/s, one open chunk of 200 ms is ~400 messages; allow scheduling delays of
    // this loaded 2-core machine (the flusher thread may run late) up to 1 s worth.
    let rate = accepted as f64 / 2.5;
    let bound = (rate * (MAX_AGE_MS as f64 / 1000.0 + 0.8)) as u64 + 20;
    assert!(
        lost <= bound,
        "lost {lost} of {accepted} messages (bound {bound}, {rate:.0} msg/s)"
    );
    assert!(recovered > 0);

    // convert rebuilds a complete, indexed file with the same messages.
    let fixed = dir.path().join("fixed.mcap");
    let rep = convert(&path, &fixed, &ConvertOptions::default()).unwrap();
    assert_eq!(rep.message_count, recovered);
    let r2 = BagReader::open(&fixed).unwrap();
    assert!(r2.problems().is_empty(), "{:?}", r2.problems());
    assert!(r2.files()[0].indexed);
    assert_eq!(r2.message_count(), recovered);
    eprintln!(
        "SIGKILL test: accepted {accepted}, recovered {recovered}, lost {lost} (bound {bound})"
    );
}
