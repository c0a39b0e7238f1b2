//! The link faults over the whole 6.2 RT route, seeds 1-5 in parallel: a lossy link (1% byte
//! loss, a bit flip in 1e-3 of the bytes, both ways) under both forms, and outages of 0.1, 0.5, 2
//! and 10 s. Each bound is the worst of the 5 seeds measured with at least 20% margin (the
//! figures are in the comments; the README gives the 20-seed figures of `vpf sim --runs 20`).

use std::collections::HashMap;
use std::sync::{Mutex, OnceLock};
use vpf_host::sim::metrics::Metrics;
use vpf_protocol::FaultCode;
use vpf_tests::{assert_at_most, builtin_world, mean_of, parallel_runs, worst};

/// Seeds per scenario (a run of the 54 m route takes about 0.3 s here; 20 seeds of the eight
/// scenarios took two minutes on two shared cores).
const RUNS: usize = 5;

/// The runs of a built-in, computed once per test binary.
fn runs(name: &str) -> Vec<Metrics> {
    static CACHE: OnceLock<Mutex<HashMap<String, Vec<Metrics>>>> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(HashMap::new()));
    if let Some(r) = cache.lock().unwrap().get(name) {
        return r.clone();
    }
    let r = parallel_runs(&builtin_world(name), RUNS);
    cache.lock().unwrap().insert(name.to_string(), r.clone());
    r
}

/// The controller ran through its plan on every seed, and at most the last key image was missed
/// (RT stops short of it on some seeds, faults or not).
fn assert_finished_every_seed(name: &str, runs: &[Metrics]) {
    for m in runs {
        let last = (m.key_images_total - 1) as u16;
        assert!(
            m.controller_finished && m.missed_key_images.iter().all(|&k| k == last),
            "{name} seed {}: finished {}, missed {:?}",
            m.seed,
            m.controller_finished,
            m.missed_key_images
        );
    }
}

/// True when the firmware reported `code` during the run.
fn has_fault(m: &Metrics, code: FaultCode) -> bool {
    m.firmware_faults.iter().any(|f| f.code == code)
}

#[test]
fn a_lossy_link_costs_frames_but_every_seed_of_both_forms_runs_to_the_end_of_its_plan() {
    // No link timeout on any seed: the host's Heartbeat every 50 ms gets through where a run of
    // lost measurement frames does not; `PlanFrom` makes a lost first segment be asked for again.
    for (form, ratio_bound) in [("paper", 1.5), ("vpf", 1.5)] {
        let lossy_name = format!("faults-lossy-link-{form}-6.2-rt");
        let lossy = runs(&lossy_name);
        let clean = runs(&format!("{form}-6.2-rt"));
        for m in &lossy {
            assert!(
                m.controller_finished,
                "{lossy_name} seed {} did not finish",
                m.seed
            );
            for d in [&m.link.host_to_mcu, &m.link.mcu_to_host] {
                assert!(d.frames_consistent && d.frames_lost > Some(0), "{d:?}");
                assert!(
                    d.bytes_dropped_on_line > 0 && d.bytes_bit_flipped > 0,
                    "{d:?}"
                );
                assert_eq!(d.bytes_dropped_outage + d.bytes_dropped_in_burst, 0);
            }
            // The firmware reports the frames it dropped; the host hears most of the reports.
            assert!(has_fault(m, FaultCode::BadFrames), "seed {}", m.seed);
            let (sent, heard) = (m.firmware_faults.len(), m.faults_received_by_host.len());
            assert!(
                heard > 0 && heard <= sent,
                "seed {}: {heard} of {sent}",
                m.seed
            );
            assert_eq!(m.link_outages.len(), 0);
            assert!(
                !has_fault(m, FaultCode::LinkTimeout),
                "{lossy_name} seed {}",
                m.seed
            );
            assert!(
                !m.missed_key_images.contains(&0),
                "{lossy_name} seed {}",
                m.seed
            );
        }
        // Completed on every seed the fault-free run completed.
        for (l, c) in lossy.iter().zip(&clean) {
            assert_eq!(l.seed, c.seed);
            eprintln!(
                "{lossy_name} seed {}: completed {} (fault-free {}), mean {:.4} m (fault-free {:.4} m)",
                l.seed, l.completed, c.completed, l.mean_position_error_m, c.mean_position_error_m
            );
            assert!(l.completed || !c.completed, "{lossy_name} seed {}", l.seed);
        }
        if form == "vpf" {
            // The key-crossing switch (method.md §7.18) ends each segment at its key image, so
            // the vpf form completes every seed on the lossy link: it stops 0.047-0.116 m from the
            // last key image (bound 0.14 m, 20%; seeds 1-20: 20/20, 0.019-0.135 m).
            for m in &lossy {
                assert!(m.completed, "{lossy_name} seed {}", m.seed);
            }
            assert_at_most(
                &format!("{lossy_name} final distance to the last key image"),
                worst(&lossy, |m| m.final_distance_to_last_key_m),
                0.14,
            );
        }
        // Ratio of the mean errors, seeds 1-5: 1.055 in the vpf form, 1.134 in the paper's (the
        // goal 1.5 is the bound; seeds 1-20: 1.05 and 1.12).
        let ratio = mean_of(&lossy, |m| m.mean_position_error_m)
            / mean_of(&clean, |m| m.mean_position_error_m);
        eprintln!("{lossy_name}: ratio of the mean errors {ratio:.3}");
        assert_at_most(&format!("{form} mean error ratio"), ratio, ratio_bound);
    }
}

