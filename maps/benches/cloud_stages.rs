//! Cloud-stage benchmark: time and peak RSS per stage on synthetic scenes of N points.
//!
//! `cargo bench -p bimscan-maps --bench cloud_stages -- [N ...] [--write-dir DIR]`
//! (default N = 1000000 10000000). With `--write-dir`, each scene is also written there as
//! `scene_<N>.ply` and `scene_<N>.pcd` for the peer scripts in `maps/bench_peers/`, and the
//! stage outputs (`bimscan_sor_kept.u32`, `bimscan_normals.f32`, `bimscan_rg_labels.i32`,
//! `bimscan_knn16_every100.i32`) that `bench_peers/compare.py` checks against PCL and Open3D.
//! Prints one JSON line per stage: {"n", "stage", "seconds", "cpu_s", "peak_rss_mb", "out"}.
//! Like PCL's, every k-NN stage builds its own neighbour search inside its time: since
//! 2026-12-14 that is one `self_knn_table` (`knn_table_k16` alone is also reported, and
//! `kdtree_build`, the k-d tree the table falls back to). `shared_table_sor_normals_rg` is the
//! pipelines' way: one k=16 table for SOR, normals and region growing together.

use bimscan_core::resources::{peak_rss_mb, process_cpu_s, reset_peak_rss};
use bimscan_maps::cloud::filters::{statistical_outliers_from_table, StatisticalParams};
use bimscan_maps::cloud::io::pcd::{write_pcd, PcdEncoding};
use bimscan_maps::cloud::io::ply::{read_ply, write_ply, PlyWriteOptions};
use bimscan_maps::cloud::normals::{estimate_normals_from_table, NormalParams};
use bimscan_maps::cloud::region_growing::{region_growing_from_table, RegionGrowingParams};
use bimscan_maps::cloud::tiles::{tile_cloud, TileParams, TileSize};
use bimscan_maps::cloud::voxel::{voxel_downsample, VoxelParams};
use bimscan_maps::cloud::{self_knn_table, KnnIndex, PointCloud};
use nalgebra::Point3;
use rand::{Rng, SeedableRng};
use rand_distr::{Distribution, Normal};
use std::path::PathBuf;
use std::time::Instant;

/// A plant-room-like scene: floor, four walls, a ceiling, and a rack of horizontal pipes,
/// 2 mm Gaussian noise, sampled uniformly by area (so density is even), 2 % scattered outliers.
fn scene(n: usize, seed: u64) -> PointCloud {
    let mut r = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0f32, 0.002).unwrap();
    let (lx, ly, lz) = (20.0f32, 12.0f32, 4.0f32);
    let pipes: Vec<(f32, f32, f32)> = (0..12)
        .map(|i| (1.0 + i as f32 * 0.6, 3.0, 0.05 + 0.02 * (i % 5) as f32))
        .collect();
    let planes = [lx * ly, lx * ly, lx * lz, lx * lz, ly * lz, ly * lz];
    let pipe_area: f32 = pipes
        .iter()
        .map(|p| 2.0 * std::f32::consts::PI * p.2 * lx)
        .sum();
    let total: f32 = planes.iter().sum::<f32>() + pipe_area;
    let mut points = Vec::with_capacity(n);
    while points.len() < n {
        let e = noise.sample(&mut r);
        if r.gen::<f32>() < 0.02 {
            points.push(Point3::new(
                r.gen_range(0.0..lx),
                r.gen_range(0.0..ly),
                r.gen_range(0.0..lz),
            ));
            continue;
        }
        let mut pick = r.gen::<f32>() * total;
        let (u, v): (f32, f32) = (r.gen(), r.gen());
        let mut placed = None;
        for (k, a) in planes.iter().enumerate() {
            if pick < *a {
                placed = Some(match k {
                    0 => Point3::new(u * lx, v * ly, e),
                    1 => Point3::new(u * lx, v * ly, lz + e),
                    2 => Point3::new(u * lx, e, v * lz),
                    3 => Point3::new(u * lx, ly + e, v * lz),
                    4 => Point3::new(e, u * ly, v * lz),
                    _ => Point3::new(lx + e, u * ly, v * lz),
                });
                break;
            }
            pick -= a;
        }
        let p = placed.unwrap_or_else(|| {
            let (y, z, rad) = pipes[r.gen_range(0..pipes.len())];
            let a = v * std::f32::consts::TAU;
            Point3::new(
                u * lx,
                y + (rad + e) * a.cos(),
                z + 2.0 + (rad + e) * a.sin(),
            )
        });
        points.push(p);
    }
    PointCloud::from_points(points)
}

fn stage<T>(n: usize, name: &str, f: impl FnOnce() -> T, out: impl Fn(&T) -> String) -> T {
    reset_peak_rss();
    let t = Instant::now();
    let c = process_cpu_s();
    let v = f();
    let s = t.elapsed().as_secs_f64();
    println!(
        "{{\"n\": {n}, \"stage\": \"{name}\", \"seconds\": {s:.3}, \"cpu_s\": {:.2}, \"peak_rss_mb\": {:.0}, \"out\": \"{}\"}}",
        process_cpu_s() - c,
        peak_rss_mb(),
        out(&v)
    );
    v
}

/// Writes plain little-endian values for the comparison script.
fn dump<T: Copy>(dir: &std::path::Path, name: &str, values: &[T], bytes: impl Fn(T) -> [u8; 4]) {
    let mut buf = Vec::with_capacity(values.len() * 4);
    for v in values {
        buf.extend_from_slice(&bytes(*v));
    }
    std::fs::write(dir.join(format!("bimscan_{name}")), buf).expect("dump");
}

