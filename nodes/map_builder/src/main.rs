//! The map_builder node: wires topics, services and parameters to the library.

fn main() {
    eprintln!("map_builder: not built yet");
    std::process::exit(1);
}
