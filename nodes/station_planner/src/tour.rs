//! The driving order: shortest paths on the reachable (inflated) grid, nearest neighbour
//! from the start, then 2-opt; and the path through the stations.
//!
//! Paths run on a coarser copy of the reachable mask (`tour_cell_m`, a block is passable when
//! any of its cells is reachable: reachable cells keep the robot's inscribed radius from
//! every wall, so a block never joins both sides of a wall). Distances are exact shortest
//! 8-connected paths there (Dial's bucket queue with integer edge costs 10 and 14).

use rayon::prelude::*;

use bimscan_maps::grid::morphology::Mask;

/// The coarse grid the tour runs on. Blocks are stored with a one-block impassable border
/// so that the search's neighbour steps need no bounds checks.
#[derive(Debug, Clone)]
pub struct TourGrid {
    factor: usize,
    /// Padded width (blocks + 2).
    width: usize,
    passable: Vec<bool>,
    /// Per padded block, the reachable fine cell nearest its centre (for path output).
    rep: Vec<u32>,
    fine_width: usize,
    /// Index steps to the 8 neighbours and their costs.
    steps: [(isize, u32); 8],
}

const UNREACHED: u32 = u32::MAX;

impl TourGrid {
    /// Coarsens `reachable` by `factor` cells per block edge.
    pub fn new(reachable: &Mask, factor: usize) -> Self {
        let f = factor.max(1);
        let (w, h) = (
            reachable.width.div_ceil(f) + 2,
            reachable.height.div_ceil(f) + 2,
        );
        let mut passable = vec![false; w * h];
        let mut rep = vec![u32::MAX; w * h];
        let mut best = vec![usize::MAX; w * h];
        let centre = (f as isize - 1) / 2;
        for (i, &ok) in reachable.data.iter().enumerate() {
            if !ok {
                continue;
            }
            let (c, r) = (i % reachable.width, i / reachable.width);
            let b = (r / f + 1) * w + c / f + 1;
            passable[b] = true;
            let d = ((c % f) as isize - centre).unsigned_abs()
                + ((r % f) as isize - centre).unsigned_abs();
            if d < best[b] {
                best[b] = d;
                rep[b] = i as u32;
            }
        }
        let wi = w as isize;
        Self {
            factor: f,
            width: w,
            passable,
            rep,
            fine_width: reachable.width,
            steps: [
                (1, 10),
                (-1, 10),
                (wi, 10),
                (-wi, 10),
                (wi + 1, 14),
                (wi - 1, 14),
                (-wi + 1, 14),
                (-wi - 1, 14),
            ],
        }
    }

    /// Blocks in the grid (with the border).
    pub fn blocks(&self) -> usize {
        self.passable.len()
    }

    fn block_of(&self, cell: (usize, usize)) -> usize {
        (cell.1 / self.factor + 1) * self.width + cell.0 / self.factor + 1
    }

    /// Shortest-path costs (10 per straight block step, 14 per diagonal) from `src`, and
    /// optionally the predecessor of each block. The search ends once every block of
    /// `stop_at` is settled (blocks it did not settle then keep [`UNREACHED`]).
    fn dijkstra(&self, src: usize, want_parent: bool, stop_at: &[usize]) -> (Vec<u32>, Vec<u32>) {
        let n = self.passable.len();
        let mut dist = vec![UNREACHED; n];
        let mut parent = if want_parent {
            vec![UNREACHED; n]
        } else {
            Vec::new()
        };
        let mut wanted = vec![false; if stop_at.is_empty() { 0 } else { n }];
        let mut left = 0usize;
        for &b in stop_at {
            if !wanted[b] {
                wanted[b] = true;
                left += 1;
            }
        }
        // Dial: buckets indexed by cost modulo 15 (largest edge 14).
        let mut buckets: Vec<Vec<u32>> = vec![Vec::new(); 15];
        dist[src] = 0;
        buckets[0].push(src as u32);
        let mut cur = 0u32;
        let mut pending = 1usize;
        while pending > 0 {
            let slot = (cur % 15) as usize;
            while let Some(b) = buckets[slot].pop() {
                pending -= 1;
                let b = b as usize;
                if dist[b] != cur {
                    continue;
                }
                if !wanted.is_empty() && wanted[b] {
                    wanted[b] = false;
                    left -= 1;
                    if left == 0 {
                        return (dist, parent);
                    }
                }
                for &(step, cost) in &self.steps {
                    // The border is impassable, so a passable block's neighbours exist.
                    let j = (b as isize + step) as usize;
                    if !self.passable[j] {
                        continue;
                    }
                    let nd = cur + cost;
                    if nd < dist[j] {
                        dist[j] = nd;
                        if want_parent {
                            parent[j] = b as u32;
                        }
                        buckets[(nd % 15) as usize].push(j as u32);
                        pending += 1;
                    }
                }
            }
            cur += 1;
        }
        (dist, parent)
    }

