//! The obstacle_mapper node: wires topics, services and parameters to the library.

fn main() {
    eprintln!("obstacle_mapper: not built yet");
    std::process::exit(1);
}
