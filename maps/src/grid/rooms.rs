//! Room segmentation of an occupancy grid (seed 001, Fig. 3): close the doors by growing
//! the walls with a disc a little wider than the widest door, label the connected free
//! regions that remain (the room cores), merge tiny fragments into their neighbour, then
//! give every free cell back to the core it is geodesically nearest to (a marker-based
//! watershed). Where two rooms meet is a door.
//!
//! Why the dilation and not the full closing: a closing (dilate, then erode) seals a gap of
//! width g in a wall of thickness t only when `t > 2 (r − sqrt(r² − g²/4))` — a disc can cover
//! the middle of the gap from the room side — so with ordinary 0.1-0.2 m walls and 0.9 m
//! doors it leaves the doors open. Dilating the walls by `r ≥ g/2` seals every gap up to g
//! whatever the wall thickness; growing the labels back restores the cells it took.

use std::collections::VecDeque;

use super::morphology::{dilate, Element, Mask};
use super::OccupancyGrid;

/// Neighbourhood of connected-component labelling.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Connectivity {
    /// Edge neighbours.
    Four,
    /// Edge and corner neighbours.
    Eight,
}

impl Connectivity {
    /// The (column, row) steps to the neighbours: edges first, then corners.
    pub fn offsets(self) -> &'static [(isize, isize)] {
        match self {
            Connectivity::Four => &[(1, 0), (-1, 0), (0, 1), (0, -1)],
            Connectivity::Eight => &[
                (1, 0),
                (-1, 0),
                (0, 1),
                (0, -1),
                (1, 1),
                (1, -1),
                (-1, 1),
                (-1, -1),
            ],
        }
    }
}

/// Connected components: `labels[i]` is 0 for unset cells, else the component 1..=count.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Components {
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// Per cell, 0 or the component label.
    pub labels: Vec<u32>,
    /// Number of components.
    pub count: u32,
}

/// Labels the connected regions of set cells, in row-major order of their first cell.
///
/// Two passes over runs of set cells (a run is a maximal horizontal stretch): each run is
/// joined (union-find) with the runs of the row above it touches, then the roots are
/// numbered in the order their first run appears, so the labels are those a flood fill in
/// row-major order would give, at a fraction of its cost.
pub fn label_components(mask: &Mask, connectivity: Connectivity) -> Components {
    let (w, h) = (mask.width, mask.height);
    let mut labels = vec![0u32; w * h];
    // Runs as (row, first col, end col exclusive), in row-major order.
    let mut runs: Vec<(u32, u32, u32)> = Vec::new();
    // Index of the first run of each row (and one past the last row).
    let mut row_start = Vec::with_capacity(h + 1);
    for r in 0..h {
        row_start.push(runs.len());
        let row = &mask.data[r * w..(r + 1) * w];
        let mut c = 0;
        while c < w {
            if !row[c] {
                c += 1;
                continue;
            }
            let start = c;
            while c < w && row[c] {
                c += 1;
            }
            runs.push((r as u32, start as u32, c as u32));
        }
    }
    row_start.push(runs.len());
    let mut parent: Vec<u32> = (0..runs.len() as u32).collect();
    fn find(parent: &mut [u32], mut x: u32) -> u32 {
        while parent[x as usize] != x {
            let up = parent[parent[x as usize] as usize];
            parent[x as usize] = up;
            x = up;
        }
        x
    }
    // Corner neighbours widen the overlap test by one cell.
    let reach = u32::from(connectivity == Connectivity::Eight);
    for r in 1..h {
        let (above, here) = (
            row_start[r - 1]..row_start[r],
            row_start[r]..row_start[r + 1],
        );
        let mut k = above.start;
        for i in here {
            let (_, a, b) = runs[i];
            // Runs above ending before this one starts (widened) can touch no later run.
            while k < above.end && runs[k].2 + reach <= a {
                k += 1;
            }
            let mut m = k;
            while m < above.end && runs[m].1 < b + reach {
                let (x, y) = (find(&mut parent, i as u32), find(&mut parent, m as u32));
                if x != y {
                    // The earlier run stays the root, so a root is its component's first run.
                    let (lo, hi) = (x.min(y), x.max(y));
                    parent[hi as usize] = lo;
                }
                m += 1;
            }
        }
    }
    let mut label_of_root = vec![0u32; runs.len()];
    let mut count = 0u32;
    for (i, &(r, a, b)) in runs.iter().enumerate() {
        let root = find(&mut parent, i as u32) as usize;
        if label_of_root[root] == 0 {
            count += 1;
            label_of_root[root] = count;
        }
        let base = r as usize * w;
        labels[base + a as usize..base + b as usize].fill(label_of_root[root]);
    }
    Components {
        width: w,
        height: h,
        labels,
        count,
    }
}

