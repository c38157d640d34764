//! The pipe_extractor node: wires topics, services and parameters to the library.

fn main() {
    eprintln!("pipe_extractor: not built yet");
    std::process::exit(1);
}
