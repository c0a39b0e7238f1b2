//! Lost measurements and the clock contract (method.md §7.11): feedforward only between
//! `measurement_timeout_ms` and `measurement_stop_ms`, then a stop within the deceleration limit
//! that holds without the segment timing out, an automatic resume with the reference (13)
//! restarted at the new measurement, no resume on a measurement from before a stop, and a fault
//! and a stop when the clock goes back.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::bench::{measurement, segment, Bench, TICK_US};
use vpf_firmware::law;
use vpf_firmware::{MeasurementUse, Node};
use vpf_protocol::{ControlMode, ControlParams, ControllerState, FaultCode, HostToMcu, McuToHost};

const DT_S: f32 = TICK_US as f32 * 1e-6;

fn has(b: &Bench, code: FaultCode) -> bool {
    b.c.faults() & code.bit() != 0
}

/// Ticks without camera frames until the wheels are at rest; checks every tick against the
/// acceleration limit and returns (time to rest, its bound speed0 / accel + one tick, distance).
fn stop_blind(b: &mut Bench) -> (f32, f32, f32) {
    let accel = b.c.params().drive.max_wheel_accel_radps2;
    let speed0 = b.c.status().wheels.max_abs_radps();
    assert!(speed0 > 1.0, "not moving before the stop: {speed0}");
    let start_s = b.t_s();
    let mut prev = b.c.status().wheels;
    let mut distance_m = 0.0;
    for _ in 0..1_000 {
        let cmd = b.tick_with(&mut |_| None);
        let dl = (cmd.left_radps - prev.left_radps).abs();
        let dr = (cmd.right_radps - prev.right_radps).abs();
        assert!(
            dl <= accel * DT_S * 1.0001 && dr <= accel * DT_S * 1.0001,
            "accel {dl} {dr}"
        );
        distance_m += cmd.v_mps * DT_S;
        prev = b.c.status().wheels;
        if cmd.left_radps == 0.0 && cmd.right_radps == 0.0 {
            return (b.t_s() - start_s, speed0 / accel + DT_S, distance_m);
        }
    }
    panic!("never stopped");
}

#[test]
fn feedforward_only_then_a_stop_that_holds_without_timing_out() {
    let params = ControlParams {
        mode: ControlMode::FfRt,
        k_t: 0.5,
        ..ControlParams::default()
    };
    let mut b = Bench::new(params, &[segment(1, -0.05, false), segment(2, 0.0, true)]);
    let plan = b.c.segment_plan().unwrap();
    while b.t_s() < 1.5 {
        b.tick_with(&mut |_| Some((0.05, 100.0)));
    }
    let lost_at = b.last_camera_us as f32 * 1e-6;
    // Between the two timeouts: running on the feedforward alone, MeasurementTimeout only.
    while b.t_s() < lost_at + 0.99 {
        b.tick_with(&mut |_| None);
        if b.t_s() > lost_at + 0.27 {
            let s = *b.c.status();
            assert_eq!(s.state, ControllerState::Running);
            assert_eq!(s.omega_t_radps, 0.0);
            assert!((s.omega_law_radps - plan.omega_bar_radps).abs() < 1e-6);
            assert!(has(&b, FaultCode::MeasurementTimeout));
            assert!(!has(&b, FaultCode::MeasurementLost));
        }
    }
    // Past measurement_stop_ms (1 s): MeasurementLost and a stop within the deceleration bound.
    while b.c.state() == ControllerState::Running {
        b.tick_with(&mut |_| None);
        assert!(b.t_s() < lost_at + 1.03, "no stop after 1 s");
    }
    assert_eq!(b.c.state(), ControllerState::Stopping);
    assert!(has(&b, FaultCode::MeasurementLost));
    let stop_at = b.t_s();
    let (took, bound, distance_m) = stop_blind(&mut b);
    eprintln!(
        "measurement lost: stop {:.3} s after the last frame, then at rest in {took:.3} s \
         (bound {bound:.3} s) over {distance_m:.3} m",
        stop_at - lost_at
    );
    assert!(took <= bound + 1e-4, "took {took} > {bound}");
    // Holds for 10 s (longer than 1.1 tau): no switch, the segment time does not run.
    let t_segment_s = b.c.status().t_segment_s;
    let tau_s = plan.tau_s;
    while b.t_s() < stop_at + 10.0 {
        assert!(!b.tick_with(&mut |_| None).switched);
    }
    assert!(10.0 > 1.1 * tau_s);
    let s = *b.c.status();
    assert_eq!(s.state, ControllerState::Stopped);
    assert_eq!(s.wheels.max_abs_radps(), 0.0);
    assert_eq!(s.target_index, 1);
    assert_eq!(s.t_segment_s, t_segment_s);
    assert!(has(&b, FaultCode::MeasurementLost));
    assert!(!has(&b, FaultCode::MeasurementTimeout));
}

