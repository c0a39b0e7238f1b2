//! On the MCU target: puts `memory.x` on the linker's search path and links with cortex-m-rt's
//! `link.x` and defmt's `defmt.x`. On the host (the stub build) it does nothing.

use std::env;
use std::fs;
use std::path::PathBuf;

fn main() {
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=build.rs");
    let on_mcu = env::var("CARGO_CFG_TARGET_OS").is_ok_and(|os| os == "none");
    if !on_mcu {
        return;
    }
    let out = PathBuf::from(env::var_os("OUT_DIR").unwrap_or_default());
    if let Err(e) = fs::copy("memory.x", out.join("memory.x")) {
        println!(
            "cargo:warning=cannot copy memory.x into {}: {e}",
            out.display()
        );
    }
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rustc-link-arg-bins=--nmagic");
    println!("cargo:rustc-link-arg-bins=-Tlink.x");
    println!("cargo:rustc-link-arg-bins=-Tdefmt.x");
}
