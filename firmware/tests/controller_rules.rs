//! The controller's rules with scripted measurements: switching (image error, 1.1 tau, never
//! before tau), measurement filtering, failsafes (measurement and link timeouts, Stop), end of
//! route, plan starvation and rejected configurations.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::bench::{measurement, segment, Bench, TICK_US};
use vpf_firmware::config::ConfigError;
use vpf_firmware::{Controller, MeasurementUse};
use vpf_protocol::{
    ControlMode, ControlParams, ControllerState, FaultCode, MeasurementFlags, Segment, SwitchTiming,
};

fn two_segments() -> [Segment; 2] {
    [segment(1, 0.0, false), segment(2, 0.0, true)]
}

#[test]
fn image_error_rise_after_tau_switches_never_before() {
    // Image error rising all the time: the rule may only act after tau, on the second rise.
    let mut b = Bench::new(ControlParams::default(), &two_segments());
    let (t_switch, tau) = b.time_of_first_switch(&mut |t| Some((0.0, 100.0 + 10.0 * t)));
    eprintln!("rising error: switch at t = {t_switch:.3} s, tau = {tau:.3} s");
    assert!(t_switch > tau, "switched at {t_switch} <= tau {tau}");
    // Two camera frames after tau, plus the tick that acts on it.
    assert!(t_switch <= tau + 2.0 * 0.03 + 0.011, "late: {t_switch}");
    assert!(t_switch < 1.1 * tau);
    assert_eq!(b.c.target_index(), 2);
}

#[test]
fn decreasing_image_error_switches_at_1_1_tau() {
    let mut b = Bench::new(ControlParams::default(), &two_segments());
    let (t_switch, tau) = b.time_of_first_switch(&mut |t| Some((0.0, 500.0 - 10.0 * t)));
    eprintln!(
        "falling error: switch at t = {t_switch:.3} s, 1.1 tau = {:.3} s",
        1.1 * tau
    );
    assert!(
        t_switch > 1.1 * tau && t_switch <= 1.1 * tau + 0.011,
        "{t_switch}"
    );
}

#[test]
fn taught_distance_timing_waits_for_the_taught_spacing() {
    // Spacing 1.8 m > 1.1 d_min = 1.54 m: the paper's timer ends the segment before the key;
    // TaughtDistance waits until 1.1 * 1.8 m have been driven.
    let long = |last| Segment {
        taught_distance_m: 1.8,
        rotation_rad: 0.0,
        ..segment(if last { 2 } else { 1 }, 0.0, last)
    };
    let segments = [long(false), long(true)];
    let falling = |t: f32| Some((0.0, 500.0 - 10.0 * t));
    let paper = ControlParams::default();
    let (t_paper, tau) = Bench::new(paper, &segments).time_of_first_switch(&mut { falling });
    assert!(t_paper <= 1.1 * tau + 0.011, "paper timer at {t_paper}");
    let taught = ControlParams {
        switch_timing: SwitchTiming::TaughtDistance,
        ..paper
    };
    let mut b = Bench::new(taught, &segments);
    let driven_before_m = 1.1 * 1.8;
    let (t_taught, _) = b.time_of_first_switch(&mut { falling });
    // v ramps up from 0 over v_transition_s, so the distance takes longer than 1.98 m / v.
    let v = b.c.segment_plan().unwrap().v_mps;
    eprintln!("paper timer {t_paper:.3} s, taught distance {t_taught:.3} s (v {v:.3})");
    assert!(t_taught > driven_before_m / v, "{t_taught}");
    assert!(
        t_taught < driven_before_m / v + paper.v_transition_s,
        "{t_taught}"
    );
    // The image-error rule still acts first, and never before tau.
    let mut b = Bench::new(taught, &segments);
    let (t_rise, tau) = b.time_of_first_switch(&mut |t| Some((0.0, 100.0 + 10.0 * t)));
    assert!(t_rise > tau && t_rise < tau + 0.1, "{t_rise}");
}

