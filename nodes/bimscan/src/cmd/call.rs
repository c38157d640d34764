//! `bimscan call SERVICE TYPE [REQUEST]`: calls a ROS 2 service, like `ros2 service call`.
//!
//! REQUEST is YAML (or JSON) with the fields to set; the others keep the message defaults,
//! and a field the type does not have is an error that names it. The response is printed
//! as YAML. Only the service types bimscan knows are callable (the list is in `--help`).

use std::time::Duration;

use anyhow::{anyhow, bail, Context};
use bimscan_msgs::RosMessage;
use bimscan_runtime::{NodeBuilder, RosArgs};
use serde::de::DeserializeOwned;
use serde::Serialize;
use serde_yaml::Value;

/// Arguments of `bimscan call`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Service types: bimscan_msgs/srv/{BuildMap, PlanStations, InspectWalls, \
ExtractPipes}, nav_msgs/srv/GetMap, std_srvs/srv/{Empty, Trigger, SetBool}"
)]
pub struct Args {
    /// Service name, e.g. /map_builder/build_map.
    pub service: String,
    /// Service type, e.g. bimscan_msgs/srv/BuildMap.
    pub service_type: String,
    /// Request fields as YAML, e.g. "{storey: '1', doors: closed}" (default: all defaults).
    #[arg(default_value = "{}")]
    pub request: String,
    /// Seconds to wait for the service to appear and for each reply.
    #[arg(long, default_value_t = 30.0)]
    pub timeout: f64,
    /// Extra attempts when a reply does not come in time.
    #[arg(long, default_value_t = 0)]
    pub retries: u32,
}

/// Runs `bimscan call`.
pub fn run(args: Args) -> anyhow::Result<()> {
    if !(args.timeout.is_finite() && args.timeout > 0.0 && args.timeout < 86_400.0) {
        bail!("--timeout must be in (0, 86400) s, got {}", args.timeout);
    }
    use bimscan_msgs::{bimscan_msgs as b, nav_msgs as n, std_srvs as s};
    match args.service_type.trim_start_matches('/') {
        "bimscan_msgs/srv/BuildMap" => call::<b::BuildMapRequest, b::BuildMapResponse>(&args),
        "bimscan_msgs/srv/PlanStations" => {
            call::<b::PlanStationsRequest, b::PlanStationsResponse>(&args)
        }
        "bimscan_msgs/srv/InspectWalls" => {
            call::<b::InspectWallsRequest, b::InspectWallsResponse>(&args)
        }
        "bimscan_msgs/srv/ExtractPipes" => {
            call::<b::ExtractPipesRequest, b::ExtractPipesResponse>(&args)
        }
        "nav_msgs/srv/GetMap" => call::<n::GetMapRequest, n::GetMapResponse>(&args),
        "std_srvs/srv/Empty" => call::<s::EmptyRequest, s::EmptyResponse>(&args),
        "std_srvs/srv/Trigger" => call::<s::TriggerRequest, s::TriggerResponse>(&args),
        "std_srvs/srv/SetBool" => call::<s::SetBoolRequest, s::SetBoolResponse>(&args),
        other => bail!(
            "unknown service type {other:?} (see `bimscan call --help` for the types bimscan knows)"
        ),
    }
}

/// A node for a one-shot CLI client: its logs go to stderr (warnings and up unless
/// RUST_LOG says otherwise) so stdout holds only the reply, as with the ros2 CLI.
fn cli_node(name: &str) -> anyhow::Result<bimscan_runtime::Node> {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("warn"));
    let _ = tracing_subscriber::fmt()
        .with_writer(std::io::stderr)
        .with_env_filter(filter)
        .try_init();
    Ok(NodeBuilder::new(name)
        .args(RosArgs::default())
        .parameter_services(false)
        .logging(false)
        .build()?)
}

/// `overrides` laid over `base` (the defaults), refusing keys `base` does not have.
fn overlay(base: &mut Value, overrides: Value, path: &str) -> anyhow::Result<()> {
    match (base, overrides) {
        (Value::Mapping(b), Value::Mapping(o)) => {
            for (k, v) in o {
                let key = k
                    .as_str()
                    .ok_or_else(|| anyhow!("{path}: field names must be strings, got {k:?}"))?
                    .to_string();
                let here = if path.is_empty() {
                    key.clone()
                } else {
                    format!("{path}.{key}")
                };
                match b.get_mut(Value::String(key.clone())) {
                    Some(slot) => overlay(slot, v, &here)?,
                    None => {
                        let known: Vec<String> = b
                            .keys()
                            .filter_map(|k| k.as_str().map(str::to_string))
                            .collect();
                        bail!(
                            "no field {here:?} in the request (fields: {})",
                            known.join(", ")
                        )
                    }
                }
            }
            Ok(())
        }
        (slot, v) => {
            *slot = v;
            Ok(())
        }
    }
}

/// The request: the type's defaults with the user's fields laid over them.
fn request<Req: Default + Serialize + DeserializeOwned>(text: &str) -> anyhow::Result<Req> {
    let overrides: Value =
        serde_yaml::from_str(text).with_context(|| format!("request {text:?} is not YAML"))?;
    let mut value = serde_yaml::to_value(Req::default())?;
    match overrides {
        Value::Null => {}
        o @ Value::Mapping(_) => overlay(&mut value, o, "")?,
        other => bail!("the request must be a YAML mapping of fields, got {other:?}"),
    }
    serde_yaml::from_value(value).context("request fields have the wrong types")
}

