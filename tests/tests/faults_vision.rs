//! Vision faults through the whole loop (method.md §7.11, §7.13): features lost for longer than
//! `measurement_stop_ms` stop the robot, which holds still until they return, then resumes with
//! no omega step beyond the run's normal ones and completes the route; an occlusion shorter than
//! the stop time only costs a moment on feedforward; `min_inliers` refuses measurements with the
//! right reason. Seeds 1-5; every bound states the measured range and its margin.

use vpf_host::sim::measure::measure;
use vpf_host::sim::metrics::Metrics;
use vpf_host::sim::render::render_noise_free;
use vpf_host::sim::run::{prepare, RunOptions, World};
use vpf_host::sim::scenario::vision_faults::{PointDrop, Span};
use vpf_host::sim::scenario::{Scenario, DEFAULT_MIN_INLIERS};
use vpf_host::sim::stop_metrics::WHEEL_SETTLE_S;
use vpf_protocol::MeasurementFlags;
use vpf_tests::{
    assert_at_least, assert_at_most, builtin_world, run_world, worst, ALL_KEYS, SEEDS,
};

const STARVATION: &str = "faults-vision-starvation-stop";
const SHORT: &str = "faults-vision-occlusion-short";
const FAULT_FREE: &str = "vpf-6.2-ffrtw";

/// The one occlusion of a built-in: (from, to) since Start [s].
fn occlusion_s(world: &World) -> (f64, f64) {
    let sc = &world.scenario;
    match sc.vision_faults.occlusion_spans(&sc.origin).unwrap()[..] {
        [Span::Time { from_s, to_s }] => (from_s, to_s),
        ref other => panic!("{}: one occlusion in time expected: {other:?}", sc.name),
    }
}

/// Time for the drive to stop from v_max at the wheel acceleration limit [s].
fn deceleration_s(world: &World) -> f64 {
    let p = world.base_params;
    f64::from(p.v_max_mps) / f64::from(p.drive.wheel_radius_m * p.drive.max_wheel_accel_radps2)
}

#[test]
fn starvation_stops_after_the_stop_time_and_holds_still_until_features_return() {
    let world = builtin_world(STARVATION);
    let (lost_s, back_s) = occlusion_s(&world);
    let stop_s = f64::from(world.base_params.measurement_stop_ms) * 1e-3;
    let frame_s = 1.0 / world.scenario.rates.camera_hz;
    let decel_s = deceleration_s(&world);
    for seed in SEEDS {
        let out = run_world(&world, ALL_KEYS, seed);
        let loss = &out.metrics.measurement_loss;
        assert_eq!((loss.stops, loss.resumes), (1, 1), "seed {seed}: {loss:?}");
        // The stop comes measurement_stop_ms after the last valid frame's capture, which is at
        // most one frame period before the loss: measured 1.01 s after it on every seed.
        let stop_after_s = loss.stop_times_s[0] - lost_s;
        assert_at_least("stop after the loss", stop_after_s, stop_s - frame_s);
        // Standstill within the stop time, the deceleration from v_max (0.606 s) and 0.1 s of
        // margin (ticks, frames, latency): measured 1.56 s, bound 1.71 s (9%).
        let standstill_s = stop_after_s + loss.max_time_to_standstill_s;
        assert_at_most(
            &format!("seed {seed} standstill after the loss"),
            standstill_s,
            stop_s + decel_s + 0.1,
        );
        // Holding: from the first standing tick to the resume the wheels are commanded 0 and,
        // once they settled (the motor's response, WHEEL_SETTLE_S), the robot does not move at
        // all.
        let settle =
            (WHEEL_SETTLE_S * f64::from(world.scenario.rates.controller_hz)).round() as usize;
        let held: Vec<_> = out
            .records
            .iter()
            .filter(|r| r.measurement_lost)
            .skip_while(|r| r.v_mps != 0.0 || r.omega_radps != 0.0)
            .skip(settle)
            .collect();
        assert!(held.len() > 200, "seed {seed}: {} ticks held", held.len());
        assert!(
            held.iter()
                .all(|r| r.v_mps == 0.0 && r.omega_radps == 0.0 && r.pose == held[0].pose),
            "seed {seed}: the robot moved while holding"
        );
        assert_eq!(loss.distance_while_standing_m, 0.0, "seed {seed}");
        // Not before the features return, and with the first frame after (one frame period,
        // the 10 ms latency, a tick): measured 0.05 s after, bound 0.1 s.
        let resume_after_s = loss.resume_times_s[0] - back_s;
        assert_at_least("resume after the features return", resume_after_s, 0.0);
        assert_at_most(
            &format!("seed {seed} resume after the features return"),
            resume_after_s,
            frame_s + 0.06,
        );
    }
}

