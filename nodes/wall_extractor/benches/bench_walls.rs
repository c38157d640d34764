//! End-to-end wall-inspection benchmark on a simulated room:
//! `cargo bench -p bimscan-wall-extractor --bench bench_walls -- [POINTS] [--room rect|lshape|diagonal] [--keep DIR]`.
//!
//! Simulates the room with POINTS returns (default 20 M), writes it as binary PLY (and a
//! binary PCD for the PCL/Open3D peers when `--keep DIR` is given: the files stay there, with
//! `lod.pcd`, the level-of-detail cloud the inspection segments, so the peers' normals and
//! region growing can run on exactly the same points),
//! then times reading it back, every inspection stage, writing the outputs and the as-built
//! IFC: wall time and process CPU time (user + system of all threads, getrusage) per stage.
//! Peak memory per stage comes from a thread sampling the resident set every 5 ms
//! (stages are sequential, so a stage's window is known from the timings). Prints one JSON
//! line per stage and the accuracy against the room's known answers. The `lod.pcd` export
//! (checked to be maps' `voxel_downsample` output) comes after the timed pipeline.

use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::{bail, Context};
use bimscan_core::resources::{current_rss_bytes as rss_bytes, Clock, StageTime};
use bimscan_maps::cloud::io::pcd::{write_pcd, PcdEncoding};
use bimscan_maps::cloud::io::ply::{write_ply, PlyWriteOptions};
use bimscan_maps::cloud::io::read_cloud;
use bimscan_maps::cloud::voxel::{voxel_downsample, VoxelParams};
use bimscan_maps::cloud::PointCloud;
use bimscan_sim::scenes::walls::scan::{scan, step_for_count};
use bimscan_sim::scenes::walls::{self, ifc::design_ifc, truth, ScanSpec};
use bimscan_wall_extractor::lod::voxel_lod;
use bimscan_wall_extractor::matching::DesignFace;
use bimscan_wall_extractor::nalgebra::Isometry3;
use bimscan_wall_extractor::{asbuilt_corrections, inspect, output, InspectParams};

struct Sampler {
    samples: Arc<Mutex<Vec<(Instant, u64)>>>,
    stop: Arc<AtomicBool>,
    handle: Option<std::thread::JoinHandle<()>>,
}

impl Sampler {
    fn start() -> Self {
        let samples = Arc::new(Mutex::new(Vec::new()));
        let stop = Arc::new(AtomicBool::new(false));
        let (s, st) = (samples.clone(), stop.clone());
        let handle = std::thread::spawn(move || {
            while !st.load(Ordering::Relaxed) {
                let r = rss_bytes();
                if let Ok(mut v) = s.lock() {
                    v.push((Instant::now(), r));
                }
                std::thread::sleep(Duration::from_millis(5));
            }
        });
        Self {
            samples,
            stop,
            handle: Some(handle),
        }
    }

    /// Largest resident set sampled in [a, b] (MB).
    fn peak_mb(&self, a: Instant, b: Instant) -> f64 {
        let v = self.samples.lock().map(|v| v.clone()).unwrap_or_default();
        v.iter()
            .filter(|(t, _)| *t >= a && *t <= b)
            .map(|(_, r)| *r)
            .max()
            .unwrap_or_else(rss_bytes) as f64
            / 1e6
    }
}

impl Drop for Sampler {
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
        if let Some(h) = self.handle.take() {
            let _ = h.join();
        }
    }
}

fn line(n: usize, stage: &str, t: StageTime, peak_mb: f64, out: &str) {
    println!(
        "{{\"tool\": \"bimscan\", \"n\": {n}, \"stage\": \"{stage}\", \"seconds\": {:.3}, \"cpu_seconds\": {:.3}, \"peak_rss_mb\": {peak_mb:.0}, \"out\": \"{out}\"}}",
        t.wall_s, t.cpu_s
    );
}

