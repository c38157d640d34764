//! The sim_base node: wires topics, services and parameters to the library.

fn main() {
    eprintln!("sim_base: not built yet");
    std::process::exit(1);
}
