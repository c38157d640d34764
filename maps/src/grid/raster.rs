//! Storey-band rasterization of triangle soups into occupancy grids.
//!
//! Definitions follow the IfcOpenShell reference (`shared/tools/ifc_reference.py`):
//! the footprint F of a closed element mesh in the band [z0, z1] is the union of
//! (a) the XY projections of its triangles clipped to the band (zero-area projections of
//! vertical faces only count for the touched rule) and (b) the horizontal cross-sections
//! ("caps") at z0 + 1e-6 and z1 - 1e-6, filled even-odd per element.
//! Centre rule: a cell is occupied when its centre lies in F. Touched rule: when its square
//! meets F. Exterior (unknown): cells 4-connected to the border through cells blocked by
//! neither touched occupancy nor touched door/window footprints; when that exterior covers
//! more than 95 % of the unblocked cells the envelope leaks and nothing is unknown.

use std::collections::VecDeque;

use super::{GridGeometry, OccupancyGrid, FREE, OCCUPIED, UNKNOWN};

/// A triangle in world metres.
pub type Triangle = [[f64; 3]; 3];
/// A plan segment.
pub type Segment = [[f64; 2]; 2];

/// Offset of the cap sections inside the band (the reference's `EPS_Z`).
pub const CAP_EPS_Z: f64 = 1e-6;
/// Extra offset of a section height so vertices exactly at z are not ambiguous (as the reference).
const SECTION_JITTER_Z: f64 = 1.234e-7;
/// Exterior share of unblocked cells above which the envelope counts as open.
pub const LEAK_FRACTION: f64 = 0.95;
/// Default grid margin around the model, metres.
pub const DEFAULT_MARGIN_M: f64 = 1.0;

/// Errors of rasterization parameters.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum RasterError {
    /// Resolution not finite and positive.
    #[error("resolution must be finite and > 0, got {0}")]
    BadResolution(f64),
    /// Band empty or not finite.
    #[error("band [{0}, {1}] must be finite with lower < upper")]
    BadBand(f64, f64),
    /// Extent not finite or empty.
    #[error("extent is empty or not finite: min {0:?} max {1:?}")]
    BadExtent([f64; 2], [f64; 2]),
    /// The grid would be absurdly large.
    #[error("grid of {0} x {1} cells exceeds the limit of {2} cells")]
    TooLarge(usize, usize, usize),
}

/// Largest grid built (400 M cells, e.g. 1 km x 1 km at 5 cm is 400 M).
pub const MAX_CELLS: usize = 400_000_000;

/// The grid for a model extent: origin `floor((min - margin) / res) * res` (rounded to 1 µm,
/// as the reference), size `ceil((max + margin - origin) / res)`.
pub fn grid_for_extent(
    min: [f64; 2],
    max: [f64; 2],
    resolution: f64,
    margin: f64,
) -> Result<GridGeometry, RasterError> {
    if !(resolution.is_finite() && resolution > 0.0) {
        return Err(RasterError::BadResolution(resolution));
    }
    if !(min.iter().chain(max.iter()).all(|v| v.is_finite())
        && min[0] <= max[0]
        && min[1] <= max[1]
        && margin.is_finite())
    {
        return Err(RasterError::BadExtent(min, max));
    }
    let round6 = |v: f64| (v * 1e6).round() / 1e6;
    let x0 = round6(((min[0] - margin) / resolution).floor() * resolution);
    let y0 = round6(((min[1] - margin) / resolution).floor() * resolution);
    let nx = ((max[0] + margin - x0) / resolution).ceil().max(1.0);
    let ny = ((max[1] + margin - y0) / resolution).ceil().max(1.0);
    if nx * ny > MAX_CELLS as f64 {
        return Err(RasterError::TooLarge(nx as usize, ny as usize, MAX_CELLS));
    }
    Ok(GridGeometry {
        width: nx as usize,
        height: ny as usize,
        resolution,
        origin: [x0, y0],
    })
}

