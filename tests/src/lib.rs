//! Shared helpers of the whole-loop tests (see `tests/tests/`).
#![deny(missing_docs)]

use vpf_host::sim::metrics::Metrics;
use vpf_host::sim::run::{run, RunOptions, RunOutput, World};
use vpf_host::sim::scenario::Scenario;

/// The world of a built-in scenario; panics (in a test) if it is missing or invalid.
pub fn builtin_world(name: &str) -> World {
    let scenario = Scenario::builtin(name)
        .unwrap_or_else(|| panic!("no built-in scenario {name}"))
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    World::build(&scenario, std::path::Path::new(".")).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Runs a built-in scenario on its first `keys` key images with `seed`.
pub fn run_builtin(name: &str, keys: usize, seed: u64) -> RunOutput {
    let world = builtin_world(name);
    run(
        &world,
        &RunOptions {
            seed: Some(seed),
            max_keys: Some(keys),
            pixel_sigma_px: None,
        },
    )
    .unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Asserts that a run reached every key image, with a readable message.
pub fn assert_completed(m: &Metrics) {
    assert!(
        m.completed && m.key_images_reached == m.key_images_total,
        "{}: not completed ({}/{} key images reached)",
        m.scenario,
        m.key_images_reached,
        m.key_images_total
    );
}
