//! The paper's form (the `paper-*` built-ins: nothing the paper does not have) over whole routes
//! and seeds 1-5, through the whole loop (renderer, host estimator, SimLink, firmware node,
//! plant), judged against the paper's own figures. Every bound keeps a margin of at least 20% over
//! the worst seed measured; the measured range and the margin are stated beside it.

use vpf_host::sim::metrics::Metrics;
use vpf_host::sim::run::{run, RunOptions};
use vpf_tests::{
    assert_at_least, assert_at_most, assert_followed_to_the_last_segment, assert_settled_within,
    builtin_world, runs_of, worst, ALL_KEYS, SEEDS,
};

#[test]
fn paper_6_1_eg_steps_where_a_segment_starts_and_tt_does_not() {
    // The paper's 6.1 claim, on the law's omega (before the drive limits): where a segment's RT
    // term starts, EG's term -f1 v / f2 of (14) makes omega jump, while TT's starts from 0 by
    // construction (f1 = 0 and zeta = 0 at the reference start): the figure checks that
    // construction, and that nothing else (the feedforward, a late reference) steps there.
    let tt = runs_of("paper-6.1-tt");
    let eg = runs_of("paper-6.1-eg");
    for (tt, eg) in tt.iter().zip(&eg) {
        assert_eq!(tt.key_images_total, 28);
        // Measured 0.000742-0.00102 rad/s (TT; bound 0.00125, 23%) against 0.0739-0.0936 rad/s
        // (EG; bound 0.05, 48%).
        let (t, e) = (
            tt.max_law_omega_step_at_rt_start_radps,
            eg.max_law_omega_step_at_rt_start_radps,
        );
        assert_at_most(
            &format!("seed {} TT step at the RT start", tt.seed),
            t,
            0.00125,
        );
        assert_at_least(
            &format!("seed {} EG step at the RT start", eg.seed),
            e,
            0.05,
        );
        // Both follow to the last segment; the paper's switching ends it early, so they stop
        // 0.276-0.928 m short of the last key image (bound 1.12 m, 21%).
        assert_followed_to_the_last_segment(tt, 1.12);
        assert_followed_to_the_last_segment(eg, 1.12);
    }
    // Within 0.1 s of a switch the noise of the next frames dominates both (TT 0.0777-0.135,
    // EG 0.0794-0.127 rad/s; bound 0.165, 22%): TT's advantage is at the switch itself.
    assert_at_most("TT law step near switches", worst(&tt, at_switch), 0.165);
    assert_at_most("EG law step near switches", worst(&eg, at_switch), 0.165);
    // m against the m of the true poses, over the valid frames (metrics `estimator`): TT RMS
    // 0.0170-0.0217 (bound 0.026, 20%); EG 0.0222-0.0476, with single frames near a key image
    // 0.21-0.99 off (its baseline shrinks there). 10-12 inliers a frame in both.
    assert_at_most(
        "TT RMS m error",
        worst(&tt, |m| m.estimator.rms_m_error),
        0.026,
    );
    for m in tt.iter().chain(&eg) {
        assert!(m.estimator.m_error_frames > 4000, "seed {}", m.seed);
        assert!(m.estimator.min_inliers >= 8, "seed {}", m.seed);
    }
}

fn at_switch(m: &Metrics) -> f64 {
    m.max_law_omega_step_at_switch_radps
}

#[test]
fn paper_6_2_rt_follows_within_the_paper_error() {
    let rt = runs_of("paper-6.2-rt");
    for m in &rt {
        assert_eq!(m.key_images_total, 36);
        // Stops 0.047-0.623 m short of the last key image through the motor model and the
        // speed loop (method.md §10; 0.145-0.499 m with wheels that followed the command at
        // once; bound 0.75 m, 20%).
        assert_followed_to_the_last_segment(m, 0.75);
    }
    // Paper: 7 cm. Measured mean 0.0172-0.0327 m: the paper's figure is 2.1x our worst.
    assert_at_most(
        "6.2 RT mean position error",
        worst(&rt, |m| m.mean_position_error_m),
        0.07,
    );
}

