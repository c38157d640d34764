//! Simulated drives (scenario files in `launch_configs/params/sim_base_*.yaml`) fed to the
//! mapper exactly as the node would see them (scans + TF), and the scoring against the
//! hidden world: gate rates from the TF pose error at each stamp, obstacle precision and
//! recall within one cell.
#![allow(dead_code)]

use std::collections::HashMap;
use std::path::PathBuf;

use bimscan_core::robot::RobotModel;
use bimscan_core::tf::{ns_from_secs, StampedTransform, TfBuffer, TfConfig};
use bimscan_core::Pose2;
use bimscan_formats::world::{Shape, Walker};
use bimscan_maps::grid::OccupancyGrid;
use bimscan_obstacle_mapper::{MapperParams, ObstacleMapper, Outcome, OwnedScan, ScanPipeline};
use bimscan_sim::base::scenario::Scenario;
use bimscan_sim::base::{drive_route, Simulator, Tick, World};

/// The workspace root.
pub fn repo_root() -> PathBuf {
    let mut d = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    while !d.join("Cargo.lock").exists() {
        assert!(
            d.pop(),
            "workspace root not found above {}",
            env!("CARGO_MANIFEST_DIR")
        );
    }
    d
}

/// A scenario from `launch_configs/params/`.
pub fn scenario(file: &str) -> Scenario {
    let p = repo_root().join("launch_configs/params").join(file);
    Scenario::load(&p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// The FZK-Haus ground floor: 5 hidden obstacles, a person, 10 faults (seed 7).
pub fn fzk() -> Scenario {
    scenario("sim_base_fzk.yaml")
}

/// The simulator for a scenario, optionally without its people or faults, or another seed.
pub fn simulator(s: &Scenario, people: bool, faults: bool, seed: Option<u64>) -> Simulator {
    let mut s = s.clone();
    if !people {
        s.file.world.people.clear();
    }
    if !faults {
        s.file.sim.faults.clear();
    }
    if let Some(seed) = seed {
        s.file.sim.seed = seed;
    }
    s.simulator().expect("start pose free")
}

/// Drives the scenario's route.
pub fn drive(sim: &mut Simulator, s: &Scenario) -> Vec<Tick> {
    drive_route(sim, &s.route(), 120.0).expect("route driven")
}

/// Drives the scenario with its people and faults, checking that the base never got
/// stuck and that the drive outlasted the last fault.
pub fn drive_checked(s: &Scenario) -> (Simulator, Vec<Tick>) {
    let mut sim = simulator(s, true, true, None);
    let ticks = drive(&mut sim, s);
    assert!(!sim.was_blocked(), "the base got stuck");
    let last_fault = s
        .file
        .sim
        .faults
        .iter()
        .map(|f| f.start_s + f.duration_s)
        .fold(0.0, f64::max);
    let duration = ticks.last().expect("ticks").t;
    assert!(
        duration > last_fault,
        "drive of {duration:.1} s ends before the last fault ({last_fault:.1} s)"
    );
    (sim, ticks)
}

/// Replays a drive with the default parameters and scores it (set `BIMSCAN_DEBUG_GATE` to
/// a path for the per-scan table, `BIMSCAN_DEBUG_MISSES` for missed cells).
pub fn replay_and_evaluate(s: &Scenario, sim: &Simulator, ticks: &[Tick]) -> DriveResult {
    let (pipe, outcomes) = replay(ticks, sim.robot(), MapperParams::default(), s.map.clone());
    evaluate(ticks, &outcomes, &pipe.mapper, sim.world(), sim.robot())
}

/// Feeds the ticks to a pipeline as the node would receive them.
pub fn replay(
    ticks: &[Tick],
    robot: &RobotModel,
    params: MapperParams,
    map: OccupancyGrid,
) -> (ScanPipeline, Vec<Outcome>) {
    let mapper = ObstacleMapper::new(map, params).expect("mapper");
    let mut pipe = ScanPipeline::new(mapper, 10.0, 0.1, 0.2);
    for s in &robot.statics {
        pipe.add_transform(&s.parent, &s.child, 0.0, s.transform, true)
            .unwrap();
    }
    let laser_frame = &robot.laser().expect("the robot model has a lidar").frame;
    let mut out = Vec::new();
    for t in ticks {
        out.extend(feed(&mut pipe, t, laser_frame));
    }
    out.extend(pipe.flush());
    (pipe, out)
}

/// Hands one tick to the pipeline as the node receives it: `map → odom` when the localizer
/// published, `odom → base_link`, then the scan.
pub fn feed(pipe: &mut ScanPipeline, t: &Tick, laser: &str) -> Vec<Outcome> {
    let spec = bimscan_sim::base::LaserSpec::default();
    let mut out = Vec::new();
    if let Some(m) = t.map_t_odom {
        out.extend(
            pipe.add_transform("map", "odom", t.t, m.iso(), false)
                .unwrap(),
        );
    }
    out.extend(
        pipe.add_transform("odom", "base_link", t.t, t.odom_pose.iso(), false)
            .unwrap(),
    );
    out.extend(pipe.add_scan(OwnedScan {
        stamp: t.t,
        frame_id: laser.to_string(),
        angle_min: spec.angle_min as f32,
        angle_increment: spec.angle_increment as f32,
        range_min: spec.range_min as f32,
        range_max: spec.range_max as f32,
        ranges: t.ranges.clone(),
    }));
    out
}

fn key(stamp: f64) -> i64 {
    (stamp * 1e6).round() as i64
}

/// Per scan stamp: position (m) and heading (deg) error of the base pose the TF the mapper
/// sees gives (localizer `map → odom` interpolated, as the pipeline looks it up) against the
/// ground truth.
pub fn pose_errors(ticks: &[Tick]) -> HashMap<i64, (f64, f64)> {
    let mut tf = TfBuffer::new(TfConfig {
        cache_time_s: 1e9,
        extrapolation_limit_s: 0.1,
        ..TfConfig::default()
    });
    let at = |parent: &str, child: &str, t: f64, transform| StampedTransform {
        parent: parent.into(),
        child: child.into(),
        stamp_ns: ns_from_secs(t),
        transform,
    };
    for t in ticks {
        if let Some(m) = t.map_t_odom {
            tf.insert(at("map", "odom", t.t, m.iso()), false).unwrap();
        }
        tf.insert(at("odom", "base_link", t.t, t.odom_pose.iso()), false)
            .unwrap();
    }
    ticks
        .iter()
        .map(|t| {
            let believed = tf
                .lookup("map", "base_link", ns_from_secs(t.t))
                .map(|b| Pose2::from_iso(&b))
                .unwrap_or(Pose2::new(f64::NAN, f64::NAN, f64::NAN));
            let truth = t.true_pose;
            let d = (believed.yaw - truth.yaw + std::f64::consts::PI)
                .rem_euclid(std::f64::consts::TAU)
                - std::f64::consts::PI;
            (
                key(t.t),
                (
                    (believed.x - truth.x).hypot(believed.y - truth.y),
                    d.abs().to_degrees(),
                ),
            )
        })
        .collect()
}

/// How the gate did against the pose errors.
#[derive(Debug, Clone, Copy, Default)]
pub struct GateScore {
    /// Scans with an error of ≥ 10 cm or ≥ 3°.
    pub faulty: usize,
    /// Of those, rejected.
    pub faulty_rejected: usize,
    /// Scans with an error < 3 cm and < 1°.
    pub good: usize,
    /// Of those, accepted.
    pub good_accepted: usize,
    /// Scans TF could not place.
    pub skipped: usize,
    /// Lowest ratio of a well-localized scan and its stamp.
    pub worst_good: (f64, f64),
    /// Highest ratio of a faulty scan and its stamp.
    pub best_faulty: (f64, f64),
}

impl GateScore {
    /// Share of faulty scans rejected.
    pub fn rejected_rate(&self) -> f64 {
        self.faulty_rejected as f64 / self.faulty.max(1) as f64
    }
    /// Share of well-localized scans accepted.
    pub fn accepted_rate(&self) -> f64 {
        self.good_accepted as f64 / self.good.max(1) as f64
    }
}

/// Scores gate verdicts with [`pose_errors`].
pub fn gate_score(outcomes: &[Outcome], errors: &HashMap<i64, (f64, f64)>) -> GateScore {
    let mut s = GateScore {
        worst_good: (f64::INFINITY, 0.0),
        best_faulty: (f64::NEG_INFINITY, 0.0),
        ..Default::default()
    };
    for o in outcomes {
        let Outcome::Gated(g) = o else {
            s.skipped += 1;
            continue;
        };
        let (err_m, err_deg) = errors[&key(g.stamp)];
        if err_m >= 0.10 || err_deg >= 3.0 {
            s.faulty += 1;
            s.faulty_rejected += usize::from(!g.accepted);
            if g.ratio > s.best_faulty.0 {
                s.best_faulty = (g.ratio, g.stamp);
            }
        } else if err_m < 0.03 && err_deg < 1.0 {
            s.good += 1;
            s.good_accepted += usize::from(g.accepted);
            if g.ratio < s.worst_good.0 {
                s.worst_good = (g.ratio, g.stamp);
            }
        }
    }
    s
}

/// Accepted ticks only (for [`true_hits`]).
pub fn accepted_ticks(ticks: &[Tick], outcomes: &[Outcome]) -> Vec<Tick> {
    let accepted: std::collections::HashSet<i64> = outcomes
        .iter()
        .filter_map(|o| match o {
            Outcome::Gated(g) if g.accepted => Some(key(g.stamp)),
            _ => None,
        })
        .collect();
    ticks
        .iter()
        .filter(|t| accepted.contains(&key(t.t)))
        .cloned()
        .collect()
}

/// Precision/recall of the obstacle cells against the hidden world, within one cell.
#[derive(Debug, Clone, Copy)]
pub struct Score {
    /// Detected cells (seen + enclosed).
    pub detected: usize,
    /// Detected cells within one cell of a hidden cell.
    pub true_positive: usize,
    /// Hidden cells the lidar hit in ≥ 40 accepted scans (outside the wall band).
    pub visible: usize,
    /// Of those, cells with a detection within one cell.
    pub visible_found: usize,
    /// Hidden cells in all.
    pub hidden: usize,
    /// Hidden cells with a detection within one cell.
    pub hidden_found: usize,
    /// Detected cells on the map's walls.
    pub on_walls: usize,
}

impl Score {
    /// Precision.
    pub fn precision(&self) -> f64 {
        self.true_positive as f64 / self.detected.max(1) as f64
    }
    /// Recall over the visible hidden boundary.
    pub fn recall(&self) -> f64 {
        self.visible_found as f64 / self.visible.max(1) as f64
    }
    /// Recall over whole hidden footprints.
    pub fn footprint_recall(&self) -> f64 {
        self.hidden_found as f64 / self.hidden.max(1) as f64
    }
}

/// True when `mask` holds a cell within one cell (8-neighbourhood) of cell `i`.
pub fn near(g: &bimscan_maps::grid::GridGeometry, mask: &[bool], i: usize) -> bool {
    let (c, r) = ((i % g.width) as isize, (i / g.width) as isize);
    (-1..=1).any(|dy| {
        (-1..=1).any(|dx| {
            let (nc, nr) = (c + dx, r + dy);
            nc >= 0
                && nr >= 0
                && (nc as usize) < g.width
                && (nr as usize) < g.height
                && mask[nr as usize * g.width + nc as usize]
        })
    })
}

/// Scores `map_updated` (against the mapper's BIM map) with the world; `seen` marks hidden
/// cells the true rays hit in accepted scans.
#[allow(clippy::needless_range_loop)] // one index walks five parallel per-cell arrays
pub fn score(
    map_updated: &OccupancyGrid,
    mapper: &ObstacleMapper,
    world: &World,
    seen: &[u32],
) -> Score {
    let g = world.geometry();
    let base = mapper.map();
    let detected: Vec<bool> = (0..g.len())
        .map(|i| map_updated.data[i] >= 65 && base.data[i] < 65)
        .collect();
    let hidden = world.hidden_cells();
    let mut s = Score {
        detected: 0,
        true_positive: 0,
        visible: 0,
        visible_found: 0,
        hidden: 0,
        hidden_found: 0,
        on_walls: 0,
    };
    for i in 0..g.len() {
        if detected[i] {
            s.detected += 1;
            s.true_positive += usize::from(near(&g, &hidden, i));
            s.on_walls += usize::from(base.data[i] >= 65);
        }
        if hidden[i] {
            s.hidden += 1;
            let found = near(&g, &detected, i);
            s.hidden_found += usize::from(found);
            // Visible: hit in at least 1 s worth of scans (the mapper's persistence).
            if seen[i] >= 40 && !mapper.in_wall_band(i) {
                s.visible += 1;
                s.visible_found += usize::from(found);
                if !found && std::env::var_os("BIMSCAN_DEBUG_MISSES").is_some() {
                    let [x, y] = g.cell_center(i % g.width, i / g.width);
                    println!(
                        "missed ({x:.3}, {y:.3}) seen {} log-odds {:.2} obstacle {} {:?}",
                        seen[i],
                        mapper.layer().log_odds(i),
                        mapper.layer().is_obstacle(i),
                        mapper.layer().hit_span(i)
                    );
                }
            }
        }
    }
    if std::env::var_os("BIMSCAN_DEBUG_MISSES").is_some() {
        for i in 0..g.len() {
            if detected[i] && !near(&g, &hidden, i) {
                let [x, y] = g.cell_center(i % g.width, i / g.width);
                println!("false positive ({x:.3}, {y:.3})");
            }
        }
    }
    s
}

/// Counts, per cell, the ticks with a true return (ground-truth pose) landing in it.
pub fn true_hits(ticks: &[Tick], robot: &RobotModel, world: &World) -> Vec<u32> {
    let g = world.geometry();
    let spec = bimscan_sim::base::LaserSpec::default();
    let mut n = vec![0u32; g.len()];
    let mut last = vec![usize::MAX; g.len()];
    for (tick, t) in ticks.iter().enumerate() {
        let l = Pose2::from_iso(
            &(t.true_pose.iso()
                * robot
                    .laser()
                    .expect("the robot model has a lidar")
                    .base_t_sensor),
        );
        for (k, &r) in t.ranges.iter().enumerate() {
            if !r.is_finite() {
                continue;
            }
            let a = l.yaw + spec.angle_min + k as f64 * spec.angle_increment;
            // Push slightly inside the surface so boundary hits land in the obstacle cell.
            let d = r as f64 + 0.02;
            if let Some((c, rr)) = g.cell_of(l.x + d * a.cos(), l.y + d * a.sin()) {
                let i = rr * g.width + c;
                if last[i] != tick {
                    last[i] = tick;
                    n[i] += 1;
                }
            }
        }
    }
    n
}

/// Detected cells along a person's walk (within their radius + 10 cm) that are not hidden
/// obstacles: what a passing person left behind.
pub fn cells_on_walk(
    map_updated: &OccupancyGrid,
    base: &OccupancyGrid,
    world: &World,
    p: &Walker,
) -> usize {
    let g = world.geometry();
    let hidden = world.hidden_cells();
    (0..g.len())
        .filter(|&i| map_updated.data[i] >= 65 && base.data[i] < 65 && !near(&g, &hidden, i))
        .filter(|&i| {
            let [x, y] = g.cell_center(i % g.width, i / g.width);
            let (dx, dy) = (p.to[0] - p.from[0], p.to[1] - p.from[1]);
            let s = (((x - p.from[0]) * dx + (y - p.from[1]) * dy) / (dx * dx + dy * dy))
                .clamp(0.0, 1.0);
            (x - p.from[0] - s * dx).hypot(y - p.from[1] - s * dy) < p.radius + 0.1
        })
        .count()
}

/// The Done-when figures of one drive, printed and asserted by the tests.
#[derive(Debug)]
pub struct DriveResult {
    /// Gate.
    pub gate: GateScore,
    /// Obstacles.
    pub score: Score,
    /// Cells left by walking people.
    pub on_walks: usize,
    /// Hidden obstacles without a blob over them.
    pub obstacles_without_blob: Vec<String>,
}

/// Scores a finished run.
pub fn evaluate(
    ticks: &[Tick],
    outcomes: &[Outcome],
    mapper: &ObstacleMapper,
    world: &World,
    robot: &RobotModel,
) -> DriveResult {
    let errors = pose_errors(ticks);
    let gate = gate_score(outcomes, &errors);
    if let Some(path) = std::env::var_os("BIMSCAN_DEBUG_GATE") {
        // Per-scan table for inspection: verdict, ratio, pose error, true pose.
        let mut table =
            String::from("stamp,ratio,valid,constraint,dir_ratio,accepted,err_m,err_deg,x,y,yaw\n");
        let truth: HashMap<i64, Pose2> = ticks.iter().map(|t| (key(t.t), t.true_pose)).collect();
        for o in outcomes {
            if let Outcome::Gated(g) = o {
                let (m, d) = errors[&key(g.stamp)];
                let p = truth[&key(g.stamp)];
                table.push_str(&format!(
                    "{:.3},{:.4},{},{:.1},{:.3},{},{m:.4},{d:.3},{:.2},{:.2},{:.1}\n",
                    g.stamp,
                    g.ratio,
                    g.valid,
                    g.constraint,
                    g.direction_ratio,
                    u8::from(g.accepted),
                    p.x,
                    p.y,
                    p.yaw.to_degrees()
                ));
            }
        }
        std::fs::write(path, table).unwrap();
    }
    let seen = true_hits(&accepted_ticks(ticks, outcomes), robot, world);
    let (map_updated, blobs) = mapper.map_updated();
    let score = score(&map_updated, mapper, world, &seen);
    let on_walks = world
        .people
        .iter()
        .map(|p| cells_on_walk(&map_updated, mapper.map(), world, p))
        .sum();
    let obstacles_without_blob = world
        .obstacles
        .iter()
        .filter(|o| {
            let c = match o {
                Shape::Box { center, .. } | Shape::Cylinder { center, .. } => *center,
            };
            !blobs.iter().any(|b| {
                let [x0, y0, x1, y1] = b.bounds;
                c[0] >= x0 - 0.1 && c[0] <= x1 + 0.1 && c[1] >= y0 - 0.1 && c[1] <= y1 + 0.1
            })
        })
        .map(|o| format!("{o:?}"))
        .collect();
    DriveResult {
        gate,
        score,
        on_walks,
        obstacles_without_blob,
    }
}

/// Prints and asserts the Done-when figures; `min_accepted` is the share of
/// well-localized scans that must be accepted (the issue: 0.95).
pub fn assert_done_when(name: &str, r: &DriveResult, min_accepted: f64) {
    let (g, s) = (&r.gate, &r.score);
    println!(
        "{name}: faulty {} rejected {:.2} % (highest ratio {:.3} at {:.2} s); well-localized {} accepted {:.2} % (lowest ratio {:.3} at {:.2} s); skipped {}",
        g.faulty,
        100.0 * g.rejected_rate(),
        g.best_faulty.0,
        g.best_faulty.1,
        g.good,
        100.0 * g.accepted_rate(),
        g.worst_good.0,
        g.worst_good.1,
        g.skipped
    );
    println!(
        "{name}: {s:?} precision {:.3} recall {:.3} footprint recall {:.3}; cells from people {}",
        s.precision(),
        s.recall(),
        s.footprint_recall(),
        r.on_walks
    );
    assert_eq!(g.skipped, 0, "{name}: scans TF could not place");
    assert!(
        g.faulty > 200,
        "{name}: too few faulty scans to judge: {}",
        g.faulty
    );
    assert!(
        g.rejected_rate() >= 0.99,
        "{name}: faulty scans rejected {:.2} %",
        100.0 * g.rejected_rate()
    );
    assert!(
        g.accepted_rate() >= min_accepted,
        "{name}: well-localized scans accepted {:.2} %",
        100.0 * g.accepted_rate()
    );
    assert_eq!(s.on_walls, 0, "{name}: detections on walls");
    assert!(s.visible > 50, "{name}: {s:?}");
    assert!(
        s.precision() >= 0.95,
        "{name}: precision {:.3}",
        s.precision()
    );
    assert!(s.recall() >= 0.95, "{name}: recall {:.3}", s.recall());
    assert_eq!(r.on_walks, 0, "{name}: cells left by walking people");
    assert!(
        r.obstacles_without_blob.is_empty(),
        "{name}: no blob at {:?}",
        r.obstacles_without_blob
    );
}
