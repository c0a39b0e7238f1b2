//! Shared helpers of the whole-loop tests (see `tests/tests/`).
#![deny(missing_docs)]

pub mod bad_input;
pub mod pty_controller;

use vpf_host::sim::metrics::Metrics;
use vpf_host::sim::run::{run, RunOptions, RunOutput, World};
use vpf_host::sim::scenario::Scenario;

/// Every key image of the route.
pub const ALL_KEYS: usize = usize::MAX;

/// The world of a built-in scenario; panics (in a test) if it is missing or invalid.
pub fn builtin_world(name: &str) -> World {
    let scenario = Scenario::builtin(name)
        .unwrap_or_else(|| panic!("no built-in scenario {name}"))
        .unwrap_or_else(|e| panic!("{name}: {e}"));
    World::build(&scenario, std::path::Path::new(".")).unwrap_or_else(|e| panic!("{name}: {e}"))
}

/// Runs `world` on its first `keys` key images with `seed`.
pub fn run_world(world: &World, keys: usize, seed: u64) -> RunOutput {
    run(
        world,
        &RunOptions {
            seed: Some(seed),
            max_keys: Some(keys),
            pixel_sigma_px: None,
        },
    )
    .unwrap_or_else(|e| panic!("{}: {e}", world.scenario.name))
}

/// Runs a built-in scenario on its first `keys` key images with `seed`.
pub fn run_builtin(name: &str, keys: usize, seed: u64) -> RunOutput {
    run_world(&builtin_world(name), keys, seed)
}

fn describe(m: &Metrics) -> String {
    format!(
        "{} seed {}: finished {}, {}/{} key images reached, missed {:?}, stopped {:.3} m from the \
         last",
        m.scenario,
        m.seed,
        m.controller_finished,
        m.key_images_reached,
        m.key_images_total,
        m.missed_key_images,
        m.final_distance_to_last_key_m
    )
}

/// Asserts that a run completed: the controller finished, the robot reached every key image from
/// `settled_from_key` on and stopped within the reach radius of the last one.
pub fn assert_completed(m: &Metrics) {
    assert!(m.completed, "not completed: {}", describe(m));
}

/// Asserts that the controller finished and the robot reached every key image from
/// `settled_from_key` on except perhaps the last, and stopped within `final_distance_max_m` of
/// it: the paper's RT form ends each segment on its timer before the robot is at the key image,
/// so on the last one it stops short.
pub fn assert_followed_to_the_last_segment(m: &Metrics, final_distance_max_m: f64) {
    let last = u16::try_from(m.key_images_total.saturating_sub(1)).unwrap_or(u16::MAX);
    let early_or_last = |k: &u16| *k < m.settled_from_key || *k == last;
    assert!(
        m.controller_finished
            && m.missed_key_images.iter().all(early_or_last)
            && m.final_distance_to_last_key_m <= final_distance_max_m,
        "not followed to the last segment (final distance bound {final_distance_max_m} m): {}",
        describe(m)
    );
}

/// The seeds every whole-route bound is checked over.
pub const SEEDS: std::ops::RangeInclusive<u64> = 1..=5;

/// The metrics of `world` over its whole route for every seed of [`SEEDS`].
pub fn runs_of_world(world: &World) -> Vec<Metrics> {
    SEEDS
        .map(|seed| run_world(world, ALL_KEYS, seed).metrics)
        .collect()
}

/// The metrics of a built-in scenario over its whole route for every seed of [`SEEDS`].
pub fn runs_of(name: &str) -> Vec<Metrics> {
    runs_of_world(&builtin_world(name))
}

/// The largest value of `figure` over `runs`.
pub fn worst(runs: &[Metrics], figure: impl Fn(&Metrics) -> f64) -> f64 {
    runs.iter().map(figure).fold(f64::NEG_INFINITY, f64::max)
}

/// The smallest value of `figure` over `runs`.
pub fn best(runs: &[Metrics], figure: impl Fn(&Metrics) -> f64) -> f64 {
    runs.iter().map(figure).fold(f64::INFINITY, f64::min)
}

/// Asserts that the worst settled maximum and the worst settled mean position error of `runs`
/// are within their bounds [m].
pub fn assert_settled_within(name: &str, runs: &[Metrics], max_bound_m: f64, mean_bound_m: f64) {
    let settled_max = worst(runs, |m| m.settled_max_position_error_m);
    let settled_mean = worst(runs, |m| m.settled_mean_position_error_m);
    assert_at_most(&format!("{name} settled max"), settled_max, max_bound_m);
    assert_at_most(&format!("{name} settled mean"), settled_mean, mean_bound_m);
}

/// Asserts `value <= bound`, naming the figure and the runs.
pub fn assert_at_most(what: &str, value: f64, bound: f64) {
    assert!(value <= bound, "{what} = {value} above its bound {bound}");
}

/// Asserts `value >= bound`, naming the figure and the runs.
pub fn assert_at_least(what: &str, value: f64, bound: f64) {
    assert!(value >= bound, "{what} = {value} below its bound {bound}");
}

/// The metrics of `world` over its whole route for seeds `seed, seed + 1, ..., seed + runs - 1`
/// (`seed` the scenario's), run in parallel on all cores like `vpf sim --runs`.
pub fn parallel_runs(world: &World, runs: usize) -> Vec<Metrics> {
    let jobs = vpf_host::sim::montecarlo::jobs(world, runs);
    vpf_host::sim::montecarlo::run_jobs(world, &jobs, None, &|| {})
        .into_iter()
        .map(|r| {
            r.unwrap_or_else(|e| panic!("{} seed {}: {}", world.scenario.name, e.seed, e.reason))
        })
        .collect()
}

/// The mean of `figure` over `runs`.
pub fn mean_of(runs: &[Metrics], figure: impl Fn(&Metrics) -> f64) -> f64 {
    runs.iter().map(figure).sum::<f64>() / runs.len().max(1) as f64
}