fn main() {
    let mut sizes = Vec::new();
    let mut write_dir: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--write-dir" => write_dir = args.next().map(PathBuf::from),
            "--bench" => {}
            s => {
                if let Ok(n) = s.replace('_', "").parse::<usize>() {
                    sizes.push(n);
                }
            }
        }
    }
    if sizes.is_empty() {
        sizes = vec![1_000_000, 10_000_000];
    }
    let tmp = std::env::temp_dir().join(format!("bimscan_bench_{}", std::process::id()));
    std::fs::create_dir_all(&tmp).expect("temp dir");
    println!("{{\"threads\": {}}}", rayon::current_num_threads());
    for n in sizes {
        let cloud = stage(
            n,
            "generate",
            || scene(n, 42),
            |c| format!("{} points", c.len()),
        );
        let dir = write_dir.clone().unwrap_or_else(|| tmp.clone());
        let ply = dir.join(format!("scene_{n}.ply"));
        stage(
            n,
            "write_ply",
            || write_ply(&ply, &cloud, &PlyWriteOptions::default()).expect("write"),
            |_| ply.display().to_string(),
        );
        if write_dir.is_some() {
            write_pcd(
                &dir.join(format!("scene_{n}.pcd")),
                &cloud,
                PcdEncoding::Binary,
            )
            .expect("pcd");
        }
        let (cloud, _) = stage(
            n,
            "read_ply",
            || read_ply(&ply).expect("read"),
            |c| format!("{} points", c.0.len()),
        );
        if write_dir.is_none() {
            let _ = std::fs::remove_file(&ply);
        }
        stage(
            n,
            "tiles_4m_overlap_0.2",
            || {
                tile_cloud(
                    &cloud.points,
                    &TileParams {
                        size: TileSize::Metres([4.0, 4.0, 4.0]),
                        overlap: 0.2,
                    },
                )
                .expect("tiles")
            },
            |t| format!("{} tiles", t.len()),
        );
        let vox = stage(
            n,
            "voxel_2cm",
            || {
                voxel_downsample(
                    &cloud,
                    &VoxelParams {
                        size: Some(0.02),
                        point_count: None,
                    },
                )
                .expect("voxel")
            },
            |v| format!("{} points", v.cloud.len()),
        );
        stage(
            n,
            "knn_table_k16_after_voxel_2cm",
            || self_knn_table(&vox.cloud.points, 16).expect("table"),
            |t| format!("{} rows", t.len()),
        );
        drop(vox);
        let index = stage(
            n,
            "kdtree_build",
            || KnnIndex::build(&cloud.points).expect("index"),
            |i| format!("{} points", i.len()),
        );
        drop(index);
        let table = stage(
            n,
            "knn_table_k16",
            || self_knn_table(&cloud.points, 16).expect("table"),
            |t| format!("{} rows", t.len()),
        );
        let sor_params = StatisticalParams {
            k: 16,
            std_mul: 1.0,
        };
        // SOR with k = 16 neighbours reads 17 columns (the point itself first), as PCL's.
        let sor = stage(
            n,
            "sor_k16",
            || {
                let t = self_knn_table(&cloud.points, 17).expect("table");
                statistical_outliers_from_table(&t, &sor_params).expect("sor")
            },
            |m| format!("{} removed", m.removed),
        );
        let normal_params = NormalParams {
            k: 16,
            ..Default::default()
        };
        let normals = stage(
            n,
            "normals_k16",
            || {
                let t = self_knn_table(&cloud.points, 16).expect("table");
                estimate_normals_from_table(&cloud.points, &t, &normal_params).expect("normals")
            },
            |m| format!("{} valid", m.valid_count()),
        );
        if let Some(dir) = &write_dir {
            // Not timed: the outputs the comparison script checks.
            let kept: Vec<u32> = (0..n as u32).filter(|&i| sor.keep[i as usize]).collect();
            dump(dir, "sor_kept.u32", &kept, u32::to_le_bytes);
            let nc: Vec<f32> = normals
                .normals
                .iter()
                .zip(&normals.curvature)
                .flat_map(|(m, c)| [m.x, m.y, m.z, *c])
                .collect();
            dump(dir, "normals.f32", &nc, f32::to_le_bytes);
            let knn: Vec<u32> = (0..n)
                .step_by(100)
                .flat_map(|i| table.row(i).iter().copied())
                .collect();
            dump(dir, "knn16_every100.i32", &knn, u32::to_le_bytes);
        }
        drop((sor, table));
        let rg_params = RegionGrowingParams {
            k: 16,
            theta_th_deg: 3.0,
            curvature_th: 1.0,
            min_size: 50,
            ..Default::default()
        };
        let seg = stage(
            n,
            "region_growing_k16",
            || {
                let t = self_knn_table(&cloud.points, 16).expect("table");
                region_growing_from_table(&cloud.points, &normals, &t, &rg_params).expect("rg")
            },
            |s| format!("{} segments", s.segments.len()),
        );
        if let Some(dir) = &write_dir {
            dump(dir, "rg_labels.i32", &seg.labels, i32::to_le_bytes);
        }
        drop(seg);
        stage(
            n,
            "shared_table_sor_normals_rg",
            || {
                let mut c = cloud.clone();
                let t = self_knn_table(&c.points, 17).expect("table");
                let m = statistical_outliers_from_table(&t, &sor_params).expect("sor");
                c.retain_mask(&m.keep).expect("mask");
                let t = t.retain(&m.keep).expect("retain");
                let nr =
                    estimate_normals_from_table(&c.points, &t, &normal_params).expect("normals");
                region_growing_from_table(&c.points, &nr, &t, &rg_params).expect("rg")
            },
            |s| format!("{} segments", s.segments.len()),
        );
    }
    let _ = std::fs::remove_dir_all(&tmp);
}
