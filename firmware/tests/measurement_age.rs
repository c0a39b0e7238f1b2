//! The measurement's age (`age_us`, capture to send): predicted forward with (12) by the
//! measurement filter, used as received in the paper's form, and counted by the measurement
//! timeout from the capture time.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::bench::{measurement, segment, Bench};
use vpf_firmware::MeasurementUse;
use vpf_protocol::{ControlMode, ControlParams, FaultCode};

const AGE_US: u32 = 100_000;

/// What [`turn_then_measure`] saw.
struct AgedMeasurement {
    /// m the law holds after the tick following the measurement.
    m_law: f32,
    /// Body omega driven when the measurement arrived (and on that tick) [rad/s].
    omega_radps: f32,
}

/// FF+RT on a curved segment without camera (the stop for lost measurements put off) until the robot turns steadily at omega_bar, then
/// one measurement m = 0.1, f2 = -0.5 aged 100 ms, then one tick.
fn turn_then_measure(measurement_filter_s: f32) -> AgedMeasurement {
    let params = ControlParams {
        mode: ControlMode::FfRt,
        k_t: 0.5,
        measurement_filter_s,
        // Long enough to drive the 2 s without camera.
        measurement_stop_ms: 5_000,
        ..ControlParams::default()
    };
    let mut b = Bench::new(params, &[segment(1, -0.3, false), segment(2, 0.0, true)]);
    while b.t_s() < 2.0 {
        b.tick_with(&mut |_| None);
    }
    let omega_radps = b.c.status().omega_radps;
    assert!(omega_radps > 0.08, "not turning: {omega_radps}");
    let mut m = measurement(1, 1, 0.1, 100.0);
    m.age_us = AGE_US;
    assert_eq!(b.c.measurement(&m, b.now_us), MeasurementUse::Used);
    // The tick predicts with the body speeds of the last wheel command, still these.
    b.c.tick(b.now_us);
    AgedMeasurement {
        m_law: b.c.status().m_law,
        omega_radps,
    }
}

#[test]
fn filter_predicts_the_measurement_forward_by_its_age() {
    let AgedMeasurement {
        m_law,
        omega_radps: omega,
    } = turn_then_measure(0.1);
    // (12) for TT: m' = f2 omega, over the age; the tick at the instant of reception predicts
    // no further (nothing is predicted twice).
    let f2 = -0.5;
    let age_s = AGE_US as f32 * 1e-6;
    let expected = 0.1 + f2 * omega * age_s;
    eprintln!(
        "aged measurement: held m {m_law:.6}, (12) predicts {expected:.6} (omega {omega:.4})"
    );
    assert!((m_law - expected).abs() < 1e-5, "{m_law} vs {expected}");
    // The correction is well above the tolerance: 100 ms at about 0.1 rad/s.
    assert!((m_law - 0.1).abs() > 0.004);
}

#[test]
fn paper_form_uses_the_measurement_as_received() {
    assert_eq!(turn_then_measure(0.0).m_law, 0.1);
}

#[test]
fn measurement_timeout_counts_from_the_capture_time() {
    let mut b = Bench::new(
        ControlParams::default(),
        &[segment(1, 0.0, false), segment(2, 0.0, true)],
    );
    for _ in 0..50 {
        b.tick_with(&mut |_| None);
    }
    // Received now, captured 200 ms ago: stale 50 ms from now (timeout 250 ms), not 250 ms.
    let mut m = measurement(1, 1, 0.0, 100.0);
    m.age_us = 200_000;
    let received_s = b.t_s();
    assert_eq!(b.c.measurement(&m, b.now_us), MeasurementUse::Used);
    let timed_out = |b: &Bench| b.c.faults() & FaultCode::MeasurementTimeout.bit() != 0;
    while b.t_s() < received_s + 0.045 {
        b.tick_with(&mut |_| None);
        assert!(!timed_out(&b), "stale too early at {}", b.t_s());
    }
    while b.t_s() < received_s + 0.07 {
        b.tick_with(&mut |_| None);
    }
    assert!(timed_out(&b), "not stale 70 ms after a 200 ms old capture");
}
