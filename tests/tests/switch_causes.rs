//! Why the segments end on the paper's 54 m loop (section 6.2, RT, TT, 1 px), in the paper's form
//! and in the project's (the key-crossing switch of method.md §7.18, the reference over half the
//! span, the measurement filter, the fade-in), seeds 1-5, through the whole loop: the switch
//! counts by cause, the share of timer switches and the along-path error at the switches
//! (`switches` of metrics.json). Every bound keeps a margin of at least 20% over the worst seed
//! measured; the measured range is stated beside it.

use vpf_host::sim::metrics::Metrics;
use vpf_tests::{assert_at_least, assert_at_most, best, runs_of, worst};

/// One line of figures per run, for the test log.
fn report(name: &str, runs: &[Metrics]) {
    for m in runs {
        let s = &m.switches;
        eprintln!(
            "{name} seed {}: {} image error, {} timeout, {} key crossing, {} route end (timeout \
             share {:.3}); \
             along-path error mean {:.3} m, mean |.| {:.3} m, max |.| {:.3} m; image error mean \
             |.| {:.3} m, timeout mean |.| {:.3} m",
            m.seed,
            s.image_error,
            s.timeout,
            s.key_crossing,
            s.route_end,
            s.timeout_share,
            s.mean_along_path_error_m,
            s.mean_abs_along_path_error_m,
            s.max_abs_along_path_error_m,
            s.image_error_mean_abs_along_path_error_m,
            s.timeout_mean_abs_along_path_error_m,
        );
    }
}

/// Every switch is told and counted once: the 35 segments of the 36 key images, the last one as
/// the route end.
fn assert_every_switch_told(name: &str, runs: &[Metrics]) {
    for m in runs {
        let s = &m.switches;
        assert_eq!(s.cause_untold, 0, "{name} seed {}", m.seed);
        assert_eq!(
            s.route_end, 1,
            "{name} seed {}: the route ends once",
            m.seed
        );
        assert_eq!(
            s.image_error + s.timeout + s.key_crossing + s.route_end,
            s.total,
            "{name} seed {}",
            m.seed
        );
        assert_eq!(
            s.total,
            m.key_images_total as u64 - 1,
            "{name} seed {}: one switch per segment",
            m.seed
        );
    }
}

#[test]
fn switch_causes_and_along_path_errors_on_the_54_m_loop() {
    let paper = runs_of("paper-6.2-rt");
    let ours = runs_of("vpf-6.2-rt");
    report("paper-6.2-rt", &paper);
    report("vpf-6.2-rt", &ours);
    assert_every_switch_told("paper-6.2-rt", &paper);
    assert_every_switch_told("vpf-6.2-rt", &ours);

    // The paper's form: the timer ends about half the segments (timeout share 0.471-0.618,
    // bound 0.36, 24% under the smallest), and every cause switches short of the key image:
    // mean signed along-path error -0.562 to -0.249 m (bound -0.2 m, 20%), 94-100% of the
    // image-error switches early (bound 75%, 20%), each segment starting short of where the
    // previous key image was (method.md §7.18).
    assert_at_least(
        "paper-6.2-rt timeout share",
        best(&paper, |m| m.switches.timeout_share),
        0.36,
    );
    assert_at_most(
        "paper-6.2-rt mean along-path error at switches",
        worst(&paper, |m| m.switches.mean_along_path_error_m),
        -0.2,
    );
    assert_at_least(
        "paper-6.2-rt share of the image-error switches before the key image",
        best(&paper, |m| m.switches.image_error_early_share),
        0.75,
    );
    // Largest |along-path error| at a switch in the paper form: 0.465-0.824 m (bound 0.37 m on
    // the smallest, 20% under it: the early switches are large on every seed).
    assert_at_least(
        "paper-6.2-rt max |along-path error| at switches",
        best(&paper, |m| m.switches.max_abs_along_path_error_m),
        0.37,
    );

    // The key-crossing form switches at the key image: f2 ends 33-34 of the 34 segments to a
    // next key image (the taught-distance backstop one on seed 3; bound: at least 32), a little
    // past the key (mean along-path error +0.025 to +0.029 m: the capture-to-controller delay
    // and the second measurement at f2 >= 0; bound 0 to +0.035 m, 20%), and the largest
    // |along-path error| is 0.062-0.100 m (bound 0.12 m, 20%) against the paper form's
    // 0.465-0.824 m. It does not accumulate: f2 is measured against the key images themselves.
    for m in &ours {
        assert!(
            m.switches.key_crossing >= 32,
            "vpf-6.2-rt seed {}: {} key-crossing switches",
            m.seed,
            m.switches.key_crossing
        );
    }
    assert_at_least(
        "vpf-6.2-rt mean along-path error at switches",
        best(&ours, |m| m.switches.mean_along_path_error_m),
        0.0,
    );
    assert_at_most(
        "vpf-6.2-rt mean along-path error at switches",
        worst(&ours, |m| m.switches.mean_along_path_error_m),
        0.035,
    );
    assert_at_most(
        "vpf-6.2-rt max |along-path error| at switches",
        worst(&ours, |m| m.switches.max_abs_along_path_error_m),
        0.12,
    );
}