fn call<Req, Resp>(args: &Args) -> anyhow::Result<()>
where
    Req: RosMessage + Default + Serialize + DeserializeOwned + Clone + 'static,
    Resp: RosMessage + Serialize + DeserializeOwned + 'static,
{
    let req: Req = request(&args.request)?;
    let node = cli_node("bimscan_call")?;
    let client = node.create_client::<Req, Resp>(&args.service)?;
    let timeout = Duration::from_secs_f64(args.timeout);
    eprintln!("waiting for service {} ...", args.service);
    if !node.wait_for_service(&client, timeout, Duration::from_millis(300)) {
        bail!(
            "service {} did not appear within {} s (check the name, the domain and the service mapping)",
            args.service,
            args.timeout
        );
    }
    eprintln!(
        "requester: making request: {}",
        serde_yaml::to_string(&req)?.trim_end()
    );
    let started = std::time::Instant::now();
    let resp = client
        .call(req, timeout, args.retries)
        .with_context(|| format!("calling {}", args.service))?;
    eprintln!("response after {:.3} s:", started.elapsed().as_secs_f64());
    print!("{}", serde_yaml::to_string(&resp)?);
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use bimscan_msgs::bimscan_msgs::BuildMapRequest;

    #[test]
    fn fields_override_defaults_and_unknown_ones_are_named() {
        let r: BuildMapRequest = request("{storey: '1', doors: closed, resolution: 0.1}").unwrap();
        assert_eq!(r.storey, "1");
        assert_eq!(r.doors, "closed");
        assert_eq!(r.resolution, 0.1);
        assert_eq!(r.model_path, "");
        let e = request::<BuildMapRequest>("{stroey: '1'}").unwrap_err();
        assert!(format!("{e:#}").contains("stroey"), "{e:#}");
        let e = request::<BuildMapRequest>("{resolution: fine}").unwrap_err();
        assert!(format!("{e:#}").contains("wrong types"), "{e:#}");
        assert!(request::<BuildMapRequest>("[1, 2]").is_err());
        let d: BuildMapRequest = request("{}").unwrap();
        assert_eq!(d, BuildMapRequest::default());
    }
}

/// Arguments of `bimscan send-goal`.
#[derive(Debug, clap::Args)]
#[command(
    after_help = "Action types: bimscan_msgs/action/ScanStation, nav2_msgs/action/NavigateToPose"
)]
pub struct GoalArgs {
    /// Action name, e.g. /scan_station.
    pub action: String,
    /// Action type, e.g. bimscan_msgs/action/ScanStation.
    pub action_type: String,
    /// Goal fields as YAML (default: all defaults).
    #[arg(default_value = "{}")]
    pub goal: String,
    /// Seconds to wait for the server to appear.
    #[arg(long, default_value_t = 30.0)]
    pub wait: f64,
    /// Seconds the whole goal may take.
    #[arg(long, default_value_t = 3600.0)]
    pub timeout: f64,
}

/// Runs `bimscan send-goal` (like `ros2 action send_goal --feedback`): prints each feedback
/// as one line, then the final status and the result; fails unless the goal succeeded.
pub fn send_goal(args: GoalArgs) -> anyhow::Result<()> {
    for (name, v) in [("--wait", args.wait), ("--timeout", args.timeout)] {
        if !(v.is_finite() && v > 0.0 && v < 864_000.0) {
            bail!("{name} must be positive seconds, got {v}");
        }
    }
    use bimscan_msgs::{bimscan_msgs as b, nav2_msgs as n};
    match args.action_type.trim_start_matches('/') {
        "bimscan_msgs/action/ScanStation" => {
            goal::<b::ScanStationGoal, b::ScanStationResult, b::ScanStationFeedback>(&args)
        }
        "nav2_msgs/action/NavigateToPose" => {
            goal::<n::NavigateToPoseGoal, n::NavigateToPoseResult, n::NavigateToPoseFeedback>(
                &args,
            )
        }
        other => bail!(
            "unknown action type {other:?} (see `bimscan send-goal --help` for the types bimscan knows)"
        ),
    }
}

fn goal<G, R, F>(args: &GoalArgs) -> anyhow::Result<()>
where
    G: RosMessage + Default + Serialize + DeserializeOwned + Clone + 'static,
    R: RosMessage + Serialize + DeserializeOwned + Clone + 'static,
    F: RosMessage + Serialize + DeserializeOwned + 'static,
{
    let g: G = request(&args.goal)?;
    let node = cli_node("bimscan_send_goal")?;
    let client = node.create_action_client::<G, R, F>(&args.action)?;
    eprintln!("waiting for action server {} ...", args.action);
    if !node.wait_for_action_server(
        &client,
        Duration::from_secs_f64(args.wait),
        Duration::from_millis(500),
    ) {
        bail!(
            "action server {} did not appear within {} s",
            args.action,
            args.wait
        );
    }
    eprintln!("sending goal: {}", serde_json::to_string(&g)?);
    let (status, result) = client
        .run(
            g,
            Duration::from_secs_f64(args.timeout),
            |f| match serde_json::to_string(&f) {
                Ok(line) => println!("feedback: {line}"),
                Err(e) => eprintln!("feedback not printable: {e}"),
            },
        )
        .with_context(|| format!("goal on {}", args.action))?;
    println!("status: {status:?}");
    print!("{}", serde_yaml::to_string(&result)?);
    if status != bimscan_runtime::GoalStatus::Succeeded {
        bail!("goal ended {status:?}");
    }
    Ok(())
}