/// Parameters of [`segment_rooms`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RoomParams {
    /// Widest door opening to close, metres (the closing disc's diameter is a little more).
    pub door_width_m: f64,
    /// Regions smaller than this are fragments and join their neighbour, m².
    pub min_room_area_m2: f64,
}

impl Default for RoomParams {
    fn default() -> Self {
        Self {
            door_width_m: 1.0,
            min_room_area_m2: 1.0,
        }
    }
}

/// One room.
#[derive(Debug, Clone, PartialEq)]
pub struct Room {
    /// Label in [`RoomMap::labels`] (1-based).
    pub label: u32,
    /// Free cells of the room.
    pub cells: usize,
    /// Area in m².
    pub area_m2: f64,
    /// Centroid of its cells, frame coordinates.
    pub centroid: [f64; 2],
    /// Indices into [`RoomMap::doors`].
    pub doors: Vec<usize>,
}

/// One door: an opening the closing filled that joins two rooms.
#[derive(Debug, Clone, PartialEq)]
pub struct Door {
    /// Centre of the opening's cells, frame coordinates.
    pub center: [f64; 2],
    /// Width across the opening, metres (from the principal axis of its cells).
    pub width_m: f64,
    /// The two room labels it joins (smaller first).
    pub rooms: (u32, u32),
}

/// The result of [`segment_rooms`].
#[derive(Debug, Clone, PartialEq)]
pub struct RoomMap {
    /// Cells along x.
    pub width: usize,
    /// Cells along y.
    pub height: usize,
    /// Per cell: 0 for non-free cells, else the room label.
    pub labels: Vec<u32>,
    /// Rooms, `rooms[k].label == k + 1`.
    pub rooms: Vec<Room>,
    /// Doors between rooms.
    pub doors: Vec<Door>,
}