/// Horizontal cross-section of a triangle soup at height `z`: one segment per triangle that
/// crosses z (vertices classified strictly above / not above).
pub fn section_segments(tris: &[Triangle], z: f64) -> Vec<Segment> {
    let mut out = Vec::new();
    for t in tris {
        let d = [t[0][2] - z, t[1][2] - z, t[2][2] - z];
        let above = [d[0] > 0.0, d[1] > 0.0, d[2] > 0.0];
        if above.iter().all(|&a| a) || above.iter().all(|&a| !a) {
            continue;
        }
        let mut pts = [[0.0; 2]; 2];
        let mut n = 0;
        for (a, b) in [(0, 1), (1, 2), (2, 0)] {
            if above[a] != above[b] && n < 2 {
                let s = d[a] / (d[a] - d[b]);
                pts[n] = [
                    t[a][0] + s * (t[b][0] - t[a][0]),
                    t[a][1] + s * (t[b][1] - t[a][1]),
                ];
                n += 1;
            }
        }
        if n == 2 {
            out.push(pts);
        }
    }
    out
}

/// The band footprint of one element.
#[derive(Debug, Clone, Default)]
pub struct Footprint {
    /// Convex plan polygons with area (clipped triangle projections).
    pub polygons: Vec<Vec<[f64; 2]>>,
    /// Zero-area projections (vertical faces), as segments.
    pub lines: Vec<Segment>,
    /// Cap sections: closed segment soups, each filled even-odd.
    pub caps: Vec<Vec<Segment>>,
}

impl Footprint {
    /// True when the element does not reach into the band.
    pub fn is_empty(&self) -> bool {
        self.polygons.is_empty() && self.lines.is_empty() && self.caps.iter().all(|c| c.is_empty())
    }

    /// Every boundary segment (polygon edges, lines, cap segments).
    fn boundary(&self) -> impl Iterator<Item = Segment> + '_ {
        let poly_edges = self
            .polygons
            .iter()
            .flat_map(|p| (0..p.len()).map(move |i| [p[i], p[(i + 1) % p.len()]]));
        poly_edges
            .chain(self.lines.iter().copied())
            .chain(self.caps.iter().flatten().copied())
    }
}

fn clip_z(poly: &[[f64; 3]], z: f64, keep_above: bool) -> Vec<[f64; 3]> {
    let mut out = Vec::with_capacity(poly.len() + 2);
    for i in 0..poly.len() {
        let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
        let ina = if keep_above { a[2] >= z } else { a[2] <= z };
        let inb = if keep_above { b[2] >= z } else { b[2] <= z };
        if ina {
            out.push(a);
        }
        if ina != inb {
            let t = (z - a[2]) / (b[2] - a[2]);
            out.push([a[0] + t * (b[0] - a[0]), a[1] + t * (b[1] - a[1]), z]);
        }
    }
    out
}

/// Footprint of an element mesh in the band [z0, z1] (world z).
pub fn band_footprint(tris: &[Triangle], z0: f64, z1: f64) -> Footprint {
    let mut fp = Footprint::default();
    let mut any = false;
    for t in tris {
        let lo = t[0][2].min(t[1][2]).min(t[2][2]);
        let hi = t[0][2].max(t[1][2]).max(t[2][2]);
        if hi < z0 || lo > z1 {
            continue;
        }
        any = true;
        let clipped = if lo >= z0 && hi <= z1 {
            t.to_vec()
        } else {
            clip_z(&clip_z(t, z0, true), z1, false)
        };
        if clipped.len() < 2 {
            continue;
        }
        let p2: Vec<[f64; 2]> = clipped.iter().map(|p| [p[0], p[1]]).collect();
        let area = polygon_area(&p2).abs();
        if p2.len() >= 3 && area > 1e-10 {
            fp.polygons.push(p2);
        } else if let Some(seg) = farthest_pair(&p2) {
            fp.lines.push(seg);
        }
    }
    if any {
        for z in [z0 + CAP_EPS_Z, z1 - CAP_EPS_Z] {
            let segs = section_segments(tris, z + SECTION_JITTER_Z);
            if !segs.is_empty() {
                fp.caps.push(segs);
            }
        }
    }
    fp
}

