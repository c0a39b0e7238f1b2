//! Links the firmware image for the MCU target (cortex-m-rt's link.x with this board's memory.x
//! and an empty device.x); nothing on the host.
use std::env;
use std::fs;
use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    if env::var("CARGO_CFG_TARGET_OS").as_deref() != Ok("none") {
        return;
    }
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap_or_default());
    let memory = include_bytes!("memory.x");
    if let Err(e) = fs::write(out.join("memory.x"), memory) {
        println!("cargo:warning=writing memory.x into {}: {e}", out.display());
    }
    // cortex-m-rt's `device` feature includes device.x for the interrupt handlers' names; this
    // board's table (src/vectors.rs) points every line at DefaultHandler, so it names none.
    let device = b"/* mps2-an386: every interrupt is DefaultHandler (src/vectors.rs) */\n";
    if let Err(e) = fs::write(out.join("device.x"), device) {
        println!("cargo:warning=writing device.x into {}: {e}", out.display());
    }
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
}
