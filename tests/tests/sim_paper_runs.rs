//! Shortened runs (the first keys) of the paper's setups through the whole loop: renderer, host
//! estimator, SimLink, firmware node, plant. The bounds would break with a wrong sign, frame or
//! protocol handling anywhere in the loop.

use vpf_host::sim::metrics::trajectory_csv;
use vpf_tests::{assert_completed, assert_followed_to_the_last_segment, run_builtin};

#[test]
fn paper_6_2_rt_follows_the_first_ten_keys_closely() {
    let out = run_builtin("paper-6.2-rt", 10, 1);
    let m = &out.metrics;
    // The paper's RT form stops short of the last key image (0.40 m here).
    assert_followed_to_the_last_segment(m, 0.75);
    assert_eq!(m.key_images_total, 10);
    assert_eq!(m.measurement, "tt");
    assert_eq!(m.controller, "rt");
    // The paper's figure for the whole run: mean 0.07 m.
    assert!(
        m.mean_position_error_m <= 0.07,
        "mean {}",
        m.mean_position_error_m
    );
    assert!(
        m.max_position_error_m < 0.2,
        "max {}",
        m.max_position_error_m
    );
    assert!(m.mean_angular_error_rad < 0.1);
    // The robot drove about the taught length (keys 0..9, 1.42-1.6 m apart).
    assert!(
        m.distance_m > 12.0 && m.distance_m < 15.5,
        "{}",
        m.distance_m
    );
    // Every switch happened near its key image.
    for e in &out.switches {
        assert!(e.distance_m < 0.7, "switch {e:?}");
    }
    // One record per controller tick (100 Hz).
    assert!((m.ticks as f64 / m.duration_s - 100.0).abs() < 1.0);
    // About 30 frames per second, nearly all used; the few others were measured against the key
    // image just left (the host learns of a switch from the next telemetry).
    assert!(m.frames as f64 > 25.0 * m.duration_s);
    assert!(m.frames_dropped * 20 < m.frames);
    assert_eq!(m.frames, m.frames_used + m.frames_dropped);
    assert_eq!(m.frames_dropped, m.frames_rejected.other_target);
}

#[test]
fn paper_6_1_tt_and_eg_both_follow_from_off_the_path() {
    for name in ["paper-6.1-tt", "paper-6.1-eg"] {
        let out = run_builtin(name, 8, 1);
        let m = &out.metrics;
        // The paper's RT form stops short of the last key image (0.54 and 0.66 m here).
        assert_followed_to_the_last_segment(m, 1.0);
        // Starts 0.3 m off the path and converges.
        assert!(out.records[0].position_error_m > 0.25);
        assert!(m.settled_mean_position_error_m < 0.08, "{name}: {m:?}");
        assert!(m.mean_position_error_m < 0.1, "{name}: {m:?}");
    }
}

#[test]
fn paper_6_3_ffrts_converges_from_far_off_the_path() {
    let out = run_builtin("vpf-6.3-ffrts", 12, 1);
    let m = &out.metrics;
    assert_completed(m);
    assert!(out.records[0].position_error_m > 0.75);
    // From the 6th key image on the robot stays near the path (full route: see
    // family_vpf.rs).
    assert_eq!(m.settled_from_key, 6);
    assert!(
        m.settled_mean_position_error_m < 0.15,
        "settled mean {}",
        m.settled_mean_position_error_m
    );
    assert!(
        m.settled_max_position_error_m < 0.4,
        "settled max {}",
        m.settled_max_position_error_m
    );
    let last = out.records.last().map_or(f64::NAN, |r| r.position_error_m);
    assert!(last < 0.15, "final error {last}");
}

#[test]
fn ff_rt_weak_gives_a_smooth_omega() {
    let out = run_builtin("vpf-6.2-ffrtw", 10, 1);
    let m = &out.metrics;
    assert_completed(m);
    // Mostly feedforward: a piecewise-constant law omega with small tick-to-tick steps (full
    // route, seeds 1-5: max step 0.0016-0.0037 rad/s).
    assert!(
        m.max_law_omega_step_radps < 0.005,
        "max step {}",
        m.max_law_omega_step_radps
    );
    assert!(m.max_law_omega_step_at_switch_radps <= 0.005);
}

#[test]
fn runs_are_deterministic_per_seed() {
    let a = run_builtin("paper-6.2-rt", 4, 7);
    let b = run_builtin("paper-6.2-rt", 4, 7);
    let c = run_builtin("paper-6.2-rt", 4, 8);
    // Everything but the estimator's wall times is deterministic for a seed.
    let deterministic = |m: &vpf_host::sim::metrics::Metrics| {
        let mut m = m.clone();
        m.estimator = m.estimator.without_wall_times();
        m
    };
    assert_eq!(deterministic(&a.metrics), deterministic(&b.metrics));
    assert!(a.metrics.estimator.estimator_ms_median > 0.0);
    assert_eq!(trajectory_csv(&a.records), trajectory_csv(&b.records));
    assert_ne!(
        a.metrics.mean_position_error_m,
        c.metrics.mean_position_error_m
    );
}
