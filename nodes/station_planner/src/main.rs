//! The station_planner node: wires topics, services and parameters to the library.

fn main() {
    eprintln!("station_planner: not built yet");
    std::process::exit(1);
}
