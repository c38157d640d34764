//! Issue 5 item 7: the greedy selection against the exact optimum of the same set-cover
//! instance, solved as an integer programme with `good_lp` and its pure-Rust `microlp`
//! backend (a dev-dependency only).
//!
//! The instance: one binary per candidate; every coverable wall cell must be seen by a
//! chosen candidate; every room with candidates gets one; every chosen station has a chosen
//! partner sharing the registration overlap (the planner's rule, "registers with an
//! earlier station", implies it, so the optimum is a lower bound for the planner). The
//! optimum without the overlap rule is printed too. Run with `--nocapture` for the table.

use std::collections::BTreeSet;
use std::path::Path;

use bimscan_maps::grid::nav2::read_map;
use bimscan_maps::grid::OccupancyGrid;
use bimscan_sim::scenes::floors as synthetic;
use bimscan_station_planner::{plan, Plan, PlanRequest, PlannerParams};
use good_lp::{constraint, microlp, variable, Expression, ProblemVariables, SolverModel};

/// Shared (wall cells, floor samples) of two sorted target lists.
fn shared(a: &[u32], b: &[u32], n_wall: usize) -> (usize, usize) {
    let (mut i, mut j, mut w, mut f) = (0, 0, 0, 0);
    while i < a.len() && j < b.len() {
        match a[i].cmp(&b[j]) {
            std::cmp::Ordering::Less => i += 1,
            std::cmp::Ordering::Greater => j += 1,
            std::cmp::Ordering::Equal => {
                if (a[i] as usize) < n_wall {
                    w += 1;
                } else {
                    f += 1;
                }
                i += 1;
                j += 1;
            }
        }
    }
    (w, f)
}

/// The smallest number of candidates that covers every coverable wall cell of `p` and
/// puts one station in every room with candidates; with `registration`, also every chosen
/// station has a chosen partner sharing the registration overlap (a relaxation of the
/// planner's rule that each station registers with an earlier one, so still a lower bound).
fn optimum(p: &Plan, params: &PlannerParams, registration: bool) -> usize {
    let cov = &p.detail.coverage;
    let n_wall = p.detail.targets.n_wall;
    let mut seers: Vec<Vec<u32>> = vec![Vec::new(); n_wall];
    for k in 0..cov.len() {
        for &id in cov.of(k) {
            if (id as usize) < n_wall {
                seers[id as usize].push(k as u32);
            }
        }
    }
    // Identical rows are one constraint.
    let mut rows: BTreeSet<Vec<u32>> = seers.into_iter().filter(|s| !s.is_empty()).collect();
    let mut rooms: Vec<u32> = p.detail.candidates.iter().map(|c| c.room).collect();
    rooms.sort_unstable();
    rooms.dedup();
    for r in rooms.into_iter().filter(|&r| r != 0) {
        rows.insert(
            (0..cov.len() as u32)
                .filter(|&k| p.detail.candidates[k as usize].room == r)
                .collect(),
        );
    }
    let mut vars = ProblemVariables::new();
    let x: Vec<_> = (0..cov.len())
        .map(|_| vars.add(variable().binary()))
        .collect();
    let total: Expression = x.iter().copied().sum();
    let mut model = vars.minimise(total).using(microlp);
    for row in &rows {
        let e: Expression = row.iter().map(|&k| x[k as usize]).sum();
        model = model.with(constraint!(e >= 1));
    }
    if registration && cov.len() > 1 {
        let min_floor =
            (params.min_overlap_floor_m2 / p.detail.targets.floor_sample_area_m2).ceil() as usize;
        for i in 0..cov.len() {
            let partners: Expression = (0..cov.len())
                .filter(|&j| {
                    let (w, f) = shared(cov.of(i), cov.of(j), n_wall);
                    j != i && (w >= params.min_overlap_wall_cells || f >= min_floor)
                })
                .map(|j| x[j])
                .sum();
            model = model.with(constraint!(x[i] <= partners));
        }
    }
    let sol = model.solve().expect("the set cover has a solution");
    use good_lp::Solution;
    x.iter().filter(|&&v| sol.value(v) > 0.5).count()
}

