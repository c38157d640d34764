//! `rooms.png` and `plan.png`: what a surveyor checks at a glance. North (+y) is up.
//!
//! plan.png: walls dark grey; rooms as pale tints; floor seen by the plan in a light wash;
//! wall surface seen in green, coverable but missed in red, seen from nowhere in orange;
//! obstacles brown; the drive as a blue line from the start (green square); stations as
//! numbered discs in tour order, with a tick showing the parking heading.

use std::path::Path;

use image::{Rgb, RgbImage};

use bimscan_maps::grid::OccupancyGrid;

use crate::Plan;

/// Pixels per cell: small maps are drawn larger.
fn scale_for(grid: &OccupancyGrid) -> u32 {
    let m = grid.geometry.width.max(grid.geometry.height) as u32;
    (1000 / m.max(1)).clamp(1, 4)
}

fn palette(label: u32) -> [u8; 3] {
    // Golden-angle hues, moderately saturated.
    let h = (label as f64 * 137.508) % 360.0;
    hsv(h, 0.55, 0.92)
}

fn hsv(h: f64, s: f64, v: f64) -> [u8; 3] {
    let c = v * s;
    let x = c * (1.0 - ((h / 60.0) % 2.0 - 1.0).abs());
    let m = v - c;
    let (r, g, b) = match (h / 60.0) as u32 {
        0 => (c, x, 0.0),
        1 => (x, c, 0.0),
        2 => (0.0, c, x),
        3 => (0.0, x, c),
        4 => (x, 0.0, c),
        _ => (c, 0.0, x),
    };
    [
        ((r + m) * 255.0) as u8,
        ((g + m) * 255.0) as u8,
        ((b + m) * 255.0) as u8,
    ]
}

fn mix(a: [u8; 3], b: [u8; 3], t: f64) -> [u8; 3] {
    let f = |x: u8, y: u8| (x as f64 * (1.0 - t) + y as f64 * t).round() as u8;
    [f(a[0], b[0]), f(a[1], b[1]), f(a[2], b[2])]
}

struct Canvas {
    img: RgbImage,
    s: u32,
    h_cells: usize,
    origin: [f64; 2],
    res: f64,
}

impl Canvas {
    fn new(grid: &OccupancyGrid) -> Self {
        let g = grid.geometry;
        let s = scale_for(grid);
        Self {
            img: RgbImage::new(g.width as u32 * s, g.height as u32 * s),
            s,
            h_cells: g.height,
            origin: g.origin,
            res: g.resolution,
        }
    }

    fn fill_cell(&mut self, c: usize, r: usize, rgb: [u8; 3]) {
        let y0 = (self.h_cells - 1 - r) as u32 * self.s;
        for dy in 0..self.s {
            for dx in 0..self.s {
                self.img
                    .put_pixel(c as u32 * self.s + dx, y0 + dy, Rgb(rgb));
            }
        }
    }

    fn get_cell(&self, c: usize, r: usize) -> [u8; 3] {
        self.img
            .get_pixel(c as u32 * self.s, (self.h_cells - 1 - r) as u32 * self.s)
            .0
    }

    /// World point to pixel (floating).
    fn px(&self, p: [f64; 2]) -> (f64, f64) {
        let x = (p[0] - self.origin[0]) / self.res * self.s as f64;
        let y = (self.h_cells as f64 - (p[1] - self.origin[1]) / self.res) * self.s as f64;
        (x, y)
    }

    fn dot(&mut self, x: f64, y: f64, radius: f64, rgb: [u8; 3]) {
        let (w, h) = (self.img.width() as i64, self.img.height() as i64);
        let r = radius.ceil() as i64;
        for dy in -r..=r {
            for dx in -r..=r {
                if ((dx * dx + dy * dy) as f64) <= radius * radius {
                    let (px, py) = (x as i64 + dx, y as i64 + dy);
                    if px >= 0 && py >= 0 && px < w && py < h {
                        self.img.put_pixel(px as u32, py as u32, Rgb(rgb));
                    }
                }
            }
        }
    }

    fn line(&mut self, a: (f64, f64), b: (f64, f64), width: f64, rgb: [u8; 3]) {
        let n = ((b.0 - a.0).abs().max((b.1 - a.1).abs()).ceil() as usize).max(1);
        for i in 0..=n {
            let t = i as f64 / n as f64;
            self.dot(
                a.0 + t * (b.0 - a.0),
                a.1 + t * (b.1 - a.1),
                width / 2.0,
                rgb,
            );
        }
    }

    /// Draws `text` (digits only) with its centre at (x, y), 3 x 5 glyphs scaled by `k`.
    fn digits(&mut self, text: &str, x: f64, y: f64, k: u32, rgb: [u8; 3]) {
        const GLYPHS: [[u8; 5]; 10] = [
            [7, 5, 5, 5, 7],
            [2, 6, 2, 2, 7],
            [7, 1, 7, 4, 7],
            [7, 1, 7, 1, 7],
            [5, 5, 7, 1, 1],
            [7, 4, 7, 1, 7],
            [7, 4, 7, 5, 7],
            [7, 1, 1, 1, 1],
            [7, 5, 7, 5, 7],
            [7, 5, 7, 1, 7],
        ];
        let n = text.len() as u32;
        let (tw, th) = ((4 * n - 1) * k, 5 * k);
        let (x0, y0) = (x as i64 - tw as i64 / 2, y as i64 - th as i64 / 2);
        for (i, ch) in text.chars().enumerate() {
            let Some(d) = ch.to_digit(10) else { continue };
            for (row, bits) in GLYPHS[d as usize].iter().enumerate() {
                for col in 0..3 {
                    if bits & (4 >> col) != 0 {
                        for dy in 0..k {
                            for dx in 0..k {
                                let px = x0 + (i as i64 * 4 + col) * k as i64 + dx as i64;
                                let py = y0 + row as i64 * k as i64 + dy as i64;
                                if px >= 0
                                    && py >= 0
                                    && (px as u32) < self.img.width()
                                    && (py as u32) < self.img.height()
                                {
                                    self.img.put_pixel(px as u32, py as u32, Rgb(rgb));
                                }
                            }
                        }
                    }
                }
            }
        }
    }
}