/// Signed shoelace area.
pub fn polygon_area(p: &[[f64; 2]]) -> f64 {
    let n = p.len();
    (0..n)
        .map(|i| p[i][0] * p[(i + 1) % n][1] - p[(i + 1) % n][0] * p[i][1])
        .sum::<f64>()
        * 0.5
}

fn farthest_pair(p: &[[f64; 2]]) -> Option<Segment> {
    let mut best = (0.0, None);
    for i in 0..p.len() {
        for j in i + 1..p.len() {
            let d = (p[i][0] - p[j][0]).powi(2) + (p[i][1] - p[j][1]).powi(2);
            if d > best.0 {
                best = (d, Some([p[i], p[j]]));
            }
        }
    }
    best.1.filter(|_| best.0 > 1e-14)
}

/// Column/row index range of cells whose centres lie in [lo, hi] along one axis.
fn centre_range(lo: f64, hi: f64, origin: f64, res: f64, n: usize) -> Option<(usize, usize)> {
    let a = ((lo - origin) / res - 0.5).ceil().max(0.0);
    let b = ((hi - origin) / res - 0.5).floor().min(n as f64 - 1.0);
    (a <= b).then_some((a as usize, b as usize))
}

/// Marks cells whose centre lies in the footprint (boundary included).
pub fn burn_center(mask: &mut [bool], g: &GridGeometry, fp: &Footprint) {
    let res = g.resolution;
    for poly in &fp.polygons {
        let (mut x0, mut x1, mut y0, mut y1) = (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        );
        for p in poly {
            x0 = x0.min(p[0]);
            x1 = x1.max(p[0]);
            y0 = y0.min(p[1]);
            y1 = y1.max(p[1]);
        }
        let (Some((c0, c1)), Some((r0, r1))) = (
            centre_range(x0, x1, g.origin[0], res, g.width),
            centre_range(y0, y1, g.origin[1], res, g.height),
        ) else {
            continue;
        };
        let sign = polygon_area(poly).signum();
        for r in r0..=r1 {
            for c in c0..=c1 {
                let [px, py] = g.cell_center(c, r);
                let inside = (0..poly.len()).all(|i| {
                    let (a, b) = (poly[i], poly[(i + 1) % poly.len()]);
                    sign * ((b[0] - a[0]) * (py - a[1]) - (b[1] - a[1]) * (px - a[0])) >= -1e-12
                });
                if inside {
                    mask[r * g.width + c] = true;
                }
            }
        }
    }
    for cap in &fp.caps {
        fill_even_odd(mask, g, cap);
    }
}

/// Even-odd scanline fill of a closed segment soup at cell centres.
fn fill_even_odd(mask: &mut [bool], g: &GridGeometry, segs: &[Segment]) {
    let res = g.resolution;
    let (mut y0, mut y1) = (f64::INFINITY, f64::NEG_INFINITY);
    for s in segs {
        y0 = y0.min(s[0][1]).min(s[1][1]);
        y1 = y1.max(s[0][1]).max(s[1][1]);
    }
    let Some((r0, r1)) = centre_range(y0, y1, g.origin[1], res, g.height) else {
        return;
    };
    // Bucket segments by the rows they span so each row only looks at its own segments.
    let mut rows: Vec<Vec<u32>> = vec![Vec::new(); r1 - r0 + 1];
    for (i, s) in segs.iter().enumerate() {
        let lo = s[0][1].min(s[1][1]);
        let hi = s[0][1].max(s[1][1]);
        if let Some((a, b)) = centre_range(lo, hi, g.origin[1], res, g.height) {
            for r in a.max(r0)..=b.min(r1) {
                rows[r - r0].push(i as u32);
            }
        }
    }
    let mut xs: Vec<f64> = Vec::new();
    for (k, list) in rows.iter().enumerate() {
        let r = r0 + k;
        let py = g.origin[1] + (r as f64 + 0.5) * res;
        xs.clear();
        for &i in list {
            let [a, b] = segs[i as usize];
            if (a[1] > py) != (b[1] > py) {
                xs.push(a[0] + (py - a[1]) * (b[0] - a[0]) / (b[1] - a[1]));
            }
        }
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks_exact(2) {
            if let Some((c0, c1)) = centre_range(pair[0], pair[1], g.origin[0], res, g.width) {
                mask[r * g.width + c0..=r * g.width + c1]
                    .iter_mut()
                    .for_each(|m| *m = true);
            }
        }
    }
}

