//! Choosing stations from the candidates: greedy per room (seed 001, Algorithm 1) to a
//! coverage target, a global verification pass that closes every remaining gap in the
//! coverable wall surface, then redundancy removal; every pick keeps the registration
//! overlap with an earlier station; a station left without one gets a bridge inserted
//! before it where a candidate can link it.
//!
//! Gains only shrink as stations are added (coverage is submodular), so the greedy steps
//! use lazy evaluation: a heap of stale upper bounds, re-scored when popped.

use std::cmp::Reverse;

use rayon::prelude::*;
use std::collections::BinaryHeap;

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
    /// Stations inserted as registration bridges.
    pub bridges: usize,
    /// Stations (indices into `stations`) with no earlier partner to register with.
    pub unregistered: Vec<usize>,
}

const SCALE: f64 = 1000.0;

struct Ctx<'a> {
    cov: &'a Coverage,
    targets: &'a Targets,
    seers: &'a SeenBy,
    p: SelectParams,
    floor_w: u64,
}

const NONE: u32 = u32::MAX;

/// Which chosen stations see each target, as linked lists (entries appended as stations
/// are taken), so that a candidate's overlap with every chosen station costs one pass over
/// its own targets.
struct Owners {
    head: Vec<u32>,
    next: Vec<u32>,
    station: Vec<u32>,
}

impl Owners {
    fn new(n_targets: usize) -> Self {
        Self {
            head: vec![NONE; n_targets],
            next: Vec::new(),
            station: Vec::new(),
        }
    }

    /// The stations that see target `id`, newest first.
    fn of(&self, id: u32) -> impl Iterator<Item = usize> + '_ {
        let mut e = self.head[id as usize];
        std::iter::from_fn(move || {
            (e != NONE).then(|| {
                let s = self.station[e as usize] as usize;
                e = self.next[e as usize];
                s
            })
        })
    }

    fn add(&mut self, station: usize, ids: &[u32]) {
        for &id in ids {
            let e = self.next.len() as u32;
            self.next.push(self.head[id as usize]);
            self.station.push(station as u32);
            self.head[id as usize] = e;
        }
    }
}

