//! PointCloud2 over loopback: single big samples versus bounded tiles, latency and MB/s.
//!
//!   tests/netns.sh target/release/bench_cloud [POINTS,...] [--tile N] [--count N] [--gap-ms G]
//!
//! Two participants in one process (publisher thread, subscriber thread) talk over UDP on
//! lo, as two processes would. Latency = receive time minus the `header.stamp` set just
//! before publishing (includes serialization and deserialization). Socket buffers are what
//! the runtime requests (BIMSCAN_DDS_SOCKET_BUFFER, default 64 MiB) capped by the kernel's
//! net.core.rmem_max/wmem_max, which the output prints.

use std::time::{Duration, Instant, SystemTime, UNIX_EPOCH};

use bimscan_msgs::sensor_msgs::PointCloud2;
use bimscan_runtime::{reference, DdsSettings, Node, NodeBuilder, Qos};

fn wall_ns() -> i64 {
    SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as i64)
        .unwrap_or(0)
}

fn node(name: &str) -> anyhow::Result<Node> {
    let settings = DdsSettings::from_env()?;
    Ok(NodeBuilder::new(name)
        .settings(settings)
        .parameter_services(false)
        .logging(false)
        .build()?)
}

/// Splits `cloud` into tiles of at most `tile` points (same fields, consecutive points).
fn tiles(cloud: &PointCloud2, tile: u32) -> Vec<PointCloud2> {
    let step = cloud.point_step as usize;
    cloud
        .data
        .chunks(tile as usize * step)
        .map(|chunk| {
            let n = (chunk.len() / step) as u32;
            PointCloud2 {
                width: n,
                row_step: n * cloud.point_step,
                data: chunk.to_vec(),
                ..cloud.clone()
            }
        })
        .collect()
}

struct Run {
    label: String,
    sent_msgs: usize,
    got_msgs: usize,
    bytes: usize,
    latencies_ms: Vec<f64>,
    wall_s: f64,
}

fn run(
    points: u32,
    tile: Option<u32>,
    count: usize,
    gap: Duration,
    timeout: Duration,
) -> anyhow::Result<Run> {
    let topic = format!("/bench_cloud_{points}_{}", tile.unwrap_or(0));
    let publisher = node("bench_pub")?;
    let subscriber = node("bench_sub")?;
    let qos = Qos::CLOUD_TILES;
    let p = publisher.create_publisher::<PointCloud2>(&topic, qos.clone())?;
    let s = subscriber.create_subscription::<PointCloud2>(&topic, qos)?;
    if !publisher.wait_for_subscribers(&p, 1, Duration::from_secs(10)) {
        anyhow::bail!("no match on {topic}");
    }
    std::thread::sleep(Duration::from_millis(300));
    let cloud = reference::cloud_tile(points);
    let parts = match tile {
        Some(t) => tiles(&cloud, t),
        None => vec![cloud.clone()],
    };
    let per_cloud = parts.len();
    let expected = per_cloud * count;
    let t0 = Instant::now();
    let sender = std::thread::spawn(move || -> anyhow::Result<()> {
        for _ in 0..count {
            for part in &parts {
                let mut m = part.clone();
                let now = wall_ns();
                m.header.stamp.sec = (now / 1_000_000_000) as i32;
                m.header.stamp.nanosec = (now % 1_000_000_000) as u32;
                p.publish(m)?;
            }
            std::thread::sleep(gap);
        }
        // keep the writer alive while repairs finish
        std::thread::sleep(Duration::from_secs(2));
        drop(publisher);
        Ok(())
    });
    let mut latencies = Vec::new();
    let mut bytes = 0;
    let end = Instant::now() + timeout;
    while latencies.len() < expected && Instant::now() < end {
        if let Some(m) = s.recv_timeout(Duration::from_millis(100))? {
            let stamp = m.header.stamp.sec as i64 * 1_000_000_000 + m.header.stamp.nanosec as i64;
            latencies.push((wall_ns() - stamp) as f64 * 1e-6);
            bytes += m.data.len();
        }
    }
    let wall_s = t0.elapsed().as_secs_f64();
    let _ = sender.join();
    Ok(Run {
        label: match tile {
            Some(t) => format!("{points} pts as {per_cloud} tiles of <= {t}"),
            None => format!("{points} pts, one sample"),
        },
        sent_msgs: expected,
        got_msgs: latencies.len(),
        bytes,
        latencies_ms: latencies,
        wall_s,
    })
}

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mut sizes = vec![100_000u32, 1_000_000, 4_000_000];
    let mut tile = None;
    let mut count = 3usize;
    let mut gap_ms = 500u64;
    let mut timeout_s = 30.0;
    let mut it = args.iter();
    while let Some(a) = it.next() {
        let mut next = || {
            it.next()
                .ok_or_else(|| anyhow::anyhow!("{a} needs a value"))
        };
        match a.as_str() {
            "--tile" => tile = Some(next()?.parse()?),
            "--count" => count = next()?.parse()?,
            "--gap-ms" => gap_ms = next()?.parse()?,
            "--timeout" => timeout_s = next()?.parse()?,
            list => {
                sizes = list
                    .split(',')
                    .map(|s| s.parse())
                    .collect::<Result<_, _>>()?
            }
        }
    }
    let read = |p: &str| {
        std::fs::read_to_string(p)
            .unwrap_or_default()
            .trim()
            .to_string()
    };
    println!(
        "net.core.rmem_max={} wmem_max={} requested buffer={} B",
        read("/proc/sys/net/core/rmem_max"),
        read("/proc/sys/net/core/wmem_max"),
        DdsSettings::from_env()?.socket_buffer_bytes
    );
    println!("| cloud | MB/msg | got | latency median (min-max) ms | MB/s per sample (size / median latency) |");
    println!("|---|---|---|---|---|");
    for points in sizes {
        let r = run(
            points,
            tile,
            count,
            Duration::from_millis(gap_ms),
            Duration::from_secs_f64(timeout_s),
        )?;
        let mut l = r.latencies_ms.clone();
        l.sort_by(|a, b| a.total_cmp(b));
        let lat = if l.is_empty() {
            "-".to_string()
        } else {
            format!("{:.1} ({:.1}-{:.1})", l[l.len() / 2], l[0], l[l.len() - 1])
        };
        let per_msg_mb = points as f64 * 16.0 / 1e6 / (r.sent_msgs / count) as f64;
        let rate = if l.is_empty() {
            "-".to_string()
        } else {
            format!("{:.0}", per_msg_mb / (l[l.len() / 2] * 1e-3))
        };
        println!(
            "| {} | {:.2} | {}/{} | {} | {} | ({:.1} MB in {:.1} s)",
            r.label,
            per_msg_mb,
            r.got_msgs,
            r.sent_msgs,
            lat,
            rate,
            r.bytes as f64 / 1e6,
            r.wall_s
        );
    }
    Ok(())
}
