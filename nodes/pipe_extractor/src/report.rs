//! `report.html`: top and side views of the cloud with the fitted pipes and elbows drawn
//! (PNG, rendered with the `image` crate), and per-pipe inliers and residuals.

use crate::config::Pipeline;
use crate::error::{PipeError, Result};
use crate::run::{RunOutput, StageTiming};
use image::{Rgb, RgbImage};
use nalgebra::Point3;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

const SIZE: u32 = 1400;

/// A view: which two coordinates go to the image's x and y (y flipped).
#[derive(Clone, Copy)]
enum View {
    Top,
    Side,
}

impl View {
    fn uv(self, p: [f64; 3]) -> (f64, f64) {
        match self {
            View::Top => (p[0], p[1]),
            View::Side => (p[0], p[2]),
        }
    }
}

struct Frame {
    min: (f64, f64),
    scale: f64,
    h: u32,
}

impl Frame {
    fn px(&self, (u, v): (f64, f64)) -> (f64, f64) {
        (
            (u - self.min.0) * self.scale + 10.0,
            self.h as f64 - 10.0 - (v - self.min.1) * self.scale,
        )
    }
}

fn colour(k: u32) -> Rgb<u8> {
    // Distinct saturated hues (golden-angle steps).
    let h = (k as f64 * 137.508) % 360.0;
    let (s, v) = (0.85, 0.95);
    let c = v * s;
    let x = c * (1.0 - ((h / 60.0) % 2.0 - 1.0).abs());
    let (r, g, b) = match (h / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    let m = v - c;
    Rgb([
        ((r + m) * 255.0) as u8,
        ((g + m) * 255.0) as u8,
        ((b + m) * 255.0) as u8,
    ])
}

fn disc(img: &mut RgbImage, cx: f64, cy: f64, r: f64, c: Rgb<u8>) {
    let r = r.max(1.0);
    let (x0, x1) = ((cx - r).floor().max(0.0) as i64, (cx + r).ceil() as i64);
    let (y0, y1) = ((cy - r).floor().max(0.0) as i64, (cy + r).ceil() as i64);
    for y in y0..=y1.min(img.height() as i64 - 1) {
        for x in x0..=x1.min(img.width() as i64 - 1) {
            let (dx, dy) = (x as f64 - cx, y as f64 - cy);
            if dx * dx + dy * dy <= r * r {
                img.put_pixel(x as u32, y as u32, c);
            }
        }
    }
}

fn thick_line(img: &mut RgbImage, a: (f64, f64), b: (f64, f64), half_width: f64, c: Rgb<u8>) {
    let len = ((b.0 - a.0).powi(2) + (b.1 - a.1).powi(2)).sqrt();
    let steps = (len / 0.7).ceil().max(1.0) as usize;
    for i in 0..=steps {
        let t = i as f64 / steps as f64;
        disc(
            img,
            a.0 + (b.0 - a.0) * t,
            a.1 + (b.1 - a.1) * t,
            half_width,
            c,
        );
    }
}

fn render(view: View, cloud: &[Point3<f32>], out: &RunOutput) -> RgbImage {
    let mut us: Vec<(f64, f64)> = cloud
        .iter()
        .map(|p| view.uv([f64::from(p.x), f64::from(p.y), f64::from(p.z)]))
        .collect();
    for p in &out.network.pipes {
        us.push(view.uv(p.start));
        us.push(view.uv(p.end));
    }
    if us.is_empty() {
        return RgbImage::from_pixel(200, 100, Rgb([255, 255, 255]));
    }
    let (mut lo, mut hi) = (
        (f64::INFINITY, f64::INFINITY),
        (f64::NEG_INFINITY, f64::NEG_INFINITY),
    );
    for (u, v) in &us {
        lo = (lo.0.min(*u), lo.1.min(*v));
        hi = (hi.0.max(*u), hi.1.max(*v));
    }
    let span = ((hi.0 - lo.0).max(hi.1 - lo.1)).max(1e-3);
    let scale = (SIZE - 20) as f64 / span;
    let w = ((hi.0 - lo.0) * scale) as u32 + 20;
    let h = ((hi.1 - lo.1) * scale) as u32 + 20;
    let f = Frame { min: lo, scale, h };
    let mut img = RgbImage::from_pixel(w.max(20), h.max(20), Rgb([255, 255, 255]));
    for uv in us.iter().take(cloud.len()) {
        let (x, y) = f.px(*uv);
        if x >= 0.0 && y >= 0.0 && (x as u32) < img.width() && (y as u32) < img.height() {
            let px = img.get_pixel_mut(x as u32, y as u32);
            // Darken per hit: dense structure shows as darker grey.
            px.0 = px.0.map(|c| c.saturating_sub(40).max(90));
        }
    }
    for p in &out.network.pipes {
        let c = colour(p.id);
        thick_line(
            &mut img,
            f.px(view.uv(p.start)),
            f.px(view.uv(p.end)),
            (p.radius * scale).max(1.5),
            c,
        );
    }
    for e in &out.network.elbows {
        let (x, y) = f.px(view.uv(e.corner));
        disc(
            &mut img,
            x,
            y,
            (e.radius * scale * 1.3).max(3.0),
            Rgb([0, 0, 0]),
        );
        disc(
            &mut img,
            x,
            y,
            (e.radius * scale).max(2.0),
            Rgb([255, 210, 0]),
        );
    }
    img
}

fn esc(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// Writes `top.png`, `side.png` and `report.html` into `dir`; returns the paths.
pub fn write_report(
    dir: &Path,
    p: &Pipeline,
    out: &RunOutput,
    cloud: &[Point3<f32>],
    timings: &[StageTiming],
) -> Result<Vec<PathBuf>> {
    let mut files = Vec::new();
    for (view, name) in [(View::Top, "top.png"), (View::Side, "side.png")] {
        let path = dir.join(name);
        render(view, cloud, out)
            .save(&path)
            .map_err(|e| PipeError::BadFile {
                path: path.clone(),
                why: e.to_string(),
            })?;
        files.push(path);
    }
    let mut h = String::new();
    let _ = write!(
        h,
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>bimscan pipes: {}</title><style>body{{font-family:sans-serif;margin:2em}}table{{border-collapse:collapse}}td,th{{border:1px solid #ccc;padding:2px 6px;text-align:right}}img{{max-width:100%;border:1px solid #999}}</style></head><body>",
        esc(&p.project.name)
    );
    let _ = write!(
        h,
        "<h1>Pipes: {}</h1><p>Pipeline <b>{}</b>: {}</p>",
        esc(&p.project.name),
        esc(&p.name),
        esc(&p.description)
    );
    let s = &out.stats;
    let _ = write!(
        h,
        "<p>{} points read ({} non-finite dropped), {} after LoD, {} removed by filters, {} segments ({} curved), {} cylinders; <b>{} pipes, {} elbows</b> after merging.</p>",
        out.points_read, out.non_finite_dropped, s.after_lod, s.filtered, s.segments, s.curved_segments, s.cylinders, out.network.pipes.len(), out.network.elbows.len()
    );
    h.push_str("<h2>Top view (x-y)</h2><img src=\"top.png\"><h2>Side view (x-z)</h2><img src=\"side.png\">");
    h.push_str("<h2>Pipes</h2><table><tr><th>id</th><th>nominal</th><th>radius mm</th><th>length m</th><th>inliers</th><th>rms mm</th><th>BIM type</th><th>start</th><th>end</th></tr>");
    for q in &out.network.pipes {
        let c = colour(q.id).0;
        let _ = write!(
            h,
            "<tr><td style=\"background:rgb({},{},{})\">{}</td><td>{}</td><td>{:.1}</td><td>{:.3}</td><td>{}</td><td>{:.2}</td><td>{}</td><td>{:.3}, {:.3}, {:.3}</td><td>{:.3}, {:.3}, {:.3}</td></tr>",
            c[0], c[1], c[2], q.id, esc(q.nominal.as_deref().unwrap_or("-")), q.radius * 1000.0, q.length(), q.inliers, q.rms_mm, esc(q.bim_type.as_deref().unwrap_or("-")), q.start[0], q.start[1], q.start[2], q.end[0], q.end[1], q.end[2]
        );
    }
    h.push_str("</table><h2>Elbows</h2><table><tr><th>id</th><th>pipes</th><th>angle °</th><th>radius mm</th><th>bend radius mm</th><th>corner</th></tr>");
    for e in &out.network.elbows {
        let bend = e
            .bend_radius
            .map_or("not seen".to_string(), |b| format!("{:.0}", b * 1000.0));
        let _ = write!(h, "<tr><td>{}</td><td>{}, {}</td><td>{:.1}</td><td>{:.1}</td><td>{}</td><td>{:.3}, {:.3}, {:.3}</td></tr>", e.id, e.pipes[0], e.pipes[1], e.angle_deg, e.radius * 1000.0, bend, e.corner[0], e.corner[1], e.corner[2]);
    }
    h.push_str("</table><h2>Stage timings</h2><table><tr><th>stage</th><th>seconds</th><th>peak RSS MB</th></tr>");
    for t in timings {
        let _ = write!(
            h,
            "<tr><td style=\"text-align:left\">{}</td><td>{:.3}</td><td>{:.0}</td></tr>",
            esc(&t.stage),
            t.seconds,
            t.peak_rss_mb
        );
    }
    h.push_str("</table></body></html>\n");
    let path = dir.join("report.html");
    std::fs::write(&path, h).map_err(|e| PipeError::io(&path, e))?;
    files.push(path);
    Ok(files)
}
