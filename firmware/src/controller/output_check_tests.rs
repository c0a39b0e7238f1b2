//! The output check of every tick, fed law outputs that plausible inputs cannot produce: the
//! controller raises `InvalidOutput`, stops within the deceleration limit and never sends a
//! non-finite command or one beyond the wheel speed limit.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use super::*;
use crate::drive::WheelSpeeds;
use vpf_protocol::{MeasurementFlags, Segment};

const PERIOD_S: f32 = 0.01;

/// A controller running the default parameters at cruise speed (1 s of ticks on a straight).
fn cruising() -> (Controller, u64) {
    let mut c = Controller::new();
    c.configure(ControlParams::default()).unwrap();
    for index in 1..=8 {
        let segment = Segment {
            index,
            m_ki: 0.0,
            taught_distance_m: 1.5,
            rotation_rad: 0.0,
            last: index == 8,
        };
        c.push_segment(segment).unwrap();
    }
    assert!(c.start(0));
    let mut now_us = 0;
    for seq in 0..100u32 {
        let m = Measurement {
            seq,
            target_index: c.target_index(),
            m: 0.0,
            f2: -0.5,
            f1_times_d: 0.0,
            image_error_px: 100.0,
            inliers: 30,
            age_us: 0,
            flags: MeasurementFlags::valid(),
        };
        c.link_activity(now_us);
        let _ = c.measurement(&m, now_us);
        let _ = c.tick(now_us);
        now_us += 10_000;
    }
    assert_eq!(c.state(), ControllerState::Running);
    assert!(c.drive.wheels().max_abs_radps() > 1.0, "moving");
    (c, now_us)
}

fn finite_within(cmd: &WheelCommand, max_radps: f32) -> bool {
    let w = WheelSpeeds {
        left_radps: cmd.left_radps,
        right_radps: cmd.right_radps,
    };
    w.within(max_radps) && cmd.v_mps.is_finite() && cmd.omega_radps.is_finite()
}

#[test]
fn a_bad_law_output_faults_and_stops_within_the_deceleration_limit() {
    let bad_outputs = [
        LawOutput {
            v_mps: 0.3,
            omega_radps: f32::NAN,
            ..LawOutput::default()
        },
        LawOutput {
            v_mps: f32::INFINITY,
            ..LawOutput::default()
        },
        LawOutput {
            v_mps: 0.3,
            omega_radps: f32::NEG_INFINITY,
            ..LawOutput::default()
        },
        LawOutput {
            v_mps: 0.3,
            omega_t_radps: f32::NAN,
            ..LawOutput::default()
        },
        LawOutput {
            v_mps: 0.3,
            m_d: f32::INFINITY,
            ..LawOutput::default()
        },
        // Finite, but v above v_max_mps: not what the law can mean.
        LawOutput {
            v_mps: 5.0,
            ..LawOutput::default()
        },
    ];
    for bad in bad_outputs {
        let (mut c, mut now_us) = cruising();
        let limits = c.params.drive;
        let step_radps = limits.max_wheel_accel_radps2 * PERIOD_S * (1.0 + 1e-4);
        let before = c.drive.wheels();
        let cmd = c.output(bad, PERIOD_S);
        assert_ne!(c.faults() & FaultCode::InvalidOutput.bit(), 0, "{bad:?}");
        assert_eq!(c.state(), ControllerState::Stopping, "{bad:?}");
        assert!(finite_within(&cmd, limits.max_wheel_radps), "{cmd:?}");
        let status = c.status();
        assert_eq!(status.omega_law_radps, 0.0);
        assert_eq!(status.m_d, 0.0);
        // The deceleration is within the limit on every tick, to a standstill.
        let first_change = (cmd.left_radps - before.left_radps)
            .abs()
            .max((cmd.right_radps - before.right_radps).abs());
        assert!(first_change <= step_radps, "{first_change} rad/s");
        // `output` ended the tick before `now_us`: the next ticks follow one period apart.
        let mut previous = c.drive.wheels();
        for _ in 0..1000 {
            c.link_activity(now_us);
            let cmd = c.tick(now_us);
            assert!(finite_within(&cmd, limits.max_wheel_radps), "{cmd:?}");
            let change = (cmd.left_radps - previous.left_radps)
                .abs()
                .max((cmd.right_radps - previous.right_radps).abs());
            assert!(change <= step_radps, "{change} rad/s in a tick");
            previous = c.drive.wheels();
            now_us += 10_000;
            if c.state() == ControllerState::Stopped {
                break;
            }
        }
        assert_eq!(c.state(), ControllerState::Stopped, "{bad:?}");
        assert!(c.drive.is_stopped());
        assert_ne!(c.faults() & FaultCode::InvalidOutput.bit(), 0);
        // A new Start clears it; a good output raises nothing.
        assert!(c.start(now_us));
        assert_eq!(c.faults() & FaultCode::InvalidOutput.bit(), 0);
    }
}

#[test]
fn an_overflowing_request_faults_instead_of_commanding_nan() {
    // omega of 3e38 rad/s is finite, but its wheel speeds overflow to infinity: the drive stage
    // used to scale that by max / inf = 0 into 0 * inf = NaN.
    let (mut c, _) = cruising();
    let out = LawOutput {
        v_mps: 0.3,
        omega_radps: 3.0e38,
        ..LawOutput::default()
    };
    let cmd = c.output(out, PERIOD_S);
    assert!(
        finite_within(&cmd, c.params.drive.max_wheel_radps),
        "{cmd:?}"
    );
    assert_ne!(c.faults() & FaultCode::InvalidOutput.bit(), 0);
    assert_eq!(c.state(), ControllerState::Stopping);
    // A large finite omega whose wheel speeds are finite is only saturated (curvature kept).
    let (mut c, _) = cruising();
    let out = LawOutput {
        v_mps: 0.3,
        omega_radps: 1.0e6,
        ..LawOutput::default()
    };
    let cmd = c.output(out, PERIOD_S);
    assert!(
        finite_within(&cmd, c.params.drive.max_wheel_radps),
        "{cmd:?}"
    );
    assert_eq!(c.faults() & FaultCode::InvalidOutput.bit(), 0);
    assert_eq!(c.state(), ControllerState::Running);
}
