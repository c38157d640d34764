//! A tiny node pair showing the runtime API, used by the multi-process and interop tests.
//!
//! * `runtime_demo talker`: latched `/map`, accumulated `/tf_static`, `/tf`, `/chatter`,
//!   `/scan` (sensor QoS), `/cloud_tile`; serves `get_map` (nav_msgs/GetMap) and the action
//!   `scan_station` (bimscan_msgs/ScanStation).
//! * `runtime_demo listener`: checks all of that field by field, exit 0 on PASS.
//! * `runtime_demo scan-listener`: receives `/scan` (from a Cyclone DDS peer) and checks it.
//! * `runtime_demo params`: reads a typed parameter struct and prints the effective values.
//!
//! Parameters (`--ros-args -p name:=value`) configure each role; see `--help` text below.

use std::process::ExitCode;
use std::time::{Duration, Instant};

use bimscan_core::params::{check_range, ParamError};
use bimscan_msgs::bimscan_msgs::{ScanStationFeedback, ScanStationGoal, ScanStationResult};
use bimscan_msgs::nav_msgs::{GetMapRequest, GetMapResponse, OccupancyGrid};
use bimscan_msgs::sensor_msgs::{LaserScan, PointCloud2};
use bimscan_msgs::std_msgs::String as RosString;
use bimscan_runtime::action::GoalOutcome;
use bimscan_runtime::reference;
use bimscan_runtime::tf::{TfBroadcaster, TfListener};
use bimscan_runtime::{Node, Qos, Result};
use serde::{Deserialize, Serialize};

const USAGE: &str = "usage: runtime_demo talker|listener|scan-listener|params [--ros-args ...]";

#[derive(Serialize, Deserialize)]
#[serde(default)]
struct TalkerParams {
    count: u32,
    period_ms: u64,
    linger_s: f64,
    greeting: String,
}

impl Default for TalkerParams {
    fn default() -> Self {
        TalkerParams {
            count: 10,
            period_ms: 200,
            linger_s: 2.0,
            greeting: "hello".into(),
        }
    }
}

impl TalkerParams {
    fn validate(&self) -> Result<(), ParamError> {
        check_range("count", self.count, 0, 1_000_000)?;
        check_range("period_ms", self.period_ms, 1, 60_000)?;
        check_range("linger_s", self.linger_s, 0.0, 3600.0)
    }
}

fn talker() -> anyhow::Result<()> {
    let node = Node::from_args("demo_talker")?;
    let p: TalkerParams = node.params()?;
    p.validate()?;
    let map_pub = node.create_publisher::<OccupancyGrid>("/map", Qos::MAP)?;
    let chatter = node.create_publisher::<RosString>("chatter", Qos::DEFAULT)?;
    let scan_pub = node.create_publisher::<LaserScan>("scan", Qos::SENSOR)?;
    let tile_pub = node.create_publisher::<PointCloud2>("cloud_tile", Qos::CLOUD_TILES)?;
    let tf = TfBroadcaster::new(&node)?;
    // Latched: published once, before anyone listens; late joiners still get them.
    map_pub.publish(reference::map())?;
    let statics = reference::static_transforms();
    tf.send_static(vec![statics[0].clone()])?;
    tf.send_static(vec![statics[1].clone()])?;
    let map = reference::map();
    node.create_service::<GetMapRequest, GetMapResponse, _>("get_map", move |_req| {
        GetMapResponse { map: map.clone() }
    })?;
    node.create_action_server::<ScanStationGoal, ScanStationResult, ScanStationFeedback, _>(
        "scan_station",
        |goal, feedback| {
            let mut result = ScanStationResult::default();
            if goal.station_id.is_empty() {
                result.message = "empty station_id".into();
                return GoalOutcome::Aborted(result);
            }
            for (i, phase) in [
                ScanStationFeedback::PHASE_DRIVING,
                ScanStationFeedback::PHASE_SCANNING,
                ScanStationFeedback::PHASE_CONVERTING,
            ]
            .into_iter()
            .enumerate()
            {
                feedback.publish(ScanStationFeedback {
                    phase,
                    percent: 100.0 * (i + 1) as f32 / 3.0,
                });
                std::thread::sleep(Duration::from_millis(50));
            }
            result.success = true;
            result.message = format!("scanned {}", goal.station_id);
            result.cloud.uri = format!("file:///tmp/{}.ply", goal.station_id);
            result.cloud.format = "ply".into();
            result.cloud.point_count = 1000;
            GoalOutcome::Succeeded(result)
        },
    )?;
    tracing::info!(
        "talker ready: {} chatter messages every {} ms",
        p.count,
        p.period_ms
    );
    for i in 0..p.count {
        if !node.ok() {
            break;
        }
        chatter.publish(RosString {
            data: format!("{} {i}", p.greeting),
        })?;
        scan_pub.publish(reference::scan(i))?;
        tile_pub.publish(reference::cloud_tile(1000))?;
        let (sec, nanosec) = node.now_stamp();
        let mut odom = bimscan_msgs::geometry_msgs::TransformStamped::default();
        odom.header.stamp.sec = sec;
        odom.header.stamp.nanosec = nanosec;
        odom.header.frame_id = "odom".into();
        odom.child_frame_id = "base_link".into();
        odom.transform.translation.x = 0.1 * i as f64;
        odom.transform.rotation.w = 1.0;
        tf.send(vec![odom])?;
        bimscan_runtime::shutdown::sleep_unless_shutdown(Duration::from_millis(p.period_ms));
    }
    bimscan_runtime::shutdown::sleep_unless_shutdown(Duration::from_secs_f64(p.linger_s));
    tracing::info!("talker done");
    Ok(())
}

