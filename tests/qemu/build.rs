//! Puts memory.x on the linker's path and rebuilds when the embedded replay input changes.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap());
    fs::copy("memory.x", out.join("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-env-changed=NIASA_REPLAY_INPUT");
    if let Some(p) = env::var_os("NIASA_REPLAY_INPUT") {
        println!("cargo:rerun-if-changed={}", PathBuf::from(p).display());
    }
}