/// Marks the cells a segment passes through (supercover traversal).
fn burn_segment(mask: &mut [bool], g: &GridGeometry, s: Segment) {
    let res = g.resolution;
    let to_cell = |p: [f64; 2]| [(p[0] - g.origin[0]) / res, (p[1] - g.origin[1]) / res];
    let (a, b) = (to_cell(s[0]), to_cell(s[1]));
    let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
    // Sample at quarter-cell steps and mark each sample's cell plus the cells of the
    // straight line between consecutive samples' corners: exact enough for boundaries.
    let steps = (len * 4.0).ceil().max(1.0) as usize;
    let mut prev: Option<(i64, i64)> = None;
    for k in 0..=steps {
        let t = k as f64 / steps as f64;
        let x = a[0] + t * (b[0] - a[0]);
        let y = a[1] + t * (b[1] - a[1]);
        let cell = (x.floor() as i64, y.floor() as i64);
        if let Some(p) = prev {
            if p.0 != cell.0 && p.1 != cell.1 {
                // diagonal step: the line crossed a corner region; mark both neighbours
                mark(mask, g, (p.0, cell.1));
                mark(mask, g, (cell.0, p.1));
            }
        }
        mark(mask, g, cell);
        prev = Some(cell);
    }
}

fn mark(mask: &mut [bool], g: &GridGeometry, (c, r): (i64, i64)) {
    if c >= 0 && r >= 0 && (c as usize) < g.width && (r as usize) < g.height {
        mask[r as usize * g.width + c as usize] = true;
    }
}

/// Marks cells whose square meets the footprint: centre-rule cells plus every cell a
/// boundary segment passes through.
pub fn burn_touched(mask: &mut [bool], g: &GridGeometry, fp: &Footprint) {
    burn_center(mask, g, fp);
    for s in fp.boundary() {
        burn_segment(mask, g, s);
    }
}

/// What to rasterize for one storey band.
#[derive(Debug, Clone)]
pub struct BandInput<'a> {
    /// The grid (same for every storey of a model).
    pub geometry: GridGeometry,
    /// Band in world z: [z0, z1].
    pub band: [f64; 2],
    /// One triangle soup per occupying element (walls, curtain walls, columns...).
    pub occupying: Vec<&'a [Triangle]>,
    /// One soup per door (body, or the filled opening when the door has none).
    pub doors: Vec<&'a [Triangle]>,
    /// One soup per window.
    pub windows: Vec<&'a [Triangle]>,
    /// Doors block the map (closed) instead of leaving the passage free (open).
    pub doors_closed: bool,
}

/// A rasterized band.
#[derive(Debug, Clone)]
pub struct BandRaster {
    /// The map: occupied (100), free (0), unknown exterior (-1).
    pub grid: OccupancyGrid,
    /// Centre-rule occupancy of the occupying elements.
    pub occupied: Vec<bool>,
    /// Touched-rule occupancy of the occupying elements.
    pub occupied_touched: Vec<bool>,
    /// Touched door and window footprints (closures of the envelope).
    pub closures: Vec<bool>,
    /// Touched-rule door footprints (occupied when doors are closed, so thin leaves seal the gap).
    pub door_cells: Vec<bool>,
    /// Exterior cells (connected to the border).
    pub exterior: Vec<bool>,
    /// The envelope leaks: the exterior took > 95 % of the unblocked cells, nothing is unknown.
    pub enclosure_leak: bool,
    /// Occupying elements that reach into the band.
    pub elements_in_band: usize,
}