#[test]
fn starvation_resumes_without_an_omega_step_and_follows_the_route_as_without_it() {
    let outs: Vec<_> = SEEDS
        .map(|seed| run_world(&builtin_world(STARVATION), ALL_KEYS, seed))
        .collect();
    let runs: Vec<Metrics> = outs.iter().map(|o| o.metrics.clone()).collect();
    let fault_free = builtin_world(FAULT_FREE);
    let mut worst_extra_m: f64 = 0.0;
    for (out, m) in outs.iter().zip(&runs) {
        // The route is followed to its end; every key image is passed about as close as without
        // the fault (on seed 3 the fault-free run passes keys 27-29 within 1 cm of the 0.3 m reach
        // radius, and the stop moves them past it, so `completed` is not asked for).
        assert!(m.controller_finished, "seed {}", m.seed);
        let twin = run_world(&fault_free, ALL_KEYS, m.seed);
        for (a, b) in out.key_closest_m.iter().zip(&twin.key_closest_m) {
            worst_extra_m = worst_extra_m.max(a - b);
        }
        let loss = &m.measurement_loss;
        // The reference restarts at the new m and v ramps up from rest: the law's omega step at
        // the resume (0.000320-0.000360 rad/s) is below the same run's largest step away from
        // the fault (0.00124-0.00563 rad/s).
        assert!(
            loss.max_law_omega_step_at_resume_radps < loss.max_law_omega_step_away_radps,
            "seed {}: resume step {} vs {} away from the fault",
            m.seed,
            loss.max_law_omega_step_at_resume_radps,
            loss.max_law_omega_step_away_radps
        );
    }
    // Measured at most 0.033 m farther than the fault-free run (bound 0.04 m, 21%).
    assert_at_most(
        "closest approach beyond the fault-free run's",
        worst_extra_m,
        0.04,
    );
    // Measured 0.000320-0.000360 rad/s (bound 0.00045, 25%).
    assert_at_most(
        "law step at the resume",
        worst(&runs, |m| {
            m.measurement_loss.max_law_omega_step_at_resume_radps
        }),
        0.00045,
    );
    // Measured mean 0.0546-0.115 m (bound 0.138 m, 20%); the fault-free twin's is
    // 0.0476-0.0933 m on the same seeds: FF+RTw's weak RT term (k_t 0.003) takes several
    // segments to remove what the robot drifted while on feedforward and stopping.
    assert_at_most(
        "mean position error with a stop",
        worst(&runs, |m| m.mean_position_error_m),
        0.138,
    );
}

#[test]
fn a_short_occlusion_drives_on_feedforward_without_stopping() {
    let world = builtin_world(SHORT);
    let fault_free = builtin_world(FAULT_FREE);
    let (lost_s, back_s) = occlusion_s(&world);
    let timeout_s = f64::from(world.base_params.measurement_timeout_ms) * 1e-3;
    let mut worst_extra = (0.0_f64, 0_u64, 0_usize);
    for seed in SEEDS {
        let out = run_world(&world, ALL_KEYS, seed);
        let m = &out.metrics;
        let loss = &m.measurement_loss;
        assert_eq!(loss.stops, 0, "seed {seed}: {loss:?}");
        assert!(out.records.iter().all(|r| !r.measurement_lost));
        assert!(m.controller_finished, "seed {seed}");
        // On feedforward from the timeout to the first frame after the occlusion: measured
        // 0.39 s of the 0.6 s occlusion on every seed.
        let ff_s = loss.feedforward_only_s;
        assert_at_least("feedforward only", ff_s, back_s - lost_s - timeout_s);
        assert_at_most("feedforward only", ff_s, back_s - lost_s - timeout_s + 0.1);
        // The robot keeps its speed through the occlusion (v of (16) is at least 0.2 m/s).
        let slowest = out
            .records
            .iter()
            .filter(|r| (lost_s..back_s + 1.0).contains(&r.t_s))
            .map(|r| r.v_mps)
            .fold(f64::INFINITY, f64::min);
        assert_at_least(&format!("seed {seed} speed"), slowest, 0.15);
        // Every key image passed as closely as without the occlusion, within 3 cm (measured at
        // most 0.0242 m farther, 24%). The fault-free twin passes two key images of seed 3
        // within 8 mm of the 0.3 m reach radius, so the occlusion can tip that seed over it.
        let twin = run_world(&fault_free, ALL_KEYS, seed);
        for (k, (&a, &b)) in out
            .key_closest_m
            .iter()
            .zip(&twin.key_closest_m)
            .enumerate()
        {
            if a - b > worst_extra.0 {
                worst_extra = (a - b, seed, k);
            }
        }
    }
    eprintln!("closest approach beyond the fault-free run's: {worst_extra:?}");
    // Measured at most 0.0576 m beyond it through the motor model and the speed loop
    // (method.md §10; 0.0402 m with wheels that followed the command at once; bound 0.07 m,
    // 21%).
    assert_at_most(
        "closest approach beyond the fault-free run's",
        worst_extra.0,
        0.07,
    );
}