#[test]
fn rt_fade_in_starts_omega_t_at_zero_with_zero_slope() {
    // A constant offset m = 0.05 against a reference started at m(0) = 0: zeta = 0.05 from the
    // second frame on. Without a fade-in omega_t jumps; with it, it rises smoothly from 0.
    let seg = [segment(1, 0.0, false), segment(2, 0.0, true)];
    let run = |fade_in: f32| {
        let mut first = true;
        let mut camera = |_t: f32| {
            let m = if first { 0.0 } else { 0.05 };
            first = false;
            Some((m, 100.0))
        };
        let params = ControlParams {
            rt_fade_in_fraction: fade_in,
            ..ControlParams::default()
        };
        let mut b = Bench::new(params, &seg);
        let mut omega_t = Vec::new();
        for _ in 0..30 {
            b.tick_with(&mut camera);
            omega_t.push(b.c.status().omega_t_radps);
        }
        omega_t
    };
    let hard = run(0.0);
    let faded = run(0.2);
    let step = |w: &[f32]| {
        w.windows(2)
            .map(|p| (p[1] - p[0]).abs())
            .fold(0.0, f32::max)
    };
    eprintln!(
        "largest omega_t step: {:.4} without fade-in, {:.4} with",
        step(&hard),
        step(&faded)
    );
    assert!(step(&hard) > 0.2, "{:?}", &hard[..6]);
    assert!(step(&faded) < 0.25 * step(&hard));
    assert!(faded[3].abs() < 0.05 * hard[3].abs().max(1e-6) + 1e-3);
}

#[test]
fn single_rises_do_not_switch() {
    // Error alternating up and down after tau (never two rises in a row): timer decides.
    let mut b = Bench::new(ControlParams::default(), &two_segments());
    let mut k = 0u32;
    let (t_switch, tau) = b.time_of_first_switch(&mut |_| {
        k += 1;
        Some((0.0, 100.0 + (k % 2) as f32))
    });
    assert!(
        t_switch > 1.1 * tau,
        "switched early at {t_switch} (tau {tau})"
    );
    // Same with the rises carried by invalid or foreign measurements: they are ignored (the stop
    // for lost measurements is put beyond the segment here).
    let params = ControlParams {
        measurement_stop_ms: 60_000,
        ..ControlParams::default()
    };
    let mut b = Bench::new(params, &two_segments());
    let mut seq = 1000;
    let tau = b.c.segment_plan().unwrap().tau_s;
    while b.c.status().t_segment_s <= tau + 0.2 {
        seq += 1;
        let mut bad = measurement(seq, 1, 0.0, seq as f32);
        bad.flags = MeasurementFlags::invalid(MeasurementFlags::TOO_FEW_FEATURES);
        assert_eq!(b.c.measurement(&bad, b.now_us), MeasurementUse::Invalid);
        seq += 1;
        let foreign = measurement(seq, 2, 0.0, seq as f32);
        assert_eq!(
            b.c.measurement(&foreign, b.now_us),
            MeasurementUse::OtherTarget
        );
        assert!(!b.tick_with(&mut |_| None).switched);
    }
}

#[test]
fn old_foreign_and_invalid_measurements_are_ignored() {
    let mut b = Bench::new(ControlParams::default(), &two_segments());
    for _ in 0..100 {
        b.tick_with(&mut |_| None);
    }
    let now = b.now_us;
    for (seq, target, m, expected) in [
        (10, 1, 0.05, MeasurementUse::Used),
        (10, 1, 0.5, MeasurementUse::Old),
        (9, 1, 0.5, MeasurementUse::Old),
        (11, 2, 0.5, MeasurementUse::OtherTarget),
    ] {
        let got = b.c.measurement(&measurement(seq, target, m, 50.0), now);
        assert_eq!(got, expected, "seq {seq} target {target}");
    }
    let mut nan = measurement(12, 1, f32::NAN, 50.0);
    assert_eq!(b.c.measurement(&nan, now), MeasurementUse::Invalid);
    nan.seq = 13;
    nan.m = 0.5;
    nan.f2 = f32::INFINITY;
    assert_eq!(b.c.measurement(&nan, now), MeasurementUse::Invalid);
    // The held measurement is still the first one: m(0) = 0.05 -> zeta = 0 at once.
    b.c.tick(now);
    let s = *b.c.status();
    assert!((s.m_d - 0.05).abs() < 1e-3, "m_d {}", s.m_d);
    assert!(s.omega_t_radps.abs() < 0.01, "omega_t {}", s.omega_t_radps);
}

