//! `nav_goals SCENARIO.yaml`: sends the scenario's route to `/navigate_to_pose` goal by goal
//! (what Nav2's simple commander does with `goToPose`), printing feedback counts and results;
//! exits non-zero when a goal is not reached. Runs with `--ros-args` like every node.

use std::time::Duration;

use anyhow::Context;
use bimscan_msgs::geometry_msgs::{Pose, PoseStamped};
use bimscan_msgs::nav2_msgs::{NavigateToPoseFeedback, NavigateToPoseGoal, NavigateToPoseResult};
use bimscan_runtime::{GoalStatus, Node};
use bimscan_sim::base::record::header;
use bimscan_sim::base::scenario::Scenario;

fn main() -> anyhow::Result<()> {
    let node = Node::from_args("nav_goals")?;
    let scenario_path: String = node.param("scenario", String::new())?;
    let timeout_s: f64 = node.param_in_range("goal_timeout_s", 300.0, 1.0, 3600.0)?;
    let frame: String = node.param("frame_id", "map".to_string())?;
    node.finish_params()?;
    if scenario_path.is_empty() {
        anyhow::bail!("parameter scenario is required (a sim_base scenario YAML)");
    }
    let scenario = Scenario::load(std::path::Path::new(&scenario_path))
        .with_context(|| format!("scenario {scenario_path}"))?;
    let client = node
        .create_action_client::<NavigateToPoseGoal, NavigateToPoseResult, NavigateToPoseFeedback>(
            "/navigate_to_pose",
        )?;
    // Discovery of the action's services takes a moment on a fresh participant.
    std::thread::sleep(Duration::from_secs(1));
    let route = scenario.route();
    for (k, g) in route.iter().enumerate() {
        let goal = NavigateToPoseGoal {
            pose: PoseStamped {
                header: header(node.now_nanos() as f64 * 1e-9, &frame),
                pose: Pose::from_xy_yaw(g.x, g.y, g.yaw),
            },
            behavior_tree: String::new(),
        };
        let mut feedback = 0usize;
        let mut last_left = f32::NAN;
        let (status, result) = client
            .run(goal, Duration::from_secs_f64(timeout_s), |f| {
                feedback += 1;
                last_left = f.distance_remaining;
            })
            .with_context(|| format!("goal {k} ({:.2}, {:.2})", g.x, g.y))?;
        println!(
            "goal {k} ({:.2}, {:.2}): {status:?} after {feedback} feedback messages (last {last_left:.2} m left) {}",
            g.x, g.y, result.error_msg
        );
        if status != GoalStatus::Succeeded {
            anyhow::bail!("goal {k} not reached: {status:?} {}", result.error_msg);
        }
    }
    println!("route of {} goals driven", route.len());
    Ok(())
}