#[test]
fn an_outage_shorter_than_the_link_timeout_does_not_stop_the_controller() {
    // Measured: no stop on any seed; mean error ratio to the fault-free runs 1.00; worst final
    // distance 0.333 m through the motor model and the speed loop (method.md §10; 0.204 m with
    // wheels that followed the command at once; bound 0.40 m, 20%).
    let name = "faults-link-outage-0.1s";
    let cut = runs(name);
    let clean = runs("vpf-6.2-rt");
    assert_finished_every_seed(name, &cut);
    for m in &cut {
        let o = &m.link_outages[0];
        assert!(
            !o.controller_stopped && o.stop_s.is_none(),
            "seed {}: {o:?}",
            m.seed
        );
        assert!(!has_fault(m, FaultCode::LinkTimeout), "seed {}", m.seed);
        assert_eq!(m.stop_time_after_link_loss_s, None);
        // The outage cut both directions: bytes were lost each way, and the MCU last heard the
        // host within the 100 ms window's first byte times.
        assert!(m.link.host_to_mcu.bytes_dropped_outage > 0);
        assert!(m.link.mcu_to_host.bytes_dropped_outage > 0);
        let last = o.last_byte_to_mcu_s.unwrap_or(f64::NAN);
        assert!((59.9..=60.01).contains(&last), "seed {}: {o:?}", m.seed);
    }
    assert_at_most(
        "final distance",
        worst(&cut, |m| m.final_distance_to_last_key_m),
        0.40,
    );
    let ratio =
        mean_of(&cut, |m| m.mean_position_error_m) / mean_of(&clean, |m| m.mean_position_error_m);
    assert_at_most("mean error ratio", ratio, 1.2);
}

#[test]
fn a_longer_outage_stops_the_wheels_within_0_4_s_and_the_host_restarts_the_route() {
    // Measured on every seed and length: from the last byte the MCU received to both wheels
    // standing 0.26-0.27 s; running again 0.10 s after the end of the outage; mean error 0.96-0.98
    // of the fault-free runs'; worst final distance 0.366 m (RT stops 0.30-0.37 m short of the
    // last key image on 4 of the 15 runs, 0.10-0.20 m on the fault-free runs of these seeds).
    let clean = runs("vpf-6.2-rt");
    for length in ["0.5", "2", "10"] {
        let name = format!("faults-link-outage-{length}s");
        let cut = runs(&name);
        assert_finished_every_seed(&name, &cut);
        for m in &cut {
            let o = &m.link_outages[0];
            let what = format!("{name} seed {}: {o:?}", m.seed);
            assert!(o.controller_stopped, "{what}");
            let stop_s = o.time_to_standstill_s.unwrap_or(f64::INFINITY);
            // The requirement is 0.4 s; the bound is the worst seed's 0.27 s with 20% margin.
            assert_at_most(&what, stop_s, 0.33);
            assert_eq!(m.stop_time_after_link_loss_s, Some(stop_s));
            // The stop is the link timeout's (200 ms after the last frame), reported by the
            // firmware while the link was down, so the host did not hear that report.
            let timeouts: Vec<f64> = m
                .firmware_faults
                .iter()
                .filter(|f| f.code == FaultCode::LinkTimeout)
                .map(|f| f.t_s)
                .collect();
            assert_eq!(timeouts.len(), 1, "{what}");
            assert!(
                (o.start_s..o.start_s + 0.25).contains(&timeouts[0]),
                "{what}"
            );
            assert!(
                !m.faults_received_by_host
                    .iter()
                    .any(|f| f.code == FaultCode::LinkTimeout),
                "{what}"
            );
            let resumed_after_s = o.resumed_s.unwrap_or(f64::INFINITY) - o.end_s;
            assert!((0.0..=0.15).contains(&resumed_after_s), "{what}");
        }
        assert_at_most(
            &format!("{name} final distance"),
            worst(&cut, |m| m.final_distance_to_last_key_m),
            0.44,
        );
        let ratio = mean_of(&cut, |m| m.mean_position_error_m)
            / mean_of(&clean, |m| m.mean_position_error_m);
        assert_at_most(&format!("{name} mean error ratio"), ratio, 1.2);
    }
}