impl Ctx<'_> {
    /// Does candidate `k` share the registration overlap with one of the first `n` chosen
    /// stations (in `owners`)? True when `n` is 0 (the first station needs no partner).
    fn registers_with_first(&self, k: usize, n: usize, owners: &Owners) -> bool {
        n == 0
            || self
                .shared(k, n, |id| owners.of(id))
                .iter()
                .any(|&(w, f)| self.linked(w as usize, f as usize))
    }

    /// Per holder `0..n`: the wall cells and floor samples candidate `k` shares with it, where
    /// `holders(id)` lists the holders of target `id` (others are ignored).
    fn shared<I: Iterator<Item = usize>>(
        &self,
        k: usize,
        n: usize,
        holders: impl Fn(u32) -> I,
    ) -> Vec<(u32, u32)> {
        let mut count = vec![(0u32, 0u32); n];
        for &id in self.cov.of(k) {
            let wall = self.targets.is_wall(id);
            for s in holders(id) {
                if let Some(e) = count.get_mut(s) {
                    if wall {
                        e.0 += 1;
                    } else {
                        e.1 += 1;
                    }
                }
            }
        }
        count
    }

    /// Owner lists of the stations `list` (candidate indices), by position.
    fn owners_of(&self, list: &[usize]) -> Owners {
        let mut o = Owners::new(self.targets.len());
        for (i, &k) in list.iter().enumerate() {
            o.add(i, self.cov.of(k));
        }
        o
    }

    /// `list` reordered so that as many stations as possible register with an earlier one:
    /// the first `n_fixed` stay first, then breadth first over the registration links
    /// (ties in the given order); a station no placed one links to starts a new group.
    fn registration_order(&self, list: &[usize], n_fixed: usize) -> Vec<usize> {
        let n = list.len();
        if n < 2 {
            return list.to_vec();
        }
        let links = self.links(&self.owners_of(list), n);
        let mut placed = vec![false; n];
        let mut order: Vec<usize> = Vec::with_capacity(n);
        for (i, p) in placed.iter_mut().enumerate().take(n_fixed.clamp(1, n)) {
            *p = true;
            order.push(i);
        }
        while order.len() < n {
            let next = (0..n)
                .find(|&j| !placed[j] && order.iter().any(|&i| links[i][j]))
                .or_else(|| (0..n).find(|&j| !placed[j]))
                .unwrap_or(0);
            placed[next] = true;
            order.push(next);
        }
        order.into_iter().map(|i| list[i]).collect()
    }

    /// Positions in `list` (after the first) with no registration partner before them.
    fn unregistered_in_order(&self, list: &[usize]) -> Vec<usize> {
        let owners = self.owners_of(list);
        (1..list.len())
            .filter(|&i| !self.registers_with_first(list[i], i, &owners))
            .collect()
    }

    /// Do two stations sharing `walls` wall cells and `floor` floor samples register? The
    /// same rule as [`Ctx::registers_with_first`], which needs one shared target at least.
    fn linked(&self, walls: usize, floor: usize) -> bool {
        (walls > 0 && walls >= self.p.min_overlap_wall)
            || (floor > 0 && floor >= self.p.min_overlap_floor)
    }

    /// Per candidate: does it share the registration overlap with candidate `k`?
    fn linked_to(&self, k: usize) -> Vec<bool> {
        self.shared(k, self.cov.len(), |id| {
            self.seers.of(id).iter().map(|&c| c as usize)
        })
        .iter()
        .map(|&(w, f)| self.linked(w as usize, f as usize))
        .collect()
    }

    /// Per station of `owners` (positions `0..n`): does candidate `k` share the registration
    /// overlap with it?
    fn links_of(&self, k: usize, owners: &Owners, n: usize) -> Vec<bool> {
        self.shared(k, n, |id| owners.of(id))
            .iter()
            .map(|&(w, f)| self.linked(w as usize, f as usize))
            .collect()
    }

    /// `links[a][b]`: stations `a` and `b` (positions in `owners`) share the registration
    /// overlap.
    fn links(&self, owners: &Owners, n: usize) -> Vec<Vec<bool>> {
        let mut walls = vec![vec![0usize; n]; n];
        let mut floor = vec![vec![0usize; n]; n];
        let mut here = Vec::new();
        for id in 0..self.targets.len() {
            here.clear();
            let mut e = owners.head[id];
            while e != NONE {
                here.push(owners.station[e as usize] as usize);
                e = owners.next[e as usize];
            }
            let m = if self.targets.is_wall(id as u32) {
                &mut walls
            } else {
                &mut floor
            };
            for (x, &a) in here.iter().enumerate() {
                for &b in &here[x + 1..] {
                    m[a][b] += 1;
                    m[b][a] += 1;
                }
            }
        }
        (0..n)
            .map(|a| {
                (0..n)
                    .map(|b| a != b && self.linked(walls[a][b], floor[a][b]))
                    .collect()
            })
            .collect()
    }
}