#[derive(Serialize, Deserialize)]
#[serde(default)]
struct ListenerParams {
    expect: u32,
    timeout_s: f64,
    #[serde(rename = "check_service")]
    service: bool,
    #[serde(rename = "check_action")]
    action: bool,
    #[serde(rename = "check_tf")]
    tf: bool,
}

impl Default for ListenerParams {
    fn default() -> Self {
        ListenerParams {
            expect: 3,
            timeout_s: 20.0,
            service: true,
            action: true,
            tf: true,
        }
    }
}

impl ListenerParams {
    fn validate(&self) -> Result<(), ParamError> {
        check_range("expect", self.expect, 0, 1_000_000)?;
        check_range("timeout_s", self.timeout_s, 0.1, 3600.0)
    }
}

fn check(ok: bool, what: &str, failures: &mut Vec<String>) {
    if ok {
        println!("PASS {what}");
    } else {
        println!("FAIL {what}");
        failures.push(what.to_string());
    }
}

fn listener() -> anyhow::Result<()> {
    let node = Node::from_args("demo_listener")?;
    let p: ListenerParams = node.params()?;
    p.validate()?;
    let timeout = Duration::from_secs_f64(p.timeout_s);
    let t0 = Instant::now();
    let map_sub = node.create_subscription::<OccupancyGrid>("/map", Qos::MAP)?;
    let chatter = node.create_subscription::<RosString>("chatter", Qos::DEFAULT)?;
    let tf = if p.tf {
        Some(TfListener::new(&node)?)
    } else {
        None
    };
    let mut failures = Vec::new();

    let map = map_sub.recv_timeout(timeout)?;
    check(
        map.as_ref() == Some(&reference::map()),
        "latched /map equals the reference",
        &mut failures,
    );
    if let Some(m) = &map {
        let sum: i64 = m.data.iter().map(|v| *v as i64).sum();
        println!(
            "map {}x{} checksum {sum} after {:.0} ms",
            m.info.width,
            m.info.height,
            t0.elapsed().as_secs_f64() * 1e3
        );
    }
    let mut got = 0;
    let end = Instant::now() + timeout;
    while got < p.expect && Instant::now() < end {
        if let Some(m) = chatter.recv_timeout(Duration::from_millis(200))? {
            println!("chatter: {}", m.data);
            got += 1;
        }
    }
    check(
        got >= p.expect,
        &format!("{got}/{} chatter messages", p.expect),
        &mut failures,
    );

    if let Some(tf) = &tf {
        let laser = tf.lookup("base_link", "laser", 0, timeout);
        let mount = tf.lookup("base_link", "scanner_mount", 0, timeout);
        let ok = match (&laser, &mount) {
            (Ok(l), Ok(m)) => {
                let yaw = bimscan_core::pose::yaw_of(m);
                (l.translation.vector.x - 0.25).abs() < 1e-12
                    && (m.translation.vector.z - 0.875).abs() < 1e-12
                    && (yaw - std::f64::consts::FRAC_PI_2).abs() < 1e-9
            }
            _ => false,
        };
        check(
            ok,
            "both static transforms from ONE accumulated /tf_static message",
            &mut failures,
        );
        let dynamic = tf.lookup("odom", "laser", 0, timeout);
        check(
            dynamic.is_ok(),
            "odom -> laser through /tf and /tf_static",
            &mut failures,
        );
    }
    if p.service {
        let client = node.create_client::<GetMapRequest, GetMapResponse>("get_map")?;
        node.wait_for_service(&client, timeout, Duration::from_millis(200));
        let t = Instant::now();
        let r = client.call(GetMapRequest::default(), Duration::from_secs(2), 3);
        let ok = matches!(&r, Ok(resp) if resp.map == reference::map());
        println!(
            "get_map call took {:.1} ms: {}",
            t.elapsed().as_secs_f64() * 1e3,
            if ok { "ok" } else { "bad" }
        );
        if let Err(e) = &r {
            println!("get_map error: {e}");
        }
        check(
            ok,
            &format!(
                "service get_map ({:?} mapping) returns the map",
                node.service_mapping()
            ),
            &mut failures,
        );
    }
    if p.action {
        let client = node
            .create_action_client::<ScanStationGoal, ScanStationResult, ScanStationFeedback>(
                "scan_station",
            )?;
        std::thread::sleep(Duration::from_millis(300));
        let goal = ScanStationGoal {
            station_id: "s1".into(),
            ..Default::default()
        };
        let mut feedback = Vec::new();
        let r = client.run(goal, timeout, |f| feedback.push(f.percent));
        let ok = matches!(&r, Ok((bimscan_runtime::GoalStatus::Succeeded, res))
            if res.success && res.cloud.uri == "file:///tmp/s1.ply" && res.cloud.point_count == 1000);
        println!(
            "action result {:?}, feedback {:?}",
            r.as_ref().map(|(s, res)| (*s, res.message.clone())),
            feedback
        );
        check(
            ok && !feedback.is_empty(),
            "action scan_station: feedback and result",
            &mut failures,
        );
    }
    if failures.is_empty() {
        println!("PASS listener");
        Ok(())
    } else {
        anyhow::bail!("listener failed: {failures:?}")
    }
}

