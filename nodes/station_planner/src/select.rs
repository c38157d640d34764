//! Choosing stations from the candidates: greedy per room (seed 001, Algorithm 1) to a
//! coverage target, a global verification pass that closes every remaining gap in the
//! coverable wall surface, then redundancy removal; every pick keeps the registration
//! overlap with an earlier station.
//!
//! Gains only shrink as stations are added (coverage is submodular), so the greedy steps
//! use lazy evaluation: a heap of stale upper bounds, re-scored when popped.

use std::collections::{BinaryHeap, VecDeque};

use crate::visibility::{Coverage, Targets};

/// Inputs of [`select`].
#[derive(Debug, Clone, Copy)]
pub struct SelectParams {
    /// Per-room wall coverage to reach before moving on (0..1].
    pub room_target: f64,
    /// Weight of a floor sample relative to a wall cell.
    pub floor_weight: f64,
    /// Registration: shared wall cells with an earlier station ...
    pub min_overlap_wall: usize,
    /// ... or shared floor samples.
    pub min_overlap_floor: usize,
}

/// What [`select`] chose and how.
#[derive(Debug, Clone, Default)]
pub struct Selection {
    /// Chosen candidate indices, in selection order (fixed ones first).
    pub stations: Vec<usize>,
    /// Per target: seen by at least one candidate.
    pub coverable: Vec<bool>,
    /// Per target: number of chosen stations that see it.
    pub seen_by: Vec<u16>,
    /// Stations picked by the per-room greedy.
    pub from_rooms: usize,
    /// Stations the verification pass added.
    pub from_verification: usize,
    /// Stations removed as redundant.
    pub removed: usize,
    /// Stations (indices into `stations`) with no earlier partner to register with.
    pub unregistered: Vec<usize>,
}

const SCALE: f64 = 1000.0;

struct Ctx<'a> {
    cov: &'a Coverage,
    targets: &'a Targets,
    p: SelectParams,
    floor_w: u64,
}

impl Ctx<'_> {
    fn overlap(&self, a: usize, b: usize) -> (usize, usize) {
        let (la, lb) = (self.cov.of(a), self.cov.of(b));
        let (mut i, mut j, mut walls, mut floor) = (0, 0, 0, 0);
        while i < la.len() && j < lb.len() {
            match la[i].cmp(&lb[j]) {
                std::cmp::Ordering::Less => i += 1,
                std::cmp::Ordering::Greater => j += 1,
                std::cmp::Ordering::Equal => {
                    if self.targets.is_wall(la[i]) {
                        walls += 1;
                    } else {
                        floor += 1;
                    }
                    i += 1;
                    j += 1;
                }
            }
        }
        (walls, floor)
    }

    fn registers(&self, a: usize, b: usize) -> bool {
        let (w, f) = self.overlap(a, b);
        w >= self.p.min_overlap_wall || f >= self.p.min_overlap_floor
    }

    fn registers_with_any(&self, k: usize, chosen: &[usize]) -> bool {
        chosen.is_empty() || chosen.iter().any(|&s| self.registers(k, s))
    }
}

/// Lazy greedy: repeatedly takes the candidate of `pool` with the largest `gain` (which
/// must only shrink as `seen_by` grows) that registers with an earlier station, until
/// `done` says so or nothing gains. Returns how many it added.
#[allow(clippy::too_many_arguments)]
fn lazy_greedy(
    ctx: &Ctx,
    pool: &[usize],
    chosen: &mut Vec<usize>,
    seen_by: &mut [u16],
    gain: &dyn Fn(usize, &[u16]) -> u64,
    done: &dyn Fn(&[u16], &[usize]) -> bool,
    must_pick_one: bool,
    unregistered: &mut Vec<usize>,
) -> usize {
    let mut heap: BinaryHeap<(u64, std::cmp::Reverse<usize>)> = pool
        .iter()
        .map(|&k| (gain(k, seen_by), std::cmp::Reverse(k)))
        .filter(|g| g.0 > 0 || must_pick_one)
        .collect();
    let mut deferred: Vec<(u64, usize)> = Vec::new();
    let mut added = 0;
    loop {
        if done(seen_by, chosen) && (!must_pick_one || added > 0) {
            break;
        }
        let Some((bound, std::cmp::Reverse(k))) = heap.pop() else {
            // Nothing registers: take the best deferred one and record it.
            let Some(&(g, k)) = deferred.iter().max_by_key(|d| d.0) else {
                break;
            };
            if g == 0 && !(must_pick_one && added == 0) {
                break;
            }
            unregistered.push(chosen.len());
            take(ctx, k, chosen, seen_by);
            added += 1;
            deferred.retain(|d| d.1 != k);
            heap.extend(
                deferred
                    .drain(..)
                    .map(|(_, k)| (gain(k, seen_by), std::cmp::Reverse(k))),
            );
            continue;
        };
        let g = gain(k, seen_by);
        if g < bound {
            if g > 0 || (must_pick_one && added == 0) {
                heap.push((g, std::cmp::Reverse(k)));
            }
            continue;
        }
        if g == 0 && !(must_pick_one && added == 0) {
            break;
        }
        if !ctx.registers_with_any(k, chosen) {
            deferred.push((g, k));
            continue;
        }
        take(ctx, k, chosen, seen_by);
        added += 1;
        heap.extend(
            deferred
                .drain(..)
                .map(|(_, k)| (gain(k, seen_by), std::cmp::Reverse(k))),
        );
    }
    added
}