/// Lazy greedy: repeatedly takes the candidate of `pool` with the largest `gain` (which
/// must only shrink as `seen_by` grows) that registers with an earlier station, until
/// `done` says so or nothing gains. When no candidate with a gain registers, the best of
/// them is taken anyway and recorded in `unregistered` (later picks may register with it;
/// [`select`] then tries to bridge what is left). Returns how many it added.
fn lazy_greedy(
    ctx: &Ctx,
    pool: &[usize],
    st: &mut State,
    gain: &dyn Fn(usize, &[u16]) -> u64,
    done: &dyn Fn(&[u16]) -> bool,
    must_pick_one: bool,
) -> usize {
    let mut heap: BinaryHeap<(u64, Reverse<usize>)> = pool
        .iter()
        .map(|&k| (gain(k, &st.seen_by), Reverse(k)))
        .filter(|g| g.0 > 0 || must_pick_one)
        .collect();
    // Candidates with a gain that register with no chosen station, with their last gain
    // (an upper bound of their gain now).
    let mut deferred: Vec<(u64, usize)> = Vec::new();
    let mut added = 0;
    // `done` only changes when a station is taken.
    let mut finished = done(&st.seen_by);
    loop {
        let need_one = must_pick_one && added == 0;
        if finished && !need_one {
            break;
        }
        // The best candidate with a gain: stale bounds are re-scored until one holds.
        let mut top = None;
        while let Some((bound, Reverse(k))) = heap.pop() {
            let g = gain(k, &st.seen_by);
            if g < bound {
                if g > 0 || need_one {
                    heap.push((g, Reverse(k)));
                }
                continue;
            }
            if g > 0 || need_one {
                top = Some((g, k));
            }
            break;
        }
        let pick = match top {
            Some((g, k)) => {
                if !ctx.registers_with_first(k, st.chosen.len(), &st.owners) {
                    deferred.push((g, k));
                    continue;
                }
                k
            }
            None => {
                // Nothing that gains registers: take the best deferred one and record it.
                let best = deferred
                    .iter()
                    .map(|&(_, k)| (gain(k, &st.seen_by), Reverse(k)))
                    .filter(|&(g, _)| g > 0 || need_one)
                    .max();
                let Some((_, Reverse(k))) = best else {
                    break;
                };
                st.unregistered.push(st.chosen.len());
                k
            }
        };
        st.take(ctx, pick);
        added += 1;
        finished = done(&st.seen_by);
        // The new station may be the partner the deferred ones lacked: those it links to go
        // back with their old gain as the bound (the others still link to no station).
        deferred.retain(|&(_, k)| k != pick);
        if !deferred.is_empty() {
            let linked = ctx.linked_to(pick);
            let (back, stay): (Vec<_>, Vec<_>) = deferred.drain(..).partition(|&(_, k)| linked[k]);
            deferred = stay;
            heap.extend(back.into_iter().map(|(g, k)| (g, Reverse(k))));
        }
    }
    added
}

/// The growing selection.
struct State {
    chosen: Vec<usize>,
    seen_by: Vec<u16>,
    owners: Owners,
    unregistered: Vec<usize>,
}

impl State {
    fn take(&mut self, ctx: &Ctx, k: usize) {
        let ids = ctx.cov.of(k);
        self.owners.add(self.chosen.len(), ids);
        self.chosen.push(k);
        for &id in ids {
            self.seen_by[id as usize] = self.seen_by[id as usize].saturating_add(1);
        }
    }
}

/// Chooses stations. `cand_room[k]`: room of candidate `k`; `room_order`: rooms in the
/// order to plan them (from the start room outwards); `fixed`: candidates already scanned.
///
/// Two orders of work, each with the floor weight and without, are run and the one with
/// fewer unregistered, then fewer stations is kept: the paper's (each room to its target with its own candidates, then the global
/// verification) and the global greedy first (verification from nothing, then a station
/// for every room still without one). The first follows how surveyors work; the second
/// wins where one position covers the walls of two rooms.
pub fn select(
    cov: &Coverage,
    targets: &Targets,
    cand_room: &[u32],
    room_order: &[u32],
    fixed: &[usize],
    p: SelectParams,
) -> Selection {
    // Each order of work with the floor weight given and without it (the floor is only a
    // tie-breaker, and it can pull the greedy away from the fewest stations); ties go to
    // the earlier run (the paper's order, the floor weight given).
    let mut variants: Vec<(f64, bool)> = vec![(p.floor_weight, true), (p.floor_weight, false)];
    if p.floor_weight != 0.0 {
        variants.extend([(0.0, true), (0.0, false)]);
    }
    let seers = SeenBy::new(cov, targets.len());
    let forced = forced_candidates(&seers, targets.n_wall);
    let mut runs: Vec<Selection> = variants
        .par_iter()
        .map(|&(floor_weight, rooms_first)| {
            let q = SelectParams { floor_weight, ..p };
            let ctx = Ctx {
                cov,
                targets,
                seers: &seers,
                p: q,
                floor_w: (floor_weight * SCALE).round() as u64,
            };
            select_with(&ctx, cand_room, room_order, fixed, &forced, rooms_first)
        })
        .collect();
    let key = |s: &Selection| (s.unregistered.len(), s.stations.len());
    let best = (0..runs.len())
        .min_by_key(|&i| (key(&runs[i]), i))
        .unwrap_or(0);
    runs.swap_remove(best)
}

