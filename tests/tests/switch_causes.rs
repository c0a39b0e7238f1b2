//! Why the segments end on the paper's 54 m loop (section 6.2, RT, TT, 1 px), in the paper's form
//! and in the project's (`switch_rise_px` = 1 px of hysteresis, the measurement filter, the
//! fade-in), seeds 1-5, through the whole loop: the switch counts by cause, the share of timer
//! switches and the along-path error at the switches (`switches` of metrics.json). Every bound
//! keeps a margin of at least 20% over the worst seed measured; the measured range is stated
//! beside it.

use vpf_host::sim::metrics::Metrics;
use vpf_tests::{assert_at_least, assert_at_most, best, runs_of, worst};

/// Mean |along-path error| of the image-error switches [m].
fn image_error_along(m: &Metrics) -> f64 {
    m.switches.image_error_mean_abs_along_path_error_m
}

/// One line of figures per run, for the test log.
fn report(name: &str, runs: &[Metrics]) {
    for m in runs {
        let s = &m.switches;
        eprintln!(
            "{name} seed {}: {} image error, {} timeout, {} route end (timeout share {:.3}); \
             along-path error mean {:.3} m, mean |.| {:.3} m, max |.| {:.3} m; image error mean \
             |.| {:.3} m, timeout mean |.| {:.3} m",
            m.seed,
            s.image_error,
            s.timeout,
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
            s.image_error + s.timeout + s.route_end,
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

    // The timer, not the image error, ends about half the segments or more in both forms:
    // timeout share 0.441-0.618 in the paper form (bound 0.36, 22% under the smallest) and
    // 0.588-0.765 in ours (bound 0.48, 22%): the hysteresis moves switches to the timer.
    assert_at_least(
        "paper-6.2-rt timeout share",
        best(&paper, |m| m.switches.timeout_share),
        0.36,
    );
    assert_at_least(
        "vpf-6.2-rt timeout share",
        best(&ours, |m| m.switches.timeout_share),
        0.48,
    );

    // The hysteresis lowers the image-error switches' mean |along-path error|: through the motor
    // model and the speed loop (method.md §10) 0.113-0.357 m against the paper form's
    // 0.275-0.553 m on the same seeds, a ratio of 0.20-0.61 on seeds 1-4 (bound 0.78, 28%);
    // on seed 5 the image error rises early on keys 18-22 (0.36-0.66 m before them) and the
    // ratio is 1.06 (with wheels that followed the command at once: 0.139-0.207 m, ratio
    // 0.31-0.643 on every seed). Over the seeds the mean is 0.55 of the paper form's (bound
    // 0.66, 20%).
    let below = ours
        .iter()
        .zip(&paper)
        .filter(|(o, p)| image_error_along(o) <= 0.78 * image_error_along(p))
        .count();
    assert!(below >= 4, "on {below} of 5 seeds");
    let mean = |runs: &[Metrics]| runs.iter().map(image_error_along).sum::<f64>();
    assert_at_most(
        "vpf / paper image-error switch along-path error",
        mean(&ours) / mean(&paper),
        0.66,
    );

    // The switches still come early on the whole, in both forms: mean signed along-path error
    // -0.220 to -0.105 m in ours (bound -0.087 m, 21%) and -0.543 to -0.248 m in the paper form
    // (bound -0.2 m, 24%): each segment starts short of where the previous key image was.
    assert_at_most(
        "vpf-6.2-rt mean along-path error at switches",
        worst(&ours, |m| m.switches.mean_along_path_error_m),
        -0.087,
    );
    assert_at_most(
        "paper-6.2-rt mean along-path error at switches",
        worst(&paper, |m| m.switches.mean_along_path_error_m),
        -0.2,
    );

    // Largest |along-path error| at a switch: 0.273-0.556 m in ours (bound 0.67 m, 20%) and
    // 0.420-0.857 m in the paper form (bound 1.03 m, 20%).
    assert_at_most(
        "vpf-6.2-rt max |along-path error| at switches",
        worst(&ours, |m| m.switches.max_abs_along_path_error_m),
        0.67,
    );
    assert_at_most(
        "paper-6.2-rt max |along-path error| at switches",
        worst(&paper, |m| m.switches.max_abs_along_path_error_m),
        1.03,
    );
}
