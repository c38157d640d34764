//! A drive of the simulated Ridgeback through the FZK-Haus ground floor with hidden
//! obstacles, fed to the mapper exactly as the node would see it (scans + TF), with the
//! ground truth kept beside it for scoring.
#![allow(dead_code)]

use std::f64::consts::{FRAC_PI_2, PI};
use std::path::PathBuf;

use bimscan_maps::grid::{nav2, OccupancyGrid};
use bimscan_obstacle_mapper::{MapperParams, ObstacleMapper, Outcome, OwnedScan, ScanPipeline};
use bimscan_sim_base::{
    drive_route, LocalizationFault, Pose2, RobotModel, Shape, SimParams, Simulator, Tick, Walker,
    World, WorldSpec,
};

/// `<workspace>/../shared/data`.
pub fn data_dir() -> PathBuf {
    let mut d = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    while !d.join("Cargo.lock").exists() {
        assert!(
            d.pop(),
            "workspace root not found above {}",
            env!("CARGO_MANIFEST_DIR")
        );
    }
    d.join("../shared/data")
}

/// The reference BIM map of the FZK-Haus ground floor (14 x 12 m at 5 cm).
pub fn fzk_map() -> OccupancyGrid {
    let p = data_dir().join("ifc/reference/AC20-FZK-Haus/00_Erdgeschoss.yaml");
    nav2::read_map(&p).unwrap_or_else(|e| panic!("reference map missing: {e}"))
}

/// Hidden obstacles, all at least 0.3 m across, away from the walls.
pub fn hidden_obstacles() -> Vec<Shape> {
    vec![
        Shape::Box {
            center: [4.0, 1.6],
            size: [0.6, 0.4],
            yaw: 0.0,
        },
        Shape::Cylinder {
            center: [7.6, 2.6],
            radius: 0.2,
        },
        Shape::Box {
            center: [10.2, 1.4],
            size: [0.3, 0.3],
            yaw: 0.0,
        },
        Shape::Box {
            center: [9.7, 7.2],
            size: [0.8, 0.5],
            yaw: 0.5,
        },
        Shape::Box {
            center: [8.6, 9.6],
            size: [0.4, 0.4],
            yaw: 0.3,
        },
    ]
}

/// A person crossing the big room while the robot drives there.
pub fn person() -> Walker {
    Walker {
        from: [1.2, 3.0],
        to: [6.0, 3.3],
        speed: 1.2,
        radius: 0.15,
        start_s: 2.0,
        end_s: Some(14.0),
    }
}

/// The planned route: the big room, the corridor, the east room and back. (The Ridgeback's
/// 0.96 x 0.80 m footprint cannot turn from the 1.15 m corridor into the 0.9 m doors of
/// the north rooms, so the route stays out of them.)
pub fn route() -> Vec<Pose2> {
    vec![
        Pose2::new(2.5, 2.0, 0.0),
        Pose2::new(6.0, 0.9, 0.0),
        Pose2::new(9.0, 2.4, 0.0),
        Pose2::new(10.6, 3.2, FRAC_PI_2),
        Pose2::new(9.5, 5.2, PI),
        Pose2::new(9.9, 9.0, FRAC_PI_2),
        Pose2::new(8.4, 6.0, -FRAC_PI_2),
        Pose2::new(5.7, 5.1, PI),
        Pose2::new(2.1, 5.1, PI),
        Pose2::new(3.0, 2.8, -FRAC_PI_2),
        Pose2::new(1.2, 1.0, -FRAC_PI_2),
    ]
}

/// Faults of at least 10 cm or 3°, each for 1.5 s, every 5 s of the drive.
pub fn faults() -> Vec<LocalizationFault> {
    let f = |start_s: f64, dx_m: f64, dy_m: f64, dyaw_deg: f64| LocalizationFault {
        start_s,
        duration_s: 1.5,
        dx_m,
        dy_m,
        dyaw_deg,
    };
    vec![
        f(4.0, 0.10, 0.0, 0.0),
        f(9.0, 0.0, -0.10, 0.0),
        f(14.0, 0.0, 0.0, 3.0),
        f(19.0, -0.08, 0.08, 0.0),
        f(24.0, 0.0, 0.0, -3.5),
        f(29.0, 0.12, 0.05, 1.0),
        f(34.0, 0.0, 0.12, 0.0),
        f(39.0, 0.0, 0.0, 4.0),
        f(44.0, -0.10, 0.0, -1.0),
        f(49.0, 0.0, 0.0, 3.0),
    ]
}

/// The simulator for the scenario.
pub fn simulator(with_person: bool, faults: Vec<LocalizationFault>, seed: u64) -> Simulator {
    let spec = WorldSpec {
        obstacles: hidden_obstacles(),
        obstacle_layer: None,
        people: if with_person { vec![person()] } else { vec![] },
    };
    let world = World::new(fzk_map(), spec, std::path::Path::new(".")).expect("world");
    let robot = RobotModel::ridgeback("front_laser").expect("urdf");
    let params = SimParams {
        seed,
        faults,
        ..SimParams::default()
    };
    Simulator::new(world, robot, params, Pose2::new(1.2, 1.0, 0.0)).expect("start pose free")
}

