//! The scan_station node: wires topics, services and parameters to the library.

fn main() {
    eprintln!("scan_station: not built yet");
    std::process::exit(1);
}
