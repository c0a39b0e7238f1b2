//! The paper's experiments over their whole routes and seeds 1-5, through the whole loop:
//! renderer, host estimator, SimLink, firmware node, plant. A full route takes well under a
//! second here, so the bounds are checked on the real runs, not on shortened ones. Each bound
//! keeps a margin of at least 20% over the worst of seeds 1-5, stated next to it.

use vpf_host::sim::metrics::Metrics;
use vpf_host::sim::run::World;
use vpf_host::sim::scenario::FeedforwardChoice;
use vpf_tests::{
    assert_completed, assert_followed_to_the_last_segment, builtin_world, run_world, ALL_KEYS,
};

const SEEDS: std::ops::RangeInclusive<u64> = 1..=5;

fn runs(world: &World) -> Vec<Metrics> {
    SEEDS
        .map(|seed| run_world(world, ALL_KEYS, seed).metrics)
        .collect()
}

/// The project's settings on top of a scenario: the RT term fades in after each switch and the
/// feedforward curvature is blended across switches.
fn with_project_settings(mut world: World) -> World {
    world.scenario.controller.rt_fade_in_fraction = Some(0.1);
    world.scenario.controller.feedforward_blend = Some(true);
    world
}

#[test]
fn paper_6_2_rt_follows_the_route_within_the_paper_error() {
    for m in runs(&builtin_world("paper-6.2-rt")) {
        assert_eq!(m.key_images_total, 36);
        // Stops 0.08-0.62 m short of the last key image over seeds 1-5.
        assert_followed_to_the_last_segment(&m, 0.75);
        // Paper: 7 cm. Measured mean 0.018-0.037 m.
        assert!(m.mean_position_error_m <= 0.045, "{m:?}");
    }
}

#[test]
fn paper_6_2_ffrtw_completes_within_the_paper_error() {
    for m in runs(&builtin_world("paper-6.2-ffrtw")) {
        assert_completed(&m);
        // Paper: 10.6 cm. Measured mean 0.026-0.053 m.
        assert!(m.mean_position_error_m <= 0.065, "{m:?}");
        // Mostly feedforward: the law's omega is nearly piecewise constant (rms step measured
        // 0.00018-0.00026 rad/s, against 0.004-0.005 for RT alone).
        assert!(m.rms_law_omega_step_radps < 0.00032, "{m:?}");
    }
}

#[test]
fn a_run_that_leaves_the_path_is_not_completed() {
    // The paper's feedforward (17) with a wrong k_m: the robot leaves the path, the switching
    // timer still runs the plan to its end.
    let mut world = builtin_world("paper-6.2-ffrtw");
    world.scenario.controller.feedforward = Some(FeedforwardChoice::PaperKm);
    world.scenario.controller.k_m = Some(-4.0);
    let m = run_world(&world, ALL_KEYS, 1).metrics;
    assert!(m.controller_finished, "{m:?}");
    assert!(!m.completed, "{m:?}");
    assert!(m.key_images_missed > 30, "{:?}", m.missed_key_images);
    assert!(m.final_distance_to_last_key_m > 1.0, "{m:?}");
    // The paper's k_m = -2 on this path drifts too (0.57-0.87 m mean over seeds 1-5).
    let km = run_world(&builtin_world("paper-6.2-ffrtw-km"), ALL_KEYS, 1).metrics;
    assert!(!km.completed && km.key_images_missed > 10, "{km:?}");
}