/// `paper-6.2-rt` on a short route with `min_inliers` set (None: the file without it).
fn with_min_inliers(min_inliers: Option<usize>) -> World {
    let text = vpf_host::sim::scenario::BUILTINS
        .iter()
        .find(|(n, _)| *n == "paper-6.2-rt")
        .map(|(_, t)| *t)
        .unwrap();
    let text = match min_inliers {
        Some(n) => text.replace("min_inliers = 8", &format!("min_inliers = {n}")),
        None => text.replace("min_inliers = 8", ""),
    };
    let sc = Scenario::from_toml(&text, "paper-6.2-rt (min_inliers changed)").unwrap();
    World::build(&sc, std::path::Path::new(".")).unwrap()
}

#[test]
fn min_inliers_flags_measurements_invalid_as_too_few_features() {
    // The scenario's rule reaches the estimator: a frame at key 1 of the 12-point scene (every
    // point in view) is valid with 8, refused with 13, and with the default 30.
    for (min_inliers, valid) in [(Some(8), true), (Some(13), false), (None, false)] {
        let world = with_min_inliers(min_inliers);
        let setup = prepare(&world, &RunOptions::default()).unwrap();
        let wanted = min_inliers.unwrap_or(DEFAULT_MIN_INLIERS);
        assert_eq!(setup.estimator.min_inliers, wanted);
        let keys = &setup.memory.keys;
        let pose = keys[1].pose.offset(0.05, -0.5, 0.02);
        let frame = render_noise_free(&world.camera, &world.scene, &pose, 0.0);
        let m = measure(&setup.estimator, keys, 2, &frame);
        assert_eq!(m.flags.is_valid(), valid, "min_inliers {wanted}: {m:?}");
        if !valid {
            assert_eq!(m.flags.0, MeasurementFlags::TOO_FEW_FEATURES, "{m:?}");
        }
    }
    // Through the loop: every frame refused, the robot stops for lost measurements after the
    // stop time and stands still to the time limit.
    let world = with_min_inliers(Some(13));
    let out = run_world(&world, 4, 1);
    let m = &out.metrics;
    assert!(m.frames > 0 && m.frames_invalid == m.frames, "{m:?}");
    assert_eq!(m.frames_used, 0);
    let loss = &m.measurement_loss;
    assert_eq!((loss.stops, loss.resumes), (1, 0), "{loss:?}");
    let stop_s = f64::from(world.base_params.measurement_stop_ms) * 1e-3;
    assert_at_most("stop after Start", loss.stop_times_s[0], stop_s + 0.02);
    assert_eq!(loss.distance_while_standing_m, 0.0);
    assert!(!m.completed && !m.controller_finished);
}

#[test]
fn a_drop_below_min_inliers_stops_the_robot_for_good() {
    // From 10 s on only 6 of the 12 points are seen, fewer than min_inliers = 8: the robot
    // stops and stands to the time limit; before the drop the run is normal.
    let mut sc = Scenario::builtin("paper-6.2-rt").unwrap().unwrap();
    sc.vision_faults.point_drop = Some(PointDrop {
        from_s: Some(10.0),
        from_m: None,
        keep_points: 6,
    });
    sc.time_limit_s = 20.0;
    let world = World::build(&sc, std::path::Path::new(".")).unwrap();
    let out = run_world(&world, ALL_KEYS, 2);
    let loss = &out.metrics.measurement_loss;
    assert_eq!((loss.stops, loss.resumes), (1, 0), "{loss:?}");
    let stop_after_s = loss.stop_times_s[0] - 10.0;
    assert!(
        (0.9..=1.05).contains(&stop_after_s),
        "stop {stop_after_s} s after the drop"
    );
    assert_eq!(loss.distance_while_standing_m, 0.0);
    assert!(out
        .records
        .iter()
        .filter(|r| r.t_s < 10.0)
        .all(|r| !r.measurement_timeout && !r.measurement_lost));
}

#[test]
fn the_stop_and_resume_hold_for_eg_and_for_rt() {
    // The same 4 s occlusion on the EG twin of 6.1 and on the paper's 6.2 RT form: one stop, no
    // motion while standing, a resume whose law omega step stays below the run's normal steps
    // (EG 0-0.0024 against 0.18-0.44 rad/s, RT 0.040-0.091 against 0.38-0.45 rad/s on seeds
    // 1-3), and the controller runs its plan to the end.
    for name in ["vpf-6.1-eg", "paper-6.2-rt"] {
        let mut sc = Scenario::builtin(name).unwrap().unwrap();
        sc.vision_faults = builtin_world(STARVATION).scenario.vision_faults;
        let world = World::build(&sc, std::path::Path::new(".")).unwrap();
        for seed in 1..=3 {
            let m = run_world(&world, ALL_KEYS, seed).metrics;
            let loss = &m.measurement_loss;
            assert_eq!(
                (loss.stops, loss.resumes),
                (1, 1),
                "{name} {seed}: {loss:?}"
            );
            assert_eq!(loss.distance_while_standing_m, 0.0, "{name} {seed}");
            assert!(
                loss.max_law_omega_step_at_resume_radps < loss.max_law_omega_step_away_radps,
                "{name} seed {seed}: {loss:?}"
            );
            assert!(m.controller_finished, "{name} seed {seed}");
        }
    }
}
