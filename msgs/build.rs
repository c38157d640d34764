//! Generates the Rust message types from the `.msg`/`.srv`/`.action` text.
//!
//! Sources: `idl/<pkg>/{msg,srv,action}/*` (standard packages, ROS 2 Jazzy) and
//! `bimscan_msgs/{msg,srv,action}/*` (the project's own interface package). Output:
//! `$OUT_DIR/generated.rs`, included by `src/lib.rs`. The generator lives in `codegen/` so the
//! drift test and this script share one implementation.

#[path = "codegen/mod.rs"]
mod codegen;

use std::path::{Path, PathBuf};

fn main() {
    let root =
        PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets CARGO_MANIFEST_DIR"));
    let out = PathBuf::from(std::env::var("OUT_DIR").expect("cargo sets OUT_DIR"));
    let dirs = [root.join("idl"), root.clone()];
    println!("cargo:rerun-if-changed=codegen");
    println!("cargo:rerun-if-changed=idl");
    println!("cargo:rerun-if-changed=bimscan_msgs");
    let files = match codegen::collect_files(&dirs[0], &dirs[1]) {
        Ok(f) => f,
        Err(e) => fail(&e),
    };
    for f in &files {
        println!("cargo:rerun-if-changed={}", f.path.display());
    }
    let code = match codegen::generate(&files) {
        Ok(c) => c,
        Err(e) => fail(&e),
    };
    write(&out.join("generated.rs"), &code);
}

fn write(path: &Path, text: &str) {
    if let Err(e) = std::fs::write(path, text) {
        fail(&format!("cannot write {}: {e}", path.display()));
    }
}

fn fail(msg: &str) -> ! {
    eprintln!("bimscan-msgs generator: {msg}");
    std::process::exit(1);
}
