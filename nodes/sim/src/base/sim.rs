//! The simulated Ridgeback: drives to goals, integrates odometry with drift, publishes the
//! localizer's `map → odom` with injectable faults, and scans the world.

use bimscan_core::robot::{Mount, RobotModel};
use bimscan_core::Pose2;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

use crate::base::laser::LaserSpec;
use crate::base::plan;
use crate::base::world::World;
use crate::base::SimError;

/// A localization fault: while active, the localizer believes the base is displaced by
/// `(dx_m, dy_m)` in the map frame and rotated by `dyaw_deg` (a "jump").
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct LocalizationFault {
    /// Start (simulation seconds).
    pub start_s: f64,
    /// Duration (s).
    pub duration_s: f64,
    /// Translation error along map x (m).
    #[serde(default)]
    pub dx_m: f64,
    /// Translation error along map y (m).
    #[serde(default)]
    pub dy_m: f64,
    /// Heading error (degrees).
    #[serde(default)]
    pub dyaw_deg: f64,
}

impl LocalizationFault {
    /// True at time `t`.
    pub fn active(&self, t: f64) -> bool {
        t >= self.start_s && t < self.start_s + self.duration_s
    }
}

/// Odometry error model: wheel slip as a scale error and a yaw-rate bias, plus white noise.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct OdomDrift {
    /// Relative error of the travelled distance (0.02 = 2 %).
    pub scale_error: f64,
    /// Constant yaw-rate bias (rad/s).
    pub yaw_rate_bias: f64,
    /// Standard deviation of the per-step translation noise (m/√s).
    pub translation_noise: f64,
    /// Standard deviation of the per-step rotation noise (rad/√s).
    pub rotation_noise: f64,
}

impl Default for OdomDrift {
    fn default() -> Self {
        Self {
            scale_error: 0.02,
            yaw_rate_bias: 0.002,
            translation_noise: 0.005,
            rotation_noise: 0.002,
        }
    }
}

/// Simulator parameters (ROS parameters of the `sim_base` node).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct SimParams {
    /// Random seed: the same seed, world and goals give the same drive.
    pub seed: u64,
    /// Map frame.
    pub map_frame: String,
    /// Odometry frame.
    pub odom_frame: String,
    /// Base frame.
    pub base_frame: String,
    /// Laser frame.
    pub laser_frame: String,
    /// Top speed (m/s); the Ridgeback's is 1.1.
    pub max_speed: f64,
    /// Linear acceleration limit (m/s²).
    pub max_accel: f64,
    /// Yaw-rate limit (rad/s).
    pub max_yaw_rate: f64,
    /// Yaw acceleration limit (rad/s²).
    pub max_yaw_accel: f64,
    /// Extra clearance kept from everything beyond the footprint's inscribed radius (m).
    pub clearance_margin: f64,
    /// Clearance the path prefers where there is room (m).
    pub preferred_clearance: f64,
    /// Goal position tolerance (m).
    pub goal_tolerance: f64,
    /// Goal heading tolerance (rad).
    pub yaw_tolerance: f64,
    /// Laser model.
    pub laser: LaserSpec,
    /// Odometry drift.
    pub drift: OdomDrift,
    /// Rate of `map → odom` updates from the simulated localizer (Hz).
    pub localizer_rate_hz: f64,
    /// Localizer noise: standard deviation of position (m) and heading (rad) per update.
    pub localizer_noise: [f64; 2],
    /// Injected localization faults.
    pub faults: Vec<LocalizationFault>,
    /// A goal fails when the base has not moved for this long (s).
    pub stuck_timeout_s: f64,
}

impl Default for SimParams {
    fn default() -> Self {
        Self {
            seed: 1,
            map_frame: "map".into(),
            odom_frame: "odom".into(),
            base_frame: "base_link".into(),
            laser_frame: "front_laser".into(),
            max_speed: 1.1,
            max_accel: 2.5,
            max_yaw_rate: 2.0,
            max_yaw_accel: 1.0,
            clearance_margin: 0.03,
            preferred_clearance: 0.8,
            goal_tolerance: 0.05,
            yaw_tolerance: 0.05,
            laser: LaserSpec::default(),
            drift: OdomDrift::default(),
            localizer_rate_hz: 20.0,
            localizer_noise: [0.005, 0.1f64.to_radians()],
            faults: Vec::new(),
            stuck_timeout_s: 5.0,
        }
    }
}