/// Rasterizes one storey band.
pub fn rasterize_band(input: &BandInput<'_>) -> Result<BandRaster, RasterError> {
    let g = input.geometry;
    let [z0, z1] = input.band;
    if !(z0.is_finite() && z1.is_finite() && z0 < z1) {
        return Err(RasterError::BadBand(z0, z1));
    }
    if !(g.resolution.is_finite() && g.resolution > 0.0) {
        return Err(RasterError::BadResolution(g.resolution));
    }
    let n = g.len();
    let mut occupied = vec![false; n];
    let mut occupied_touched = vec![false; n];
    let mut closures = vec![false; n];
    let mut door_cells = vec![false; n];
    let mut elements_in_band = 0;
    for tris in &input.occupying {
        let fp = band_footprint(tris, z0, z1);
        if fp.is_empty() {
            continue;
        }
        elements_in_band += 1;
        burn_center(&mut occupied, &g, &fp);
        burn_touched(&mut occupied_touched, &g, &fp);
    }
    for (tris, is_door) in input
        .doors
        .iter()
        .map(|t| (t, true))
        .chain(input.windows.iter().map(|t| (t, false)))
    {
        let fp = band_footprint(tris, z0, z1);
        if fp.is_empty() {
            continue;
        }
        burn_touched(&mut closures, &g, &fp);
        if is_door {
            burn_touched(&mut door_cells, &g, &fp);
        }
    }
    let blocked: Vec<bool> = occupied_touched
        .iter()
        .zip(&closures)
        .map(|(a, b)| *a || *b)
        .collect();
    let exterior = flood_from_border(&g, &blocked);
    let unblocked = blocked.iter().filter(|b| !**b).count();
    let outside = exterior.iter().filter(|e| **e).count();
    let enclosure_leak = unblocked > 0 && outside as f64 > LEAK_FRACTION * unblocked as f64;
    let mut grid = OccupancyGrid::filled(g, FREE);
    for i in 0..n {
        grid.data[i] = if occupied[i] || (input.doors_closed && door_cells[i]) {
            OCCUPIED
        } else if exterior[i] && !enclosure_leak {
            UNKNOWN
        } else {
            FREE
        };
    }
    Ok(BandRaster {
        grid,
        occupied,
        occupied_touched,
        closures,
        door_cells,
        exterior,
        enclosure_leak,
        elements_in_band,
    })
}

/// Cells 4-connected to the grid border through unblocked cells.
pub fn flood_from_border(g: &GridGeometry, blocked: &[bool]) -> Vec<bool> {
    let (w, h) = (g.width, g.height);
    let mut seen = vec![false; w * h];
    let mut queue = VecDeque::new();
    let push = |i: usize, seen: &mut Vec<bool>, q: &mut VecDeque<usize>| {
        if !blocked[i] && !seen[i] {
            seen[i] = true;
            q.push_back(i);
        }
    };
    for c in 0..w {
        push(c, &mut seen, &mut queue);
        push((h - 1) * w + c, &mut seen, &mut queue);
    }
    for r in 0..h {
        push(r * w, &mut seen, &mut queue);
        push(r * w + w - 1, &mut seen, &mut queue);
    }
    while let Some(i) = queue.pop_front() {
        let (c, r) = (i % w, i / w);
        if c > 0 {
            push(i - 1, &mut seen, &mut queue);
        }
        if c + 1 < w {
            push(i + 1, &mut seen, &mut queue);
        }
        if r > 0 {
            push(i - w, &mut seen, &mut queue);
        }
        if r + 1 < h {
            push(i + w, &mut seen, &mut queue);
        }
    }
    seen
}

/// 4-connected components of the cells where `open` is true: label per cell (0 = not open),
/// and the number of components.
pub fn label_components(g: &GridGeometry, open: &[bool]) -> (Vec<u32>, u32) {
    let (w, h) = (g.width, g.height);
    let mut label = vec![0u32; w * h];
    let mut next = 0u32;
    let mut stack = Vec::new();
    for start in 0..w * h {
        if !open[start] || label[start] != 0 {
            continue;
        }
        next += 1;
        label[start] = next;
        stack.push(start);
        while let Some(i) = stack.pop() {
            let (c, r) = (i % w, i / w);
            let mut visit = |j: usize| {
                if open[j] && label[j] == 0 {
                    label[j] = next;
                    stack.push(j);
                }
            };
            if c > 0 {
                visit(i - 1);
            }
            if c + 1 < w {
                visit(i + 1);
            }
            if r > 0 {
                visit(i - w);
            }
            if r + 1 < h {
                visit(i + w);
            }
        }
    }
    (label, next)
}