#[test]
fn measurement_timeout_falls_back_to_feedforward() {
    let params = ControlParams {
        mode: ControlMode::FfRt,
        k_t: 0.5,
        ..ControlParams::default()
    };
    let mut b = Bench::new(params, &[segment(1, -0.05, false), segment(2, 0.0, true)]);
    let plan = b.c.segment_plan().unwrap();
    // Measurements with a lateral error until 1.5 s: omega_t is active.
    while b.t_s() < 1.5 {
        b.tick_with(&mut |t| Some((0.05 + 0.01 * t, 100.0)));
    }
    assert!(b.c.status().omega_t_radps.abs() > 1e-3);
    assert_eq!(b.c.faults() & FaultCode::MeasurementTimeout.bit(), 0);
    // Camera gone: within the timeout omega_t continues from the held measurement ...
    let lost_at = b.last_camera_us as f32 * 1e-6;
    while b.t_s() < lost_at + 0.24 {
        b.tick_with(&mut |_| None);
        assert_eq!(b.c.faults() & FaultCode::MeasurementTimeout.bit(), 0);
    }
    assert!(b.c.status().omega_t_radps.abs() > 1e-3);
    // ... after it omega_t = 0 and omega is the feedforward alone, with the fault bit up.
    while b.t_s() < lost_at + 0.30 {
        b.tick_with(&mut |_| None);
    }
    let s = *b.c.status();
    assert_ne!(b.c.faults() & FaultCode::MeasurementTimeout.bit(), 0);
    assert_eq!(s.omega_t_radps, 0.0);
    assert!(
        (s.omega_law_radps - plan.omega_bar_radps).abs() < 1e-6,
        "omega {} vs omega_bar {}",
        s.omega_law_radps,
        plan.omega_bar_radps
    );
    assert!(plan.omega_bar_radps > 0.0);
    assert_eq!(s.state, ControllerState::Running);
    // A measurement again: the fault clears and omega_t is back.
    b.tick_with(&mut |t| Some((0.05 + 0.01 * t, 100.0)));
    b.tick_with(&mut |_| None);
    assert_eq!(b.c.faults() & FaultCode::MeasurementTimeout.bit(), 0);
    assert!(b.c.status().omega_t_radps.abs() > 1e-3);
}

/// Wheel commands while stopping: every tick within the acceleration limit `accel`, and zero no
/// later than (largest wheel speed at the start of the stop) / accel + one tick.
fn check_stop(b: &mut Bench, accel: f32, mut during: impl FnMut(&mut Bench)) -> (f32, f32) {
    let dt = TICK_US as f32 * 1e-6;
    let w0 = b.c.status().wheels;
    let speed0 = w0.max_abs_radps();
    assert!(speed0 > 1.0, "not moving before the stop: {speed0}");
    let curvature0 = b.c.status().omega_radps / b.c.status().v_mps;
    let start_s = b.t_s();
    let mut prev = w0;
    let mut stopped_after = None;
    for _ in 0..1_000 {
        during(b);
        let cmd = b.tick_with(&mut |_| Some((0.0, 100.0)));
        let dl = (cmd.left_radps - prev.left_radps).abs();
        let dr = (cmd.right_radps - prev.right_radps).abs();
        assert!(
            dl <= accel * dt * 1.0001 && dr <= accel * dt * 1.0001,
            "accel {dl} {dr}"
        );
        if cmd.v_mps != 0.0 {
            // The stop keeps the path's curvature.
            assert!((cmd.omega_radps / cmd.v_mps - curvature0).abs() < 1e-3);
        }
        prev = b.c.status().wheels;
        if cmd.left_radps == 0.0 && cmd.right_radps == 0.0 {
            stopped_after = Some(b.t_s() - start_s);
            break;
        }
    }
    let took = stopped_after.expect("stopped");
    (took, speed0 / accel + dt)
}

