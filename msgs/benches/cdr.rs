//! CDR encode/decode of a 1 M-point PointCloud2 (x, y, z, intensity float32 = 16 MB), and a
//! TFMessage for the per-message overhead. Run: `cargo bench -p bimscan-msgs --bench cdr`.

use bimscan_msgs::pointcloud::{build, PointCloud2Reader};
use bimscan_msgs::sensor_msgs::PointCloud2;
use bimscan_msgs::std_msgs::Header;
use bimscan_msgs::{decode, encode};
use std::time::Instant;

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

fn main() {
    let n = 1_000_000usize;
    let xyz: Vec<[f32; 3]> = (0..n)
        .map(|i| [i as f32 * 1e-3, (i % 1000) as f32, 1.5])
        .collect();
    let inten: Vec<f32> = (0..n).map(|i| (i % 255) as f32).collect();
    let msg = build(
        Header {
            frame_id: "map".into(),
            ..Header::default()
        },
        &xyz,
        Some(&inten),
        None,
    )
    .unwrap();
    let bytes = encode(&msg).unwrap();
    let mb = bytes.len() as f64 / 1e6;
    let reps = 7;
    let enc: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(encode(std::hint::black_box(&msg)).unwrap());
            t.elapsed().as_secs_f64()
        })
        .collect();
    let dec: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            std::hint::black_box(decode::<PointCloud2>(std::hint::black_box(&bytes)).unwrap());
            t.elapsed().as_secs_f64()
        })
        .collect();
    let read: Vec<f64> = (0..reps)
        .map(|_| {
            let t = Instant::now();
            let r = PointCloud2Reader::new(&msg).unwrap();
            std::hint::black_box(r.to_columns());
            t.elapsed().as_secs_f64()
        })
        .collect();
    let (e, d, r) = (median(enc), median(dec), median(read));
    println!("PointCloud2 1 M points, {mb:.1} MB CDR (median of {reps})");
    println!("| operation | ms | MB/s |");
    println!("|---|---|---|");
    println!("| encode (CDR) | {:.1} | {:.0} |", e * 1e3, mb / e);
    println!("| decode (CDR) | {:.1} | {:.0} |", d * 1e3, mb / d);
    println!(
        "| read x,y,z,intensity columns | {:.1} | {:.0} |",
        r * 1e3,
        mb / r
    );

    let tf = bimscan_msgs::tf2_msgs::TFMessage {
        transforms: vec![bimscan_msgs::geometry_msgs::TransformStamped::default(); 3],
    };
    let tfb = encode(&tf).unwrap();
    let k = 200_000;
    let t = Instant::now();
    for _ in 0..k {
        std::hint::black_box(encode(std::hint::black_box(&tf)).unwrap());
    }
    let te = t.elapsed().as_secs_f64() / k as f64;
    let t = Instant::now();
    for _ in 0..k {
        std::hint::black_box(
            decode::<bimscan_msgs::tf2_msgs::TFMessage>(std::hint::black_box(&tfb)).unwrap(),
        );
    }
    let td = t.elapsed().as_secs_f64() / k as f64;
    println!(
        "| TFMessage (3 transforms, {} B) encode / decode | {:.2} / {:.2} us | |",
        tfb.len(),
        te * 1e6,
        td * 1e6
    );
}