const WALL: [u8; 3] = [45, 45, 45];
const UNKNOWN: [u8; 3] = [214, 214, 214];
const FREE: [u8; 3] = [255, 255, 255];

fn base(grid: &OccupancyGrid, c: &mut Canvas) {
    let g = grid.geometry;
    for r in 0..g.height {
        for col in 0..g.width {
            let v = grid.get(col, r);
            let rgb = if v >= 65 {
                WALL
            } else if (0..=25).contains(&v) {
                FREE
            } else {
                UNKNOWN
            };
            c.fill_cell(col, r, rgb);
        }
    }
}

/// Writes rooms.png: every room in its colour with its label, doors as red marks.
pub fn rooms_png(grid: &OccupancyGrid, plan: &Plan, path: &Path) -> Result<(), image::ImageError> {
    let mut c = Canvas::new(grid);
    base(grid, &mut c);
    let g = grid.geometry;
    for (i, &l) in plan.rooms.labels.iter().enumerate() {
        if l != 0 {
            c.fill_cell(i % g.width, i / g.width, palette(l));
        }
    }
    let k = (c.s).max(2);
    for door in &plan.rooms.doors {
        let (x, y) = c.px(door.center);
        c.dot(x, y, 1.5 * c.s as f64 + 1.0, [220, 20, 20]);
    }
    for room in &plan.rooms.rooms {
        let (x, y) = c.px(room.centroid);
        c.digits(&room.label.to_string(), x, y, k, [20, 20, 20]);
    }
    c.img.save(path)
}

/// Writes plan.png (see the module documentation).
pub fn plan_png(grid: &OccupancyGrid, plan: &Plan, path: &Path) -> Result<(), image::ImageError> {
    let mut c = Canvas::new(grid);
    base(grid, &mut c);
    let g = grid.geometry;
    let d = &plan.detail;
    // Room tints.
    for (i, &l) in plan.rooms.labels.iter().enumerate() {
        if l != 0 && d.area.data[i] {
            let (col, r) = (i % g.width, i / g.width);
            c.fill_cell(col, r, mix(FREE, palette(l), 0.18));
        }
    }
    // Floor seen: wash the block around each seen floor sample.
    let t = &d.targets;
    let step = (t.floor_sample_area_m2.sqrt() / g.resolution)
        .round()
        .max(1.0) as isize;
    for id in t.n_wall..t.len() {
        if !d.seen[id] {
            continue;
        }
        let i = t.cell[id] as usize;
        let (col, r) = ((i % g.width) as isize, (i / g.width) as isize);
        for dr in -(step / 2)..=(step - 1) / 2 {
            for dc in -(step / 2)..=(step - 1) / 2 {
                let (cc, rr) = (col + dc, r + dr);
                if cc >= 0 && rr >= 0 && (cc as usize) < g.width && (rr as usize) < g.height {
                    let j = rr as usize * g.width + cc as usize;
                    if d.area.data[j] && t.id_of_cell[j] as usize >= t.n_wall {
                        let cur = c.get_cell(cc as usize, rr as usize);
                        c.fill_cell(cc as usize, rr as usize, mix(cur, [120, 170, 230], 0.35));
                    }
                }
            }
        }
    }
    // Wall surface.
    for id in 0..t.n_wall {
        let i = t.cell[id] as usize;
        let rgb = if d.seen[id] {
            [30, 160, 60]
        } else if d.coverable[id] {
            [230, 30, 30]
        } else {
            [250, 150, 0]
        };
        c.fill_cell(i % g.width, i / g.width, rgb);
    }
    for (i, &o) in d.obstacles.data.iter().enumerate() {
        if o {
            c.fill_cell(i % g.width, i / g.width, [140, 80, 30]);
        }
    }
    // The drive.
    let lw = (0.06 / g.resolution * c.s as f64).max(1.5);
    for seg in plan.path.windows(2) {
        let (a, b) = (c.px(seg[0]), c.px(seg[1]));
        c.line(a, b, lw, [40, 90, 220]);
    }
    let (sx, sy) = c.px(plan.start);
    let half = (0.2 / g.resolution * c.s as f64).max(4.0);
    for dy in -half as i64..=half as i64 {
        for dx in -half as i64..=half as i64 {
            let (px, py) = (sx as i64 + dx, sy as i64 + dy);
            if px >= 0 && py >= 0 && (px as u32) < c.img.width() && (py as u32) < c.img.height() {
                c.img.put_pixel(px as u32, py as u32, Rgb([20, 150, 40]));
            }
        }
    }
    // Stations.
    let radius = (0.28 / g.resolution * c.s as f64).max(7.0);
    let k = ((radius / 6.0).floor() as u32).max(1);
    for s in &plan.stations {
        let (x, y) = c.px([s.x, s.y]);
        let tip = c.px([s.x + 0.5 * s.yaw.cos(), s.y + 0.5 * s.yaw.sin()]);
        c.line((x, y), tip, lw, [10, 10, 10]);
        c.dot(x, y, radius + 1.5, [255, 255, 255]);
        let fill = if s.scanned {
            [90, 90, 90]
        } else {
            [25, 45, 120]
        };
        c.dot(x, y, radius, fill);
        c.digits(&(s.order + 1).to_string(), x, y, k, [255, 255, 255]);
    }
    c.img.save(path)
}
