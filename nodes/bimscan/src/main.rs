//! `bimscan`: the one command line of the bimscan node graph.
//!
//! Each subcommand is a thin shell over a node library (see `cmd/`), so what the CLI does
//! offline is exactly what the node does online.

mod cmd;

use clap::{Parser, Subcommand};

/// bimscan: BIM-driven scanning robot tools (ROS 2, Jazzy).
#[derive(Debug, Parser)]
#[command(name = "bimscan", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// IFC model to Nav2 occupancy maps and bim.json per storey.
    Map(cmd::map::Args),
    /// Rooms and scan stations for a Nav2 map.
    Plan(cmd::plan::Args),
    /// Rule-based Scan-to-BIM pipe extraction from a point cloud.
    Pipes(cmd::pipes::Args),
    /// Wall inspection: planes, BIM matching, flatness, as-built dimensions.
    Walls(cmd::walls::Args),
    /// FARO station scans of a plan on the simulated S70, persisted in a scan store.
    Scan(cmd::scan::Args),
    /// Merge the station clouds of a scan store into one site cloud.
    Merge(cmd::merge::Args),
    /// Drive a scenario's route with the simulated Ridgeback and record /scan, /tf, /odom.
    Drive(bimscan_sim::base::drive_cli::DriveArgs),
    /// Obstacle map update from a recorded 2D lidar drive.
    Obstacles(cmd::obstacles::Args),
    /// rosbag2-compatible MCAP tools: info, convert, record, play.
    Bag(cmd::bag::Args),
    /// Call a ROS 2 service with a YAML request, like `ros2 service call`.
    Call(cmd::call::Args),
    /// Send an action goal and follow its feedback, like `ros2 action send_goal --feedback`.
    SendGoal(cmd::call::GoalArgs),
    /// Start the nodes of a launch file.
    Launch(cmd::launch::Args),
    /// The main job on the bundled default site, end to end.
    Demo(cmd::demo::Args),
}

fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Map(a) => cmd::map::run(a),
        Command::Plan(a) => cmd::plan::run(a),
        Command::Pipes(a) => cmd::pipes::run(a),
        Command::Walls(a) => cmd::walls::run(a),
        Command::Scan(a) => cmd::scan::run(a),
        Command::Merge(a) => cmd::merge::run(a),
        Command::Drive(a) => bimscan_sim::base::drive_cli::run(a),
        Command::Obstacles(a) => cmd::obstacles::run(a),
        Command::Bag(a) => cmd::bag::run(a),
        Command::Call(a) => cmd::call::run(a),
        Command::SendGoal(a) => cmd::call::send_goal(a),
        Command::Launch(a) => cmd::launch::run(a),
        Command::Demo(a) => cmd::demo::run(a),
    };
    match result {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("bimscan: error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}