impl SimParams {
    /// Checks the parameters, naming the first bad one.
    pub fn validate(&self) -> Result<(), SimError> {
        let bad = |n: &str, why: &str| Err(SimError::Param(format!("{n}: {why}")));
        let pos = |v: f64| v.is_finite() && v > 0.0;
        for (n, v) in [
            ("max_speed", self.max_speed),
            ("max_accel", self.max_accel),
            ("max_yaw_rate", self.max_yaw_rate),
            ("max_yaw_accel", self.max_yaw_accel),
            ("goal_tolerance", self.goal_tolerance),
            ("yaw_tolerance", self.yaw_tolerance),
            ("localizer_rate_hz", self.localizer_rate_hz),
            ("laser.rate_hz", self.laser.rate_hz),
            ("laser.angle_increment", self.laser.angle_increment),
            ("laser.range_max", self.laser.range_max),
        ] {
            if !pos(v) {
                return bad(n, "must be a positive number");
            }
        }
        if self.max_speed > 1.1 + 1e-9 {
            return bad("max_speed", "the Ridgeback tops out at 1.1 m/s");
        }
        if !(self.laser.angle_max > self.laser.angle_min
            && self.laser.range_min >= 0.0
            && self.laser.range_min < self.laser.range_max)
        {
            return bad(
                "laser",
                "angle_min < angle_max and 0 <= range_min < range_max required",
            );
        }
        if !(self.clearance_margin.is_finite()
            && self.clearance_margin >= 0.0
            && self.preferred_clearance.is_finite())
        {
            return bad(
                "clearance_margin/preferred_clearance",
                "must be non-negative numbers",
            );
        }
        for (k, f) in self.faults.iter().enumerate() {
            if ![f.start_s, f.duration_s, f.dx_m, f.dy_m, f.dyaw_deg]
                .iter()
                .all(|v| v.is_finite())
                || f.duration_s < 0.0
            {
                return bad(
                    &format!("faults[{k}]"),
                    "values must be finite and duration >= 0",
                );
            }
        }
        Ok(())
    }
}

/// One simulation tick: one laser scan and the transforms valid at its stamp.
#[derive(Debug, Clone)]
pub struct Tick {
    /// Simulation time (s) = scan stamp.
    pub t: f64,
    /// Scan ranges (see [`LaserSpec::scan`]).
    pub ranges: Vec<f32>,
    /// Ground truth `map_T_base`.
    pub true_pose: Pose2,
    /// Odometry `odom_T_base`.
    pub odom_pose: Pose2,
    /// Body-frame velocity `(vx, vy, wz)`.
    pub twist: [f64; 3],
    /// The localizer's `map_T_odom` when it published this tick.
    pub map_t_odom: Option<Pose2>,
    /// True while a localization fault is active.
    pub fault_active: bool,
    /// Navigation state after this tick.
    pub nav: NavState,
}

/// Where the base is with its current goal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub enum NavState {
    /// No goal.
    Idle,
    /// Driving; metres of path left.
    Driving {
        /// Remaining path length (m).
        remaining_m: f64,
    },
    /// The last goal was reached.
    Reached,
    /// The base could not move towards the goal for `stuck_timeout_s` (NavigateToPose aborts).
    Failed,
}

/// The simulated base.
#[derive(Debug)]
pub struct Simulator {
    world: World,
    robot: RobotModel,
    /// The robot's 2D lidar (checked present in [`Simulator::new`]).
    laser: Mount,
    params: SimParams,
    clearance: Vec<f64>,
    rng: ChaCha8Rng,
    t: f64,
    tick: u64,
    pose: Pose2,
    vel: [f64; 2],
    yaw_rate: f64,
    odom: Pose2,
    path: Vec<[f64; 2]>,
    /// Per path point: the heading axis to hold on the way to it ([`plan::Route`]).
    hold_axis: Vec<Option<f64>>,
    /// Past a passage's turning point, on its line.
    in_passage: bool,
    goal: Option<Pose2>,
    state: NavState,
    next_localizer: f64,
    min_footprint_gap: f64,
    stuck_since: Option<f64>,
}

fn wrap(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    }
    if a < -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

