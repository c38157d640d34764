//! The sim_base node: the simulated Ridgeback with its front Hokuyo UST-10LX.
//!
//! - action server `/navigate_to_pose` (nav2_msgs/NavigateToPose): plans and drives the
//!   footprint at Ridgeback limits; feedback carries the true pose and the path left; a new
//!   goal replaces the current one (Nav2 preemption); aborts when the base is wedged;
//! - publishes `/odom` (nav_msgs/Odometry), `/tf` (`map → odom` from the simulated localizer,
//!   with the scenario's drift and injected faults, and `odom → base_link`), `/tf_static`
//!   (the URDF's fixed joints), `/scan` (sensor_msgs/LaserScan, sensor QoS, 40 Hz) and the
//!   ground truth `/sim/ground_truth` (nav_msgs/Odometry in the map frame);
//! - with `publish_map`, also the scenario's BIM map on `/map` (transient local): the stand-in
//!   for map_builder when the graph runs without it.
//!
//! Parameters: `scenario` (YAML, required: map, hidden obstacles, people, start pose, route,
//! simulator parameters; see `bimscan_sim::base::scenario`), `publish_map` (true), `seed`
//! (-1 = the scenario's), `time_scale` (1.0: simulated seconds per wall second),
//! `drive_route` (false: drive the scenario's route without an action client),
//! `exit_after_route_s` (-1: keep running; otherwise exit that long after `drive_route`
//! finished). Stamps are the wall clock at start plus simulation time.

use std::sync::{Arc, Mutex};
use std::time::{Duration, Instant};

use anyhow::Context;
use bimscan_maps::grid::ros::to_msg;
use bimscan_msgs::nav2_msgs::{NavigateToPoseFeedback, NavigateToPoseGoal, NavigateToPoseResult};
use bimscan_msgs::nav_msgs::{OccupancyGrid as GridMsg, Odometry};
use bimscan_msgs::sensor_msgs::LaserScan;
use bimscan_runtime::action::GoalOutcome;
use bimscan_runtime::tf::TfBroadcaster;
use bimscan_runtime::{Node, Qos};
use bimscan_sim::base::record::{
    header, static_transforms, tick_odom, tick_scan, tick_tf, tick_truth, GROUND_TRUTH_TOPIC,
};
use bimscan_sim::base::scenario::Scenario;
use bimscan_sim::base::{nav, NavState, Simulator};

fn lock(sim: &Mutex<Simulator>) -> std::sync::MutexGuard<'_, Simulator> {
    sim.lock().unwrap_or_else(|p| p.into_inner())
}

