//! Paths for the base: A* over the world grid, kept away from walls by a clearance cost.

use bimscan_maps::grid::rooms::Connectivity;
use std::cmp::Ordering;
use std::collections::BinaryHeap;

use bimscan_maps::grid::morphology::{distance_transform, Mask};
use bimscan_maps::grid::GridGeometry;

use crate::base::SimError;

/// Euclidean distance (m) from every cell centre to the nearest blocked cell centre.
pub fn clearance(g: &GridGeometry, blocked: &[bool]) -> Vec<f64> {
    let mask = Mask {
        width: g.width,
        height: g.height,
        data: blocked.to_vec(),
    };
    distance_transform(&mask)
        .into_iter()
        .map(|d| d as f64 * g.resolution)
        .collect()
}

#[derive(Debug, Clone, Copy, PartialEq)]
struct Node {
    cost: f64,
    index: usize,
}
impl Eq for Node {}
impl Ord for Node {
    fn cmp(&self, o: &Self) -> Ordering {
        o.cost.total_cmp(&self.cost).then(self.index.cmp(&o.index))
    }
}
impl PartialOrd for Node {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}

/// A path for the base with, per point, the axis (radians, either direction) its heading
/// must hold from the previous point to this one: set through passages narrower than the
/// footprint's turning circle, where a base that is not aligned before it enters jams its
/// corners against the jambs.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Route {
    /// Points from the start to the goal (world m).
    pub points: Vec<[f64; 2]>,
    /// Per point: the heading axis to hold on the way to it, or `None`.
    pub hold_axis: Vec<Option<f64>>,
}

/// A* from `start` to `goal` (world m) over cells with clearance ≥ `min_clearance`; the
/// cost grows near walls up to `preferred_clearance` so paths keep to the middle. Returns
/// the path as world points, shortened by line-of-sight where the clearance holds.
pub fn plan(
    g: &GridGeometry,
    clearance: &[f64],
    start: [f64; 2],
    goal: [f64; 2],
    min_clearance: f64,
    preferred_clearance: f64,
) -> Result<Vec<[f64; 2]>, SimError> {
    // No cell is tight below a zero turning clearance: one free stretch, shortcut.
    plan_route(
        g,
        clearance,
        start,
        None,
        goal,
        None,
        min_clearance,
        preferred_clearance,
        0.0,
    )
    .map(|route| route.points)
}

/// [`plan`], then every run of cells with less clearance than `turn_clearance` (the
/// footprint's circumscribed radius: where it cannot turn in place) is driven with one
/// heading: the path's direction at the run's narrowest cell (a door's axis). The point
/// before the run, where the base can still turn, holds that axis too, so the base aligns
/// there and then drives through straight along the A* ridge. A run that ends at the goal
/// holds `goal_yaw` instead (when given): there is no room to turn onto it at the goal; one
/// that starts at the start holds `start_yaw` (no room to turn there either).
#[allow(clippy::too_many_arguments)]
pub fn plan_route(
    g: &GridGeometry,
    clearance: &[f64],
    start: [f64; 2],
    start_yaw: Option<f64>,
    goal: [f64; 2],
    goal_yaw: Option<f64>,
    min_clearance: f64,
    preferred_clearance: f64,
    turn_clearance: f64,
) -> Result<Route, SimError> {
    let cells = astar(
        g,
        clearance,
        start,
        goal,
        min_clearance,
        preferred_clearance,
    )?;
    let pts = centres(g, &cells);
    let n = cells.len();
    let tight: Vec<bool> = cells
        .iter()
        .enumerate()
        .map(|(i, &c)| i > 0 && clearance[c] < turn_clearance)
        .collect();
    let mut route = Route::default();
    let push = |route: &mut Route, p: [f64; 2], axis: Option<f64>| {
        if route.points.last() != Some(&p) {
            route.points.push(p);
            route.hold_axis.push(axis);
        } else if axis.is_some() {
            *route.hold_axis.last_mut().expect("non-empty") = axis;
        }
    };
    let mut i = 0;
    while i < n {
        // Free stretch i..=e (cells the base can turn on), shortened by line of sight.
        let mut e = i;
        while e + 1 < n && !tight[e + 1] {
            e += 1;
        }
        let keep = shortcut(
            g,
            clearance,
            &pts[i..=e],
            &cells[i..=e],
            min_clearance,
            preferred_clearance,
        );
        for &k in &keep {
            push(&mut route, pts[i + k], None);
        }
        if e + 1 >= n {
            break;
        }
        // Tight run a..=b.
        let a = e + 1;
        let mut b = a;
        while b + 1 < n && tight[b + 1] {
            b += 1;
        }
        let m = (a..=b)
            .min_by(|&x, &y| clearance[cells[x]].total_cmp(&clearance[cells[y]]))
            .unwrap_or(a);
        let (from, to) = (
            pts[m.saturating_sub(4).max(a - 1)],
            pts[(m + 4).min(b + 1).min(n - 1)],
        );
        let axis = match (start_yaw, goal_yaw) {
            (Some(y), _) if a == 1 => y,
            (_, Some(y)) if b + 1 == n => y,
            _ => (to[1] - from[1]).atan2(to[0] - from[0]),
        };
        // The turning point before the run holds the axis: align there.
        *route
            .hold_axis
            .last_mut()
            .expect("the run follows a free cell") = Some(axis);
        for k in simplify(&pts[a..=b], g.resolution * 0.5) {
            push(&mut route, pts[a + k], Some(axis));
        }
        if b + 1 < n {
            push(&mut route, pts[b + 1], Some(axis));
        }
        i = b + 1;
    }
    route.points[0] = start;
    route.hold_axis[0] = None;
    *route.points.last_mut().expect("non-empty") = goal;
    Ok(route)
}