/// Drives the route.
pub fn drive(sim: &mut Simulator) -> Vec<Tick> {
    drive_route(sim, &route(), 120.0).expect("route driven")
}

/// One scan's fate with its ground truth.
#[derive(Debug, Clone)]
pub struct Scored {
    /// The gate's verdict.
    pub outcome: Outcome,
    /// Position error of the base pose TF gives at the scan stamp (m).
    pub err_m: f64,
    /// Heading error (degrees).
    pub err_deg: f64,
}

/// Feeds the ticks to a pipeline as the node would receive them.
pub fn replay(
    ticks: &[Tick],
    robot: &RobotModel,
    params: MapperParams,
    map: OccupancyGrid,
) -> (ScanPipeline, Vec<Scored>) {
    let laser = robot.laser_frame.clone();
    let mapper = ObstacleMapper::new(map, params).expect("mapper");
    let mut pipe = ScanPipeline::new(mapper, 10.0, 0.1, 0.2);
    for s in &robot.statics {
        pipe.add_transform(&s.parent, &s.child, 0.0, s.transform, true)
            .unwrap();
    }
    let mut truth = std::collections::HashMap::new();
    let mut scored = Vec::new();
    // Label each verdict when it is produced, while TF still holds its stamp.
    let label = |pipe: &ScanPipeline, truth: &std::collections::HashMap<i64, Pose2>, o: Outcome| {
        let stamp = o.stamp();
        let truth = truth[&((stamp * 1e6).round() as i64)];
        let believed = pipe
            .tf
            .lookup("map", "base_link", stamp)
            .map(|t| Pose2::from_iso(&t))
            .unwrap_or(Pose2::new(f64::NAN, f64::NAN, f64::NAN));
        let err_m = (believed.x - truth.x).hypot(believed.y - truth.y);
        let d = (believed.yaw - truth.yaw + std::f64::consts::PI).rem_euclid(std::f64::consts::TAU)
            - std::f64::consts::PI;
        Scored {
            outcome: o,
            err_m,
            err_deg: d.abs().to_degrees(),
        }
    };
    for t in ticks {
        truth.insert((t.t * 1e6).round() as i64, t.true_pose);
        let out = feed(&mut pipe, t, &laser);
        for o in out {
            scored.push(label(&pipe, &truth, o));
        }
    }
    for o in pipe.flush() {
        scored.push(label(&pipe, &truth, o));
    }
    (pipe, scored)
}

/// Hands one tick to the pipeline as the node receives it: `map → odom` when the localizer
/// published, `odom → base_link`, then the scan.
pub fn feed(pipe: &mut ScanPipeline, t: &Tick, laser: &str) -> Vec<Outcome> {
    let spec = bimscan_sim_base::LaserSpec::default();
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

/// Scores the mapper against the world; `seen` marks hidden cells the true rays hit.
pub fn score(pipe: &ScanPipeline, world: &World, seen: &[u32]) -> Score {
    let g = world.geometry();
    let (map_updated, _) = pipe.mapper.map_updated();
    let base = pipe.mapper.map();
    let detected: Vec<bool> = (0..g.len())
        .map(|i| map_updated.data[i] >= 65 && base.data[i] < 65)
        .collect();
    let hidden = world.hidden_cells();
    let near = |mask: &[bool], i: usize| {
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
    };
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
            s.true_positive += usize::from(near(&hidden, i));
            s.on_walls += usize::from(base.data[i] >= 65);
        }
        if hidden[i] {
            s.hidden += 1;
            let found = near(&detected, i);
            s.hidden_found += usize::from(found);
            // Visible: hit in at least 1 s worth of scans (the mapper's persistence).
            if seen[i] >= 40 && !pipe.mapper.in_wall_band(i) {
                s.visible += 1;
                s.visible_found += usize::from(found);
                if !found && std::env::var_os("BIMSCAN_DEBUG_MISSES").is_some() {
                    let [x, y] = g.cell_center(i % g.width, i / g.width);
                    println!(
                        "missed ({x:.3}, {y:.3}) seen {} log-odds {:.2} obstacle {} {:?}",
                        seen[i],
                        pipe.mapper.layer().log_odds(i),
                        pipe.mapper.layer().is_obstacle(i),
                        pipe.mapper.layer().hit_span(i)
                    );
                }
            }
        }
    }
    s
}

/// Counts, per cell, the ticks with a true return (ground-truth pose) landing in it.
pub fn true_hits(ticks: &[Tick], robot: &RobotModel, world: &World) -> Vec<u32> {
    let g = world.geometry();
    let spec = bimscan_sim_base::LaserSpec::default();
    let mut n = vec![0u32; g.len()];
    let mut last = vec![usize::MAX; g.len()];
    for (tick, t) in ticks.iter().enumerate() {
        let l = Pose2::from_iso(&(t.true_pose.iso() * robot.base_t_laser));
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
