//! Files of an inspection: `walls.json` (the exact interface layout), `wireframe.obj`,
//! per-wall deviation heat maps, a wireframe drawing and `report.html`.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use image::{Rgb, RgbImage};
use serde::{Deserialize, Serialize};

use crate::flatness::SurfaceGrid;
use crate::geometry::Wireframe;
use crate::Inspection;

/// `{"normal": [x,y,z], "d": d}`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PlaneJson {
    /// Unit normal into the room.
    pub normal: [f64; 3],
    /// Offset in n·x + d = 0.
    pub d: f64,
}

/// One wall of `walls.json` (field order is the interface).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallJson {
    /// GlobalId of the matched BIM wall, or null.
    pub bim_id: Option<String>,
    /// Plane in the cloud frame.
    pub plane: PlaneJson,
    /// Worst 2 m straightedge deviation (mm); null when no patch reached 75 % coverage.
    pub flatness_mm: Option<f64>,
    /// Worst patch peak-to-valley (mm).
    pub flatness_ptv_mm: Option<f64>,
    /// Floor-level length between neighbour intersections (m).
    pub length_m: f64,
    /// Floor to ceiling at mid length (m); null without floor or ceiling.
    pub height_m: Option<f64>,
    /// Offset from the design face, positive into the room (mm); null when unmatched.
    pub deviation_mm: Option<f64>,
    /// Lean, positive = top into the room (mm/m).
    pub tilt_mm_per_m: f64,
    /// Points on the wall.
    pub points: usize,
    /// Flatness measured and within tolerance (false also when no patch was measurable).
    pub pass: bool,
}

/// The whole `walls.json`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallsJson {
    /// Inspected walls.
    pub walls: Vec<WallJson>,
    /// Room wireframe (`{"vertices": [[x,y,z], ...], "edges": [[i,j], ...]}`, vertices
    /// rounded to 10 µm).
    pub wireframe: Wireframe,
}

fn round(x: f64, digits: i32) -> f64 {
    let s = 10f64.powi(digits);
    (x * s).round() / s
}

impl WallsJson {
    /// The JSON view of an inspection.
    pub fn from_inspection(ins: &Inspection) -> Self {
        let walls = ins
            .walls
            .iter()
            .map(|w| WallJson {
                bim_id: w.bim_id.clone(),
                plane: PlaneJson {
                    normal: [
                        round(w.plane.normal.x, 9),
                        round(w.plane.normal.y, 9),
                        round(w.plane.normal.z, 9),
                    ],
                    d: round(w.plane.d, 6),
                },
                flatness_mm: w.flatness.flatness_mm.map(|x| round(x, 3)),
                flatness_ptv_mm: w.flatness.ptv_mm.map(|x| round(x, 3)),
                length_m: round(w.dims.length_m, 4),
                height_m: w.dims.height_m.map(|x| round(x, 4)),
                deviation_mm: w.deviation_mm.map(|x| round(x, 2)),
                tilt_mm_per_m: round(w.dims.tilt_mm_per_m, 3),
                points: w.points,
                pass: w.flatness.pass,
            })
            .collect();
        let wf = &ins.wireframe;
        WallsJson {
            walls,
            wireframe: Wireframe {
                vertices: wf
                    .vertices
                    .iter()
                    .map(|v| [round(v[0], 5), round(v[1], 5), round(v[2], 5)])
                    .collect(),
                edges: wf.edges.clone(),
            },
        }
    }
}

/// The wireframe as OBJ (`v` lines and `l` lines).
pub fn wireframe_obj(wf: &Wireframe) -> String {
    let mut s = String::from("# bimscan room wireframe (metres, cloud frame)\n");
    for v in &wf.vertices {
        let _ = writeln!(s, "v {:.5} {:.5} {:.5}", v[0], v[1], v[2]);
    }
    for e in &wf.edges {
        let _ = writeln!(s, "l {} {}", e[0] + 1, e[1] + 1);
    }
    s
}

/// Blue (below, away from the room) - white - red (proud, into the room).
fn diverging(t: f64) -> Rgb<u8> {
    let t = t.clamp(-1.0, 1.0);
    let (r, g, b) = if t < 0.0 {
        (1.0 + t, 1.0 + t, 1.0)
    } else {
        (1.0, 1.0 - t, 1.0 - t)
    };
    Rgb([(r * 255.0) as u8, (g * 255.0) as u8, (b * 255.0) as u8])
}

