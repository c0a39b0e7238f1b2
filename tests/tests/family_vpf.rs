//! The project's form (the `vpf-*` built-ins: the paper's values plus the extensions each file
//! names) over whole routes and seeds 1-5, through the whole loop, judged against the project's
//! goals and compared with the paper's form on the same seeds. Every bound keeps a margin of at
//! least 20% over the worst seed measured; the measured range and the margin are stated beside it.

use vpf_host::sim::metrics::Metrics;
use vpf_tests::{
    assert_at_least, assert_at_most, assert_completed, assert_followed_to_the_last_segment,
    assert_settled_within, runs_of, worst,
};

fn at_switch(m: &Metrics) -> f64 {
    m.max_law_omega_step_at_switch_radps
}

#[test]
fn vpf_6_1_switches_smoothly_with_tt_and_eg() {
    for (name, paper) in [
        ("vpf-6.1-tt", "paper-6.1-tt"),
        ("vpf-6.1-eg", "paper-6.1-eg"),
    ] {
        let ours = runs_of(name);
        let theirs = runs_of(paper);
        for (o, p) in ours.iter().zip(&theirs) {
            // The fade-in removes the steps of the law at switches: 0.00149-0.00258 rad/s (TT,
            // switching at the key image) against the paper form's 0.0777-0.135 rad/s on the
            // same seeds (ratio at most 0.033; bound a tenth).
            assert!(
                at_switch(o) < 0.1 * at_switch(p),
                "{name} seed {}: {} vs {}",
                o.seed,
                at_switch(o),
                at_switch(p)
            );
            // Stops 0.027-0.121 m from the last key image with TT (the key-crossing switch,
            // method.md §7.18: every seed completes) and up to 0.525 m with EG, whose switch is
            // still the image error's (bound 0.64 m, 22%).
            assert_followed_to_the_last_segment(o, 0.64);
        }
        // Measured 0.00149-0.00432 rad/s (bound 0.0052, 20%): TT 0.00149-0.00258, EG
        // 0.00181-0.00432 (seed 5, the EG measurement near a key image). Without the parallax
        // rule of method.md §7.14 EG seed 5 reaches 0.0051 (0.0125 with ideal wheels: m swung
        // -0.09, 0.20, -0.10 on consecutive frames 0.8 s before a switch).
        assert_at_most(
            &format!("{name} law step near switches"),
            worst(&ours, at_switch),
            0.0052,
        );
        // Measured mean 0.0297-0.0437 m (bound 0.053 m, 21%): TT 0.0331-0.0406 m.
        assert_at_most(
            &format!("{name} mean position error"),
            worst(&ours, |m| m.mean_position_error_m),
            0.053,
        );
    }
}

#[test]
fn vpf_6_2_rt_completes_every_seed() {
    let runs = runs_of("vpf-6.2-rt");
    for m in &runs {
        // The key-crossing switch (method.md §7.18) ends each segment at its key image, so the
        // robot does not fall behind the key images and stops 0.018-0.105 m from the last one.
        assert_completed(m);
    }
    // Measured mean 0.0190-0.0239 m (bound 0.030 m, 26%; the paper's 7 cm; 0.0232-0.0380 m
    // with the image-error switch and its hysteresis, when the bound was 0.046 m).
    assert_at_most(
        "vpf 6.2 RT mean position error",
        worst(&runs, |m| m.mean_position_error_m),
        0.030,
    );
    // Measured 0.00230-0.00369 rad/s (bound 0.0045, 22%). The bound was 0.0038 with the
    // image-error switch (0.00132-0.00313 rad/s): switching at the key image, with the
    // reference over half the span, the new segment's first omega_t comes at a larger m(0)
    // than from a switch 0.1-0.3 m before the key, where the robot already pointed at the next.
    assert_at_most(
        "vpf 6.2 RT law step near switches",
        worst(&runs, at_switch),
        0.0045,
    );
}

#[test]
fn vpf_6_2_ffrtw_completes_within_the_paper_error() {
    let runs = runs_of("vpf-6.2-ffrtw");
    // Every seed completes with the key-crossing switch (method.md §7.18). With the image-error
    // switch seed 3 passed keys 28 and 29 at 0.3021 and 0.3045 m, just outside the 0.3 m reach
    // radius; over seeds 1-20 19 complete (seed 10 passes a key at 0.30 m), 16 before. The bound
    // keeps 4 of 5.
    let completed = runs.iter().filter(|m| m.completed).count();
    assert!(completed >= 4, "{completed} of 5 completed");
    for m in &runs {
        assert!(
            m.controller_finished && m.missed_key_images.len() <= 2,
            "seed {}: {:?}",
            m.seed,
            m.missed_key_images
        );
    }
    // Measured mean 0.0496-0.0890 m (0.0462-0.0954 m with the image-error switch; bound
    // 0.115 m, 29%; the paper's 10.6 cm, which the worst seed is within). The worst
    // seed draws a large scale error of the teach odometry, which the key-rotation feedforward
    // divides by.
    assert_at_most(
        "vpf 6.2 FF+RTw mean position error",
        worst(&runs, |m| m.mean_position_error_m),
        0.115,
    );
    // Nearly piecewise-constant omega: rms law step 0.000200-0.000293 rad/s (bound 0.00038,
    // 29%).
    assert_at_most(
        "vpf 6.2 FF+RTw rms law step",
        worst(&runs, |m| m.rms_law_omega_step_radps),
        0.00038,
    );
}

#[test]
fn vpf_6_3_ffrts_settles_after_the_approach() {
    let runs = runs_of("vpf-6.3-ffrts");
    for m in &runs {
        assert_completed(m);
        assert_at_least("start error", m.max_position_error_m, 0.75);
    }
    // From key index 6 on, with the k_t recovery (its deviation measured against m(0) on the
    // path, -m_ki in TT, method.md §7.3), the key-crossing switch (method.md §7.18) and the wheel
    // speed loop at 1 kHz: settled max 0.083-0.210 m on seeds 1-5 (0.064-0.210 m on seeds 1-20;
    // bound 0.25 m, 19% over the worst: with the speed loop at the control rate it was
    // 0.080-0.168 m, and the wheels' faster response moves the single worst excursion of seed 3),
    // settled mean 0.0185-0.0349 m (bound 0.042 m, 20%; with the image-error switch 0.080-0.153 m
    // and 0.0226-0.0325 m); the paper form's settled mean on the same seeds is 0.0439-0.0604 m. (With m_ki in place of -m_ki the recovery raised k_t on
    // every bend, and the figures were 0.0673-0.150 m and 0.0208-0.0312 m.)
    assert_settled_within("vpf 6.3", &runs, 0.25, 0.042);
}