/// Re-runs the bridge pass of [`select`] on `sel` over a candidate set that grew (the
/// first candidates and the targets unchanged; `cov` holds the new ones after them): for
/// stations left unregistered when candidates are added along their way to the others.
pub fn bridge(
    cov: &Coverage,
    targets: &Targets,
    mut sel: Selection,
    n_fixed: usize,
    p: SelectParams,
) -> Selection {
    let seers = SeenBy::new(cov, targets.len());
    let ctx = Ctx {
        cov,
        targets,
        seers: &seers,
        p,
        floor_w: 0,
    };
    let (kept, added) = bridge_groups(&ctx, sel.stations, n_fixed, &mut sel.seen_by);
    sel.unregistered = ctx.unregistered_in_order(&kept);
    sel.stations = kept;
    sel.bridges += added;
    sel
}

/// Candidates that are the only one to see some wall cell: every complete plan holds them.
fn forced_candidates(seers: &SeenBy, n_wall: usize) -> Vec<usize> {
    let mut forced: Vec<usize> = (0..n_wall as u32)
        .filter_map(|id| match seers.of(id) {
            &[k] => Some(k as usize),
            _ => None,
        })
        .collect();
    forced.sort_unstable();
    forced.dedup();
    forced
}

/// [`select`] with the per-room stage first (`rooms_first`) or last; `forced`: from
/// [`forced_candidates`].
fn select_with(
    ctx: &Ctx,
    cand_room: &[u32],
    room_order: &[u32],
    fixed: &[usize],
    forced: &[usize],
    rooms_first: bool,
) -> Selection {
    let (cov, targets, p, seers) = (ctx.cov, ctx.targets, ctx.p, ctx.seers);
    let n_t = targets.len();
    let coverable: Vec<bool> = (0..n_t as u32).map(|id| !seers.of(id).is_empty()).collect();
    let mut st = State {
        chosen: Vec::new(),
        seen_by: vec![0u16; n_t],
        owners: Owners::new(n_t),
        unregistered: Vec::new(),
    };
    for &k in fixed {
        st.take(ctx, k);
    }
    // A wall cell that only one candidate sees forces that candidate into every complete
    // plan: taking those first tells the greedy what they already cover.
    for &k in forced {
        if !st.chosen.contains(&k) {
            st.take(ctx, k);
        }
    }
    let wt = |id: u32| {
        if targets.is_wall(id) {
            SCALE as u64
        } else {
            ctx.floor_w
        }
    };
    // Candidates and coverable wall cells by room, gathered once.
    let n_rooms = cand_room
        .iter()
        .copied()
        .chain(targets.room.iter().copied())
        .max()
        .unwrap_or(0) as usize
        + 1;
    let mut pools: Vec<Vec<usize>> = vec![Vec::new(); n_rooms];
    for (k, &r) in cand_room.iter().enumerate().take(cov.len()) {
        pools[r as usize].push(k);
    }
    let mut walls_of_room: Vec<Vec<u32>> = vec![Vec::new(); n_rooms];
    for id in 0..targets.n_wall {
        if coverable[id] {
            walls_of_room[targets.room[id] as usize].push(id as u32);
        }
    }

    // 1. Per room, Algorithm 1 until the room's coverable walls reach the target.
    let per_room = |st: &mut State| {
        let mut from_rooms = 0;
        for &room in room_order {
            let Some(pool) = pools.get(room as usize).filter(|p| !p.is_empty()) else {
                continue;
            };
            let room_walls = &walls_of_room[room as usize];
            let need = (p.room_target * room_walls.len() as f64).ceil() as usize;
            let has_station = st.chosen.iter().any(|&k| cand_room[k] == room);
            let gain = |k: usize, seen: &[u16]| -> u64 {
                cov.of(k)
                    .iter()
                    .filter(|&&id| seen[id as usize] == 0 && targets.room[id as usize] == room)
                    .map(|&id| wt(id))
                    .sum()
            };
            let done = |seen: &[u16]| {
                room_walls
                    .iter()
                    .filter(|&&id| seen[id as usize] > 0)
                    .count()
                    >= need
            };
            from_rooms += lazy_greedy(ctx, pool, st, &gain, &done, !has_station);
        }
        from_rooms
    };

    // 2. Verification over the whole area: every coverable wall cell must be seen.
    let all: Vec<usize> = (0..cov.len()).collect();
    let gain = |k: usize, seen: &[u16]| -> u64 {
        let (mut walls, mut floor) = (0u64, 0u64);
        for &id in cov.of(k) {
            if seen[id as usize] == 0 {
                if targets.is_wall(id) {
                    walls += 1;
                } else {
                    floor += 1;
                }
            }
        }
        if walls == 0 {
            return 0;
        }
        walls * SCALE as u64 + floor * ctx.floor_w
    };
    let done = |seen: &[u16]| (0..targets.n_wall).all(|id| !coverable[id] || seen[id] > 0);
    let mut from_rooms = 0;
    let from_verification;
    if rooms_first {
        from_rooms += per_room(&mut st);
        from_verification = lazy_greedy(ctx, &all, &mut st, &gain, &done, false);
    } else {
        from_verification = lazy_greedy(ctx, &all, &mut st, &gain, &done, false);
        // Every room with candidates still gets a station: the best registering one.
        for &room in room_order {
            let Some(pool) = pools.get(room as usize).filter(|p| !p.is_empty()) else {
                continue;
            };
            if st.chosen.iter().any(|&k| cand_room[k] == room) {
                continue;
            }
            let any = |k: usize, seen: &[u16]| -> u64 {
                cov.of(k)
                    .iter()
                    .filter(|&&id| seen[id as usize] == 0)
                    .map(|&id| wt(id))
                    .sum()
            };
            from_rooms += lazy_greedy(ctx, pool, &mut st, &any, &|_: &[u16]| true, true);
        }
    }

    // 3. Redundancy removal: drop stations whose wall cells others all see, keeping one
    //    station per room and every station's registration partner.
    let State {
        chosen,
        mut seen_by,
        owners,
        ..
    } = st;
    let n_fixed = fixed.len();
    let mut alive = vec![true; chosen.len()];
    let links = ctx.links(&owners, chosen.len());
    let unique = |s: usize, seen: &[u16]| {
        cov.of(chosen[s])
            .iter()
            .filter(|&&id| targets.is_wall(id) && seen[id as usize] == 1)
            .count()
    };
    let mut order: Vec<usize> = (n_fixed..chosen.len()).collect();
    order.sort_by_key(|&s| (unique(s, &seen_by), cov.of(chosen[s]).len()));
    let mut removed = 0;
    let mut lonely = count_unregistered(&links, &alive);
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
        let now = count_unregistered(&links, &alive);
        if now > lonely {
            alive[s] = true;
            continue;
        }
        lonely = now;
        for &id in cov.of(chosen[s]) {
            seen_by[id as usize] -= 1;
        }
        removed += 1;
    }
    let kept = live(&chosen, &alive);

    // 4. Two for one: where one candidate sees every wall cell that only a pair of
    //    stations sees, it replaces both (keeping rooms and registration as they were).
    let mut swaps = 0;
    // Stations live in slots (the fixed ones first); a swap kills two slots and appends one,
    // so owner lists and links by slot are only ever extended.
    let mut slots: Vec<usize> = kept;
    let mut alive = vec![true; slots.len()];
    let mut in_plan = vec![false; cov.len()];
    for &k in &slots {
        in_plan[k] = true;
    }
    let mut owners = ctx.owners_of(&slots);
    let mut links = ctx.links(&owners, slots.len());
    let mut lonely = lonely_after_order(&links, &alive, None, n_fixed);
    let mut only: Vec<u32> = Vec::new();
    let mut partners: Vec<usize> = Vec::new();
    let mut a = n_fixed;
    while a < slots.len() {
        if !alive[a] {
            a += 1;
            continue;
        }
        // Partners: later live stations sharing a wall cell with `a`.
        partners.clear();
        for &id in cov.of(slots[a]) {
            if !targets.is_wall(id) {
                break;
            }
            partners.extend(owners.of(id).filter(|&b| b > a && alive[b]));
        }
        partners.sort_unstable();
        partners.dedup();
        for &b in &partners {
            let (ka, kb) = (slots[a], slots[b]);
            let sees = |k: usize, id: u32| cov.of(k).binary_search(&id).is_ok();
            // Wall cells no other station sees (a merge of the two sorted lists).
            only.clear();
            let (la, lb) = (cov.of(ka), cov.of(kb));
            let (mut i, mut j) = (0, 0);
            while i < la.len() || j < lb.len() {
                let (x, y) = (
                    la.get(i).copied().unwrap_or(u32::MAX),
                    lb.get(j).copied().unwrap_or(u32::MAX),
                );
                let id = x.min(y);
                if !targets.is_wall(id) {
                    break;
                }
                let n = u16::from(x == id) + u16::from(y == id);
                i += usize::from(x == id);
                j += usize::from(y == id);
                if seen_by[id as usize] == n {
                    only.push(id);
                }
            }
            let Some(&first) = only.first() else {
                continue;
            };
            // Rooms that would lose their last station.
            let alone = |k: usize| {
                let r = cand_room[k];
                !(0..slots.len()).any(|o| alive[o] && o != a && o != b && cand_room[slots[o]] == r)
            };
            let need_room: Vec<u32> = [ka, kb]
                .iter()
                .filter(|&&k| alone(k))
                .map(|&k| cand_room[k])
                .collect();
            let best = seers
                .of(first)
                .iter()
                .map(|&c| c as usize)
                .filter(|&c| {
                    !in_plan[c]
                        && need_room.iter().all(|&r| cand_room[c] == r)
                        && only.iter().all(|&id| sees(c, id))
                })
                .max_by_key(|&c| (cov.of(c).len(), Reverse(c)));
            let Some(c) = best else {
                continue;
            };
            // Registration with c in a's place and b gone.
            let c_links = ctx.links_of(c, &owners, slots.len());
            let now = lonely_after_order(&links, &alive, Some((a, b, &c_links)), n_fixed);
            if now > lonely {
                continue;
            }
            lonely = now;
            for &id in la.iter().chain(lb) {
                seen_by[id as usize] -= 1;
            }
            for &id in cov.of(c) {
                seen_by[id as usize] += 1;
            }
            let new = slots.len();
            alive[a] = false;
            alive[b] = false;
            in_plan[ka] = false;
            in_plan[kb] = false;
            in_plan[c] = true;
            for (row, &l) in links.iter_mut().zip(&c_links) {
                row.push(l);
            }
            let mut row = c_links;
            row.push(false);
            links.push(row);
            owners.add(new, cov.of(c));
            slots.push(c);
            alive.push(true);
            swaps += 1;
            break;
        }
        a += 1;
    }
    let kept = ctx.registration_order(&live(&slots, &alive), n_fixed);

    // 5. Bridges: every group of stations that registers with none of the first group gets
    //    joined to it by the shortest chain of candidates (fewest stations).
    let (kept, bridges) = bridge_groups(ctx, kept, n_fixed, &mut seen_by);
    let unregistered = ctx.unregistered_in_order(&kept);
    Selection {
        stations: kept,
        coverable,
        seen_by,
        from_rooms,
        from_verification,
        bridges,
        removed: removed + swaps,
        unregistered,
    }
}

