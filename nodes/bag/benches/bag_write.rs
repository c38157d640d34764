//! Bag write throughput for 16 MiB PointCloud2 messages with none / lz4 / zstd(1), and the
//! offline read speed of the same bags. Run: `cargo bench -p bimscan-bag --bench bag_write`.
//!
//! Data: 128 rings x 4096 points x 32 B (x, y, z, intensity, t, reflectivity, ring, ambient,
//! range; Ouster-like) from smooth geometry plus noise, so compression sees realistic floats.
//! Throughput = message payload MB (10^6 B) / wall time including finish() and fsync.

use bimscan_bag::{
    qos, BagReader, BagWriter, Compression, MessageFilter, QosProfile, WriterOptions,
};
use bimscan_msgs::sensor_msgs::{PointCloud2, PointField};
use bimscan_msgs::std_msgs::Header;
use std::time::Instant;

fn lidar_cloud(seed: u64) -> PointCloud2 {
    let (rings, cols, step) = (128u32, 4096u32, 32u32);
    let mut s = seed | 1;
    let mut rnd = move || {
        s ^= s << 13;
        s ^= s >> 7;
        s ^= s << 17;
        (s >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut data = Vec::with_capacity((rings * cols * step) as usize);
    for r in 0..rings {
        let elev = (f64::from(r) / f64::from(rings) - 0.5) * 0.78;
        for c in 0..cols {
            let az = f64::from(c) / f64::from(cols) * std::f64::consts::TAU;
            let range = 8.0 + 3.0 * (az * 3.0).sin() + 0.5 * (elev * 5.0).cos() + rnd() * 0.01;
            let (x, y, z) = (
                range * elev.cos() * az.cos(),
                range * elev.cos() * az.sin(),
                range * elev.sin(),
            );
            for v in [x as f32, y as f32, z as f32, (rnd() * 1000.0) as f32] {
                data.extend_from_slice(&v.to_le_bytes());
            }
            data.extend_from_slice(&(c * 1000).to_le_bytes());
            data.extend_from_slice(&((rnd() * 65535.0) as u16).to_le_bytes());
            data.extend_from_slice(&(r as u16).to_le_bytes());
            data.extend_from_slice(&((rnd() * 65535.0) as u16).to_le_bytes());
            data.extend_from_slice(&[0u8; 2]);
            data.extend_from_slice(&((range * 1000.0) as u32).to_le_bytes());
        }
    }
    let f = |name: &str, offset, datatype| PointField {
        name: name.into(),
        offset,
        datatype,
        count: 1,
    };
    PointCloud2 {
        header: Header {
            frame_id: "os_lidar".into(),
            ..Header::default()
        },
        height: rings,
        width: cols,
        fields: vec![
            f("x", 0, PointField::FLOAT32),
            f("y", 4, PointField::FLOAT32),
            f("z", 8, PointField::FLOAT32),
            f("intensity", 12, PointField::FLOAT32),
            f("t", 16, PointField::UINT32),
            f("reflectivity", 20, PointField::UINT16),
            f("ring", 22, PointField::UINT16),
            f("ambient", 24, PointField::UINT16),
            f("range", 28, PointField::UINT32),
        ],
        is_bigendian: false,
        point_step: step,
        row_step: step * cols,
        data,
        is_dense: true,
    }
}

fn main() {
    let n_msgs = 8;
    let msgs: Vec<Vec<u8>> = (0..n_msgs)
        .map(|i| bimscan_msgs::encode(&lidar_cloud(i + 1)).unwrap())
        .collect();
    let payload: usize = msgs.iter().map(Vec::len).sum();
    let dir = tempfile::tempdir().unwrap();
    println!(
        "{n_msgs} PointCloud2 messages of {:.1} MiB each ({:.0} MB total)",
        msgs[0].len() as f64 / 1048576.0,
        payload as f64 / 1e6
    );
    println!("| compression | write MB/s (median of 3) | file/payload | read MB/s |");
    println!("|---|---|---|---|");
    for compression in [Compression::None, Compression::Lz4, Compression::Zstd] {
        let mut rates = Vec::new();
        let mut ratio = 0.0;
        let mut read_rate = 0.0;
        for rep in 0..3 {
            let path = dir.path().join(format!("{compression}_{rep}.mcap"));
            let t = Instant::now();
            let mut w = BagWriter::create(
                &path,
                WriterOptions {
                    compression,
                    ..WriterOptions::default()
                },
            )
            .unwrap();
            w.add_topic(
                "/points",
                "sensor_msgs/msg/PointCloud2",
                &qos::to_yaml(&[QosProfile::sensor_data()]),
            )
            .unwrap();
            for (i, m) in msgs.iter().enumerate() {
                let ts = 1_700_000_000_000_000_000 + i as u64 * 100_000_000;
                w.write("/points", ts, ts, m).unwrap();
            }
            w.finish().unwrap();
            rates.push(payload as f64 / 1e6 / t.elapsed().as_secs_f64());
            ratio = std::fs::metadata(&path).unwrap().len() as f64 / payload as f64;
            let t = Instant::now();
            let r = BagReader::open(&path).unwrap();
            let got: usize = r
                .messages(MessageFilter::default())
                .unwrap()
                .map(|m| m.unwrap().data.len())
                .sum();
            assert_eq!(got, payload);
            read_rate = payload as f64 / 1e6 / t.elapsed().as_secs_f64();
            std::fs::remove_file(&path).unwrap();
        }
        rates.sort_by(f64::total_cmp);
        println!(
            "| {compression} | {:.0} | {ratio:.3} | {read_rate:.0} |",
            rates[1]
        );
    }
}