/// RT on a straight segment: m = 0.05 until 1.5 s, no camera until the stop for lost
/// measurements holds for a second; the bench then, ready for a camera frame with m = `m_new`.
fn lose_then_hold(m_new: f32) -> Bench {
    let mut b = Bench::new(
        ControlParams::default(),
        &[segment(1, 0.0, false), segment(2, 0.0, true)],
    );
    while b.t_s() < 1.5 {
        b.tick_with(&mut |_| Some((0.05, 100.0)));
    }
    while b.c.state() != ControllerState::Stopped {
        b.tick_with(&mut |_| None);
        assert!(b.t_s() < 10.0);
    }
    for _ in 0..100 {
        b.tick_with(&mut |_| None);
    }
    assert!(m_new.abs() > 0.05);
    b
}

#[test]
fn valid_measurements_resume_with_the_reference_restarted_at_the_new_m() {
    let m_new = 0.1;
    let mut b = lose_then_hold(m_new);
    let plan = b.c.segment_plan().unwrap();
    let t_resume_s = b.c.status().t_segment_s;
    b.seq += 1;
    let used =
        b.c.measurement(&measurement(b.seq, 1, m_new, 100.0), b.now_us);
    assert_eq!(used, MeasurementUse::Used);
    assert_eq!(b.c.state(), ControllerState::Running);
    assert!(!has(&b, FaultCode::MeasurementLost));
    // The first tick after the resume: m_d starts at the new m, omega_t from 0.
    b.c.link_activity(b.now_us);
    b.c.tick(b.now_us);
    b.now_us += TICK_US;
    let s = *b.c.status();
    let step_radps = s.omega_law_radps.abs();
    eprintln!(
        "resume at segment time {t_resume_s:.3} s (tau {:.3} s): m_d {:.5} for m {m_new}, \
         omega step {step_radps:.2e} rad/s",
        plan.tau_s, s.m_d
    );
    assert!((s.m_d - m_new).abs() < 1e-3, "m_d {} vs m {m_new}", s.m_d);
    // Bound: one tick into a reference started at m, zeta and m_d' are O(dt^2) and O(dt), so
    // omega_t is below 0.02 rad/s (as at a segment start). Without the re-anchoring the reference
    // of the first measurement (m(0) = 0.05 at t0 = 0) would be at m_d ~ 0.01 here: zeta ~ 0.09
    // and omega_t = -k zeta / f2 ~ 0.6 rad/s, a step 30 times the bound.
    const RESUME_STEP_BOUND_RADPS: f32 = 0.02;
    assert!(
        step_radps < RESUME_STEP_BOUND_RADPS,
        "omega step {step_radps}"
    );
    let old = law::reference(0.05, t_resume_s + DT_S, plan.tau_s);
    let k = plan.k;
    let omega_old = law::omega_t_radps(0.0, -0.5, 0.0, m_new - old.m_d, old.m_d_dot, k).abs();
    assert!(
        omega_old > 10.0 * RESUME_STEP_BOUND_RADPS,
        "the old reference would give {omega_old}"
    );
    // v ramps up from rest again and the run goes on to the switch.
    let mut switched = false;
    for _ in 0..2_000 {
        if b.tick_with(&mut |_| Some((0.0, 100.0))).switched {
            switched = true;
            break;
        }
    }
    assert!(switched, "no switch after the resume");
}