/// The deviation heat map of a wall (4 px per cell, v up); returns the image and the colour
/// scale half-range in mm.
pub fn heat_map(grid: &SurfaceGrid) -> (RgbImage, f64) {
    let max = grid
        .deviation
        .iter()
        .filter(|d| d.is_finite())
        .fold(0.0f64, |m, d| m.max(d.abs()));
    let scale = (max * 1e3).max(2.0);
    let px = 4u32;
    let mut img = RgbImage::from_pixel(
        grid.nu as u32 * px,
        grid.nv as u32 * px,
        Rgb([200, 200, 200]),
    );
    for iv in 0..grid.nv {
        for iu in 0..grid.nu {
            let d = grid.deviation[iv * grid.nu + iu];
            if !d.is_finite() {
                continue;
            }
            let c = diverging(d * 1e3 / scale);
            let y0 = (grid.nv - 1 - iv) as u32 * px;
            for dy in 0..px {
                for dx in 0..px {
                    img.put_pixel(iu as u32 * px + dx, y0 + dy, c);
                }
            }
        }
    }
    (img, scale)
}

fn draw_line(img: &mut RgbImage, a: (f64, f64), b: (f64, f64), c: Rgb<u8>) {
    let steps = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).max(1);
    for s in 0..=steps {
        let t = s as f64 / steps as f64;
        let (x, y) = (a.0 + (b.0 - a.0) * t, a.1 + (b.1 - a.1) * t);
        for (dx, dy) in [(0i64, 0i64), (1, 0), (0, 1), (1, 1)] {
            let (xi, yi) = (x as i64 + dx, y as i64 + dy);
            if xi >= 0 && yi >= 0 && (xi as u32) < img.width() && (yi as u32) < img.height() {
                img.put_pixel(xi as u32, yi as u32, c);
            }
        }
    }
}

/// A projection of a 3D point onto drawing coordinates (m).
type View<'a> = &'a dyn Fn(&[f64; 3]) -> (f64, f64);

/// Wireframe drawing: plan view (left) and an oblique view (right), 100 px per metre.
pub fn wireframe_png(wf: &Wireframe) -> RgbImage {
    let views: [View; 2] = [&|v| (v[0], v[1]), &|v| {
        (v[0] + 0.5 * v[1], v[2] + 0.35 * v[1])
    }];
    let ppm = 100.0;
    let mut panels = Vec::new();
    for view in views {
        let pts: Vec<(f64, f64)> = wf.vertices.iter().map(view).collect();
        let (x0, x1, y0, y1) = pts.iter().fold(
            (
                f64::INFINITY,
                f64::NEG_INFINITY,
                f64::INFINITY,
                f64::NEG_INFINITY,
            ),
            |a, p| (a.0.min(p.0), a.1.max(p.0), a.2.min(p.1), a.3.max(p.1)),
        );
        panels.push((pts, x0, x1, y0, y1));
    }
    let w: f64 = panels
        .iter()
        .map(|p| {
            if p.1.is_finite() {
                (p.2 - p.1) * ppm + 40.0
            } else {
                40.0
            }
        })
        .sum();
    let h: f64 = panels
        .iter()
        .map(|p| {
            if p.3.is_finite() {
                (p.4 - p.3) * ppm + 40.0
            } else {
                40.0
            }
        })
        .fold(40.0, f64::max);
    let mut img = RgbImage::from_pixel(
        w.min(4000.0) as u32,
        h.min(4000.0) as u32,
        Rgb([255, 255, 255]),
    );
    let mut offset = 0.0;
    for (pts, x0, x1, _y0, y1) in &panels {
        if !x0.is_finite() {
            continue;
        }
        let map = |p: &(f64, f64)| (offset + 20.0 + (p.0 - x0) * ppm, 20.0 + (y1 - p.1) * ppm);
        for e in &wf.edges {
            draw_line(
                &mut img,
                map(&pts[e[0]]),
                map(&pts[e[1]]),
                Rgb([20, 60, 160]),
            );
        }
        for p in pts {
            let (x, y) = map(p);
            draw_line(&mut img, (x - 3.0, y), (x + 3.0, y), Rgb([200, 30, 30]));
            draw_line(&mut img, (x, y - 3.0), (x, y + 3.0), Rgb([200, 30, 30]));
        }
        offset += (x1 - x0) * ppm + 40.0;
    }
    img
}

/// Writes `walls.json`, `wireframe.obj`, `wireframe.png`, `heatmap_wall_NN.png` and
/// `report.html` into `dir`; returns the paths written.
pub fn write_all(
    dir: &Path,
    ins: &Inspection,
    source: &str,
    tolerance_mm: f64,
) -> std::io::Result<Vec<PathBuf>> {
    std::fs::create_dir_all(dir)?;
    let mut written = Vec::new();
    let json = WallsJson::from_inspection(ins);
    let p = dir.join("walls.json");
    std::fs::write(
        &p,
        serde_json::to_string_pretty(&json).map_err(std::io::Error::other)?,
    )?;
    written.push(p);
    let p = dir.join("wireframe.obj");
    std::fs::write(&p, wireframe_obj(&ins.wireframe))?;
    written.push(p);
    let p = dir.join("wireframe.png");
    wireframe_png(&ins.wireframe)
        .save(&p)
        .map_err(std::io::Error::other)?;
    written.push(p);
    let mut scales = Vec::new();
    for (i, w) in ins.walls.iter().enumerate() {
        let (img, scale) = heat_map(&w.flatness.grid);
        let p = dir.join(format!("heatmap_wall_{i:02}.png"));
        img.save(&p).map_err(std::io::Error::other)?;
        written.push(p);
        scales.push(scale);
    }
    let p = dir.join("report.html");
    std::fs::write(&p, report_html(ins, &json, &scales, source, tolerance_mm))?;
    written.push(p);
    Ok(written)
}