#[test]
fn paper_6_1_eg_shows_peaks_of_the_law_at_switches_and_tt_does_not() {
    let tt = runs(&builtin_world("paper-6.1-tt"));
    let eg = runs(&builtin_world("paper-6.1-eg"));
    for (tt, eg) in tt.iter().zip(&eg) {
        assert_eq!(tt.key_images_total, 28);
        // Both stop 0.41-1.11 m short of the last key image over seeds 1-5.
        assert_followed_to_the_last_segment(tt, 1.35);
        assert_followed_to_the_last_segment(eg, 1.35);
        // The law's omega within 0.1 s of a switch: TT 0.015-0.030 rad/s, EG 0.078-0.093 rad/s.
        assert!(
            tt.max_law_omega_step_at_switch_radps < eg.max_law_omega_step_at_switch_radps,
            "seed {}: TT {} vs EG {}",
            tt.seed,
            tt.max_law_omega_step_at_switch_radps,
            eg.max_law_omega_step_at_switch_radps
        );
        assert!(tt.max_law_omega_step_at_switch_radps <= 0.037, "{tt:?}");
        assert!(eg.max_law_omega_step_at_switch_radps >= 0.065, "{eg:?}");
    }
}

#[test]
fn with_the_rt_fade_in_every_tt_run_keeps_the_law_continuous_at_switches() {
    for name in [
        "paper-6.1-tt",
        "paper-6.2-rt",
        "paper-6.2-ffrtw",
        "paper-6.3-ffrts",
    ] {
        for m in runs(&with_project_settings(builtin_world(name))) {
            // Measured 0.0009-0.0065 rad/s (the worst: 6.3, seed 4).
            assert!(
                m.max_law_omega_step_at_switch_radps <= 0.008,
                "{name} seed {}: {}",
                m.seed,
                m.max_law_omega_step_at_switch_radps
            );
        }
    }
}

#[test]
fn paper_6_3_ffrts_converges_from_far_off_the_path() {
    let world = builtin_world("paper-6.3-ffrts");
    for seed in SEEDS {
        let out = run_world(&world, ALL_KEYS, seed);
        let m = &out.metrics;
        assert_completed(m);
        assert!(out.records[0].position_error_m > 0.75);
        // From the 6th key image on, with the k_t recovery, the shortened reference, the ramped
        // key-rotation feedforward and the measurement filter of the scenario. Measured settled
        // max 0.078-0.0995 m, settled mean 0.021-0.025 m; with the paper's fixed k_t about 0.2 m.
        assert!(m.settled_max_position_error_m < 0.12, "seed {seed}: {m:?}");
        assert!(
            m.settled_mean_position_error_m < 0.031,
            "seed {seed}: {m:?}"
        );
    }
}

#[test]
fn paper_6_3_with_the_paper_fixed_k_t_converges_slowly() {
    // The same run with the paper's fixed k_t and full-length reference (13): the approach is a
    // slowly damped oscillation over segments, far above the recovery's 0.1 m (settled max
    // measured 0.178-0.208 m over seeds 1-5).
    let mut world = builtin_world("paper-6.3-ffrts");
    world.scenario.controller.k_t_recovery_deviation = Some(0.0);
    world.scenario.controller.reference_fraction = Some(1.0);
    let m = run_world(&world, ALL_KEYS, 1).metrics;
    assert_completed(&m);
    assert!(m.settled_max_position_error_m > 0.145, "{m:?}");
}

#[test]
fn the_noise_sweep_completes_at_the_lowest_and_highest_level() {
    use vpf_host::sim::run::{run, RunOptions};
    let world = builtin_world("paper-6.3-noise");
    let mut previous_m = 0.0;
    for sigma_px in [0.5, 3.0] {
        let mut total_m = 0.0;
        for seed in SEEDS {
            let out = run(
                &world,
                &RunOptions {
                    seed: Some(seed),
                    max_keys: None,
                    pixel_sigma_px: Some(sigma_px),
                },
            )
            .unwrap_or_else(|e| panic!("{sigma_px} px: {e}"));
            assert_completed(&out.metrics);
            total_m += out.metrics.mean_position_error_m;
        }
        // More noise, larger error; bounded (mean over seeds 1-5: 0.027 and 0.048 m).
        let mean_m = total_m / 5.0;
        assert!(
            mean_m > previous_m && mean_m < 0.058,
            "{sigma_px} px: {mean_m}"
        );
        previous_m = mean_m;
    }
}
