//! Degraded inputs: a scene too sparse for the estimators is refused with a message (and a Monte
//! Carlo reports such seeds as failed runs and goes on), and a lossy serial line (bytes dropped
//! and bits flipped at random) still gives a complete run: the host repeats unanswered
//! Hello/Configure and the controller asks again for missing segments; every camera frame lost on
//! the way is accounted for.

use vpf_host::sim::montecarlo::{jobs, run_jobs, summarise_runs, FailedStage};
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
fn a_lossy_link_still_completes_and_every_lost_frame_is_accounted_for() {
    let mut sc = Scenario::builtin("paper-6.2-rt").unwrap().unwrap();
    sc.link.drop_probability = 0.002;
    sc.link.bit_flip_probability = 2e-4;
    let world = World::build(&sc, std::path::Path::new(".")).unwrap();
    let out = run(
        &world,
        &RunOptions {
            seed: Some(1),
            max_keys: Some(6),
            pixel_sigma_px: None,
        },
    )
    .unwrap();
    let m = &out.metrics;
    assert!(m.completed, "{m:?}");
    assert!(m.mean_position_error_m < 0.1);
    // Every camera frame is used or dropped for one cause, and the causes add up.
    assert!(m.frames_accounting_consistent, "{m:?}");
    assert_eq!(m.frames, m.frames_used + m.frames_dropped, "{m:?}");
    assert_eq!(
        m.frames_dropped,
        m.frames_invalid
            + m.frames_not_sent
            + m.frames_lost_on_link
            + m.frames_rejected_by_controller,
        "{m:?}"
    );
    let r = &m.frames_rejected;
    assert_eq!(
        m.frames_rejected_by_controller,
        r.not_running + r.other_target + r.old + r.invalid
    );
    assert!(
        m.frames_lost_on_link > 0,
        "the line should cost some frames: {m:?}"
    );
    // Per direction: the line's losses show up as lost frames and decoder rejections.
    for (name, d) in [
        ("host->mcu", &m.link.host_to_mcu),
        ("mcu->host", &m.link.mcu_to_host),
    ] {
        assert!(
            d.bytes_dropped > 0 && d.bytes_bit_flipped > 0,
            "{name}: {d:?}"
        );
        assert_eq!(
            d.frames_sent,
            d.frames_decoded + d.frames_lost.unwrap_or(u64::MAX),
            "{name}: {d:?}"
        );
        assert!(d.frames_lost > Some(0), "{name}: {d:?}");
        let rejected = d.frames_rejected_crc
            + d.frames_rejected_cobs
            + d.frames_rejected_oversize
            + d.frames_rejected_unknown;
        assert!(rejected > 0, "{name}: {d:?}");
    }
    // Measurement frames are a part of the host's frames.
    assert!(m.link.host_to_mcu.frames_lost >= Some(m.frames_lost_on_link));
}

#[test]
fn a_clean_link_loses_no_frame() {
    let base = Scenario::builtin("paper-6.2-rt").unwrap().unwrap();
    let world = World::build(&base, std::path::Path::new(".")).unwrap();
    let m = run(
        &world,
        &RunOptions {
            seed: Some(2),
            max_keys: Some(6),
            pixel_sigma_px: None,
        },
    )
    .unwrap()
    .metrics;
    for d in [&m.link.host_to_mcu, &m.link.mcu_to_host] {
        assert_eq!((d.bytes_dropped, d.bytes_bit_flipped), (0, 0), "{d:?}");
        // What was still on the line when the run ended is not lost.
        assert_eq!(
            d.frames_sent,
            d.frames_decoded + d.frames_in_flight,
            "{d:?}"
        );
        assert_eq!(d.frames_lost, Some(0), "{d:?}");
    }
    assert_eq!(m.frames_lost_on_link, 0);
    assert!(m.frames_accounting_consistent, "{m:?}");
    assert_eq!(m.frames, m.frames_used + m.frames_dropped);
}

#[test]
fn a_monte_carlo_reports_seeds_whose_set_up_fails_and_goes_on() {
    // A small cluster of points above the start of a straight path: seeds whose third key image
    // is too far along cannot build segment 2's m_ki.
    let text = r#"
name = "sparse"
description = "a small cluster of points seen from the start only"
seed = 1
[camera]
preset = "paper-6.2-paracatadioptric"
[scene]
points = [[-0.3, 0.8, 2.0], [0.0, 0.8, 2.0], [0.3, 0.8, 2.0], [-0.3, 1.0, 2.2], [0.0, 1.0, 2.1], [0.3, 1.0, 2.3], [-0.3, 1.2, 2.0], [0.0, 1.2, 2.4], [0.3, 1.2, 2.1], [0.1, 0.9, 2.5]]
[path]
start = { x_m = 0.0, y_m = 0.0, phi_rad = 0.0 }
primitives = [{ kind = "straight", length_m = 8.0 }]
[keys]
count = 3
min_spacing_m = 0.5
max_spacing_m = 2.5
[estimator]
# Ten points: below the default 30 inliers every frame would be refused.
min_inliers = 7
[controller]
mode = "rt"
measurement = "tt"
d_min_m = 0.5
"#;
    let sc = Scenario::from_toml(text, "test").unwrap();
    let world = World::build(&sc, std::path::Path::new(".")).unwrap();
    let jobs = jobs(&world, 6);
    let results = run_jobs(&world, &jobs, None, &|| {});
    let summary = summarise_runs("sparse", &results).unwrap();
    assert_eq!(summary.runs, 6);
    assert!(
        summary.failed_runs > 0 && summary.failed_runs < 6,
        "{summary:?}"
    );
    assert_eq!(summary.failures.len(), summary.failed_runs);
    for f in &summary.failures {
        assert_eq!(f.stage, FailedStage::SetUp);
        assert!(f.reason.contains("segment"), "{}", f.reason);
    }
    let level = &summary.levels[0];
    assert_eq!((level.runs, level.failed_runs), (6, summary.failed_runs));
    // The statistics are over the runs that produced metrics.
    assert!(level.metrics.contains_key("frames"));
    assert!(level.metrics.contains_key("link.host_to_mcu.bytes_sent"));
}