fn main() -> anyhow::Result<()> {
    let start = Instant::now();
    let mut points = 20_000_000usize;
    let mut room_name = "lshape".to_string();
    let mut keep: Option<PathBuf> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        match a.as_str() {
            "--room" => room_name = args.next().context("--room needs a value")?,
            "--keep" => keep = Some(args.next().context("--keep needs a directory")?.into()),
            // `cargo bench` passes `--bench` to every benchmark binary.
            "--bench" => {}
            s => {
                points = s
                    .parse()
                    .ok()
                    .filter(|&n| n >= 10_000)
                    .with_context(|| format!("POINTS '{s}' must be an integer >= 10000"))?
            }
        }
    }
    let (room, stations) = walls::named_room(&room_name)
        .with_context(|| format!("unknown room '{room_name}' (rect, lshape, diagonal)"))?;
    let tmp;
    let dir = match &keep {
        Some(d) => {
            std::fs::create_dir_all(d)?;
            d.clone()
        }
        None => {
            tmp = std::env::temp_dir().join(format!("bench_walls_{}", std::process::id()));
            std::fs::create_dir_all(&tmp)?;
            tmp.clone()
        }
    };
    let sampler = Sampler::start();
    eprintln!(
        "bench_walls: {} threads, room {room_name}, {points} points, files in {}",
        rayon::current_num_threads(),
        dir.display()
    );

    // Simulation and files (not part of the pipeline).
    let t = Instant::now();
    let design = design_ifc(&room).context("design IFC")?;
    let step = step_for_count(&room, &stations, points);
    let s = scan(&room, &ScanSpec::new(stations, step));
    let n = s.cloud.len();
    let visible: Vec<bool> = (0..room.wall_count())
        .map(|i| s.labels.iter().filter(|&&l| l == i as u32).count() > 20_000)
        .collect();
    let ply = dir.join("room.ply");
    write_ply(&ply, &s.cloud, &PlyWriteOptions::default())?;
    if keep.is_some() {
        write_pcd(&dir.join("room.pcd"), &s.cloud, PcdEncoding::Binary)?;
        std::fs::write(dir.join("design.ifc"), &design.text)?;
    }
    drop(s);
    eprintln!(
        "bench_walls: simulated and written in {:.1} s",
        t.elapsed().as_secs_f64()
    );

    // The pipeline, end to end from the file.
    let (model, _) = bimscan_bim::Model::from_bytes(design.text.as_bytes(), "design.ifc")
        .context("reading the design IFC back")?;
    let faces = DesignFace::from_model(&model, None);
    let t0 = Instant::now();
    let mut clock = Clock::start();
    let (cloud, _) = read_cloud(&ply).with_context(|| format!("reading {}", ply.display()))?;
    let t_read = Instant::now();
    let read = clock.lap();
    let params = InspectParams::default();
    let ins = inspect(&cloud, &faces, &Isometry3::identity(), &params)?;
    let t_ins = Instant::now();
    let mut clock = Clock::start();
    let out_dir = dir.join("out");
    let written = output::write_all(&out_dir, &ins, "bench", params.flatness.tolerance_mm)?;
    let corrections = asbuilt_corrections(&ins, &faces);
    let (asbuilt, _) = bimscan_bim::asbuilt::correct_walls(&design.text, &corrections)?;
    std::fs::write(out_dir.join("asbuilt.ifc"), asbuilt)?;
    let t_end = Instant::now();
    let write = clock.lap();

    line(n, "read_ply", read, sampler.peak_mb(t0, t_read), "");
    let tm = &ins.timings;
    let sg = &tm.segment;
    let mut a = t_read;
    let mut inspect_total = StageTime::default();
    for (stage, st, out) in [
        (
            "voxel_lod",
            sg.voxel,
            format!("{} LoD points", sg.lod_points),
        ),
        ("knn_table", sg.knn, format!("k={}", params.segment.k)),
        ("normals", sg.normals, String::new()),
        (
            "region_growing",
            sg.region_growing,
            format!("{} regions", sg.regions),
        ),
        ("refit_merge_classify", sg.classify, String::new()),
        ("assign_full_resolution", sg.assign, String::new()),
        ("refit_full_resolution", sg.refit, String::new()),
        (
            "flatness",
            tm.flatness,
            format!("{} walls", ins.walls.len()),
        ),
        ("match_dims_wireframe", tm.match_dims, String::new()),
    ] {
        let b = a + Duration::from_secs_f64(st.wall_s);
        line(n, stage, st, sampler.peak_mb(a, b), &out);
        inspect_total = inspect_total + st;
        a = b;
    }
    line(
        n,
        "write_outputs_asbuilt",
        write,
        sampler.peak_mb(t_ins, t_end),
        &format!("{} files", written.len() + 1),
    );
    line(
        n,
        "segmentation_lod",
        sg.knn + sg.normals + sg.region_growing,
        sampler.peak_mb(t_read, t_ins),
        "k-NN table + normals + region growing (what PCL's normals + region growing do)",
    );
    line(
        n,
        "total",
        read + inspect_total + write,
        sampler.peak_mb(t0, t_end),
        "read + inspect + write",
    );

    if keep.is_some() {
        // Not timed: the LoD the inspection segmented, for the peers; it is maps' voxel
        // downsampling (checked here on the benchmark cloud itself).
        let lod = voxel_lod(&cloud.points, params.segment.voxel)?;
        let maps = voxel_downsample(
            &cloud,
            &VoxelParams {
                size: Some(params.segment.voxel),
                point_count: None,
            },
        )?;
        if maps.cloud.points != lod.points {
            bail!("the inspection's LoD differs from maps' voxel_downsample");
        }
        let lod_cloud = PointCloud {
            points: lod.points,
            ..Default::default()
        };
        write_pcd(&dir.join("lod.pcd"), &lod_cloud, PcdEncoding::Binary)?;
        eprintln!(
            "bench_walls: lod.pcd written ({} points, identical to maps' voxel_downsample)",
            lod_cloud.len()
        );
    }

    // Accuracy on the same run.
    let mut worst = (0.0f64, 0.0f64, 0.0f64);
    let mut matched = 0;
    for w in &ins.walls {
        let Some(i) = design
            .wall_ids
            .iter()
            .position(|id| Some(id) == w.bim_id.as_ref())
        else {
            continue;
        };
        matched += 1;
        let dev = w.deviation_mm.unwrap_or(f64::NAN);
        worst.0 = worst
            .0
            .max((dev - truth::wall_offset(&room, i) * 1e3).abs());
        worst.1 = worst
            .1
            .max((w.dims.length_m - truth::wall_length(&room, i)).abs() * 1e3);
        if let Some(h) = w.dims.height_m {
            worst.2 = worst.2.max((h - truth::clear_height(&room)).abs() * 1e3);
        }
    }
    let visible_n = visible.iter().filter(|&&v| v).count();
    eprintln!(
        "bench_walls: {} walls, {matched} matched of {visible_n} visible; worst offset error {:.2} mm, length {:.2} mm, height {:.2} mm",
        ins.walls.len(),
        worst.0,
        worst.1,
        worst.2
    );
    if keep.is_none() {
        let _ = std::fs::remove_dir_all(&dir);
    }
    eprintln!(
        "bench_walls: whole process (with the simulation) {:.2} s wall, {:.2} CPU-s",
        start.elapsed().as_secs_f64(),
        bimscan_core::resources::process_cpu_s()
    );
    if matched != visible_n {
        bail!("{matched} walls matched, {visible_n} visible");
    }
    Ok(())
}
