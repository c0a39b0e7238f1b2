//! Restarts of either end of the link in the middle of the 6.2 RT route, through the whole loop,
//! seeds 1-5, the paper's form and ours (method.md §7.13): the host program restarting twice for
//! 0.5 s (longer than the link timeout, so the controller stops each time) and the MCU resetting
//! twice for 0.1 s. Each run is compared with the fault-free run of its form on the same seed.
//! Bounds keep at least 20% margin over the worst seed measured; the measured values are beside
//! them.

use vpf_host::sim::metrics::Metrics;
use vpf_host::sim::restarts::SessionAccounting;
use vpf_host::sim::run::World;
use vpf_host::sim::scenario::restarts::RestartsSection;
use vpf_host::sim::scenario::Scenario;
use vpf_tests::{
    assert_at_most, assert_completed, assert_followed_to_the_last_segment, runs_of, runs_of_world,
};

/// `base` (a built-in) with the restarts of the built-in `faults` scenario.
fn with_restarts_of(base: &str, faults: &str) -> World {
    let restarts: RestartsSection = Scenario::builtin(faults).unwrap().unwrap().restarts;
    let mut s = Scenario::builtin(base).unwrap().unwrap();
    s.restarts = restarts;
    World::build(&s, std::path::Path::new(".")).unwrap()
}

/// Every run's session counts are `expected` (host sessions, MCU boots, MCU resets seen, routes
/// adopted, configures), and its frame accounting is consistent.
fn assert_sessions<'a>(runs: impl Iterator<Item = &'a Metrics>, expected: [u32; 5]) {
    for m in runs {
        let s: &SessionAccounting = &m.session;
        let got = [
            s.host_sessions,
            s.mcu_boots,
            s.mcu_resets_seen,
            s.routes_adopted,
            s.configures,
        ];
        assert_eq!(got, expected, "seed {}: {s:?}", m.seed);
        assert!(m.frames_accounting_consistent, "seed {}", m.seed);
    }
}

/// Each faulty run against the fault-free run of the same seed: mean position error at most
/// `ratio_bound` times it.
fn compare(name: &str, faulty: &[Metrics], clean: &[Metrics], ratio_bound: f64) {
    for (f, c) in faulty.iter().zip(clean) {
        assert_eq!(f.seed, c.seed);
        let ratio = f.mean_position_error_m / c.mean_position_error_m;
        eprintln!(
            "{name} seed {}: mean {:.4} m vs {:.4} m fault-free (x{ratio:.2}), final {:.3} m, missed {:?}",
            f.seed, f.mean_position_error_m, c.mean_position_error_m, f.final_distance_to_last_key_m, f.missed_key_images
        );
        assert_at_most(
            &format!("{name} seed {} error ratio", f.seed),
            ratio,
            ratio_bound,
        );
    }
}

#[test]
fn a_restarted_host_resumes_the_route_without_configuring_it_again() {
    let ours = runs_of("faults-host-restart");
    let paper = runs_of_world(&with_restarts_of("paper-6.2-rt", "faults-host-restart"));
    // Two new sessions, each adopting the running route: one Configure in all.
    assert_sessions(ours.iter().chain(&paper), [3, 1, 0, 2, 1]);
    // Ours completes every seed, as without faults (mean 0.019-0.025 m against 0.019-0.024 m
    // fault-free with the key-crossing switch; ratio at most 1.05, bound 1.5).
    for m in &ours {
        assert_completed(m);
    }
    compare("vpf host restart", &ours, &runs_of("vpf-6.2-rt"), 1.5);
    // The paper's form stops short of the last key image as it does without faults (fault-free
    // 0.145-0.499 m from it, here 0.152-0.692 m; bound 0.84 m, 21%); mean 0.0175-0.0248 m
    // against 0.0172-0.0327 m (ratio at most 1.33 on seed 2, bound 1.6).
    for m in &paper {
        assert_followed_to_the_last_segment(m, 0.84);
    }
    compare("paper host restart", &paper, &runs_of("paper-6.2-rt"), 1.6);
}

#[test]
fn after_an_mcu_reset_the_host_configures_again_and_the_route_resumes_where_it_was() {
    let ours = runs_of("faults-mcu-reset");
    let paper = runs_of_world(&with_restarts_of("paper-6.2-rt", "faults-mcu-reset"));
    // Two resets seen, each followed by a new Configure; no route to adopt after a reset.
    assert_sessions(ours.iter().chain(&paper), [1, 3, 2, 0, 3]);
    // Ours completes every seed with the key-crossing switch (method.md §7.18; with the
    // image-error switch seed 2 stopped 0.335 m from the last key image, 4 of 5 complete); mean
    // 0.019-0.024 m against 0.019-0.024 m fault-free (ratio at most 1.09, bound 1.5).
    // Without the resume at the segment time reached, seed 3 left the path by 8.6 m.
    for m in &ours {
        assert_completed(m);
    }
    compare("vpf MCU reset", &ours, &runs_of("vpf-6.2-rt"), 1.5);
    // The paper's form: final distance 0.025-0.589 m (bound 0.71 m, 20%), mean 0.0182-0.0342 m
    // against 0.0172-0.0327 m (ratio at most 1.25, bound 1.5).
    for m in &paper {
        assert_followed_to_the_last_segment(m, 0.71);
    }
    compare("paper MCU reset", &paper, &runs_of("paper-6.2-rt"), 1.5);
}