#[test]
fn link_timeout_stops_within_the_deceleration_bound() {
    let params = ControlParams {
        mode: ControlMode::FfRt,
        ..ControlParams::default()
    };
    let mut b = Bench::new(params, &[segment(1, 0.05, false), segment(2, 0.0, true)]);
    while b.t_s() < 2.0 {
        b.tick_with(&mut |_| Some((0.0, 100.0)));
    }
    b.link_alive = false;
    let silent_at = b.t_s();
    // Link timeout 200 ms: still running at 190 ms ...
    while b.t_s() < silent_at + 0.19 {
        b.tick_with(&mut |_| Some((0.0, 100.0)));
    }
    assert_eq!(b.c.state(), ControllerState::Running);
    while b.c.state() == ControllerState::Running {
        b.tick_with(&mut |_| Some((0.0, 100.0)));
        assert!(b.t_s() < silent_at + 0.22, "no link timeout");
    }
    assert_ne!(b.c.faults() & FaultCode::LinkTimeout.bit(), 0);
    assert_eq!(b.c.state(), ControllerState::Stopping);
    // Measurements keep coming (on another path) but no longer steer. The stop is the
    // emergency deceleration, far harder than the normal limit.
    let drive = b.c.params().drive;
    assert!(drive.link_loss_decel_radps2 > 5.0 * drive.max_wheel_accel_radps2);
    let (took, bound) = check_stop(&mut b, drive.link_loss_decel_radps2, |_| {});
    eprintln!("link timeout: stopped in {took:.3} s, bound {bound:.3} s");
    assert!(took <= bound + 1e-4, "took {took} > {bound}");
    // From the last frame to standstill within 0.4 s, even from the wheel speed limit.
    let from_limit_s = 0.2 + drive.max_wheel_radps / drive.link_loss_decel_radps2 + 0.01;
    assert!(from_limit_s <= 0.4, "{from_limit_s}");
    assert!(b.t_s() - silent_at <= 0.4, "{}", b.t_s() - silent_at);
    b.tick_with(&mut |_| None);
    assert_eq!(b.c.state(), ControllerState::Stopped);
    assert_eq!(b.c.status().wheels.max_abs_radps(), 0.0);
    // The link comes back: the fault clears, the robot stays stopped until Start.
    b.link_alive = true;
    b.tick_with(&mut |_| None);
    assert_eq!(b.c.faults() & FaultCode::LinkTimeout.bit(), 0);
    assert_eq!(b.c.state(), ControllerState::Stopped);
    assert!(b.c.start(b.now_us));
    assert_eq!(b.c.state(), ControllerState::Running);
    assert_eq!(b.c.target_index(), 1, "resumes the same segment");
}

#[test]
fn stop_decelerates_to_stopped() {
    let mut b = Bench::new(ControlParams::default(), &two_segments());
    while b.t_s() < 2.0 {
        b.tick_with(&mut |_| Some((0.0, 100.0)));
    }
    b.c.stop();
    assert_eq!(b.c.state(), ControllerState::Stopping);
    let accel = b.c.params().drive.max_wheel_accel_radps2;
    let (took, bound) = check_stop(&mut b, accel, |_| {});
    assert!(took <= bound + 1e-4, "took {took} > {bound}");
    b.tick_with(&mut |_| None);
    assert_eq!(b.c.state(), ControllerState::Stopped);
    // Configure is refused while moving, accepted once stopped.
    let mut moving = Bench::new(ControlParams::default(), &two_segments());
    moving.tick_with(&mut |_| None);
    assert_eq!(
        moving.c.configure(ControlParams::default()),
        Err(ConfigError::WhileRunning)
    );
    assert_ne!(moving.c.faults() & FaultCode::BadConfig.bit(), 0);
    assert_eq!(b.c.configure(ControlParams::default()), Ok(()));
    assert_eq!(b.c.state(), ControllerState::Idle);
}

#[test]
fn route_end_finishes_and_starvation_stops() {
    // Two segments, the second last: Finished after the second switch, wheels at rest.
    let mut b = Bench::new(ControlParams::default(), &two_segments());
    let mut switches = 0;
    while b.c.state() == ControllerState::Running && b.t_s() < 20.0 {
        switches += usize::from(b.tick_with(&mut |_| Some((0.0, 100.0))).switched);
    }
    assert_eq!(switches, 2);
    assert_eq!(b.c.state(), ControllerState::Stopping);
    while b.c.state() == ControllerState::Stopping {
        b.tick_with(&mut |_| None);
    }
    assert_eq!(b.c.state(), ControllerState::Finished);
    assert_eq!(b.c.status().wheels.max_abs_radps(), 0.0);
    assert!(!b.c.start(b.now_us), "a finished route does not restart");

    // Segments without `last` and no more coming: PlanStarved, stop; more segments + Start resume.
    let mut b = Bench::new(ControlParams::default(), &[segment(1, 0.0, false)]);
    while b.c.state() == ControllerState::Running && b.t_s() < 20.0 {
        b.tick_with(&mut |_| Some((0.0, 100.0)));
    }
    assert_ne!(b.c.faults() & FaultCode::PlanStarved.bit(), 0);
    assert_eq!(b.c.need_segments(), Some(2));
    while b.c.state() == ControllerState::Stopping {
        b.tick_with(&mut |_| None);
    }
    assert_eq!(b.c.state(), ControllerState::Stopped);
    assert_eq!(b.c.target_index(), 2);
    b.c.push_segment(segment(2, 0.0, true)).unwrap();
    assert_eq!(b.c.faults() & FaultCode::PlanStarved.bit(), 0);
    assert!(b.c.start(b.now_us));
    assert_eq!(b.c.target_index(), 2);
}

