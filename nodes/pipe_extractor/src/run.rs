//! Running a pipeline: chains the components, starting and stopping at any of them, reusing
//! intermediate files, and writes `segments.ply`, `geometry.json`, `pipes.json`, `bim.json`,
//! `pipes.ifc`, `timings.json` and `report.html` into the output directory.

use crate::config::{resolve, Component, Pipeline};
use crate::elbows::find_elbows;
use crate::error::{PipeError, Result};
use crate::merge::merge_pipes;
use crate::model::{Pipe, PipeNetwork};
use crate::stages::{check_stages, process_tile, TileResult, TileStages, TileStats};
use crate::to_bim::{apply_rules, network_ifc};
use bimscan_bim::rules::{Catalogue, RuleSet};
use bimscan_core::resources::peak_rss_mb;
use bimscan_maps::cloud::io::ply::{read_ply_with, write_ply, PlyWriteOptions};
use bimscan_maps::cloud::io::read_cloud;
use bimscan_maps::cloud::tiles::tile_cloud;
use bimscan_maps::cloud::voxel::voxel_downsample;
use bimscan_maps::cloud::PointCloud;
use nalgebra::{Point3, Vector3};
use serde::Serialize;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// How to run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// Input: a cloud (or `segments.ply` when starting at scan_to_geometry, or
    /// `geometry.json` when starting at merge_geometry / elbows / geometry_to_bim).
    pub input: PathBuf,
    /// Output directory (created).
    pub out_dir: PathBuf,
    /// First component to run (None: the beginning).
    pub from: Option<Component>,
    /// Last component to run (None: the end).
    pub to: Option<Component>,
    /// Show progress bars on stderr.
    pub progress: bool,
    /// Write report.html with pictures.
    pub report: bool,
}

/// Wall time of one component.
#[derive(Debug, Clone, Serialize)]
pub struct StageTiming {
    /// Component name.
    pub stage: String,
    /// Seconds.
    pub seconds: f64,
    /// Peak resident memory of the process so far (VmHWM, MB; NaN where /proc is absent).
    pub peak_rss_mb: f64,
}

/// What a run produced.
#[derive(Debug, Clone, Default)]
pub struct RunOutput {
    /// The pipes and elbows (with BIM types when GeometryToBIM ran).
    pub network: PipeNetwork,
    /// Stage timings.
    pub timings: Vec<StageTiming>,
    /// Files written.
    pub files: Vec<PathBuf>,
    /// Counters summed over tiles.
    pub stats: TileStats,
    /// Points read.
    pub points_read: usize,
    /// Points with NaN / inf coordinates dropped on input.
    pub non_finite_dropped: usize,
    /// Path of the IFC file when written.
    pub ifc: Option<PathBuf>,
}

struct Timer {
    timings: Vec<StageTiming>,
    t: Instant,
}

impl Timer {
    fn lap(&mut self, stage: &str) {
        let now = Instant::now();
        self.timings.push(StageTiming {
            stage: stage.into(),
            seconds: (now - self.t).as_secs_f64(),
            peak_rss_mb: peak_rss_mb(),
        });
        self.t = now;
    }
}

fn runs(c: Component, opts: &RunOptions) -> bool {
    opts.from.is_none_or(|f| c >= f) && opts.to.is_none_or(|t| c <= t)
}

fn write_json<T: Serialize>(path: &Path, v: &T) -> Result<()> {
    let text = serde_json::to_string_pretty(v).map_err(|e| PipeError::BadFile {
        path: path.into(),
        why: e.to_string(),
    })?;
    std::fs::write(path, text).map_err(|e| PipeError::io(path, e))
}

fn cloud_err(e: impl std::fmt::Display) -> PipeError {
    PipeError::Cloud(e.to_string())
}

/// Loads the catalogue the geometry parameters name (None for "").
pub fn load_catalogue(name: &str) -> Result<Option<Catalogue>> {
    if name.is_empty() {
        return Ok(None);
    }
    let path = resolve(name, "bim/rules", "catalogue_")?;
    let text = std::fs::read_to_string(&path).map_err(|e| PipeError::io(&path, e))?;
    let c: Catalogue = serde_yaml::from_str(&text)
        .map_err(|e| PipeError::Rules(format!("{}: {e}", path.display())))?;
    c.validate()
        .map_err(|e| PipeError::Rules(format!("{}: {e}", path.display())))?;
    Ok(Some(c))
}

