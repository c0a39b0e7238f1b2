//! Shared by the hardware-in-the-loop tests: QEMU and the board's firmware image, or a skip.
//!
//! Without `qemu-system-arm` the tests print SKIPPED and pass, unless `VPF_REQUIRE_QEMU=1`
//! (set in CI), which makes a missing QEMU or a firmware image that cannot be built a failure.
//! The image is `VPF_FIRMWARE` when set, else built with the `cargo board` command.

use std::path::PathBuf;
use std::process::Command;
use std::sync::OnceLock;
use vpf_host::hil::{find_qemu, QemuConfig};

fn require() -> bool {
    std::env::var("VPF_REQUIRE_QEMU").is_ok_and(|v| v == "1")
}

fn skip_or_fail(what: &str) -> Option<QemuConfig> {
    if require() {
        panic!("VPF_REQUIRE_QEMU=1: {what}");
    }
    eprintln!("SKIPPED: {what}");
    None
}

/// Builds the firmware image once per test binary; its path or why not.
fn firmware() -> Result<PathBuf, String> {
    static IMAGE: OnceLock<Result<PathBuf, String>> = OnceLock::new();
    IMAGE
        .get_or_init(|| {
            if let Some(p) = std::env::var_os("VPF_FIRMWARE") {
                return Ok(PathBuf::from(p));
            }
            let root = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("..");
            // Its own target directory: the test's cargo may still hold the workspace's.
            let target = root.join("target").join("hil-board");
            let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
            let out = Command::new(cargo)
                .current_dir(&root)
                .args(["build", "--locked", "-p", "vpf-board-mps2-an386"])
                .args(["--target", "thumbv7em-none-eabihf", "--profile", "mcu"])
                .arg("--target-dir")
                .arg(&target)
                .output()
                .map_err(|e| format!("running cargo to build the board: {e}"))?;
            if !out.status.success() {
                return Err(format!(
                    "building the board's firmware failed: {}",
                    String::from_utf8_lossy(&out.stderr)
                ));
            }
            Ok(target
                .join("thumbv7em-none-eabihf")
                .join("mcu")
                .join("vpf-board-mps2-an386"))
        })
        .clone()
}

/// QEMU and the firmware image, or None (after printing SKIPPED) when QEMU is missing.
pub fn qemu() -> Option<QemuConfig> {
    if let Err(e) = find_qemu() {
        return skip_or_fail(&e.to_string());
    }
    match firmware() {
        Ok(image) => match QemuConfig::new(image) {
            Ok(c) => Some(c),
            Err(e) => skip_or_fail(&e.to_string()),
        },
        Err(e) => skip_or_fail(&e),
    }
}

/// The world and set-up of `paper-6.2-rt`, seed 1, on its first `keys` key images (the failsafe
/// and fault tests; the route test sets up its own comparison).
#[allow(dead_code)]
pub fn paper_rt_setup(keys: usize) -> (vpf_host::sim::run::World, vpf_host::sim::run::RunSetup) {
    let world = vpf_tests::builtin_world("paper-6.2-rt");
    let setup = vpf_host::sim::run::prepare(
        &world,
        &vpf_host::sim::run::RunOptions {
            seed: Some(1),
            max_keys: Some(keys),
            pixel_sigma_px: None,
        },
    )
    .unwrap_or_else(|e| panic!("{e}"));
    (world, setup)
}