/// Plans `map`, solves its instance exactly, prints both counts; returns a failure message
/// when the greedy count is over max(1.1 optimum, optimum + 1).
fn check(name: &str, map: &OccupancyGrid) -> Option<String> {
    let p = plan(
        &PlanRequest {
            map,
            updated: None,
            start: None,
            door_widths_m: &[],
            scanned: &[],
        },
        &PlannerParams::default(),
    )
    .expect("plan");
    let greedy = p.stations.len();
    if std::env::var("OPT_DEBUG").is_ok() {
        for (fw, rt) in [
            (0.0, 0.98),
            (0.05, 0.9),
            (0.05, 1.0),
            (0.0, 0.8),
            (0.2, 0.98),
        ] {
            let q = plan(
                &PlanRequest {
                    map,
                    updated: None,
                    start: None,
                    door_widths_m: &[],
                    scanned: &[],
                },
                &PlannerParams {
                    floor_weight: fw,
                    room_coverage_target: rt,
                    ..PlannerParams::default()
                },
            )
            .expect("plan");
            eprintln!(
                "{name} fw {fw} rt {rt}: {} (removed {} bridges {} unreg {})",
                q.stations.len(),
                q.stats.removed,
                q.stats.bridges,
                q.stats.unregistered.len()
            );
        }
    }
    let params = PlannerParams::default();
    let cover_only = optimum(&p, &params, false);
    // One station needs no partner.
    let opt = if cover_only <= 1 {
        cover_only
    } else {
        optimum(&p, &params, true)
    };
    eprintln!(
        "{name:<40} candidates {:>4}  greedy {greedy:>3}  optimal {opt:>3}  (without the overlap rule {cover_only})",
        p.detail.candidates.len()
    );
    assert!(
        opt <= greedy,
        "{name}: the optimum {opt} is not below the greedy {greedy}"
    );
    let bound = ((opt as f64 * 1.1).floor() as usize).max(opt + 1);
    (greedy > bound)
        .then(|| format!("{name}: greedy {greedy} stations, optimum {opt} (bound {bound})"))
}

#[test]
fn greedy_is_within_ten_percent_or_one_station_of_the_optimum_on_synthetic_floors() {
    let mut failed = Vec::new();
    for (size, nx, ny) in [(8.0, 1, 1), (12.0, 2, 1), (14.0, 2, 2)] {
        let map = synthetic::floor(size, nx, ny, 0.9, 0.15, 0.05);
        failed.extend(check(&format!("synthetic {size} m {nx}x{ny}"), &map));
    }
    assert!(failed.is_empty(), "{failed:#?}");
}

#[test]
fn greedy_is_within_ten_percent_or_one_station_of_the_optimum_on_small_ifc_storeys() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../../shared/data/ifc/reference");
    let maps = [
        "AC20-FZK-Haus/00_Erdgeschoss",
        "AC20-FZK-Haus/01_Dachgeschoss",
        "Duplex_A_20110907/00_T_FDN",
        "Duplex_A_20110907/01_Level_1",
        "Duplex_A_20110907/02_Level_2",
        "IfcOpenHouse_IFC4/00_unnamed",
        "bSI_Building-Architecture_SketchUp/00_00_groundfloor",
        "xbim_House/00_1",
    ];
    let mut checked = 0;
    let mut failed = Vec::new();
    for m in maps {
        let path = root.join(format!("{m}.yaml"));
        if !path.exists() {
            eprintln!("{m}: not in the shared data, skipped");
            continue;
        }
        let grid = read_map(&path).unwrap_or_else(|e| panic!("{m}: {e}"));
        failed.extend(check(m, &grid));
        checked += 1;
    }
    assert!(failed.is_empty(), "{failed:#?}");
    // The shared data is part of the workspace's test set-up; without it nothing was compared.
    assert!(checked > 0 || !root.exists(), "no storey was compared");
}
