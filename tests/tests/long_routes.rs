//! A long route's first 200 key images (about 300 m: a 250 m straight, a bend of 0.5 rad there and
//! back, and on), seeds 1-5, in the paper's form (`long-paper-1km-rt`) and the project's
//! (`long-vpf-1km-rt`), through the whole loop under a generated field of points. The paper's
//! reference (13), anchored at m(0) and reaching 0 at tau, hands the heading error at a key image
//! to the next one with the sign turned (a flip gain near -1, method.md §7.15), and on the
//! straight it swings into oscillations; the reference over half the span damps it. Every bound
//! keeps a margin of at least 20% over the worst seed measured (or is the goal where that is
//! looser); the measured range is stated beside it. The whole kilometre of the vpf form is run
//! too, against the goals and the final stop at the last key image.

use vpf_host::sim::metrics::Metrics;
use vpf_tests::{
    assert_at_least, assert_at_most, assert_completed, best, builtin_world, run_world, worst,
};

/// Key images of the shortened route.
const KEYS: usize = 200;

fn runs(name: &str) -> Vec<Metrics> {
    let world = builtin_world(name);
    (1..=5)
        .map(|seed| run_world(&world, KEYS, seed).metrics)
        .collect()
}

fn gain(m: &Metrics) -> f64 {
    m.switches.heading_flip_gain
}

#[test]
fn on_a_long_straight_the_vpf_form_does_not_oscillate_and_the_paper_form_does() {
    // The two forms on the two cores.
    let (ours, theirs) = std::thread::scope(|scope| {
        let ours = scope.spawn(|| runs("long-vpf-1km-rt"));
        let theirs = runs("long-paper-1km-rt");
        (ours.join().expect("the vpf form's runs"), theirs)
    });
    for m in ours.iter().chain(&theirs) {
        eprintln!(
            "{} seed {}: mean {:.4} m, max {:.4} m, heading max {:.4} rad, flip gain {:.3}, \
             timeout share {:.3}, along-path error at switches {:.3} m",
            m.scenario,
            m.seed,
            m.mean_position_error_m,
            m.max_position_error_m,
            m.max_angular_error_rad,
            gain(m),
            m.switches.timeout_share,
            m.switches.mean_along_path_error_m
        );
        assert_completed(m);
        assert_eq!(m.key_images_total, KEYS);
    }
    // The goals: max 0.10 m (measured 0.022-0.032 m), heading 0.15 rad (0.039-0.046 rad),
    // mean 1.5 cm (0.53-0.55 cm), with the key-crossing switch (method.md §7.18; with the
    // image-error switch 0.029-0.036 m, 0.047-0.069 rad, 0.57-0.62 cm).
    assert_at_most(
        "vpf max position error",
        worst(&ours, |m| m.max_position_error_m),
        0.10,
    );
    assert_at_most(
        "vpf max heading error",
        worst(&ours, |m| m.max_angular_error_rad),
        0.15,
    );
    assert_at_most(
        "vpf mean position error",
        worst(&ours, |m| m.mean_position_error_m),
        0.015,
    );
    // The mechanism: flip gain -0.913 to -0.962 in the paper's form (bound: at most -0.74),
    // -0.44 to -0.57 with the reference over half the span and the key-crossing switch (-0.564
    // to -0.675 with the image-error switch; bound: at least -0.79).
    assert_at_most("paper flip gain", worst(&theirs, gain), -0.74);
    assert_at_least("vpf flip gain", best(&ours, gain), -0.79);
    // And its effect: the paper form swings to 0.095-0.406 m (bound: at least 0.075 m on every
    // seed, 21% under the smallest), 2.6-12 times the vpf form's largest error (0.029-0.036 m).
    assert_at_least(
        "paper max position error",
        best(&theirs, |m| m.max_position_error_m),
        0.075,
    );
}

/// The whole 1 km route of `name`, seeds 1-5, on the two cores.
fn whole_route(name: &str) -> Vec<Metrics> {
    let world = builtin_world(name);
    let keys = world.scenario.keys.count;
    let (low, high) = std::thread::scope(|scope| {
        let low = scope.spawn(|| {
            (1..=3)
                .map(|seed| run_world(&world, keys, seed).metrics)
                .collect::<Vec<_>>()
        });
        let high: Vec<Metrics> = (4..=5)
            .map(|seed| run_world(&world, keys, seed).metrics)
            .collect();
        (low.join().expect("seeds 1-3"), high)
    });
    low.into_iter().chain(high).collect()
}

#[test]
fn the_whole_kilometre_in_the_vpf_form_meets_the_goals_and_ends_at_the_last_key_image() {
    let ours = whole_route("long-vpf-1km-rt");
    for m in &ours {
        eprintln!(
            "{} seed {}: completed {}, final distance {:.3} m, mean {:.4} m, max {:.4} m, heading \
             max {:.4} rad, flip gain {:.3}",
            m.scenario,
            m.seed,
            m.completed,
            m.final_distance_to_last_key_m,
            m.mean_position_error_m,
            m.max_position_error_m,
            m.max_angular_error_rad,
            gain(m)
        );
        // The key-crossing switch (method.md §7.18) ends every segment at its key image, the
        // last one too: every seed completes. Every switch to a next key image is a key
        // crossing (658-659 per seed; none by the timeout).
        assert_completed(m);
        assert_eq!(m.switches.timeout, 0, "seed {}", m.seed);
    }
    // Switches +0.029 to +0.030 m past their key images on the mean (bound 0.036 m, 20%).
    assert_at_most(
        "mean along-path error at the switches",
        worst(&ours, |m| m.switches.mean_along_path_error_m),
        0.036,
    );
    // Stopped 0.040-0.067 m from the last key image (bound 0.085 m, 27%; 0.068-0.237 m with the
    // image-error switch and the final approach, when the bound was 0.285 m).
    assert_at_most(
        "final distance to the last key image",
        worst(&ours, |m| m.final_distance_to_last_key_m),
        0.085,
    );
    // The goals: max 0.10 m (measured 0.034-0.045 m), mean 1.5 cm (0.53-0.56 cm), heading
    // 0.15 rad (0.113-0.121 rad, on the 5 m U-turn, method.md §7.17; the bound is 0.145 rad, 20%
    // over the worst: with the image-error switch it was 0.105-0.148 rad, under 2% from the
    // goal).
    assert_at_most(
        "vpf max position error",
        worst(&ours, |m| m.max_position_error_m),
        0.10,
    );
    assert_at_most(
        "vpf mean position error",
        worst(&ours, |m| m.mean_position_error_m),
        0.015,
    );
    assert_at_most(
        "vpf max heading error",
        worst(&ours, |m| m.max_angular_error_rad),
        0.145,
    );
    // No oscillation over the whole route: flip gain +0.03 to +0.08 (-0.10 to -0.20 with the
    // image-error switch; bound: at least -0.40).
    assert_at_least("vpf flip gain", best(&ours, gain), -0.40);
}