fn take(ctx: &Ctx, k: usize, chosen: &mut Vec<usize>, seen_by: &mut [u16]) {
    chosen.push(k);
    for &id in ctx.cov.of(k) {
        seen_by[id as usize] = seen_by[id as usize].saturating_add(1);
    }
}

/// Chooses stations. `cand_room[k]`: room of candidate `k`; `room_order`: rooms in the
/// order to plan them (from the start room outwards); `fixed`: candidates already scanned.
pub fn select(
    cov: &Coverage,
    targets: &Targets,
    cand_room: &[u32],
    room_order: &[u32],
    fixed: &[usize],
    p: SelectParams,
) -> Selection {
    let ctx = Ctx {
        cov,
        targets,
        p,
        floor_w: (p.floor_weight * SCALE).round() as u64,
    };
    let n_t = targets.len();
    let mut coverable = vec![false; n_t];
    for &id in &cov.ids {
        coverable[id as usize] = true;
    }
    let mut seen_by = vec![0u16; n_t];
    let mut chosen: Vec<usize> = Vec::new();
    let mut unregistered = Vec::new();
    for &k in fixed {
        take(&ctx, k, &mut chosen, &mut seen_by);
    }
    let wt = |id: u32| {
        if targets.is_wall(id) {
            SCALE as u64
        } else {
            ctx.floor_w
        }
    };

    // 1. Per room, Algorithm 1 until the room's coverable walls reach the target.
    let mut from_rooms = 0;
    for &room in room_order {
        let pool: Vec<usize> = (0..cov.len()).filter(|&k| cand_room[k] == room).collect();
        if pool.is_empty() {
            continue;
        }
        let room_walls: Vec<u32> = (0..targets.n_wall as u32)
            .filter(|&id| targets.room[id as usize] == room && coverable[id as usize])
            .collect();
        let need = (p.room_target * room_walls.len() as f64).ceil() as usize;
        let has_station = chosen.iter().any(|&k| cand_room[k] == room);
        let gain = |k: usize, seen: &[u16]| -> u64 {
            cov.of(k)
                .iter()
                .filter(|&&id| seen[id as usize] == 0 && targets.room[id as usize] == room)
                .map(|&id| wt(id))
                .sum()
        };
        let done = |seen: &[u16], _: &[usize]| {
            room_walls
                .iter()
                .filter(|&&id| seen[id as usize] > 0)
                .count()
                >= need
        };
        from_rooms += lazy_greedy(
            &ctx,
            &pool,
            &mut chosen,
            &mut seen_by,
            &gain,
            &done,
            !has_station,
            &mut unregistered,
        );
    }

    // 2. Verification over the whole area: every coverable wall cell must be seen.
    let all: Vec<usize> = (0..cov.len()).collect();
    let gain = |k: usize, seen: &[u16]| -> u64 {
        let walls: u64 = cov
            .of(k)
            .iter()
            .filter(|&&id| targets.is_wall(id) && seen[id as usize] == 0)
            .count() as u64;
        if walls == 0 {
            return 0;
        }
        walls * SCALE as u64
            + cov
                .of(k)
                .iter()
                .filter(|&&id| !targets.is_wall(id) && seen[id as usize] == 0)
                .count() as u64
                * ctx.floor_w
    };
    let done =
        |seen: &[u16], _: &[usize]| (0..targets.n_wall).all(|id| !coverable[id] || seen[id] > 0);
    let from_verification = lazy_greedy(
        &ctx,
        &all,
        &mut chosen,
        &mut seen_by,
        &gain,
        &done,
        false,
        &mut unregistered,
    );

    // 3. Redundancy removal: drop stations whose wall cells others all see, keeping one
    //    station per room and the registration graph connected.
    let n_fixed = fixed.len();
    let mut alive = vec![true; chosen.len()];
    let links: Vec<Vec<bool>> = (0..chosen.len())
        .map(|a| {
            (0..chosen.len())
                .map(|b| a != b && ctx.registers(chosen[a], chosen[b]))
                .collect()
        })
        .collect();
    let unique = |s: usize, seen: &[u16]| {
        cov.of(chosen[s])
            .iter()
            .filter(|&&id| targets.is_wall(id) && seen[id as usize] == 1)
            .count()
    };
    let mut order: Vec<usize> = (n_fixed..chosen.len()).collect();
    order.sort_by_key(|&s| (unique(s, &seen_by), cov.of(chosen[s]).len()));
    let mut removed = 0;
    for s in order {
        if unique(s, &seen_by) > 0 {
            continue;
        }
        let room = cand_room[chosen[s]];
        let others_in_room =
            (0..chosen.len()).any(|o| o != s && alive[o] && cand_room[chosen[o]] == room);
        if !others_in_room {
            continue;
        }
        alive[s] = false;
        if !connected(&links, &alive) {
            alive[s] = true;
            continue;
        }
        for &id in cov.of(chosen[s]) {
            seen_by[id as usize] -= 1;
        }
        removed += 1;
    }
    let kept: Vec<usize> = chosen
        .iter()
        .zip(&alive)
        .filter(|(_, &a)| a)
        .map(|(&k, _)| k)
        .collect();
    // Registration check in the final selection order.
    let unregistered: Vec<usize> = (1..kept.len())
        .filter(|&i| !kept[..i].iter().any(|&e| ctx.registers(kept[i], e)))
        .collect();
    Selection {
        stations: kept,
        coverable,
        seen_by,
        from_rooms,
        from_verification,
        removed,
        unregistered,
    }
}

