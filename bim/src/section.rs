//! Horizontal sections of meshes as closed plan loops (space footprints, door cuts).

use std::collections::HashMap;

use bimscan_maps::grid::raster::{polygon_area, section_segments, Triangle};

use crate::mesh::TriMesh;

/// Plan loops of the section of `mesh` at world height `z`, chained from the section
/// segments (endpoints matched at 0.1 mm). Open chains are dropped; loops are returned with
/// their signed area (counter-clockwise positive), largest |area| first.
pub fn section_loops(mesh: &TriMesh, z: f64) -> Vec<Vec<[f64; 2]>> {
    let tris: Vec<Triangle> = mesh.triangle_soup().collect();
    let segs = section_segments(&tris, z + 1.234e-7);
    let key = |p: [f64; 2]| ((p[0] * 1e4).round() as i64, (p[1] * 1e4).round() as i64);
    let mut by_start: HashMap<(i64, i64), Vec<usize>> = HashMap::new();
    for (i, s) in segs.iter().enumerate() {
        by_start.entry(key(s[0])).or_default().push(i);
        by_start.entry(key(s[1])).or_default().push(i);
    }
    let mut used = vec![false; segs.len()];
    let mut loops = Vec::new();
    for first in 0..segs.len() {
        if used[first] {
            continue;
        }
        used[first] = true;
        let start = key(segs[first][0]);
        let mut pts = vec![segs[first][0], segs[first][1]];
        let mut end = key(segs[first][1]);
        let mut closed = false;
        for _ in 0..segs.len() {
            if end == start {
                closed = true;
                break;
            }
            let Some(next) = by_start
                .get(&end)
                .and_then(|c| c.iter().copied().find(|&j| !used[j]))
            else {
                break;
            };
            used[next] = true;
            let s = segs[next];
            let other = if key(s[0]) == end { s[1] } else { s[0] };
            pts.push(other);
            end = key(other);
        }
        if closed && pts.len() >= 4 {
            pts.pop();
            if polygon_area(&pts).abs() > 1e-6 {
                loops.push(pts);
            }
        }
    }
    loops.sort_by(|a, b| polygon_area(b).abs().total_cmp(&polygon_area(a).abs()));
    loops
}

/// A point inside the largest loop (even-odd over all loops), for labelling rooms: the
/// midpoint of the widest interior span on the horizontal line through the loop's centroid
/// height.
pub fn interior_point(loops: &[Vec<[f64; 2]>]) -> Option<[f64; 2]> {
    let main = loops.first()?;
    let (ymin, ymax) = main
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), p| {
            (a.min(p[1]), b.max(p[1]))
        });
    let mut best: Option<([f64; 2], f64)> = None;
    for k in 1..8 {
        let y = ymin + (ymax - ymin) * k as f64 / 8.0 + 1.1e-7;
        let mut xs: Vec<f64> = Vec::new();
        for l in loops {
            for i in 0..l.len() {
                let (a, b) = (l[i], l[(i + 1) % l.len()]);
                if (a[1] > y) != (b[1] > y) {
                    xs.push(a[0] + (y - a[1]) * (b[0] - a[0]) / (b[1] - a[1]));
                }
            }
        }
        xs.sort_by(f64::total_cmp);
        for pair in xs.chunks_exact(2) {
            let w = pair[1] - pair[0];
            if best.is_none_or(|(_, bw)| w > bw) {
                best = Some(([(pair[0] + pair[1]) * 0.5, y], w));
            }
        }
    }
    best.map(|(p, _)| p)
}