/// Splits the free space of `grid` into rooms.
pub fn segment_rooms(grid: &OccupancyGrid, params: &RoomParams) -> RoomMap {
    let g = grid.geometry;
    let (w, h) = (g.width, g.height);
    let free = Mask::free(grid);
    let walls = Mask::occupied(grid);
    // A disc of diameter slightly over the door width bridges any opening up to it.
    let radius = (0.5 * params.door_width_m / g.resolution + 0.75).max(0.0);
    let grown = dilate(&walls, Element::Disc { radius });
    let cores = free.and(&grown.not());
    let comps = label_components(&cores, Connectivity::Four);
    let cell_area = g.resolution * g.resolution;
    let min_cells = (params.min_room_area_m2 / cell_area).ceil() as usize;

    // Keep components that are big enough; the others become unlabelled and are grown into.
    let mut sizes = vec![0usize; comps.count as usize + 1];
    for &l in &comps.labels {
        sizes[l as usize] += 1;
    }
    let mut remap = vec![0u32; comps.count as usize + 1];
    let mut next = 0u32;
    for l in 1..=comps.count as usize {
        if sizes[l] >= min_cells.max(1) {
            next += 1;
            remap[l] = next;
        }
    }
    let mut labels: Vec<u32> = comps.labels.iter().map(|&l| remap[l as usize]).collect();
    // A map whose free space is all fragments (a tiny map) is one room.
    if next == 0 {
        if let Some(first) = free.data.iter().position(|&b| b) {
            labels[first] = 1;
            next = 1;
        }
    }
    grow_labels(&free, &mut labels);
    // Free regions no core reaches (closets sealed off by the growth, say) become rooms of
    // their own when big enough, else stay unlabelled.
    let leftover = Mask {
        width: w,
        height: h,
        data: free
            .data
            .iter()
            .zip(&labels)
            .map(|(&f, &l)| f && l == 0)
            .collect(),
    };
    let rest = label_components(&leftover, Connectivity::Four);
    if rest.count > 0 {
        let mut rest_sizes = vec![0usize; rest.count as usize + 1];
        for &l in &rest.labels {
            rest_sizes[l as usize] += 1;
        }
        let mut rest_map = vec![0u32; rest.count as usize + 1];
        for l in 1..=rest.count as usize {
            if rest_sizes[l] >= min_cells.max(1) {
                next += 1;
                rest_map[l] = next;
            }
        }
        for (lab, &r) in labels.iter_mut().zip(&rest.labels) {
            if r != 0 {
                *lab = rest_map[r as usize];
            }
        }
    }

    // Doors: 8-connected groups of cells where two rooms touch, one group per room pair.
    let mut boundary = Mask::new(w, h);
    let mut pair_of = vec![(0u32, 0u32); w * h];
    for r in 0..h {
        for c in 0..w {
            let i = r * w + c;
            let a = labels[i];
            if a == 0 {
                continue;
            }
            for (dc, dr) in [(1isize, 0isize), (0, 1)] {
                let (nc, nr) = (c as isize + dc, r as isize + dr);
                if nc >= w as isize || nr >= h as isize {
                    continue;
                }
                let j = nr as usize * w + nc as usize;
                let b = labels[j];
                if b != 0 && b != a {
                    let pair = (a.min(b), a.max(b));
                    for k in [i, j] {
                        boundary.data[k] = true;
                        pair_of[k] = pair;
                    }
                }
            }
        }
    }
    let groups = label_components(&boundary, Connectivity::Eight);
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); groups.count as usize + 1];
    for (i, &l) in groups.labels.iter().enumerate() {
        if l != 0 {
            members[l as usize].push(i);
        }
    }
    let mut doors = Vec::new();
    for cells in members.iter().skip(1) {
        // A group may hold several pairs where three rooms meet; the majority pair names it.
        let mut pairs: Vec<((u32, u32), usize)> = Vec::new();
        for &i in cells {
            match pairs.iter_mut().find(|p| p.0 == pair_of[i]) {
                Some(p) => p.1 += 1,
                None => pairs.push((pair_of[i], 1)),
            }
        }
        pairs.sort_by_key(|p| std::cmp::Reverse(p.1));
        let (center, width_m) = principal_extent(cells, w, g.resolution, g.origin);
        doors.push(Door {
            center,
            width_m,
            rooms: pairs[0].0,
        });
    }

    let mut rooms: Vec<Room> = (1..=next)
        .map(|label| Room {
            label,
            cells: 0,
            area_m2: 0.0,
            centroid: [0.0, 0.0],
            doors: Vec::new(),
        })
        .collect();
    let mut sums = vec![[0.0f64; 2]; next as usize];
    for (i, &l) in labels.iter().enumerate() {
        if l != 0 {
            let k = l as usize - 1;
            rooms[k].cells += 1;
            let p = g.cell_center(i % w, i / w);
            sums[k][0] += p[0];
            sums[k][1] += p[1];
        }
    }
    for (room, s) in rooms.iter_mut().zip(&sums) {
        room.area_m2 = room.cells as f64 * cell_area;
        if room.cells > 0 {
            room.centroid = [s[0] / room.cells as f64, s[1] / room.cells as f64];
        }
    }
    for (d, door) in doors.iter().enumerate() {
        rooms[door.rooms.0 as usize - 1].doors.push(d);
        rooms[door.rooms.1 as usize - 1].doors.push(d);
    }
    RoomMap {
        width: w,
        height: h,
        labels,
        rooms,
        doors,
    }
}