impl Simulator {
    /// A base standing at `start` in `world`.
    pub fn new(
        world: World,
        robot: RobotModel,
        params: SimParams,
        start: Pose2,
    ) -> Result<Self, SimError> {
        params.validate()?;
        let laser = robot.laser()?.clone();
        let g = world.geometry();
        // Planning blocks walls, hidden obstacles and the unknown outside of the building.
        let hidden = world.hidden_cells();
        let blocked: Vec<bool> = (0..g.len())
            .map(|i| world.solid_cell(i) || hidden[i] || world.map.data[i] < 0)
            .collect();
        let clearance = plan::clearance(&g, &blocked);
        let sim = Self {
            rng: ChaCha8Rng::seed_from_u64(params.seed),
            world,
            robot,
            laser,
            params,
            clearance,
            t: 0.0,
            tick: 0,
            pose: start,
            vel: [0.0; 2],
            yaw_rate: 0.0,
            odom: Pose2::default(),
            path: Vec::new(),
            hold_axis: Vec::new(),
            in_passage: false,
            goal: None,
            state: NavState::Idle,
            next_localizer: 0.0,
            min_footprint_gap: f64::INFINITY,
            stuck_since: None,
        };
        if sim.footprint_collides(start, 0.0) {
            return Err(SimError::Plan(format!(
                "start pose {start:?} collides with the world"
            )));
        }
        Ok(sim)
    }

    /// The world.
    pub fn world(&self) -> &World {
        &self.world
    }
    /// The robot model.
    pub fn robot(&self) -> &RobotModel {
        &self.robot
    }
    /// The 2D lidar the scans come from.
    pub fn laser(&self) -> &Mount {
        &self.laser
    }
    /// Parameters.
    pub fn params(&self) -> &SimParams {
        &self.params
    }
    /// Simulation time (s).
    pub fn time(&self) -> f64 {
        self.t
    }
    /// Ground-truth pose.
    pub fn pose(&self) -> Pose2 {
        self.pose
    }
    /// The path being followed.
    pub fn path(&self) -> &[[f64; 2]] {
        &self.path
    }
    /// Navigation state.
    pub fn nav_state(&self) -> NavState {
        self.state
    }

    /// True once the base had to stop because every motion it wanted would have put the
    /// footprint into something solid (never moves into collision; tests check this stays
    /// false for a clean drive).
    pub fn was_blocked(&self) -> bool {
        self.min_footprint_gap <= 0.0
    }

    /// Plans to `goal` and starts driving (NavigateToPose).
    pub fn set_goal(&mut self, goal: Pose2) -> Result<f64, SimError> {
        if ![goal.x, goal.y, goal.yaw].iter().all(|v| v.is_finite()) {
            return Err(SimError::Plan(format!("goal {goal:?} is not finite")));
        }
        let need = self.robot.inscribed_radius() + self.params.clearance_margin;
        let route = plan::plan_route(
            &self.world.geometry(),
            &self.clearance,
            [self.pose.x, self.pose.y],
            Some(self.pose.yaw),
            [goal.x, goal.y],
            Some(goal.yaw),
            need,
            self.params.preferred_clearance.max(need),
            self.robot.circumscribed_radius() + self.params.clearance_margin,
        )?;
        let len = path_length(&route.points);
        self.path = route.points;
        self.hold_axis = route.hold_axis;
        self.in_passage = false;
        self.goal = Some(goal);
        self.stuck_since = None;
        self.state = NavState::Driving { remaining_m: len };
        Ok(len)
    }

    /// Drops the goal and stops (goal cancelled).
    pub fn cancel(&mut self) {
        self.goal = None;
        self.path.clear();
        self.hold_axis.clear();
        self.state = NavState::Idle;
    }

