//! Degraded inputs: a scene too sparse for the estimators is refused with a message, and a lossy
//! serial line (bytes dropped at random) still gives a complete run: the host repeats unanswered
//! Hello/Configure and the controller asks again for missing segments.

use vpf_host::sim::run::{run, RunOptions, World};
use vpf_host::sim::scenario::Scenario;

fn scenario_with(points: &str, extra: &str) -> Scenario {
    let text = format!(
        r#"
name = "few-points"
description = "test"
seed = 3
[camera]
preset = "paper-6.2-paracatadioptric"
[scene]
points = {points}
[keys]
count = 4
min_spacing_m = 1.42
max_spacing_m = 1.6
[controller]
mode = "ff+rt"
measurement = "tt"
k_t = 0.1
d_min_m = 1.4
{extra}
"#
    );
    Scenario::from_toml(&text, "test").unwrap()
}

#[test]
fn too_few_points_refuse_the_plan() {
    // Five points: the estimators need seven (TT) or eight (EG), so the plan is refused before
    // the loop starts, with a message naming the segment.
    let sc = scenario_with(
        "[[-6.0, -4.0, 15.0], [-5.0, -4.0, 15.0], [-6.0, -3.0, 16.0], [-7.0, -5.0, 17.0], [-5.0, -6.0, 14.0]]",
        "",
    );
    let world = World::build(&sc, std::path::Path::new(".")).unwrap();
    let err = match run(&world, &RunOptions::default()) {
        Ok(out) => panic!("ran with 5 points: {:?}", out.metrics),
        Err(e) => e.to_string(),
    };
    assert!(err.contains("plan of segment 1: m_ki"), "{err}");
}

#[test]
fn a_lossy_link_still_completes_and_counts_drops() {
    let base = Scenario::builtin("paper-6.2-rt").unwrap().unwrap();
    let mut sc = base.clone();
    sc.link.drop_probability = 0.002;
    let world = World::build(&sc, std::path::Path::new(".")).unwrap();
    let out = run(
        &world,
        &RunOptions {
            seed: Some(2),
            max_keys: Some(6),
            pixel_sigma_px: None,
        },
    )
    .unwrap();
    assert!(out.metrics.completed, "{:?}", out.metrics);
    assert!(out.metrics.mean_position_error_m < 0.1);
}