/// Gives every unlabelled cell of `free` the label of the nearest labelled cell through free
/// space (multi-source breadth-first search, 4-connected). Cells of free regions without
/// any label stay 0.
pub fn grow_labels(free: &Mask, labels: &mut [u32]) {
    let (w, h) = (free.width, free.height);
    let mut queue: VecDeque<usize> = labels
        .iter()
        .enumerate()
        .filter(|(_, &l)| l != 0)
        .map(|(i, _)| i)
        .collect();
    while let Some(i) = queue.pop_front() {
        let (c, r) = (i % w, i / w);
        let l = labels[i];
        let mut try_cell = |j: usize| {
            if free.data[j] && labels[j] == 0 {
                labels[j] = l;
                queue.push_back(j);
            }
        };
        if c + 1 < w {
            try_cell(i + 1);
        }
        if c > 0 {
            try_cell(i - 1);
        }
        if r + 1 < h {
            try_cell(i + w);
        }
        if r > 0 {
            try_cell(i - w);
        }
    }
}

/// Centre and length along the principal axis of a set of cells (a bar of n cells has
/// variance `(n² − 1) / 12`, so `n = sqrt(12 λ_max + 1)`).
fn principal_extent(cells: &[usize], w: usize, res: f64, origin: [f64; 2]) -> ([f64; 2], f64) {
    let n = cells.len() as f64;
    let pts = cells.iter().map(|&i| ((i % w) as f64, (i / w) as f64));
    let (sx, sy) = pts.clone().fold((0.0, 0.0), |a, p| (a.0 + p.0, a.1 + p.1));
    let (mx, my) = (sx / n, sy / n);
    let (mut cxx, mut cyy, mut cxy) = (0.0, 0.0, 0.0);
    for (x, y) in pts {
        cxx += (x - mx) * (x - mx);
        cyy += (y - my) * (y - my);
        cxy += (x - mx) * (y - my);
    }
    let (cxx, cyy, cxy) = (cxx / n, cyy / n, cxy / n);
    let tr = cxx + cyy;
    let det = cxx * cyy - cxy * cxy;
    let lmax = 0.5 * tr + (0.25 * tr * tr - det).max(0.0).sqrt();
    let center = [origin[0] + (mx + 0.5) * res, origin[1] + (my + 0.5) * res];
    (center, (12.0 * lmax + 1.0).sqrt() * res)
}

#[cfg(test)]
mod tests {
    use super::super::{GridGeometry, FREE, OCCUPIED, UNKNOWN};
    use super::*;

    /// A 2.75 m x 3 m and a 3 m x 3 m room side by side, joined by a door of `door` metres, at 0.05 m.
    fn two_rooms(door: f64) -> OccupancyGrid {
        let res = 0.05;
        let geometry = GridGeometry {
            width: 140,
            height: 80,
            resolution: res,
            origin: [0.0, 0.0],
        };
        let mut g = OccupancyGrid::filled(geometry, UNKNOWN);
        for r in 5..75 {
            for c in 5..135 {
                let wall =
                    !(10..70).contains(&r) || !(10..130).contains(&c) || (65..70).contains(&c);
                g.set(c, r, if wall { OCCUPIED } else { FREE });
            }
        }
        let half = (door / res / 2.0).round() as usize;
        for r in 40 - half..40 + half {
            for c in 65..70 {
                g.set(c, r, FREE);
            }
        }
        g
    }

    #[test]
    fn labels_four_and_eight_connected_regions() {
        let mut m = Mask::new(4, 4);
        m.set(0, 0, true);
        m.set(1, 1, true);
        m.set(3, 3, true);
        assert_eq!(label_components(&m, Connectivity::Four).count, 3);
        let eight = label_components(&m, Connectivity::Eight);
        assert_eq!(eight.count, 2);
        assert_eq!(eight.labels[0], eight.labels[5]);
    }

