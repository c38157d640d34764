//! The wall_extractor node: wires topics, services and parameters to the library.

fn main() {
    eprintln!("wall_extractor: not built yet");
    std::process::exit(1);
}
