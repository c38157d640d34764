//! End-to-end benchmark on generated plant clouds of 1 M, 20 M and 89 M points (or `--points N`):
//! the cloud is generated on the fly (bays of a plant: floor, walls, a pipe rack, risers,
//! elbows; σ = 2 mm), written as binary PLY to a temporary directory, then the whole pipeline
//! runs on the file: read, tiling, LoD, filtering, normals, segmentation, RANSAC, ScanToGeometry,
//! merge, elbows, rules, IFC. Prints wall time and the peak resident memory (VmHWM, a running
//! high-water mark) after each stage, as a Markdown table.
//!
//! `cargo run --release -p bimscan-pipe-extractor --bin bench_pipes -- [--points N]... [--pipeline NAME] [-p k=v]`

use bimscan_maps::cloud::io::ply::{write_ply, PlyWriteOptions};
use bimscan_maps::cloud::PointCloud;
use bimscan_pipe_extractor::config::load_pipeline;
use bimscan_pipe_extractor::run::{peak_rss_mb, run, RunOptions};
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use rayon::prelude::*;

const BAY_POINTS: usize = 1_000_000;

/// Points of one 10 x 10 m bay with its origin at `o`.
fn bay(o: Vector3<f64>, n: usize, seed: u64) -> Vec<Point3<f32>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, 0.002).expect("finite");
    let radii = [0.03015, 0.05715, 0.08415, 0.04445, 0.10955, 0.0211];
    let mut pipes: Vec<(Point3<f64>, Vector3<f64>, f64, f64)> = Vec::new();
    let mut y = 2.0;
    for (k, r) in radii.iter().enumerate() {
        y += r + 0.08 + if k > 0 { radii[k - 1] } else { 0.0 };
        pipes.push((Point3::new(0.3, y, 3.0), Vector3::x(), 9.4, *r));
    }
    pipes.push((Point3::new(8.0, 8.0, 0.2), Vector3::z(), 3.5, 0.08415)); // riser
    pipes.push((Point3::new(1.0, 8.5, 0.6), Vector3::x(), 6.0, 0.05715)); // low run
    let mut pts = Vec::with_capacity(n);
    let floor_n = n * 45 / 100;
    let wall_n = n * 15 / 100;
    for _ in 0..floor_n {
        pts.push(Point3::new(
            rng.gen_range(0.0..10.0),
            rng.gen_range(0.0..10.0),
            noise.sample(&mut rng),
        ));
    }
    for _ in 0..wall_n {
        pts.push(Point3::new(
            rng.gen_range(0.0..10.0),
            0.1 + noise.sample(&mut rng),
            rng.gen_range(0.0..4.0),
        ));
    }
    let total_area: f64 = pipes.iter().map(|p| p.2 * p.3).sum();
    let pipe_n = n - floor_n - wall_n;
    for (s, d, len, r) in &pipes {
        let m = (pipe_n as f64 * len * r / total_area) as usize;
        let e1 = if d.z.abs() > 0.9 {
            Vector3::x()
        } else {
            d.cross(&Vector3::z()).normalize()
        };
        let e2 = d.cross(&e1);
        for _ in 0..m {
            // A scanner below and to the side sees about two thirds of the circumference.
            let th: f64 = rng.gen_range(-2.2..2.2f64) + std::f64::consts::PI;
            let t: f64 = rng.gen_range(0.0..*len);
            let radial = e1 * th.cos() + e2 * th.sin();
            pts.push(s + d * t + radial * (r + noise.sample(&mut rng)));
        }
    }
    pts.iter()
        .map(|p| Point3::new((p.x + o.x) as f32, (p.y + o.y) as f32, (p.z + o.z) as f32))
        .collect()
}

fn generate(n: usize) -> Vec<Point3<f32>> {
    let bays = n.div_ceil(BAY_POINTS);
    let side = (bays as f64).sqrt().ceil() as usize;
    (0..bays)
        .into_par_iter()
        .flat_map_iter(|b| {
            let m = if b + 1 == bays {
                n - (bays - 1) * BAY_POINTS
            } else {
                BAY_POINTS
            };
            bay(
                Vector3::new((b % side) as f64 * 10.5, (b / side) as f64 * 10.5, 0.0),
                m,
                b as u64,
            )
        })
        .collect()
}

fn main() -> anyhow::Result<()> {
    let mut args = std::env::args().skip(1);
    let (mut sizes, mut pipeline, mut overrides) =
        (Vec::new(), "plant_piping".to_string(), Vec::new());
    while let Some(a) = args.next() {
        let mut val = || {
            args.next()
                .ok_or_else(|| anyhow::anyhow!("{a} needs a value"))
        };
        match a.as_str() {
            "--points" => sizes.push(val()?.parse::<usize>()?),
            "--pipeline" => pipeline = val()?,
            "-p" => overrides.push(val()?),
            other => anyhow::bail!("unknown argument {other}"),
        }
    }
    if sizes.is_empty() {
        sizes = vec![1_000_000, 20_000_000, 89_000_000];
    }
    let (_, p) = load_pipeline(&pipeline, &overrides)?;
    for n in sizes {
        let dir = std::env::temp_dir().join(format!("bench_pipes_{}_{n}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        let ply = dir.join("bench.ply");
        {
            let cloud = PointCloud::from_points(generate(n));
            write_ply(&ply, &cloud, &PlyWriteOptions::default())?;
        }
        let t = std::time::Instant::now();
        let out = run(
            &p,
            &RunOptions {
                input: ply,
                out_dir: dir.join("out"),
                from: None,
                to: None,
                progress: false,
                report: false,
            },
        )?;
        let total = t.elapsed().as_secs_f64();
        println!(
            "\n### {n} points, pipeline {pipeline}: {total:.1} s end to end, peak RSS {:.0} MB",
            peak_rss_mb()
        );
        println!(
            "{} pipes, {} elbows; {} points after LoD\n",
            out.network.pipes.len(),
            out.network.elbows.len(),
            out.stats.after_lod
        );
        println!("| stage | seconds | peak RSS so far (MB) |\n|---|---|---|");
        for s in &out.timings {
            println!("| {} | {:.2} | {:.0} |", s.stage, s.seconds, s.peak_rss_mb);
        }
        std::fs::remove_dir_all(&dir)?;
    }
    Ok(())
}