/// The items whose `alive` flag is set, in order.
fn live(items: &[usize], alive: &[bool]) -> Vec<usize> {
    items
        .iter()
        .zip(alive)
        .filter(|(_, &a)| a)
        .map(|(&k, _)| k)
        .collect()
}

/// Longest chain of bridge stations [`bridge_groups`] inserts between two groups.
const MAX_BRIDGE_CHAIN: usize = 8;

/// Joins the registration groups of `kept` (in registration order, the first `n_fixed`
/// already scanned) to the first group: per cut-off group, a breadth-first search over the
/// candidates' registration links from the group's stations to any candidate that links to
/// the first group, at most [`MAX_BRIDGE_CHAIN`] candidates long; the chain found is
/// inserted. A group no chain reaches stays unregistered (reported). Returns the stations
/// in registration order and how many bridges were inserted.
fn bridge_groups(
    ctx: &Ctx,
    mut kept: Vec<usize>,
    n_fixed: usize,
    seen_by: &mut [u16],
) -> (Vec<usize>, usize) {
    let mut bridges = 0;
    let mut given_up: Vec<usize> = Vec::new();
    loop {
        kept = ctx.registration_order(&kept, n_fixed);
        let lonely = ctx.unregistered_in_order(&kept);
        // The first group ends at the first station without an earlier partner.
        let Some(&cut) = lonely.first() else {
            break;
        };
        let Some(&head) = lonely.iter().find(|&&i| !given_up.contains(&kept[i])) else {
            break;
        };
        let main: Vec<usize> = kept[..cut].to_vec();
        let owners = ctx.owners_of(&main);
        // The group starting at `head` runs to the next lonely station.
        let end = lonely
            .iter()
            .copied()
            .find(|&i| i > head)
            .unwrap_or(kept.len());
        let group: Vec<usize> = kept[head..end].to_vec();
        match shortest_bridge(ctx, &group, &kept, &owners, main.len()) {
            Some(chain) => {
                for &b in &chain {
                    for &id in ctx.cov.of(b) {
                        seen_by[id as usize] = seen_by[id as usize].saturating_add(1);
                    }
                }
                bridges += chain.len();
                kept.extend(chain);
            }
            None => given_up.push(kept[head]),
        }
    }
    (kept, bridges)
}

