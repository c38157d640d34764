//! End-to-end benchmark on generated plant clouds of 1 M, 20 M and 89 M points (or `--points N`):
//! the cloud is generated on the fly (bays of a plant: floor, walls, a pipe rack, risers,
//! elbows; σ = 2 mm), written as binary PLY to a temporary directory, then the whole pipeline
//! runs on the file: read, tiling, LoD, filtering, normals, segmentation, RANSAC, ScanToGeometry,
//! merge, elbows, rules, IFC. Prints wall time and the peak resident memory (VmHWM, a running
//! high-water mark) after each stage, as a Markdown table.
//!
//! `cargo bench -p bimscan-pipe-extractor --bench bench_pipes -- [--points N]... [--pipeline NAME] [-p k=v]`
//!
//! With `--input FILE [--out DIR]` it runs on that cloud instead (a real scan) and keeps the
//! outputs (pipes.json, pipes.ifc, report.html, ...) in DIR.

use bimscan_core::resources::{
    load_average, peak_rss_mb, process_cpu_user_system_s as cpu_seconds,
};
use bimscan_maps::cloud::io::ply::{write_ply, PlyWriteOptions};
use bimscan_maps::cloud::PointCloud;
use bimscan_pipe_extractor::config::load_pipeline;
use bimscan_pipe_extractor::run::{run, RunOptions};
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
    let (mut sizes, mut pipeline, mut overrides) =
        (Vec::new(), "plant_piping".to_string(), Vec::new());
    let (mut input, mut keep): (Option<std::path::PathBuf>, Option<std::path::PathBuf>) =
        (None, None);
    bimscan_pipe_extractor::cli::for_each_flag(|flag, val| {
        match flag {
            "--points" => sizes.push(val()?.parse::<usize>()?),
            "--pipeline" => pipeline = val()?,
            "-p" => overrides.push(val()?),
            "--input" => input = Some(val()?.into()),
            "--out" => keep = Some(val()?.into()),
            // `cargo bench` passes `--bench` to every benchmark binary.
            "--bench" => {}
            _ => return Ok(false),
        }
        Ok(true)
    })?;
    if sizes.is_empty() {
        sizes = vec![1_000_000, 20_000_000, 89_000_000];
    }
    let (_, p) = load_pipeline(&pipeline, &overrides)?;
    if let Some(input) = input {
        let out_dir = keep.unwrap_or_else(|| std::env::temp_dir().join("bench_pipes_input"));
        let cpu = cpu_seconds();
        let t = std::time::Instant::now();
        let out = run(
            &p,
            &RunOptions {
                input: input.clone(),
                out_dir: out_dir.clone(),
                from: None,
                to: None,
                progress: false,
                report: true,
            },
        )?;
        println!(
            "\n### {}: {} points, pipeline {pipeline}: {:.2} s end to end, peak RSS {:.0} MB, {}",
            input.display(),
            out.points_read,
            t.elapsed().as_secs_f64(),
            peak_rss_mb(),
            cpu_since(cpu)
        );
        print_run(&out);
        for pp in &out.network.pipes {
            println!(
                "pipe {}: r {:.1} mm ({}), length {:.2} m, {} inliers, rms {:.1} mm, {:?} -> {:?}",
                pp.id,
                pp.radius * 1e3,
                pp.nominal.as_deref().unwrap_or("-"),
                pp.length(),
                pp.inliers,
                pp.rms_mm,
                pp.start.map(|v| (v * 1e3).round() / 1e3),
                pp.end.map(|v| (v * 1e3).round() / 1e3)
            );
        }
        for e in &out.network.elbows {
            println!(
                "elbow {}: pipes {:?}, {:.1} deg, corner {:?}",
                e.id,
                e.pipes,
                e.angle_deg,
                e.corner.map(|v| (v * 1e3).round() / 1e3)
            );
        }
        println!("outputs in {}", out_dir.display());
        return Ok(());
    }
    for n in sizes {
        let dir = std::env::temp_dir().join(format!("bench_pipes_{}_{n}", std::process::id()));
        std::fs::create_dir_all(&dir)?;
        let ply = dir.join("bench.ply");
        {
            let cloud = PointCloud::from_points(generate(n));
            write_ply(&ply, &cloud, &PlyWriteOptions::default())?;
        }
        let cpu = cpu_seconds();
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
            "\n### {n} points, pipeline {pipeline}: {total:.1} s end to end, peak RSS {:.0} MB, {}",
            peak_rss_mb(),
            cpu_since(cpu)
        );
        print_run(&out);
        std::fs::remove_dir_all(&dir)?;
    }
    Ok(())
}

/// CPU time spent since `before` (from [`cpu_seconds`]) and the load average now.
fn cpu_since(before: (f64, f64)) -> String {
    let now = cpu_seconds();
    format!(
        "CPU user {:.1} s + sys {:.1} s during the run, load average {}",
        now.0 - before.0,
        now.1 - before.1,
        load_average()
    )
}

fn print_run(out: &bimscan_pipe_extractor::run::RunOutput) {
    println!(
        "{} pipes, {} elbows; {} points read, {} after LoD\n",
        out.network.pipes.len(),
        out.network.elbows.len(),
        out.points_read,
        out.stats.after_lod
    );
    println!("| stage | seconds | peak RSS so far (MB) |\n|---|---|---|");
    for s in &out.timings {
        println!("| {} | {:.2} | {:.0} |", s.stage, s.seconds, s.peak_rss_mb);
    }
    let st = &out.stats;
    println!(
        "\nInside the per-tile stage (seconds summed over tiles, which run in parallel): \
         LoD {:.2}, filtering {:.2}, k-NN + normals {:.2}, region growing {:.2}, \
         RANSAC + ScanToGeometry {:.2}; {} segments, {} sent to RANSAC, {} cylinders.",
        st.lod_s,
        st.filtering_s,
        st.normals_s,
        st.segmentation_s,
        st.cylinders_s,
        st.segments,
        st.curved_segments,
        st.cylinders
    );
}
