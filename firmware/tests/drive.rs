//! Differential drive: kinematics round trip, saturation keeping the curvature, acceleration limit,
//! and a non-finite or overflowing request decelerating to 0 instead of commanding NaN.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use vpf_firmware::drive::{
    body_from_wheels, limit_acceleration, saturate, wheels_from_body, DiffDrive, NonFiniteRequest,
    WheelSpeeds,
};
use vpf_protocol::DriveParams;

#[test]
fn kinematics_round_trip_and_turn_direction() {
    let p = DriveParams::default();
    let w = wheels_from_body(&p, 0.3, 0.5);
    // omega > 0 turns left: the right wheel is faster (method.md §1).
    assert!(w.right_radps > w.left_radps);
    assert!((w.left_radps - (0.3 - 0.5 * 0.165) / 0.0825).abs() < 1e-5);
    let b = body_from_wheels(&p, w);
    assert!((b.v_mps - 0.3).abs() < 1e-6 && (b.omega_radps - 0.5).abs() < 1e-6);
    assert_eq!(wheels_from_body(&p, f32::NAN, 0.1), WheelSpeeds::ZERO);
}

#[test]
fn saturation_keeps_curvature() {
    let p = DriveParams::default();
    for (v, omega) in [(1.5, 0.5), (0.8, 3.0), (-1.2, 2.0), (0.0, 9.0)] {
        let raw = wheels_from_body(&p, v, omega);
        assert!(raw.max_abs_radps() > p.max_wheel_radps);
        let sat = saturate(&p, raw);
        assert!((sat.max_abs_radps() - p.max_wheel_radps).abs() < 1e-4);
        let b = body_from_wheels(&p, sat);
        // omega / v kept: omega * v0 == v * omega0 (also right for v = 0).
        assert!(
            (b.omega_radps * v - b.v_mps * omega).abs() < 1e-5,
            "{v} {omega} -> {b:?}"
        );
        assert!(b.omega_radps.signum() == omega.signum());
    }
    let within = wheels_from_body(&p, 0.3, 0.2);
    assert_eq!(saturate(&p, within), within);
}

#[test]
fn acceleration_limit_respected_and_target_reached() {
    let p = DriveParams::default();
    let dt = 0.01;
    let step = p.max_wheel_accel_radps2 * dt;
    let mut drive = DiffDrive::new(p);
    let target = wheels_from_body(&p, 0.4, 0.6);
    let mut prev = drive.wheels();
    let mut ticks = 0;
    while drive.wheels() != target {
        let w = drive.command(0.4, 0.6, dt);
        assert!((w.left_radps - prev.left_radps).abs() <= step * 1.0001);
        assert!((w.right_radps - prev.right_radps).abs() <= step * 1.0001);
        prev = w;
        ticks += 1;
        assert!(ticks < 1000);
    }
    // The larger change is always at the limit: as fast as allowed.
    let expected = (target.max_abs_radps() / step).ceil() as usize;
    assert_eq!(ticks, expected);
    // A stop from there keeps the wheel ratio (the curvature) on every tick.
    let ratio = target.left_radps / target.right_radps;
    let mut w = target;
    for _ in 0..expected {
        w = limit_acceleration(&p, w, WheelSpeeds::ZERO, dt);
        if w.right_radps != 0.0 {
            assert!((w.left_radps / w.right_radps - ratio).abs() < 1e-4);
        }
    }
    assert_eq!(w, WheelSpeeds::ZERO);
}

#[test]
fn the_drive_stage_never_turns_an_overflow_into_nan() {
    let p = DriveParams::default();
    // max / inf = 0 and 0 * inf = NaN was the old saturation of an overflowed request.
    let inf = WheelSpeeds {
        left_radps: f32::INFINITY,
        right_radps: 1.0,
    };
    assert_eq!(saturate(&p, inf), WheelSpeeds::ZERO);
    let nan = WheelSpeeds {
        left_radps: 1.0,
        right_radps: f32::NAN,
    };
    assert_eq!(saturate(&p, nan), WheelSpeeds::ZERO);
    let mut drive = DiffDrive::new(p);
    for _ in 0..100 {
        drive.command(0.4, 0.3, 0.01);
    }
    let moving = drive.wheels();
    let step = p.max_wheel_accel_radps2 * 0.01 * 1.0001;
    for (v, omega) in [
        (0.3, 3.0e38),
        (f32::MAX, f32::MAX),
        (f32::NAN, 0.0),
        (0.0, f32::INFINITY),
    ] {
        let mut d = drive;
        let Err(NonFiniteRequest { wheels }) = d.try_command(v, omega, 0.01) else {
            panic!("({v}, {omega}) accepted");
        };
        assert!(wheels.within(p.max_wheel_radps), "{wheels:?}");
        // Decelerating from where the wheels were, within the limit.
        assert!((wheels.left_radps - moving.left_radps).abs() <= step);
        assert!((wheels.right_radps - moving.right_radps).abs() <= step);
        assert!(wheels.max_abs_radps() < moving.max_abs_radps());
        assert_eq!(d.command(v, omega, 0.01), d.wheels());
        assert!(d.wheels().is_finite());
    }
    // A huge finite request with finite wheel speeds is saturated, curvature kept.
    let mut d = DiffDrive::new(p);
    assert!(d.try_command(1.0e30, 0.0, 0.01).is_ok());
}
