//! Cylinder fitting side by side with PCL's `SACMODEL_CYLINDER` on the same points and normals:
//! one DN100 pipe (r = 57.15 mm, 2 m, two thirds of the circumference seen, σ = 2 mm) plus
//! floor points as outliers, normals by bimscan-maps (k = 16). Writes `DIR/cyl_N.pcd`
//! (x y z normal_x normal_y normal_z, ascii) for `bench_peers/pcl_cylinder.cpp`, fits with this
//! crate's RANSAC and prints one JSON line per size.
//!
//! `cargo bench -p bimscan-pipe-extractor --bench bench_cylinder -- --write-dir DIR [--points N]...`

use bimscan_maps::cloud::normals::{estimate_normals, NormalParams};
use bimscan_maps::cloud::KnnIndex;
use bimscan_pipe_extractor::cylinder::{fit_cylinder, RansacParams};
use nalgebra::{Point3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use std::io::Write as _;

const RADIUS: f64 = 0.05715;

fn scene(n: usize, seed: u64) -> Vec<Point3<f32>> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let noise = Normal::new(0.0, 0.002).expect("finite");
    let pipe_n = n * 7 / 10;
    let mut pts = Vec::with_capacity(n);
    for _ in 0..pipe_n {
        let th: f64 = rng.gen_range(-2.1..2.1f64) - std::f64::consts::FRAC_PI_2;
        let x: f64 = rng.gen_range(0.0..2.0);
        let r = RADIUS + noise.sample(&mut rng);
        pts.push(Point3::new(
            x as f32,
            (r * th.cos()) as f32,
            (0.3 + r * th.sin()) as f32,
        ));
    }
    for _ in pipe_n..n {
        pts.push(Point3::new(
            rng.gen_range(-0.2..2.2f32),
            rng.gen_range(-0.6..0.6f32),
            noise.sample(&mut rng) as f32,
        ));
    }
    pts
}

fn main() -> anyhow::Result<()> {
    let (mut sizes, mut dir) = (Vec::new(), std::env::temp_dir());
    bimscan_pipe_extractor::cli::for_each_flag(|flag, val| {
        match flag {
            "--points" => sizes.push(val()?.parse::<usize>()?),
            "--write-dir" => dir = val()?.into(),
            // `cargo bench` passes `--bench` to every benchmark binary.
            "--bench" => {}
            _ => return Ok(false),
        }
        Ok(true)
    })?;
    if sizes.is_empty() {
        sizes = vec![20_000, 200_000];
    }
    for n in sizes {
        let pts = scene(n, 3);
        let index = KnnIndex::build(&pts)?;
        let nr = estimate_normals(&pts, &index, &NormalParams::default())?;
        let path = dir.join(format!("cyl_{n}.pcd"));
        let mut f = std::io::BufWriter::new(std::fs::File::create(&path)?);
        let valid: Vec<usize> = (0..pts.len())
            .filter(|&i| nr.normals[i].iter().all(|c| c.is_finite()))
            .collect();
        write!(
            f,
            "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z normal_x normal_y normal_z\nSIZE 4 4 4 4 4 4\n\
             TYPE F F F F F F\nCOUNT 1 1 1 1 1 1\nWIDTH {0}\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\n\
             POINTS {0}\nDATA ascii\n",
            valid.len()
        )?;
        for &i in &valid {
            let (p, q) = (pts[i], nr.normals[i]);
            writeln!(f, "{} {} {} {} {} {}", p.x, p.y, p.z, q.x, q.y, q.z)?;
        }
        f.flush()?;
        let p64: Vec<Point3<f64>> = valid.iter().map(|&i| pts[i].cast::<f64>()).collect();
        let n64: Vec<Vector3<f64>> = valid.iter().map(|&i| nr.normals[i].cast::<f64>()).collect();
        let params = RansacParams::default();
        let t = std::time::Instant::now();
        let fit = fit_cylinder(&p64, &n64, &params, &mut ChaCha8Rng::seed_from_u64(1));
        let secs = t.elapsed().as_secs_f64();
        let (r, inl, axis_err) = fit.as_ref().map_or((f64::NAN, 0, f64::NAN), |f| {
            (
                f.cylinder.radius,
                f.inliers.len(),
                f.cylinder.axis.x.abs().clamp(0.0, 1.0).acos().to_degrees(),
            )
        });
        println!(
            "{{\"tool\": \"bimscan\", \"n\": {}, \"stage\": \"cylinder\", \"seconds\": {secs:.4}, \
             \"radius_mm\": {:.2}, \"radius_err_mm\": {:.2}, \"axis_err_deg\": {axis_err:.2}, \
             \"inliers\": {inl}, \"pcd\": \"{}\"}}",
            valid.len(),
            r * 1e3,
            (r - RADIUS) * 1e3,
            path.display()
        );
    }
    Ok(())
}