#[test]
fn start_after_a_stop_drops_the_measurement_from_before_it() {
    let mut b = Bench::new(
        ControlParams::default(),
        &[segment(1, 0.0, false), segment(2, 0.0, true)],
    );
    while b.t_s() < 1.0 {
        b.tick_with(&mut |_| Some((0.05, 100.0)));
    }
    assert!(b.c.status().omega_t_radps.abs() > 1e-3);
    b.c.stop();
    while b.c.state() != ControllerState::Stopped {
        b.tick_with(&mut |_| None);
    }
    let t_segment_s = b.c.status().t_segment_s;
    assert!(b.c.start(b.now_us));
    // For 200 ms (within the 250 ms measurement timeout) no fresh measurement: the one held from
    // before the stop does not steer (omega_t = 0, no reference).
    let start_s = b.t_s();
    while b.t_s() < start_s + 0.2 {
        b.tick_with(&mut |_| None);
        let s = *b.c.status();
        assert_eq!(s.state, ControllerState::Running);
        assert_eq!(
            s.omega_t_radps, 0.0,
            "steered on a measurement older than the stop"
        );
        assert_eq!(s.m_d, 0.0);
        assert_eq!(s.target_index, 1, "the segment is kept");
    }
    assert!(
        b.c.status().t_segment_s > t_segment_s,
        "the segment time continues"
    );
    // The next fresh measurement starts the reference there.
    b.seq += 1;
    let fresh = measurement(b.seq, 1, 0.12, 100.0);
    assert_eq!(b.c.measurement(&fresh, b.now_us), MeasurementUse::Used);
    b.c.link_activity(b.now_us);
    b.c.tick(b.now_us);
    assert!(
        (b.c.status().m_d - 0.12).abs() < 1e-3,
        "{}",
        b.c.status().m_d
    );
}

#[test]
fn a_clock_that_goes_back_faults_and_stops() {
    let mut b = Bench::new(
        ControlParams::default(),
        &[segment(1, 0.0, false), segment(2, 0.0, true)],
    );
    while b.t_s() < 1.5 {
        b.tick_with(&mut |_| Some((0.0, 100.0)));
    }
    assert!(!has(&b, FaultCode::ClockBackwards));
    // A tick 1 ms before the latest one.
    let latest_us = b.now_us - TICK_US;
    b.c.tick(latest_us - 1_000);
    assert!(has(&b, FaultCode::ClockBackwards));
    assert_eq!(b.c.state(), ControllerState::Stopping);
    let (took, bound, _) = stop_blind(&mut b);
    assert!(took <= bound + 1e-4, "took {took} > {bound}");
    b.tick_with(&mut |_| None);
    assert_eq!(b.c.state(), ControllerState::Stopped);
    // It holds: a measurement does not resume it, the fault stays until Start.
    b.tick_with(&mut |_| Some((0.0, 100.0)));
    assert_eq!(b.c.state(), ControllerState::Stopped);
    assert!(has(&b, FaultCode::ClockBackwards));
    assert!(b.c.start(b.now_us));
    assert!(!has(&b, FaultCode::ClockBackwards));
    assert_eq!(b.c.state(), ControllerState::Running);
    // A message with an earlier time faults and stops the same way.
    b.tick_with(&mut |_| None);
    b.c.link_activity(b.now_us - 2 * TICK_US);
    assert!(has(&b, FaultCode::ClockBackwards));
    assert_eq!(b.c.state(), ControllerState::Stopping);
}

#[test]
fn the_node_reports_the_loss_and_the_resume_in_its_messages() {
    let mut node = Node::new();
    node.handle(HostToMcu::Configure(ControlParams::default()), 0);
    node.handle(HostToMcu::PlanFrom { first_index: 1 }, 0);
    node.handle(HostToMcu::Segment(segment(1, 0.0, false)), 0);
    node.handle(HostToMcu::Segment(segment(2, 0.0, true)), 0);
    node.handle(HostToMcu::Start, 0);
    // Heartbeats only for 1.5 s: the link is alive, the measurements are lost.
    let mut now_us = 0;
    let mut faults = Vec::new();
    while now_us < 1_500_000 {
        node.handle(HostToMcu::Heartbeat, now_us);
        node.tick(now_us);
        while let Some(msg) = node.pop_message() {
            if let McuToHost::Fault { code } = msg {
                faults.push(code);
            }
        }
        now_us += TICK_US;
    }
    assert!(faults.contains(&FaultCode::MeasurementLost), "{faults:?}");
    assert!(!faults.contains(&FaultCode::LinkTimeout), "{faults:?}");
    let telemetry = node.telemetry();
    assert_ne!(telemetry.faults & FaultCode::MeasurementLost.bit(), 0);
    assert_ne!(telemetry.state, ControllerState::Running);
    // A valid measurement resumes it and clears the fault.
    node.handle(
        HostToMcu::Measurement(measurement(1, 1, 0.02, 100.0)),
        now_us,
    );
    node.tick(now_us);
    let telemetry = node.telemetry();
    assert_eq!(telemetry.state, ControllerState::Running);
    assert_eq!(telemetry.faults & FaultCode::MeasurementLost.bit(), 0);
}