fn scan_listener() -> anyhow::Result<()> {
    let node = Node::from_args("scan_listener")?;
    let expect: u32 = node.param_in_range("expect", 3, 1, 100_000)?;
    let timeout_s: f64 = node.param_in_range("timeout_s", 20.0, 0.1, 3600.0)?;
    node.finish_params()?;
    let sub = node.create_subscription::<LaserScan>("scan", Qos::SENSOR)?;
    let end = Instant::now() + Duration::from_secs_f64(timeout_s);
    let (mut good, mut bad) = (0, 0);
    while good < expect && Instant::now() < end {
        if let Some(s) = sub.recv_timeout(Duration::from_millis(200))? {
            let seq = (s.header.stamp.sec - 1_700_000_100) as u32;
            if s == reference::scan(seq) {
                good += 1;
                println!(
                    "scan {seq}: equal to the reference ({} ranges)",
                    s.ranges.len()
                );
            } else {
                bad += 1;
                println!("scan {seq}: DIFFERS from the reference: {:?}", s.header);
            }
        }
    }
    if good >= expect && bad == 0 {
        println!("PASS scan-listener {good}/{expect}");
        Ok(())
    } else {
        anyhow::bail!("scan-listener: {good} good, {bad} bad, {expect} expected")
    }
}

#[derive(Serialize, Deserialize)]
#[serde(default)]
struct DemoParams {
    resolution: f64,
    frame_id: String,
    names: Vec<String>,
    robot: DemoRobot,
    enabled: bool,
    max_points: u32,
}

#[derive(Serialize, Deserialize)]
#[serde(default)]
struct DemoRobot {
    radius: f64,
}

impl Default for DemoRobot {
    fn default() -> Self {
        DemoRobot { radius: 0.5 }
    }
}

impl Default for DemoParams {
    fn default() -> Self {
        DemoParams {
            resolution: 0.05,
            frame_id: "map".into(),
            names: vec![],
            robot: DemoRobot::default(),
            enabled: false,
            max_points: 500_000,
        }
    }
}

impl DemoParams {
    fn validate(&self) -> Result<(), ParamError> {
        check_range("resolution", self.resolution, 0.005, 1.0)?;
        if self.frame_id.is_empty() {
            return Err(ParamError::Param {
                name: "frame_id".into(),
                message: "must not be empty".into(),
            });
        }
        check_range("robot.radius", self.robot.radius, 0.05, 5.0)?;
        check_range("max_points", self.max_points, 1, 100_000_000)
    }
}

fn params() -> anyhow::Result<()> {
    let node = Node::from_args("demo_params")?;
    let p: DemoParams = node.params()?;
    p.validate()?;
    println!("node={}", node.fqn());
    println!("resolution={}", p.resolution);
    println!("frame_id={}", p.frame_id);
    println!("names={}", p.names.join(","));
    println!("robot.radius={}", p.robot.radius);
    println!("enabled={}", p.enabled);
    println!("max_points={}", p.max_points);
    println!("use_sim_time={}", node.use_sim_time());
    println!("service_mapping={:?}", node.service_mapping());
    println!("remapped chatter={}", node.resolve("chatter")?);
    Ok(())
}

fn main() -> ExitCode {
    let role = std::env::args().nth(1).unwrap_or_default();
    let r = match role.as_str() {
        "talker" => talker(),
        "listener" => listener(),
        "scan-listener" => scan_listener(),
        "params" => params(),
        _ => {
            eprintln!("{USAGE}");
            return ExitCode::from(2);
        }
    };
    match r {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("runtime_demo {role}: error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