/// Loads a rule set by name (`bim/rules/pipes_<name>.yaml`) or path.
pub fn load_rules(name: &str) -> Result<RuleSet> {
    let path = resolve(name, "bim/rules", "pipes_")?;
    let text = std::fs::read_to_string(&path).map_err(|e| PipeError::io(&path, e))?;
    let r: RuleSet = if path.extension().is_some_and(|e| e == "json") {
        serde_json::from_str(&text)
            .map_err(|e| PipeError::Rules(format!("{}: {e}", path.display())))?
    } else {
        serde_yaml::from_str(&text)
            .map_err(|e| PipeError::Rules(format!("{}: {e}", path.display())))?
    };
    r.validate()
        .map_err(|e| PipeError::Rules(format!("{}: {e}", path.display())))?;
    Ok(r)
}

fn bar(len: u64, msg: &str, show: bool) -> indicatif::ProgressBar {
    if !show {
        return indicatif::ProgressBar::hidden();
    }
    let b = indicatif::ProgressBar::new(len);
    b.set_style(
        indicatif::ProgressStyle::with_template(
            "{msg:>14} [{bar:40}] {pos}/{len} tiles {elapsed_precise}",
        )
        .expect("valid template")
        .progress_chars("=> "),
    );
    b.set_message(msg.to_string());
    b
}