/// Indices of `pts` kept by Douglas-Peucker with tolerance `tol` (first and last always).
fn simplify(pts: &[[f64; 2]], tol: f64) -> Vec<usize> {
    fn rec(pts: &[[f64; 2]], lo: usize, hi: usize, tol: f64, out: &mut Vec<usize>) {
        let (a, b) = (pts[lo], pts[hi]);
        let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
        let len = dx.hypot(dy).max(1e-12);
        let far = (lo + 1..hi)
            .map(|i| {
                (
                    i,
                    ((pts[i][0] - a[0]) * dy - (pts[i][1] - a[1]) * dx).abs() / len,
                )
            })
            .max_by(|x, y| x.1.total_cmp(&y.1));
        if let Some((i, d)) = far {
            if d > tol {
                rec(pts, lo, i, tol, out);
                rec(pts, i, hi, tol, out);
                return;
            }
        }
        out.push(hi);
    }
    let mut out = vec![0];
    if pts.len() > 1 {
        rec(pts, 0, pts.len() - 1, tol, &mut out);
    }
    out
}

fn centres(g: &GridGeometry, cells: &[usize]) -> Vec<[f64; 2]> {
    cells
        .iter()
        .map(|&i| g.cell_center(i % g.width, i / g.width))
        .collect()
}

/// A* cells from `start` to `goal` (see [`plan`]).
fn astar(
    g: &GridGeometry,
    clearance: &[f64],
    start: [f64; 2],
    goal: [f64; 2],
    min_clearance: f64,
    preferred_clearance: f64,
) -> Result<Vec<usize>, SimError> {
    let cell = |p: [f64; 2], what: &str| {
        g.cell_of(p[0], p[1]).ok_or_else(|| {
            SimError::Plan(format!(
                "{what} ({:.2}, {:.2}) is outside the map",
                p[0], p[1]
            ))
        })
    };
    let (sc, sr) = cell(start, "start")?;
    let (gc, gr) = cell(goal, "goal")?;
    let (s, t) = (sr * g.width + sc, gr * g.width + gc);
    if clearance[t] < min_clearance {
        return Err(SimError::Plan(format!(
            "goal ({:.2}, {:.2}) has {:.2} m clearance, the footprint needs {min_clearance:.2} m",
            goal[0], goal[1], clearance[t]
        )));
    }
    let res = g.resolution;
    let step_cost = |i: usize, len: f64| {
        let c = clearance[i];
        let penalty = if c < preferred_clearance {
            4.0 * (preferred_clearance - c) / preferred_clearance.max(1e-9)
        } else {
            0.0
        };
        len * (1.0 + penalty)
    };
    let hfun = |i: usize| {
        let (c, r) = ((i % g.width) as f64, (i / g.width) as f64);
        ((c - gc as f64).hypot(r - gr as f64)) * res
    };
    let mut best = vec![f64::INFINITY; g.len()];
    let mut came = vec![usize::MAX; g.len()];
    let mut heap = BinaryHeap::new();
    best[s] = 0.0;
    heap.push(Node {
        cost: hfun(s),
        index: s,
    });
    let (w, h) = (g.width as isize, g.height as isize);
    while let Some(Node { index, .. }) = heap.pop() {
        if index == t {
            break;
        }
        let (c, r) = ((index % g.width) as isize, (index / g.width) as isize);
        for &(dx, dy) in Connectivity::Eight.offsets() {
            let (nc, nr) = (c + dx, r + dy);
            if nc < 0 || nr < 0 || nc >= w || nr >= h {
                continue;
            }
            let j = (nr * w + nc) as usize;
            // The start may sit in a tight spot; everything after it must be clear.
            if clearance[j] < min_clearance {
                continue;
            }
            let len = if dx != 0 && dy != 0 {
                res * std::f64::consts::SQRT_2
            } else {
                res
            };
            let nb = best[index] + step_cost(j, len);
            if nb < best[j] {
                best[j] = nb;
                came[j] = index;
                heap.push(Node {
                    cost: nb + hfun(j),
                    index: j,
                });
            }
        }
    }
    if !best[t].is_finite() {
        return Err(SimError::Plan(format!(
            "no path from ({:.2}, {:.2}) to ({:.2}, {:.2}) with {min_clearance:.2} m clearance",
            start[0], start[1], goal[0], goal[1]
        )));
    }
    let mut cells = vec![t];
    while *cells.last().expect("non-empty") != s {
        cells.push(came[*cells.last().expect("non-empty")]);
    }
    cells.reverse();
    Ok(cells)
}