#[test]
fn paper_6_2_ffrtw_is_nearly_piecewise_constant_and_drifts_with_feedforward_17() {
    let rt = runs_of("paper-6.2-rt");
    let ff = runs_of("paper-6.2-ffrtw");
    for (rt, ff) in rt.iter().zip(&ff) {
        // The paper's FF+RT omega is piecewise constant: rms law step 0.0024-0.0029 rad/s
        // against RT's 0.032-0.042 on the same seeds (ratio 0.0610-0.0789; bound 0.1, 27%).
        assert_at_most(
            &format!("seed {} FF+RTw / RT rms law step", ff.seed),
            ff.rms_law_omega_step_radps / rt.rms_law_omega_step_radps,
            0.1,
        );
    }
    // Feedforward (17) with k_m by the rule -2 d_min / s (method.md §3.3) and k_t = 0.003 is
    // close to open loop: measured mean 0.232-0.403 m (bound 0.49 m, 22%), against the paper's
    // 10.6 cm; keys are missed, so the runs do not complete.
    assert_at_most(
        "6.2 FF+RTw mean position error",
        worst(&ff, |m| m.mean_position_error_m),
        0.49,
    );
    assert!(ff.iter().all(|m| !m.completed), "{ff:?}");
}

#[test]
fn a_run_that_leaves_the_path_is_not_completed() {
    // The paper's feedforward (17) with a wrong k_m: the robot leaves the path, the estimator
    // loses the scene (invalid measurements) and the controller stops for lost measurements
    // instead of running the plan to its end blind.
    let mut world = builtin_world("paper-6.2-ffrtw");
    world.scenario.controller.k_m = Some(-4.0);
    let m = vpf_tests::run_world(&world, ALL_KEYS, 1).metrics;
    assert!(!m.controller_finished, "{m:?}");
    assert!(m.frames_invalid > 0, "{m:?}");
    assert!(!m.completed, "{m:?}");
    assert!(m.key_images_missed > 30, "{:?}", m.missed_key_images);
    assert!(m.final_distance_to_last_key_m > 1.0, "{m:?}");
}

#[test]
fn paper_6_3_ffrts_approaches_from_far_off_the_path() {
    let runs = runs_of("paper-6.3-ffrts");
    for m in &runs {
        // Starts 0.8 m off: key 0 and the first keys of the approach are missed, every key from
        // index 6 on is reached.
        assert!(m.completed, "{m:?}");
        assert_at_least("start error", m.max_position_error_m, 0.75);
    }
    // Paper: errors near 0 after the 6th key image (index 6 on). With the paper's fixed k_t the
    // approach is a slowly damped oscillation: settled max 0.182-0.247 m (bound 0.30 m, 21%),
    // settled mean 0.0439-0.0604 m (bound 0.073 m, 21%).
    assert_settled_within("6.3", &runs, 0.30, 0.073);
}

#[test]
fn paper_6_3_noise_error_grows_with_the_pixel_noise() {
    let world = builtin_world("paper-6.3-noise");
    let mean_error_at = |sigma_px: f64| {
        let total: f64 = SEEDS
            .map(|seed| {
                let opts = RunOptions {
                    seed: Some(seed),
                    max_keys: None,
                    pixel_sigma_px: Some(sigma_px),
                };
                run(&world, &opts)
                    .unwrap_or_else(|e| panic!("{sigma_px} px: {e}"))
                    .metrics
                    .mean_position_error_m
            })
            .sum();
        total / SEEDS.count() as f64
    };
    let (low, high) = (mean_error_at(0.5), mean_error_at(3.0));
    // The mean over seeds 1-5 of each run's mean error: 0.0433 m at 0.5 px, 0.0943 m at 3 px
    // (ratio 2.18; bound 1.8, 21%; bound 0.12 m at 3 px, 27%).
    assert_at_least("error ratio 3 px / 0.5 px", high / low, 1.8);
    assert_at_most("mean error at 3 px", high, 0.12);
}