    /// True if any footprint outline sample at `p` is inside something solid.
    fn footprint_collides(&self, p: Pose2, t: f64) -> bool {
        let fp = self.robot.footprint_polygon();
        let res = self.world.geometry().resolution * 0.5;
        (0..4).any(|k| {
            let (a, b) = (fp[k], fp[(k + 1) % 4]);
            let n = ((b[0] - a[0]).hypot(b[1] - a[1]) / res).ceil() as usize;
            (0..n).any(|s| {
                let f = s as f64 / n as f64;
                self.world.blocked(
                    p.apply([a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])]),
                    t,
                )
            })
        })
    }

    /// Advances one laser period: motion (in substeps), odometry, localizer, scan.
    pub fn step(&mut self) -> Tick {
        let dt_tick = 1.0 / self.params.laser.rate_hz;
        let substeps = 4;
        let dt = dt_tick / substeps as f64;
        for _ in 0..substeps {
            self.control(dt);
        }
        self.tick += 1;
        self.t = self.tick as f64 * dt_tick;
        if matches!(self.state, NavState::Driving { .. }) {
            let still = self.vel == [0.0; 2] && self.yaw_rate == 0.0;
            match (still, self.stuck_since) {
                (true, None) => self.stuck_since = Some(self.t),
                (true, Some(t0)) if self.t - t0 > self.params.stuck_timeout_s => {
                    self.state = NavState::Failed;
                    self.goal = None;
                    self.path.clear();
                    self.hold_axis.clear();
                    self.stuck_since = None;
                }
                (false, _) => self.stuck_since = None,
                _ => {}
            }
        }
        let map_t_odom = if self.t + 1e-9 >= self.next_localizer {
            self.next_localizer += 1.0 / self.params.localizer_rate_hz;
            Some(self.localize())
        } else {
            None
        };
        let laser = Pose2::from_iso(&(self.pose.iso() * self.laser.base_t_sensor));
        let ranges = self
            .params
            .laser
            .scan(&self.world, laser, self.t, &mut self.rng);
        let (s, c) = self.pose.yaw.sin_cos();
        let twist = [
            c * self.vel[0] + s * self.vel[1],
            -s * self.vel[0] + c * self.vel[1],
            self.yaw_rate,
        ];
        Tick {
            t: self.t,
            ranges,
            true_pose: self.pose,
            odom_pose: self.odom,
            twist,
            map_t_odom,
            fault_active: self.params.faults.iter().any(|f| f.active(self.t)),
            nav: self.state,
        }
    }

    /// The localizer's estimate of `map_T_odom`: truth plus noise plus any active fault.
    fn localize(&mut self) -> Pose2 {
        let [sxy, syaw] = self.params.localizer_noise;
        let nxy = Normal::new(0.0, sxy.max(0.0)).expect("finite std");
        let nyaw = Normal::new(0.0, syaw.max(0.0)).expect("finite std");
        let mut believed = Pose2::new(
            self.pose.x + nxy.sample(&mut self.rng),
            self.pose.y + nxy.sample(&mut self.rng),
            self.pose.yaw + nyaw.sample(&mut self.rng),
        );
        for f in self.params.faults.iter().filter(|f| f.active(self.t)) {
            believed.x += f.dx_m;
            believed.y += f.dy_m;
            believed.yaw += f.dyaw_deg.to_radians();
        }
        Pose2::from_iso(&(believed.iso() * self.odom.iso().inverse()))
    }

    fn control(&mut self, dt: f64) {
        let p = &self.params;
        let (mut v_des, mut yaw_des) = ([0.0, 0.0], None);
        if let (Some(goal), NavState::Driving { .. }) = (self.goal, self.state) {
            // Drop path points already reached; one that holds an axis only once the base
            // is aligned with it (it is where the base turns before a narrow passage).
            while self.path.len() > 1 && {
                let d = (self.path[0][0] - self.pose.x).hypot(self.path[0][1] - self.pose.y);
                let next_held = self.hold_axis.get(1).copied().flatten().is_some();
                match self.hold_axis.first().copied().flatten() {
                    // Cutting the corner before a passage's turning point would leave the
                    // clear segment to it.
                    None if next_held => d < 0.05,
                    None => d < 0.15,
                    Some(_) if self.in_passage => d < 0.15,
                    // The turning point: on the passage's line a few cm matter (the
                    // Ridgeback clears a 0.9 m door by 5 cm a side).
                    Some(a) => d < 0.02 && axis_error(a, self.pose.yaw) < 2f64.to_radians(),
                }
            } {
                self.path.remove(0);
                if !self.hold_axis.is_empty() {
                    self.hold_axis.remove(0);
                }
                self.in_passage = self.hold_axis.first().copied().flatten().is_some();
            }
            let hold = self.hold_axis.first().copied().flatten();
            let remaining = dist_along(&self.path, [self.pose.x, self.pose.y]);
            let target = self.path[0];
            let (dx, dy) = (target[0] - self.pose.x, target[1] - self.pose.y);
            let d = dx.hypot(dy);
            let mut speed = p
                .max_speed
                .min((2.0 * p.max_accel * 0.8 * remaining).sqrt());
            // Arrive at a passage's turning point nearly stopped: momentum carried into the
            // passage is a sideways drift into its jamb.
            if hold.is_some() && !self.in_passage {
                speed = speed.min(0.1 + (2.0 * p.max_accel * 0.5 * d).sqrt());
            }
            // Slow down for a turn ahead and while the heading is far off.
            // Face where the path goes 0.8 m ahead, so the base is aligned before a door.
            let ahead = point_along(&self.path, [self.pose.x, self.pose.y], 0.8);
            let heading = (ahead[1] - self.pose.y).atan2(ahead[0] - self.pose.x);
            let heading_err = wrap(heading - self.pose.yaw).abs();
            // Never to zero: the Ridgeback is holonomic, and a base that only moves once
            // aligned stays wedged wherever the turn itself does not fit (a door off a
            // corridor with the door beside it).
            speed *= (1.0 - heading_err / std::f64::consts::FRAC_PI_3).clamp(0.25, 1.0);
            // Towards a narrow passage: hold its axis, and stand still while turning onto it
            // (the base can turn where the axis is first set, not in the passage).
            let held = hold.map(|a| {
                let err = axis_error(a, self.pose.yaw);
                speed *= ((10f64.to_radians() - err) / 7f64.to_radians()).clamp(0.0, 1.0);
                nearest_direction(a, self.pose.yaw)
            });
            if remaining < p.goal_tolerance {
                yaw_des = Some(goal.yaw);
                if wrap(goal.yaw - self.pose.yaw).abs() < p.yaw_tolerance
                    && self.yaw_rate.abs() < 0.05
                {
                    self.state = NavState::Reached;
                    self.goal = None;
                    self.path.clear();
                    self.hold_axis.clear();
                }
            } else {
                if d > 1e-9 {
                    v_des = [dx / d * speed, dy / d * speed];
                }
                if held.is_some() {
                    yaw_des = held;
                } else if d > 0.3 || self.path.len() > 1 {
                    yaw_des = Some(heading);
                } else {
                    yaw_des = Some(goal.yaw);
                }
                self.state = NavState::Driving {
                    remaining_m: remaining,
                };
            }
        }
        // Linear: acceleration-limited tracking of the desired velocity.
        let dv = [v_des[0] - self.vel[0], v_des[1] - self.vel[1]];
        let n = dv[0].hypot(dv[1]);
        let lim = p.max_accel * dt;
        let f = if n > lim { lim / n } else { 1.0 };
        let vel = [self.vel[0] + dv[0] * f, self.vel[1] + dv[1] * f];
        // Angular: bang-bang with braking distance.
        let yaw_err = yaw_des.map_or(0.0, |y| wrap(y - self.pose.yaw));
        let brake = (2.0 * p.max_yaw_accel * yaw_err.abs()).sqrt();
        let w_des = yaw_err.signum() * p.max_yaw_rate.min(brake).min(yaw_err.abs() / dt);
        let dw = (w_des - self.yaw_rate).clamp(-p.max_yaw_accel * dt, p.max_yaw_accel * dt);
        let w = self.yaw_rate + dw;
        let next = Pose2::new(
            self.pose.x + vel[0] * dt,
            self.pose.y + vel[1] * dt,
            wrap(self.pose.yaw + w * dt),
        );
        // Where the full motion would touch something, a holonomic base can translate
        // without turning or turn without translating; it stops only when neither fits.
        let candidates = [
            (next, vel, w),
            (
                Pose2 {
                    yaw: self.pose.yaw,
                    ..next
                },
                vel,
                0.0,
            ),
            (
                Pose2 {
                    x: self.pose.x,
                    y: self.pose.y,
                    ..next
                },
                [0.0, 0.0],
                w,
            ),
        ];
        let next = match candidates
            .iter()
            .find(|(c, _, _)| !self.footprint_collides(*c, self.t))
        {
            Some(&(c, v, cw)) => {
                self.vel = v;
                self.yaw_rate = cw;
                c
            }
            None => {
                self.vel = [0.0; 2];
                self.yaw_rate = 0.0;
                match self.wriggle(v_des, yaw_des) {
                    Some(c) => c,
                    None => {
                        self.min_footprint_gap = 0.0;
                        self.pose
                    }
                }
            }
        };
        // Odometry sees the body-frame motion with scale error, bias and noise.
        let (s, c) = self.pose.yaw.sin_cos();
        let (mx, my) = (next.x - self.pose.x, next.y - self.pose.y);
        let body = [c * mx + s * my, -s * mx + c * my];
        let dyaw = wrap(next.yaw - self.pose.yaw);
        let d = p.drift;
        let nt = Normal::new(0.0, d.translation_noise.max(0.0) * dt.sqrt()).expect("finite std");
        let nr = Normal::new(0.0, d.rotation_noise.max(0.0) * dt.sqrt()).expect("finite std");
        let moving = body[0].hypot(body[1]) > 1e-9 || dyaw.abs() > 1e-9;
        let (ex, ey, er) = if moving {
            (
                nt.sample(&mut self.rng),
                nt.sample(&mut self.rng),
                nr.sample(&mut self.rng) + d.yaw_rate_bias * dt,
            )
        } else {
            (0.0, 0.0, 0.0)
        };
        let ob = [
            body[0] * (1.0 + d.scale_error) + ex,
            body[1] * (1.0 + d.scale_error) + ey,
        ];
        let (os, oc) = self.odom.yaw.sin_cos();
        self.odom = Pose2::new(
            self.odom.x + oc * ob[0] - os * ob[1],
            self.odom.y + os * ob[0] + oc * ob[1],
            wrap(self.odom.yaw + dyaw + er),
        );
        self.pose = next;
    }
}