/// Is the graph of live stations connected?
fn connected(links: &[Vec<bool>], alive: &[bool]) -> bool {
    let Some(first) = alive.iter().position(|&a| a) else {
        return true;
    };
    let mut seen = vec![false; alive.len()];
    seen[first] = true;
    let mut queue = VecDeque::from([first]);
    while let Some(a) = queue.pop_front() {
        for b in 0..alive.len() {
            if alive[b] && !seen[b] && links[a][b] {
                seen[b] = true;
                queue.push_back(b);
            }
        }
    }
    (0..alive.len()).all(|i| !alive[i] || seen[i])
}

#[cfg(test)]
mod tests {
    use super::*;

    fn toy() -> (Coverage, Targets) {
        // 6 wall targets; candidate 0 sees 0..3, 1 sees 2..6, 2 sees 0..6 minus 5, 3 sees 5.
        let lists: Vec<Vec<u32>> = vec![
            vec![0, 1, 2],
            vec![2, 3, 4, 5],
            vec![0, 1, 2, 3, 4],
            vec![5],
        ];
        let mut offsets = vec![0];
        let mut ids = Vec::new();
        for l in &lists {
            ids.extend_from_slice(l);
            offsets.push(ids.len());
        }
        let t = Targets {
            cell: (0..6).collect(),
            normal: vec![[0.0, 0.0]; 6],
            room: vec![1; 6],
            n_wall: 6,
            id_of_cell: vec![],
            floor_sample_area_m2: 0.0,
        };
        (Coverage { offsets, ids }, t)
    }

    #[test]
    fn greedy_covers_everything_and_drops_redundant_stations() {
        let (cov, t) = toy();
        let p = SelectParams {
            room_target: 1.0,
            floor_weight: 0.0,
            min_overlap_wall: 1,
            min_overlap_floor: 0,
        };
        let s = select(&cov, &t, &[1, 1, 1, 1], &[1], &[], p);
        assert!(s.seen_by.iter().all(|&c| c > 0));
        // Greedy: 2 (5 cells), then 1 (cell 5); nothing is redundant afterwards.
        assert_eq!(s.stations, vec![2, 1]);
        assert!(s.unregistered.is_empty());
    }

    #[test]
    fn registration_overlap_is_enforced() {
        let (cov, t) = toy();
        // Candidate 3 shares nothing with 2, so cell 5 must come from candidate 1.
        let p = SelectParams {
            room_target: 1.0,
            floor_weight: 0.0,
            min_overlap_wall: 1,
            min_overlap_floor: usize::MAX,
        };
        let s = select(&cov, &t, &[1, 1, 1, 1], &[1], &[], p);
        assert!(!s.stations.contains(&3));
        // A fixed (already scanned) station stays even when redundant.
        let s = select(&cov, &t, &[1, 1, 1, 1], &[1], &[0], p);
        assert_eq!(s.stations[0], 0);
    }
}