/// Runs `p` as `opts` says.
pub fn run(p: &Pipeline, opts: &RunOptions) -> Result<RunOutput> {
    std::fs::create_dir_all(&opts.out_dir).map_err(|e| PipeError::io(&opts.out_dir, e))?;
    if let (Some(f), Some(t)) = (opts.from, opts.to) {
        if f > t {
            return Err(PipeError::param(
                "from",
                f.name(),
                &format!("comes after to = {}", t.name()),
            ));
        }
    }
    let mut stages = TileStages {
        lod: if runs(Component::Lod, opts) {
            p.lod
        } else {
            None
        },
        filtering: if runs(Component::Filtering, opts) {
            p.filtering.clone()
        } else {
            None
        },
        normals: Some(p.normals),
        segmentation: Some(p.segmentation.clone()),
        stop_after: opts.to.filter(|t| *t < Component::Segmentation),
        ransac: p.cylinders.clone(),
        geometry: p.geometry.clone(),
    };
    check_stages(&stages)?;
    if let Some(m) = &p.merge {
        for (n, v) in [
            ("angle_deg", m.angle_deg),
            ("distance_rel", m.distance_rel),
            ("min_distance", m.min_distance),
            ("max_gap", m.max_gap),
            ("radius_rel", m.radius_rel),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return Err(PipeError::param(
                    &format!("merge_geometry.{n}"),
                    v,
                    "must be a non-negative number",
                ));
            }
        }
    }
    let catalogue = load_catalogue(&p.geometry.catalogue)?;
    let rules = if runs(Component::GeometryToBim, opts) {
        Some(load_rules(&p.bim.rules)?)
    } else {
        None
    };
    let mut timer = Timer {
        timings: Vec::new(),
        t: Instant::now(),
    };
    let mut out = RunOutput::default();
    let from = opts.from.unwrap_or(Component::ProjectSetup);
    let mut leftovers: Vec<Point3<f64>> = Vec::new();
    let mut report_cloud: Vec<Point3<f32>> = Vec::new();
    let mut pipes: Vec<Pipe>;
    let mut net: PipeNetwork;
    if from <= Component::ScanToGeometry {
        // ---- cloud side ----
        let (mut cloud, given_normals, given_segments) =
            if from == Component::ScanToGeometry || from == Component::Cylinders {
                let (c, report, cols) = read_ply_with(&opts.input, &["nx", "ny", "nz", "segment"])
                    .map_err(cloud_err)?;
                out.non_finite_dropped = report.non_finite_dropped;
                let n: Vec<Vector3<f32>> = (0..c.len())
                    .map(|i| Vector3::new(cols[0][i] as f32, cols[1][i] as f32, cols[2][i] as f32))
                    .collect();
                let s: Vec<i32> = cols[3].iter().map(|v| *v as i32).collect();
                (c, Some(n), Some(s))
            } else {
                let (c, report) = read_cloud(&opts.input).map_err(cloud_err)?;
                out.non_finite_dropped = report.non_finite_dropped;
                (c, None, None)
            };
        if p.project.units == "millimetre" {
            cloud
                .points
                .iter_mut()
                .for_each(|q| *q = Point3::from(q.coords * 0.001));
        }
        out.points_read = cloud.len();
        if cloud.is_empty() {
            return Err(PipeError::Empty(format!(
                "{} holds no finite points",
                opts.input.display()
            )));
        }
        timer.lap("input");
        if opts.to.is_some_and(|t| t < Component::Tiling) {
            return finish_early(out, timer, opts);
        }
        let tiling = p
            .tiling
            .as_ref()
            .filter(|_| runs(Component::Tiling, opts) && given_normals.is_none());
        // A LoD by voxel size is done once on the whole cloud before tiling: its lattice is
        // global, so every tile's core gets the same voxels as a LoD per tile would give (only
        // voxels cut by a tile's outer margin differ, and those points are not the tile's), the
        // overlap is not downsampled twice, and tiling sorts the smaller cloud. A LoD by point
        // count stays per tile (its voxel size depends on the tile's points).
        let mut global_lod = None;
        if let (Some(_), Some(l)) = (tiling, stages.lod) {
            if l.size.is_some() && l.point_count.is_none() {
                // Too large an extent for one lattice (over 2^21 voxels per axis): per tile.
                if let Ok(v) = voxel_downsample(&cloud, &l) {
                    cloud = v.cloud;
                    global_lod = Some(cloud.len());
                    stages.lod = None;
                    timer.lap("lod (whole cloud, before tiling)");
                }
            }
        }
        let tiles = match tiling {
            Some(tp) => tile_cloud(&cloud.points, tp).map_err(cloud_err)?,
            _ => Vec::new(),
        };
        timer.lap("tiling");
        let started = Instant::now();
        let results: Vec<(TileResult, Vec<bool>)> = if tiles.is_empty() {
            let b = bar(1, "tile stages", opts.progress);
            let n = cloud.len();
            let r = process_tile(
                cloud,
                given_normals,
                given_segments,
                &stages,
                catalogue.as_ref(),
                0,
            )?;
            b.finish_and_clear();
            let owned = vec![true; r.points.len()];
            let _ = n;
            vec![(r, owned)]
        } else {
            use rayon::prelude::*;
            let b = bar(tiles.len() as u64, "tile stages", opts.progress);
            let res: Result<Vec<(TileResult, Vec<bool>)>> = tiles
                .par_iter()
                .enumerate()
                .map(|(ti, tile)| {
                    let sub = cloud.select(&tile.indices);
                    let r =
                        process_tile(sub, None, None, &stages, catalogue.as_ref(), ti as u64 + 1)?;
                    let owned = r.points.iter().map(|q| tile.owns(q)).collect();
                    b.inc(1);
                    Ok((r, owned))
                })
                .collect();
            b.finish_and_clear();
            drop(cloud);
            res?
        };
        let per_tile = started.elapsed().as_secs_f64();
        timer.t = Instant::now();
        timer.timings.push(StageTiming {
            stage: "lod+filtering+normals+segmentation+cylinders+scan_to_geometry (per tile)"
                .into(),
            seconds: per_tile,
            peak_rss_mb: peak_rss_mb(),
        });
        if let Some(t) = stages.stop_after {
            // Stopped before segmentation: write the processed cloud (owned points only).
            let mut c = PointCloud::default();
            let mut nr = Vec::new();
            for (r, owned) in &results {
                for (k, q) in r.points.iter().enumerate() {
                    if owned[k] {
                        c.points.push(*q);
                        nr.push(r.normals[k]);
                    }
                }
            }
            let path = opts.out_dir.join(format!("{}.ply", t.name()));
            let with_normals = t == Component::Normals;
            write_ply(
                &path,
                &c,
                &PlyWriteOptions {
                    normals: with_normals.then_some(nr.as_slice()),
                    ..Default::default()
                },
            )
            .map_err(cloud_err)?;
            out.files.push(path);
            return finish_early(out, timer, opts);
        }
        // Gather: pipes, leftovers, and the segmented cloud (owned points only).
        pipes = Vec::new();
        let mut seg_cloud = PointCloud::default();
        let mut seg_normals = Vec::new();
        let mut seg_ids = Vec::new();
        for (r, owned) in &results {
            let base = pipes.len() as i32;
            add_stats(&mut out.stats, &r.stats);
            for (k, q) in r.points.iter().enumerate() {
                if owned[k] {
                    seg_cloud.points.push(*q);
                    seg_normals.push(r.normals[k]);
                    seg_ids.push(if r.cylinder[k] >= 0 {
                        base + r.cylinder[k]
                    } else {
                        -1
                    });
                }
            }
            for pp in &r.pipes {
                pipes.push(pp.clone().unwrap_or(Pipe {
                    id: u32::MAX,
                    start: [0.0; 3],
                    end: [0.0; 3],
                    radius: 0.0,
                    nominal: None,
                    inliers: 0,
                    rms_mm: 0.0,
                    bim_type: None,
                }));
            }
            leftovers.extend(r.leftovers.iter().copied());
        }
        if let Some(n) = global_lod {
            out.stats.after_lod = n;
        }
        // Ids = segment ids in segments.ply; dropped fits keep their slot then go.
        for (k, pp) in pipes.iter_mut().enumerate() {
            if pp.id != u32::MAX {
                pp.id = k as u32;
            }
        }
        pipes.retain(|pp| pp.id != u32::MAX);
        let seg_path = opts.out_dir.join("segments.ply");
        let normals_ok = seg_normals
            .iter()
            .map(|v: &Vector3<f32>| {
                if v.iter().all(|c| c.is_finite()) {
                    *v
                } else {
                    Vector3::zeros()
                }
            })
            .collect::<Vec<_>>();
        write_ply(
            &seg_path,
            &seg_cloud,
            &PlyWriteOptions {
                normals: Some(&normals_ok),
                segment: Some(&seg_ids),
                ..Default::default()
            },
        )
        .map_err(cloud_err)?;
        out.files.push(seg_path);
        timer.lap("write segments.ply");
        net = PipeNetwork {
            frame: p.project.frame.clone(),
            pipes: pipes.clone(),
            elbows: Vec::new(),
        };
        if opts.report {
            // Keep a thinned copy of the cloud for the report pictures.
            let step = (seg_cloud.len() / 400_000).max(1);
            report_cloud = seg_cloud.points.iter().step_by(step).copied().collect();
        }
        if opts.to.is_some_and(|t| t <= Component::ScanToGeometry) {
            let g = opts.out_dir.join("geometry.json");
            write_json(&g, &net)?;
            out.files.push(g);
            out.network = net;
            return finish_early(out, timer, opts);
        }
    } else {
        let text =
            std::fs::read_to_string(&opts.input).map_err(|e| PipeError::io(&opts.input, e))?;
        net = serde_json::from_str(&text).map_err(|e| PipeError::BadFile {
            path: opts.input.clone(),
            why: format!("not a geometry JSON ({{frame, pipes, elbows}}): {e}"),
        })?;
        for pp in &net.pipes {
            if !(pp.radius.is_finite() && pp.radius > 0.0)
                || pp.start.iter().chain(&pp.end).any(|c| !c.is_finite())
            {
                return Err(PipeError::BadFile {
                    path: opts.input.clone(),
                    why: format!("pipe {} has a non-finite or non-positive geometry", pp.id),
                });
            }
        }
        timer.lap("input");
    }
    if runs(Component::MergeGeometry, opts) {
        if let Some(m) = &p.merge {
            net.pipes = merge_pipes(std::mem::take(&mut net.pipes), m);
        }
        timer.lap("merge_geometry");
    }
    if runs(Component::Elbows, opts) {
        if let Some(e) = &p.elbows {
            net.elbows = find_elbows(&net.pipes, &leftovers, e);
        }
        timer.lap("elbows");
    }
    let g = opts.out_dir.join("geometry.json");
    write_json(&g, &net)?;
    out.files.push(g);
    if let Some(rules) = rules
        .as_ref()
        .filter(|_| runs(Component::GeometryToBim, opts))
    {
        let objects = apply_rules(&mut net, rules);
        let info = bimscan_bim::step::ProjectInfo {
            name: p.project.name.clone(),
            description: p.project.description.clone(),
            creation_time: std::time::SystemTime::now()
                .duration_since(std::time::UNIX_EPOCH)
                .map(|d| d.as_secs() as i64)
                .unwrap_or(0),
            ..Default::default()
        };
        let ifc = network_ifc(
            &net,
            &objects,
            catalogue.as_ref(),
            info,
            "pipes.ifc",
            &p.bim,
        )?;
        let ifc_path = opts.out_dir.join("pipes.ifc");
        std::fs::write(&ifc_path, ifc).map_err(|e| PipeError::io(&ifc_path, e))?;
        let bim_path = opts.out_dir.join("bim.json");
        write_json(&bim_path, &objects)?;
        let pj = opts.out_dir.join("pipes.json");
        write_json(&pj, &net)?;
        out.files.extend([ifc_path.clone(), bim_path, pj]);
        out.ifc = Some(ifc_path);
        timer.lap("geometry_to_bim");
    }
    out.network = net;
    if opts.report {
        let files =
            crate::report::write_report(&opts.out_dir, p, &out, &report_cloud, &timer.timings)?;
        out.files.extend(files);
        timer.lap("report");
    }
    finish_early(out, timer, opts)
}

fn add_stats(a: &mut TileStats, b: &TileStats) {
    a.input += b.input;
    a.after_lod += b.after_lod;
    a.filtered += b.filtered;
    a.segments += b.segments;
    a.curved_segments += b.curved_segments;
    a.cylinders += b.cylinders;
    a.lod_s += b.lod_s;
    a.filtering_s += b.filtering_s;
    a.normals_s += b.normals_s;
    a.segmentation_s += b.segmentation_s;
    a.cylinders_s += b.cylinders_s;
}

fn finish_early(mut out: RunOutput, timer: Timer, opts: &RunOptions) -> Result<RunOutput> {
    out.timings = timer.timings;
    let t = opts.out_dir.join("timings.json");
    write_json(&t, &out.timings)?;
    out.files.push(t);
    Ok(out)
}