/// Angle (0..=π/2) between heading `yaw` and the axis `axis` (either direction).
fn axis_error(axis: f64, yaw: f64) -> f64 {
    let e = wrap(axis - yaw).abs();
    e.min(std::f64::consts::PI - e)
}

/// The direction of `axis` (it or its opposite) nearest to heading `yaw`.
fn nearest_direction(axis: f64, yaw: f64) -> f64 {
    if wrap(axis - yaw).abs() <= std::f64::consts::FRAC_PI_2 {
        axis
    } else {
        wrap(axis + std::f64::consts::PI)
    }
}

/// The point `dist` metres along the polyline `from → path[0] → path[1] …` (its end if shorter).
fn point_along(path: &[[f64; 2]], from: [f64; 2], dist: f64) -> [f64; 2] {
    let mut left = dist;
    let mut a = from;
    for &b in path {
        let l = (b[0] - a[0]).hypot(b[1] - a[1]);
        if l >= left && l > 1e-12 {
            let f = left / l;
            return [a[0] + f * (b[0] - a[0]), a[1] + f * (b[1] - a[1])];
        }
        left -= l;
        a = b;
    }
    a
}

impl Simulator {
    /// A small collision-free creep (5 mm, 0.5°) that brings the footprint closer to the
    /// wanted direction and heading, for when it sits wedged at a door jamb.
    fn wriggle(&self, v_des: [f64; 2], yaw_des: Option<f64>) -> Option<Pose2> {
        let speed = v_des[0].hypot(v_des[1]);
        let want = if speed > 1e-9 {
            [v_des[0] / speed, v_des[1] / speed]
        } else {
            [0.0, 0.0]
        };
        let yaw_goal = yaw_des.unwrap_or(self.pose.yaw);
        let cost = |p: &Pose2| {
            let progress = (p.x - self.pose.x) * want[0] + (p.y - self.pose.y) * want[1];
            -progress + 0.05 * wrap(yaw_goal - p.yaw).abs()
        };
        let here = cost(&self.pose);
        let step = 0.005;
        let dyaw = 0.5f64.to_radians();
        let mut best: Option<(f64, Pose2)> = None;
        for k in 0..8 {
            let a = k as f64 * std::f64::consts::FRAC_PI_4;
            for dy in [-dyaw, 0.0, dyaw] {
                let c = Pose2::new(
                    self.pose.x + step * a.cos(),
                    self.pose.y + step * a.sin(),
                    wrap(self.pose.yaw + dy),
                );
                let v = cost(&c);
                if v < here - 1e-6
                    && best.is_none_or(|(b, _)| v < b)
                    && !self.footprint_collides(c, self.t)
                {
                    best = Some((v, c));
                }
            }
        }
        best.map(|(_, c)| c)
    }
}

fn path_length(p: &[[f64; 2]]) -> f64 {
    p.windows(2)
        .map(|w| (w[1][0] - w[0][0]).hypot(w[1][1] - w[0][1]))
        .sum()
}

fn dist_along(path: &[[f64; 2]], from: [f64; 2]) -> f64 {
    match path.first() {
        None => 0.0,
        Some(first) => (first[0] - from[0]).hypot(first[1] - from[1]) + path_length(path),
    }
}