#[test]
fn v_ramps_from_zero_and_blends_between_segments() {
    // Segment 1 straight (fast), segment 2 curved (slow): v never steps.
    let params = ControlParams::default();
    let mut b = Bench::new(params, &[segment(1, 0.0, false), segment(2, 0.15, true)]);
    let dt = TICK_US as f32 * 1e-6;
    // Smoothstep over v_transition_s: slope at most 1.5 dv / T.
    let max_dv = 1.5 * 0.4 / params.v_transition_s * dt + 1e-6;
    let mut prev_v = 0.0;
    let mut seen_switch = false;
    while b.c.state() == ControllerState::Running {
        let cmd = b.tick_with(&mut |_| Some((0.0, 100.0)));
        let v = b.c.status().v_law_mps;
        if b.c.state() == ControllerState::Running {
            assert!(
                (v - prev_v).abs() <= max_dv,
                "v step {} at {}",
                v - prev_v,
                b.t_s()
            );
        }
        seen_switch |= cmd.switched;
        prev_v = v;
    }
    assert!(seen_switch);
}

#[test]
fn rejected_configure_raises_bad_config() {
    let mut c = Controller::new();
    let bad = ControlParams {
        tick_hz: 5,
        ..ControlParams::default()
    };
    assert_eq!(c.configure(bad), Err(ConfigError::TickRate { tick_hz: 5 }));
    assert_ne!(c.faults() & FaultCode::BadConfig.bit(), 0);
    assert!(!c.is_configured());
    assert!(!c.start(0));
    assert_eq!(c.configure(ControlParams::default()), Ok(()));
    assert_eq!(c.faults() & FaultCode::BadConfig.bit(), 0);
    // Configured but no plan: cannot start.
    assert!(!c.start(0));
    assert_eq!(c.state(), ControllerState::Idle);
}

#[test]
fn measurement_filter_smooths_measurement_noise() {
    // m alternates +-0.02 frame to frame around 0 (noise only): with the filter (T = 0.1 s,
    // gain 0.26 per 30 ms frame) omega_t swings far less than with the raw held m.
    let seg = [segment(1, 0.0, false), segment(2, 0.0, true)];
    let run = |filter_s: f32| {
        let mut k = 0u32;
        let mut camera = |_t: f32| {
            k += 1;
            Some((if k.is_multiple_of(2) { 0.02 } else { -0.02 }, 100.0))
        };
        let params = ControlParams {
            measurement_filter_s: filter_s,
            ..ControlParams::default()
        };
        let mut b = Bench::new(params, &seg);
        let mut omega_t = Vec::new();
        for i in 0..200 {
            b.tick_with(&mut camera);
            if i >= 100 {
                omega_t.push(b.c.status().omega_t_radps);
            }
        }
        let mean = omega_t.iter().sum::<f32>() / omega_t.len() as f32;
        omega_t.iter().map(|w| (w - mean).abs()).fold(0.0, f32::max)
    };
    let raw = run(0.0);
    let filtered = run(0.1);
    eprintln!("omega_t swing: raw {raw:.4}, filtered {filtered:.4}");
    assert!(raw > 0.05, "{raw}");
    assert!(filtered < 0.4 * raw, "raw {raw}, filtered {filtered}");
}

#[test]
fn ff_rt_recovery_gives_the_rt_term_full_weight_far_from_the_path() {
    // FF+RT with k_t = 0.1 on a straight (m_ki = 0): m(0) = 0.3 is far off the path, so with the
    // recovery (D = 0.05) omega = 1 * omega_t + omega_bar; without it omega = 0.1 omega_t.
    let seg = [segment(1, 0.0, false), segment(2, 0.0, true)];
    let ratio = |deviation: f32| {
        let mut camera = |_t: f32| Some((0.3, 100.0));
        let params = ControlParams {
            mode: ControlMode::FfRt,
            k_t: 0.1,
            k_t_recovery_deviation: deviation,
            ..ControlParams::default()
        };
        let mut b = Bench::new(params, &seg);
        for _ in 0..150 {
            b.tick_with(&mut camera);
        }
        let s = b.c.status();
        // (17) with m_ki = 0: omega_bar = 0, so omega = k_t omega_t.
        assert_eq!(b.c.segment_plan().unwrap().omega_bar_radps, 0.0);
        assert!(s.omega_t_radps.abs() > 1e-3, "{s:?}");
        s.omega_law_radps / s.omega_t_radps
    };
    let paper = ratio(0.0);
    let recovery = ratio(0.05);
    assert!((paper - 0.1).abs() < 1e-3, "{paper}");
    assert!((recovery - 1.0).abs() < 1e-3, "{recovery}");
}
