//! The cloud_merger node: wires topics, services and parameters to the library.

fn main() {
    eprintln!("cloud_merger: not built yet");
    std::process::exit(1);
}