fn main() -> anyhow::Result<()> {
    let node = Node::from_args("sim_base")?;
    let scenario_path: String = node.param("scenario", String::new())?;
    let publish_map: bool = node.param("publish_map", true)?;
    let seed: i64 = node.param("seed", -1)?;
    let time_scale: f64 = node.param_in_range("time_scale", 1.0, 0.05, 20.0)?;
    let drive_route: bool = node.param("drive_route", false)?;
    let exit_after_route_s: f64 = node.param("exit_after_route_s", -1.0)?;
    node.finish_params()?;
    if scenario_path.is_empty() {
        anyhow::bail!("parameter scenario is required (a sim_base scenario YAML)");
    }
    let mut scenario = Scenario::load(std::path::Path::new(&scenario_path))
        .with_context(|| format!("scenario {scenario_path}"))?;
    if seed >= 0 {
        scenario.file.sim.seed = seed as u64;
    }
    let route = scenario.route();
    let sim = scenario.simulator()?;
    let params = sim.params().clone();
    let robot = sim.robot().clone();
    let laser_frame = sim.laser().frame.clone();
    let sim = Arc::new(Mutex::new(sim));

    let tf = TfBroadcaster::new(&node)?;
    let odom_pub = node.create_publisher::<Odometry>("/odom", Qos::DEFAULT)?;
    let truth_pub = node.create_publisher::<Odometry>(GROUND_TRUTH_TOPIC, Qos::DEFAULT)?;
    let scan_pub = node.create_publisher::<LaserScan>("/scan", Qos::SENSOR)?;
    let map_pub = node.create_publisher::<GridMsg>("/map", Qos::MAP)?;
    let epoch = node.now_nanos() as f64 * 1e-9;
    tf.send_static(static_transforms(&robot, epoch).transforms)?;
    if publish_map {
        map_pub.publish(to_msg(&scenario.map, header(epoch, &params.map_frame)))?;
        tracing::info!(
            "published /map from {} ({}x{} cells)",
            scenario.map_path.display(),
            scenario.map.geometry.width,
            scenario.map.geometry.height
        );
    }

    {
        let sim = sim.clone();
        let map_frame = params.map_frame.clone();
        let speed = params.max_speed.max(0.1);
        node.create_action_server::<NavigateToPoseGoal, NavigateToPoseResult, NavigateToPoseFeedback, _>(
            "/navigate_to_pose",
            move |goal, feedback| {
                let fail = |result: NavigateToPoseResult| {
                    tracing::warn!("navigate_to_pose: {}", result.error_msg);
                    GoalOutcome::Aborted(result)
                };
                let target = match nav::goal_target(&goal, &map_frame) {
                    Ok(t) => t,
                    Err(result) => return fail(result),
                };
                let started = Instant::now();
                let (len, t0) = {
                    let mut s = lock(&sim);
                    match s.set_goal(target) {
                        Ok(len) => (len, s.time()),
                        Err(e) => return fail(nav::failure(nav::ERR_FAILED_TO_PLAN, e.to_string())),
                    }
                };
                tracing::info!(
                    "navigate_to_pose: ({:.2}, {:.2}, {:.0}°), path {len:.2} m",
                    target.x,
                    target.y,
                    target.yaw.to_degrees()
                );
                loop {
                    std::thread::sleep(Duration::from_millis(100));
                    let (state, pose, now) = {
                        let s = lock(&sim);
                        (s.nav_state(), s.pose(), s.time())
                    };
                    match nav::drive_outcome(state) {
                        Some(Ok(())) => {
                            return GoalOutcome::Succeeded(NavigateToPoseResult::default())
                        }
                        Some(Err(result)) => return fail(result),
                        None => {
                            if let NavState::Driving { remaining_m } = state {
                                let progress = nav::DriveProgress {
                                    pose,
                                    now_s: now,
                                    started_s: t0,
                                    remaining_m,
                                    speed_mps: speed,
                                };
                                feedback.publish(nav::feedback(&progress, epoch, &map_frame));
                            }
                        }
                    }
                    if !node_ok() || started.elapsed() > Duration::from_secs(3600) {
                        return fail(nav::failure(nav::ERR_ABORTED, "shutting down"));
                    }
                }
            },
        )?;
    }

    tracing::info!(
        "sim_base ready: {} hidden obstacles, {} people, {} faults, seed {}",
        scenario.file.world.obstacles.len(),
        scenario.file.world.people.len(),
        params.faults.len(),
        params.seed
    );
    let wall0 = Instant::now();
    let mut next_goal = 0usize;
    let mut route_done_at: Option<f64> = None;
    while node.ok() {
        let tick = {
            let mut s = lock(&sim);
            if drive_route && route_done_at.is_none() {
                match s.nav_state() {
                    NavState::Idle | NavState::Reached if next_goal < route.len() => {
                        if let Err(e) = s.set_goal(route[next_goal]) {
                            anyhow::bail!("route goal {next_goal}: {e}");
                        }
                        tracing::info!("route goal {next_goal} of {}", route.len());
                        next_goal += 1;
                    }
                    NavState::Idle | NavState::Reached => {
                        route_done_at = Some(s.time());
                        tracing::info!("route done at {:.1} s", s.time());
                    }
                    NavState::Failed => anyhow::bail!("route goal {} failed", next_goal - 1),
                    NavState::Driving { .. } => {}
                }
            }
            s.step()
        };
        for e in [
            tf.send(tick_tf(&tick, &params, epoch).transforms).err(),
            odom_pub.publish(tick_odom(&tick, &params, epoch)).err(),
            truth_pub.publish(tick_truth(&tick, &params, epoch)).err(),
            scan_pub
                .publish(tick_scan(&tick, &params, &laser_frame, epoch))
                .err(),
        ]
        .into_iter()
        .flatten()
        {
            tracing::warn!("publishing tick {:.3}: {e}", tick.t);
        }
        if let (Some(done), true) = (route_done_at, exit_after_route_s >= 0.0) {
            if tick.t - done >= exit_after_route_s {
                tracing::info!("exiting {exit_after_route_s} s after the route");
                break;
            }
        }
        // Keep simulated time in step with the wall clock (scaled); never sleep when behind.
        let due = wall0 + Duration::from_secs_f64(tick.t / time_scale);
        if let Some(wait) = due.checked_duration_since(Instant::now()) {
            std::thread::sleep(wait);
        }
    }
    Ok(())
}

fn node_ok() -> bool {
    !bimscan_runtime::shutdown_requested()
}