fn opt(x: Option<f64>, digits: usize) -> String {
    x.map_or("–".into(), |v| format!("{v:.digits$}"))
}

fn report_html(
    ins: &Inspection,
    json: &WallsJson,
    scales: &[f64],
    source: &str,
    tolerance_mm: f64,
) -> String {
    let esc = |s: &str| {
        s.replace('&', "&amp;")
            .replace('<', "&lt;")
            .replace('>', "&gt;")
    };
    let mut h = String::new();
    let _ = write!(
        h,
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>bimscan wall inspection</title>\
         <style>body{{font-family:sans-serif}}td,th{{padding:2px 8px;border-bottom:1px solid #ccc}}\
         .fail{{color:#b00}}</style></head><body><h1>Wall inspection</h1><p>Cloud: {}<br>\
         Tolerance: {tolerance_mm} mm per 2 m straightedge.</p>",
        esc(source)
    );
    h.push_str("<table><tr><th>#</th><th>BIM wall</th><th>points</th><th>flatness mm</th><th>PtV mm</th><th>length m</th><th>height m</th><th>offset mm</th><th>tilt mm/m</th><th>result</th></tr>");
    for (i, (w, j)) in ins.walls.iter().zip(&json.walls).enumerate() {
        let name = match (&w.bim_id, &w.bim_name) {
            (Some(id), Some(n)) => format!("{} ({})", esc(n), esc(id)),
            _ => "<i>unmatched</i>".into(),
        };
        let _ = write!(
            h,
            "<tr><td>{i}</td><td>{name}</td><td>{}</td><td>{}</td><td>{}</td><td>{:.4}</td><td>{}</td><td>{}</td><td>{:.2}</td><td class=\"{}\">{}</td></tr>",
            j.points,
            opt(j.flatness_mm, 2),
            opt(j.flatness_ptv_mm, 2),
            j.length_m,
            opt(j.height_m, 4),
            opt(j.deviation_mm, 1),
            j.tilt_mm_per_m,
            if j.pass || j.flatness_mm.is_none() { "" } else { "fail" },
            match (j.flatness_mm, j.pass) {
                (None, _) => "not measured",
                (_, true) => "pass",
                (_, false) => "fail",
            }
        );
    }
    h.push_str("</table>");
    if !ins.unseen_bim_walls.is_empty() {
        let _ = write!(
            h,
            "<p>BIM walls not seen in the scan: {}</p>",
            esc(&ins.unseen_bim_walls.join(", "))
        );
    }
    let _ = write!(
        h,
        "<p>Planes classified other (furniture, door reveals, ...): {}</p>",
        ins.other_planes
    );
    h.push_str("<h2>Wireframe</h2><img src=\"wireframe.png\"><h2>Deviation from each wall's best-fit plane</h2>");
    for (i, s) in scales.iter().enumerate() {
        let _ = write!(h, "<p>Wall {i}: blue = recessed, red = proud, full colour = ±{s:.1} mm</p><img src=\"heatmap_wall_{i:02}.png\">");
    }
    let t = &ins.timings;
    let sg = &t.segment;
    let _ = write!(
        h,
        "<h2>Timings (wall / CPU s)</h2><p>voxel {:.2} / {:.2}, k-NN {:.2} / {:.2}, normals {:.2} / {:.2}, region growing {:.2} / {:.2}, classify {:.2} / {:.2}, assign {:.2} / {:.2}, refit {:.2} / {:.2}, flatness {:.2} / {:.2}, match+dims {:.3} / {:.3}; {} LoD points, {} regions</p></body></html>",
        sg.voxel.wall_s, sg.voxel.cpu_s, sg.knn.wall_s, sg.knn.cpu_s, sg.normals.wall_s, sg.normals.cpu_s,
        sg.region_growing.wall_s, sg.region_growing.cpu_s, sg.classify.wall_s, sg.classify.cpu_s,
        sg.assign.wall_s, sg.assign.cpu_s, sg.refit.wall_s, sg.refit.cpu_s, t.flatness.wall_s,
        t.flatness.cpu_s, t.match_dims.wall_s, t.match_dims.cpu_s, sg.lod_points, sg.regions
    );
    h
}
