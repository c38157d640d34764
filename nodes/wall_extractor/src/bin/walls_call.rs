//! A client of the wall_extractor node, for checks and by hand: calls `~/inspect_walls`,
//! prints each returned wall, waits for the latched `/walls/inspection` and `~/markers`, and
//! (with `expect_ids`) fails unless every listed GlobalId came back matched exactly once.
//!
//! Parameters (`--ros-args -p name:=value`): `cloud`, `bim`, `storey`, `parameters`
//! (`key=value;key=value`), `service` (default `/wall_extractor/inspect_walls`),
//! `expect_ids` (comma separated), `timeout_s` (default 60).

use std::time::Duration;

use anyhow::{bail, Context};
use bimscan_msgs::bimscan_msgs::{InspectWallsRequest, InspectWallsResponse, WallInspectionArray};
use bimscan_msgs::visualization_msgs::MarkerArray;
use bimscan_runtime::{Node, Qos};

fn main() -> anyhow::Result<()> {
    let node = Node::from_args("walls_call")?;
    let cloud: String = node.param("cloud", String::new())?;
    let bim: String = node.param("bim", String::new())?;
    let storey: String = node.param("storey", String::new())?;
    let parameters: String = node.param("parameters", String::new())?;
    let service: String = node.param("service", "/wall_extractor/inspect_walls".to_string())?;
    let expect: String = node.param("expect_ids", String::new())?;
    let timeout_s: f64 = node.param_in_range("timeout_s", 60.0, 1.0, 3600.0)?;
    node.finish_params()?;
    if cloud.is_empty() {
        bail!("parameter cloud (the cloud file) is required");
    }
    let timeout = Duration::from_secs_f64(timeout_s);
    let inspection =
        node.create_subscription::<WallInspectionArray>("/walls/inspection", Qos::LATCHED)?;
    let marker_topic = format!("{}/markers", service.rsplit_once('/').map_or("", |s| s.0));
    let markers = node.create_subscription::<MarkerArray>(&marker_topic, Qos::LATCHED)?;
    let client = node.create_client::<InspectWallsRequest, InspectWallsResponse>(&service)?;
    if !node.wait_for_service(&client, timeout, Duration::from_millis(300)) {
        bail!("service {service} not found within {timeout_s} s");
    }
    let req = InspectWallsRequest {
        cloud_path: cloud,
        bim_path: bim,
        storey,
        parameters: parameters
            .split(';')
            .map(str::trim)
            .filter(|s| !s.is_empty())
            .map(String::from)
            .collect(),
        ..Default::default()
    };
    // One attempt with the whole timeout: an inspection takes seconds, a re-sent request
    // would run it twice.
    let resp = client
        .call(req, timeout, 1)
        .with_context(|| format!("calling {service}"))?;
    println!("success={} message={}", resp.success, resp.message);
    if !resp.success {
        bail!("the service failed: {}", resp.message);
    }
    for (i, w) in resp.walls.iter().enumerate() {
        println!(
            "wall {i} bim_id={} flatness_mm={:.2} length_m={:.4} height_m={:.4} deviation_mm={:.2} points={} passed={}",
            if w.bim_id.is_empty() { "-" } else { &w.bim_id },
            w.flatness_mm,
            w.length_m,
            w.height_m,
            w.deviation_mm,
            w.points,
            w.passed
        );
    }
    println!("report {}", resp.report_path);
    let published = inspection
        .recv_timeout(timeout)?
        .context("no /walls/inspection message")?;
    println!(
        "/walls/inspection: {} walls, {} wireframe vertices, {} edges",
        published.walls.len(),
        published.wireframe_vertices.len(),
        published.wireframe_edges.len() / 2
    );
    if published.walls.len() != resp.walls.len() {
        bail!(
            "/walls/inspection has {} walls, the reply {}",
            published.walls.len(),
            resp.walls.len()
        );
    }
    let m = markers
        .recv_timeout(timeout)?
        .with_context(|| format!("no {marker_topic} message"))?;
    let cubes = m
        .markers
        .iter()
        .filter(|m| m.ns == "walls" && m.r#type == 1)
        .count();
    let lines = m
        .markers
        .iter()
        .filter(|m| m.ns == "wireframe")
        .map(|m| m.points.len() / 2)
        .sum::<usize>();
    println!("{marker_topic}: {cubes} wall boxes, {lines} wireframe lines");
    if !std::path::Path::new(&resp.walls_json_path).is_file() {
        bail!("walls.json {} was not written", resp.walls_json_path);
    }
    let mut bad = Vec::new();
    for id in expect.split(',').map(str::trim).filter(|s| !s.is_empty()) {
        let n = resp.walls.iter().filter(|w| w.bim_id == id).count();
        if n != 1 {
            bad.push(format!("{id} matched {n} times"));
        }
    }
    if !bad.is_empty() {
        bail!("expected walls not matched once: {}", bad.join(", "));
    }
    println!("PASS walls_call");
    Ok(())
}