    #[test]
    fn run_labelling_matches_a_flood_fill_in_row_major_order() {
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        for case in 0..60 {
            let (w, h) = (1 + case % 17, 1 + (case * 7) % 23);
            let mut m = Mask::new(w, h);
            for v in m.data.iter_mut() {
                seed ^= seed << 13;
                seed ^= seed >> 7;
                seed ^= seed << 17;
                *v = seed % 100 < 55;
            }
            for conn in [Connectivity::Four, Connectivity::Eight] {
                // Reference: flood fill from each unlabelled set cell in row-major order.
                let mut want = vec![0u32; w * h];
                let mut n = 0;
                for s in 0..w * h {
                    if !m.data[s] || want[s] != 0 {
                        continue;
                    }
                    n += 1;
                    want[s] = n;
                    let mut stack = vec![s];
                    while let Some(i) = stack.pop() {
                        let (c, r) = ((i % w) as isize, (i / w) as isize);
                        for &(dc, dr) in conn.offsets() {
                            let (nc, nr) = (c + dc, r + dr);
                            if m.get_or_unset(nc, nr) {
                                let j = nr as usize * w + nc as usize;
                                if want[j] == 0 {
                                    want[j] = n;
                                    stack.push(j);
                                }
                            }
                        }
                    }
                }
                let got = label_components(&m, conn);
                assert_eq!(got.count, n, "{w}x{h} {conn:?}");
                assert_eq!(got.labels, want, "{w}x{h} {conn:?}");
            }
        }
    }

    #[test]
    fn a_door_splits_two_rooms_and_is_found() {
        let g = two_rooms(0.9);
        let rooms = segment_rooms(
            &g,
            &RoomParams {
                door_width_m: 1.0,
                min_room_area_m2: 1.0,
            },
        );
        assert_eq!(rooms.rooms.len(), 2, "{:?}", rooms.rooms);
        assert_eq!(rooms.doors.len(), 1, "{:?}", rooms.doors);
        let d = &rooms.doors[0];
        assert_eq!(d.rooms, (1, 2));
        assert!(
            (d.center[0] - 3.375).abs() < 0.1 && (d.center[1] - 2.0).abs() < 0.1,
            "{d:?}"
        );
        assert!((d.width_m - 0.9).abs() < 0.15, "door width {}", d.width_m);
        // Every free cell belongs to a room; the rooms are 2.75 m x 3 m and 3 m x 3 m, plus
        // their share of the 0.225 m² doorway.
        let free = Mask::free(&g);
        assert!(free
            .data
            .iter()
            .zip(&rooms.labels)
            .all(|(&f, &l)| f == (l != 0)));
        for (room, core) in rooms.rooms.iter().zip([8.25, 9.0]) {
            assert!(
                room.area_m2 >= core && room.area_m2 <= core + 0.225,
                "{room:?}"
            );
            assert_eq!(room.doors, vec![0]);
        }
    }

    #[test]
    fn an_opening_wider_than_the_door_width_is_not_a_door() {
        let g = two_rooms(2.0);
        let rooms = segment_rooms(
            &g,
            &RoomParams {
                door_width_m: 1.0,
                min_room_area_m2: 1.0,
            },
        );
        assert_eq!(rooms.rooms.len(), 1);
        assert!(rooms.doors.is_empty());
    }

    #[test]
    fn fragments_join_their_neighbour() {
        let mut g = two_rooms(0.9);
        // A 0.4 m x 0.4 m niche cut into the top wall of the left room, with a 0.3 m mouth.
        for r in 70..72 {
            for c in 30..36 {
                g.set(c, r, FREE);
            }
        }
        for r in 72..74 {
            for c in 28..38 {
                g.set(c, r, FREE);
            }
        }
        let rooms = segment_rooms(
            &g,
            &RoomParams {
                door_width_m: 1.0,
                min_room_area_m2: 1.0,
            },
        );
        assert_eq!(rooms.rooms.len(), 2);
        assert_ne!(rooms.labels[73 * 140 + 30], 0);
        assert_eq!(rooms.labels[73 * 140 + 30], rooms.labels[40 * 140 + 30]);
    }
}