    /// Driving distance matrix between `cells` in metres (`f64::INFINITY` when unreachable).
    pub fn distances(&self, cells: &[(usize, usize)], resolution: f64) -> Vec<Vec<f64>> {
        let blocks: Vec<usize> = cells.iter().map(|&c| self.block_of(c)).collect();
        let scale = self.factor as f64 * resolution / 10.0;
        blocks
            .par_iter()
            .map(|&src| {
                if !self.passable[src] {
                    return vec![f64::INFINITY; blocks.len()];
                }
                let (dist, _) = self.dijkstra(src, false, &blocks);
                blocks
                    .iter()
                    .map(|&b| {
                        if dist[b] == UNREACHED {
                            f64::INFINITY
                        } else {
                            dist[b] as f64 * scale
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// Fine cells along a shortest path from `a` to `b` (both included).
    pub fn path(&self, a: (usize, usize), b: (usize, usize)) -> Vec<(usize, usize)> {
        self.path_and_length(a, b, 1.0).0
    }

    /// [`TourGrid::path`] and its length in metres on a grid of `resolution`
    /// (`f64::INFINITY` when `b` cannot be reached).
    pub fn path_and_length(
        &self,
        a: (usize, usize),
        b: (usize, usize),
        resolution: f64,
    ) -> (Vec<(usize, usize)>, f64) {
        let (sa, sb) = (self.block_of(a), self.block_of(b));
        let (dist, parent) = if self.passable[sa] {
            self.dijkstra(sa, true, &[sb])
        } else {
            (vec![UNREACHED; self.passable.len()], Vec::new())
        };
        let mut blocks = Vec::new();
        let length = if dist[sb] == UNREACHED {
            f64::INFINITY
        } else {
            let mut cur = sb;
            while cur != sa {
                blocks.push(cur);
                cur = parent[cur] as usize;
            }
            dist[sb] as f64 * self.factor as f64 * resolution / 10.0
        };
        blocks.reverse();
        let mut out = vec![a];
        // The end block is represented by b itself.
        if let Some((_, middle)) = blocks.split_last() {
            for &blk in middle {
                let i = self.rep[blk] as usize;
                out.push((i % self.fine_width, i / self.fine_width));
            }
        }
        if b != a {
            out.push(b);
        }
        (out, length)
    }
}

/// An open tour from point 0 through all points: nearest neighbour, then 2-opt (segment
/// reversals; the start stays first, the end is free). Returns the visiting order
/// (starting with 0) and its length.
pub fn order(d: &[Vec<f64>]) -> (Vec<usize>, f64) {
    let n = d.len();
    if n == 0 {
        return (Vec::new(), 0.0);
    }
    let mut tour = vec![0usize];
    let mut used = vec![false; n];
    used[0] = true;
    for _ in 1..n {
        let last = *tour.last().unwrap_or(&0);
        let next = (0..n)
            .filter(|&j| !used[j])
            .min_by(|&a, &b| d[last][a].total_cmp(&d[last][b]));
        let Some(next) = next else { break };
        used[next] = true;
        tour.push(next);
    }
    let cost = |a: usize, b: usize| d[a][b];
    let mut improved = true;
    while improved {
        improved = false;
        for i in 1..n.saturating_sub(1) {
            for j in i + 1..n {
                let before = cost(tour[i - 1], tour[i])
                    + if j + 1 < n {
                        cost(tour[j], tour[j + 1])
                    } else {
                        0.0
                    };
                let after = cost(tour[i - 1], tour[j])
                    + if j + 1 < n {
                        cost(tour[i], tour[j + 1])
                    } else {
                        0.0
                    };
                if after + 1e-9 < before {
                    tour[i..=j].reverse();
                    improved = true;
                }
            }
        }
    }
    let len = tour.windows(2).map(|w| d[w[0]][w[1]]).sum();
    (tour, len)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn two_opt_untangles_a_crossing() {
        // Points on a line at 0, 3, 1, 2: the best open tour from 0 is 0 1 2 3 by position.
        let x = [0.0f64, 3.0, 1.0, 2.0];
        let d: Vec<Vec<f64>> = x
            .iter()
            .map(|a| x.iter().map(|b| (a - b).abs()).collect())
            .collect();
        let (t, len) = order(&d);
        assert_eq!(t, vec![0, 2, 3, 1]);
        assert!((len - 3.0).abs() < 1e-12);
    }

    #[test]
    fn paths_go_around_a_wall() {
        // 40 x 20 free with a wall at column 20 from row 0 to 15: the path must go over it.
        let mut m = Mask::new(40, 20);
        m.data.iter_mut().for_each(|b| *b = true);
        for r in 0..16 {
            m.set(20, r, false);
        }
        let g = TourGrid::new(&m, 1);
        let d = g.distances(&[(10, 2), (30, 2)], 1.0);
        // Straight line is 20; the 8-connected way around the wall end (row 16) is twice
        // (10 diagonal + 4 straight steps) = 2 * (10 * 1.4 + 4) = 36.
        assert!((d[0][1] - 36.0).abs() < 1e-9, "{}", d[0][1]);
        let p = g.path((10, 2), (30, 2));
        assert!(p.iter().all(|&(c, r)| m.get(c, r)));
        assert!(p.iter().any(|&(_, r)| r >= 16));
    }
}