/// The fewest candidates (not in `kept`) that chain `group` to a station of `owners` (the
/// first `n_main` stations), each linking to the one before: breadth first from the group.
fn shortest_bridge(
    ctx: &Ctx,
    group: &[usize],
    kept: &[usize],
    owners: &Owners,
    n_main: usize,
) -> Option<Vec<usize>> {
    let n = ctx.cov.len();
    let mut parent: Vec<u32> = vec![NONE; n];
    let mut visited = vec![false; n];
    for &k in kept {
        visited[k] = true;
    }
    let mut frontier: Vec<usize> = group.to_vec();
    for _ in 0..MAX_BRIDGE_CHAIN {
        let mut next = Vec::new();
        for &x in &frontier {
            for (y, linked) in ctx.linked_to(x).into_iter().enumerate() {
                if !linked || visited[y] {
                    continue;
                }
                visited[y] = true;
                parent[y] = x as u32;
                next.push(y);
            }
        }
        // Of the candidates reached at this depth, the first (in candidate order) that
        // links to the first group ends the chain.
        if let Some(&end) = next
            .iter()
            .find(|&&y| ctx.registers_with_first(y, n_main, owners))
        {
            let mut chain = vec![end];
            let mut y = end;
            while parent[y] != NONE && !group.contains(&(parent[y] as usize)) {
                y = parent[y] as usize;
                chain.push(y);
            }
            return Some(chain);
        }
        if next.is_empty() {
            break;
        }
        frontier = next;
    }
    None
}