/// Indices of `pts` (A* cell centres, `cells` their cells) kept when shortcutting while the
/// straight segment keeps the preferred clearance (or the path's own, if less).
fn shortcut(
    g: &GridGeometry,
    clearance: &[f64],
    pts: &[[f64; 2]],
    cells: &[usize],
    min_clearance: f64,
    preferred_clearance: f64,
) -> Vec<usize> {
    let mut out = vec![0];
    let mut k = 0;
    while k + 1 < pts.len() {
        let mut far = k + 1;
        for j in (k + 2..pts.len()).rev().take(200) {
            if segment_clear(
                g,
                clearance,
                pts[k],
                pts[j],
                min_clearance
                    .max(preferred_clearance.min(min_path_clearance(clearance, &cells[k..=j]))),
            ) {
                far = j;
                break;
            }
        }
        out.push(far);
        k = far;
    }
    out
}

fn min_path_clearance(clearance: &[f64], cells: &[usize]) -> f64 {
    cells
        .iter()
        .map(|&i| clearance[i])
        .fold(f64::INFINITY, f64::min)
}

/// True when every cell sampled along the segment has at least `need` clearance.
pub fn segment_clear(
    g: &GridGeometry,
    clearance: &[f64],
    a: [f64; 2],
    b: [f64; 2],
    need: f64,
) -> bool {
    let len = (b[0] - a[0]).hypot(b[1] - a[1]);
    let n = (len / (g.resolution * 0.5)).ceil() as usize + 1;
    (0..=n).all(|k| {
        let s = k as f64 / n as f64;
        g.cell_of(a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1]))
            .is_some_and(|(c, r)| clearance[r * g.width + c] >= need - 1e-9)
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clearance_is_euclidean_and_path_goes_through_the_gap() {
        // 60x40 cells at 0.1 m, a wall at x = 3 m with a 1.2 m gap at y 1.4..2.6.
        let g = GridGeometry {
            width: 60,
            height: 40,
            resolution: 0.1,
            origin: [0.0, 0.0],
        };
        let mut blocked = vec![false; g.len()];
        for r in 0..40 {
            if !(14..26).contains(&r) {
                blocked[r * 60 + 30] = true;
            }
        }
        let cl = clearance(&g, &blocked);
        assert!((cl[5 * 60 + 25] - 0.5).abs() < 1e-6);
        assert!((cl[10 * 60 + 27] - 0.3).abs() < 1e-6);
        let p = plan(&g, &cl, [1.0, 0.5], [5.0, 0.5], 0.4, 0.6).unwrap();
        assert_eq!(p.first(), Some(&[1.0, 0.5]));
        assert_eq!(p.last(), Some(&[5.0, 0.5]));
        for w in p.windows(2).skip(1).take(p.len().saturating_sub(3)) {
            assert!(segment_clear(&g, &cl, w[0], w[1], 0.4), "{w:?}");
        }
        let through = p
            .iter()
            .any(|q| (q[0] - 3.0).abs() < 0.6 && (1.4..2.6).contains(&q[1]));
        assert!(through, "{p:?}");
        assert!(plan(&g, &cl, [1.0, 0.5], [5.0, 0.5], 0.7, 0.8).is_err());
        assert!(plan(&g, &cl, [1.0, 0.5], [50.0, 0.5], 0.4, 0.6).is_err());
    }
}