/// For each target, the candidates that see it (the transpose of [`Coverage`]).
struct SeenBy {
    offsets: Vec<usize>,
    cands: Vec<u32>,
}

impl SeenBy {
    /// The candidates that see target `id`.
    fn of(&self, id: u32) -> &[u32] {
        &self.cands[self.offsets[id as usize]..self.offsets[id as usize + 1]]
    }

    fn new(cov: &Coverage, n_targets: usize) -> Self {
        let mut offsets = vec![0usize; n_targets + 1];
        for &id in &cov.ids {
            offsets[id as usize + 1] += 1;
        }
        for i in 0..n_targets {
            offsets[i + 1] += offsets[i];
        }
        let mut fill = offsets.clone();
        let mut cands = vec![0u32; cov.ids.len()];
        for k in 0..cov.len() {
            for &id in cov.of(k) {
                cands[fill[id as usize]] = k as u32;
                fill[id as usize] += 1;
            }
        }
        Self { offsets, cands }
    }
}

/// How many stations [`Ctx::unregistered_in_order`] finds after
/// [`Ctx::registration_order`] of the `alive` stations (in order), from the registration
/// graph `links` alone; with `swap` =
/// (a, b, row), as if station `a` had the links `row` and station `b` were gone (neither may
/// be one of the first `n_fixed`). The order places the fixed stations (at least the first)
/// and then exhausts their connected groups before it starts another, so the count is the
/// fixed stations without an earlier fixed partner plus the groups holding no fixed one.
fn lonely_after_order(
    links: &[Vec<bool>],
    alive: &[bool],
    swap: Option<(usize, usize, &[bool])>,
    n_fixed: usize,
) -> usize {
    let n = links.len();
    let gone = swap.map(|s| s.1);
    let link = |i: usize, j: usize| match swap {
        Some((a, _, row)) if i == a => row[j],
        Some((a, _, row)) if j == a => row[i],
        _ => links[i][j],
    };
    let live: Vec<usize> = (0..n).filter(|&i| alive[i] && Some(i) != gone).collect();
    if live.len() < 2 {
        return 0;
    }
    // With no fixed station the first live one is placed first.
    let anchors = n_fixed.clamp(1, live.len());
    let fixed_alone = (1..anchors)
        .filter(|&i| !(0..i).any(|j| link(live[i], live[j])))
        .count();
    let mut seen = vec![false; n];
    let mut stack = Vec::new();
    let mut flood = |s: usize, seen: &mut Vec<bool>| {
        seen[s] = true;
        stack.push(s);
        while let Some(i) = stack.pop() {
            for &j in &live {
                if !seen[j] && i != j && link(i, j) {
                    seen[j] = true;
                    stack.push(j);
                }
            }
        }
    };
    for &s in &live[..anchors] {
        if !seen[s] {
            flood(s, &mut seen);
        }
    }
    let mut groups = 0;
    for &s in &live[anchors..] {
        if !seen[s] {
            groups += 1;
            flood(s, &mut seen);
        }
    }
    fixed_alone + groups
}

/// Live stations (in order) without a live registration partner before them.
fn count_unregistered(links: &[Vec<bool>], alive: &[bool]) -> usize {
    let live: Vec<usize> = (0..alive.len()).filter(|&i| alive[i]).collect();
    (1..live.len())
        .filter(|&n| !live[..n].iter().any(|&j| links[live[n]][j]))
        .count()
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
            floor_step: 1,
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
    fn swap_count_from_links_matches_reordering_the_trial() {
        // Random instances: the count the two-for-one pass uses must equal what
        // re-ordering the trial list and counting its unregistered stations gives.
        let mut seed = 0x9e37_79b9_7f4a_7c15u64;
        let mut rnd = |m: u64| {
            seed ^= seed << 13;
            seed ^= seed >> 7;
            seed ^= seed << 17;
            seed % m
        };
        for _ in 0..200 {
            let n_targets = 30;
            let n_cands = 9;
            let mut offsets = vec![0];
            let mut ids = Vec::new();
            for _ in 0..n_cands {
                let mut l: Vec<u32> = (0..n_targets).filter(|_| rnd(3) == 0).collect();
                l.dedup();
                ids.extend_from_slice(&l);
                offsets.push(ids.len());
            }
            let cov = Coverage { offsets, ids };
            let seers = SeenBy::new(&cov, n_targets as usize);
            let t = Targets {
                cell: (0..n_targets).collect(),
                normal: vec![[0.0, 0.0]; n_targets as usize],
                room: vec![1; n_targets as usize],
                n_wall: 20,
                id_of_cell: vec![],
                floor_sample_area_m2: 0.0,
                floor_step: 1,
            };
            let ctx = Ctx {
                cov: &cov,
                targets: &t,
                p: SelectParams {
                    room_target: 1.0,
                    floor_weight: 0.0,
                    min_overlap_wall: 1 + rnd(3) as usize,
                    min_overlap_floor: 2 + rnd(2) as usize,
                },
                seers: &seers,
                floor_w: 0,
            };
            let n_kept = 3 + rnd(4) as usize;
            let n_fixed = rnd(3) as usize;
            let kept = ctx.registration_order(&(0..n_kept).collect::<Vec<_>>(), n_fixed);
            let owners = ctx.owners_of(&kept);
            let links = ctx.links(&owners, kept.len());
            assert_eq!(
                lonely_after_order(&links, &vec![true; kept.len()], None, n_fixed),
                ctx.unregistered_in_order(&kept).len()
            );
            for a in n_fixed..kept.len() {
                for b in a + 1..kept.len() {
                    for c in n_kept..n_cands {
                        let mut trial = kept.clone();
                        trial[a] = c;
                        trial.remove(b);
                        let trial = ctx.registration_order(&trial, n_fixed);
                        let want = ctx.unregistered_in_order(&trial).len();
                        let row = ctx.links_of(c, &owners, kept.len());
                        let got = lonely_after_order(
                            &links,
                            &vec![true; kept.len()],
                            Some((a, b, &row)),
                            n_fixed,
                        );
                        assert_eq!(got, want, "kept {kept:?} a {a} b {b} c {c} fixed {n_fixed}");
                    }
                }
            }
        }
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
