//! Bad values from the host never reach the wheels: a `Configure`, `Segment` or `Measurement`
//! with a NaN, an infinity or a finite value no robot can mean is refused (and counted), and a
//! configured, running node fed random messages with extreme floats only ever commands finite
//! wheel speeds within `max_wheel_radps`.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use core::f32::consts::PI;

use proptest::prelude::*;
use vpf_firmware::config::{validate, ConfigError};
use vpf_firmware::drive::WheelSpeeds;
use vpf_firmware::plan::{PlanError, PlanWindow};
use vpf_firmware::plausibility::{CONFIG_RANGES, TIMEOUT_MS_MAX};
use vpf_firmware::{Node, WheelCommand, PLAN_CAPACITY};
use vpf_protocol::{
    ControlMode, ControlParams, ControllerState, DriveParams, FaultCode, Feedforward, HostToMcu,
    McuToHost, Measurement, MeasurementFlags, MeasurementKind, Segment,
};

const PERIOD_US: u64 = 10_000;

/// Non-finite values every float field is tried with.
const NON_FINITE: [f32; 3] = [f32::NAN, f32::INFINITY, f32::NEG_INFINITY];

fn segment(index: u16) -> Segment {
    Segment {
        index,
        m_ki: 0.02,
        taught_distance_m: 1.5,
        rotation_rad: -0.03,
        last: false,
    }
}

fn measurement(seq: u32, target_index: u16) -> Measurement {
    Measurement {
        seq,
        target_index,
        m: 0.02,
        f2: -0.5,
        f1_times_d: 0.0,
        image_error_px: 100.0,
        inliers: 30,
        age_us: 5_000,
        flags: MeasurementFlags::valid(),
    }
}

/// A node configured with `params`, a full plan window, started and driven for 0.5 s with
/// good measurements; returns it with the next free sequence number and the time.
fn running_node(params: ControlParams) -> (Node, u32, u64) {
    let mut node = Node::new();
    node.handle(HostToMcu::Configure(params), 0);
    assert!(node.controller().is_configured());
    for index in 1..=PLAN_CAPACITY as u16 {
        node.handle(HostToMcu::Segment(segment(index)), 0);
    }
    node.handle(HostToMcu::Start, 0);
    let mut now_us = 0;
    let mut seq = 0;
    for _ in 0..50 {
        seq += 1;
        let m = measurement(seq, node.controller().target_index());
        node.handle(HostToMcu::Measurement(m), now_us);
        tick_checked(&mut node, now_us);
        now_us += PERIOD_US;
    }
    assert_eq!(node.controller().state(), ControllerState::Running);
    (node, seq + 1, now_us)
}

/// One tick, checked with [`assert_bounded`].
fn tick_checked(node: &mut Node, now_us: u64) {
    let cmd = node.tick(now_us);
    assert_bounded(node, &cmd);
}

/// The wheel command is finite and within the configured limit; the law's outputs are finite.
fn assert_bounded(node: &Node, cmd: &WheelCommand) {
    let limit = node.controller().params().drive.max_wheel_radps * 1.0001;
    let w = WheelSpeeds {
        left_radps: cmd.left_radps,
        right_radps: cmd.right_radps,
    };
    assert!(w.within(limit), "{cmd:?} beyond {limit}");
    let s = node.controller().status();
    assert!(
        s.v_law_mps.is_finite() && s.omega_law_radps.is_finite(),
        "{s:?}"
    );
    assert!(s.omega_t_radps.is_finite() && s.m_d.is_finite(), "{s:?}");
}

#[test]
fn a_measurement_with_m_3e37_is_invalid_and_the_wheels_stay_finite() {
    // The fuzzing case: m = 3e37 overflowed omega_t to infinity with the default parameters.
    let (mut node, mut seq, mut now_us) = running_node(ControlParams::default());
    let before = node.measurement_stats();
    let mut offer = |node: &mut Node, count: u32| {
        for _ in 0..count {
            let m = Measurement {
                m: 3.0e37,
                ..measurement(seq, node.controller().target_index())
            };
            seq += 1;
            node.handle(HostToMcu::Measurement(m), now_us);
            tick_checked(node, now_us);
            now_us += PERIOD_US;
        }
    };
    offer(&mut node, 50);
    let after = node.measurement_stats();
    assert_eq!(after.invalid - before.invalid, 50);
    assert_eq!(after.used, before.used);
    // Without a valid measurement it drives on feedforward and reports the timeout ...
    assert_eq!(node.controller().state(), ControllerState::Running);
    assert_ne!(node.faults() & FaultCode::MeasurementTimeout.bit(), 0);
    assert_eq!(node.faults() & FaultCode::InvalidOutput.bit(), 0);
    // ... and past `measurement_stop_ms` (1 s) it stops for lost measurements.
    offer(&mut node, 60);
    let state = node.controller().state();
    assert!(
        matches!(state, ControllerState::Stopping | ControllerState::Stopped),
        "{state:?}"
    );
    assert_ne!(node.faults() & FaultCode::MeasurementLost.bit(), 0);
    assert_eq!(node.faults() & FaultCode::InvalidOutput.bit(), 0);
}

#[test]
fn every_measurement_float_outside_its_range_is_invalid() {
    type Edit = fn(&mut Measurement, f32);
    let fields: [(&str, Edit, f32, f32); 4] = [
        ("m", |m, x| m.m = x, 1.0e3, 1.001e3),
        ("f2", |m, x| m.f2 = x, -1.0e3, -1.001e3),
        ("f1_times_d", |m, x| m.f1_times_d = x, 1.0e3, 1.001e3),
        ("image_error_px", |m, x| m.image_error_px = x, 1.0e5, -1.0),
    ];
    let params = ControlParams {
        kind: MeasurementKind::Eg,
        ..ControlParams::default()
    };
    let (mut node, mut seq, mut now_us) = running_node(params);
    for (field, edit, at_bound, outside) in fields {
        let extremes = [3.0e37, -3.0e37, f32::MAX, f32::MIN, outside];
        for x in NON_FINITE.into_iter().chain(extremes) {
            let mut m = measurement(seq, node.controller().target_index());
            seq += 1;
            edit(&mut m, x);
            let before = node.measurement_stats();
            node.handle(HostToMcu::Measurement(m), now_us);
            let after = node.measurement_stats();
            assert_eq!(after.invalid, before.invalid + 1, "{field} = {x}");
            tick_checked(&mut node, now_us);
            now_us += PERIOD_US;
        }
        // The bound itself is plausible.
        let mut m = measurement(seq, node.controller().target_index());
        seq += 1;
        edit(&mut m, at_bound);
        let before = node.measurement_stats();
        node.handle(HostToMcu::Measurement(m), now_us);
        assert_eq!(node.measurement_stats().used, before.used + 1, "{field}");
        tick_checked(&mut node, now_us);
        now_us += PERIOD_US;
    }
    assert_eq!(node.controller().state(), ControllerState::Running);
    assert_eq!(node.faults() & FaultCode::InvalidOutput.bit(), 0);
}

type ConfigEdit = fn(&mut ControlParams, f32);

/// A setter for every float field of `ControlParams`, named as in `ConfigError`.
const CONFIG_FIELDS: [(&str, ConfigEdit); 21] = [
    ("v_min_mps", |p, x| p.v_min_mps = x),
    ("v_max_mps", |p, x| p.v_max_mps = x),
    ("d_min_m", |p, x| p.d_min_m = x),
    ("sigma", |p, x| p.sigma = x),
    ("k_m", |p, x| p.k_m = x),
    ("k_t", |p, x| p.k_t = x),
    ("k_t_recovery_deviation", |p, x| {
        p.k_t_recovery_deviation = x
    }),
    ("reference_fraction", |p, x| p.reference_fraction = x),
    ("measurement_filter_s", |p, x| p.measurement_filter_s = x),
    ("k_times_tau", |p, x| p.k_times_tau = x),
    ("f2_guard", |p, x| p.f2_guard = x),
    ("rt_fade_fraction", |p, x| p.rt_fade_fraction = x),
    ("rt_fade_in_fraction", |p, x| p.rt_fade_in_fraction = x),
    ("switch_timeout_factor", |p, x| p.switch_timeout_factor = x),
    ("switch_rise_px", |p, x| p.switch_rise_px = x),
    ("v_transition_s", |p, x| p.v_transition_s = x),
    ("drive.wheel_radius_m", |p, x| p.drive.wheel_radius_m = x),
    ("drive.track_width_m", |p, x| p.drive.track_width_m = x),
    ("drive.max_wheel_radps", |p, x| p.drive.max_wheel_radps = x),
    ("drive.max_wheel_accel_radps2", |p, x| {
        p.drive.max_wheel_accel_radps2 = x
    }),
    ("drive.link_loss_decel_radps2", |p, x| {
        p.drive.link_loss_decel_radps2 = x
    }),
];

#[test]
fn configure_with_wheel_radius_1e_45_is_refused_naming_the_field() {
    let p = ControlParams {
        drive: DriveParams {
            wheel_radius_m: 1.0e-45,
            ..DriveParams::default()
        },
        ..ControlParams::default()
    };
    let err = validate(&p).unwrap_err();
    assert_eq!(
        err,
        ConfigError::BelowMinimum {
            field: "drive.wheel_radius_m",
            value: 1.0e-45,
            min: 1.0e-3
        }
    );
    assert_eq!(
        err.to_string(),
        "drive.wheel_radius_m = 0.000000000000000000000000000000000000000000001 must be >= 0.001"
    );
    let mut node = Node::new();
    node.handle(HostToMcu::Configure(p), 0);
    assert!(!node.controller().is_configured());
    assert_eq!(
        node.pop_message(),
        Some(McuToHost::Fault {
            code: FaultCode::BadConfig
        })
    );
}

#[test]
fn every_config_float_outside_its_range_is_refused_naming_the_field() {
    // The setters cover the ranges' table, one for one.
    let ranged: Vec<&str> = CONFIG_RANGES.iter().map(|r| r.field).collect();
    let set: Vec<&str> = CONFIG_FIELDS.iter().map(|f| f.0).collect();
    assert_eq!(ranged, set);
    for (entry, (field, edit)) in CONFIG_RANGES.iter().zip(CONFIG_FIELDS) {
        let (min, max) = (entry.range.min, entry.range.max);
        let below = if min > 0.0 { 0.5 * min } else { min - 1.0 };
        let above = if max > 0.0 { 2.0 * max } else { max + 1.0 };
        for x in NON_FINITE
            .into_iter()
            .chain([below, above, 3.0e38, -3.0e38])
        {
            let mut p = ControlParams::default();
            edit(&mut p, x);
            let err = validate(&p).expect_err(field);
            // v_min_mps must be <= v_max_mps: a v_max below the default v_min names v_min.
            let named = if field == "v_max_mps" && x.is_finite() && x < p.v_min_mps {
                "v_min_mps"
            } else {
                field
            };
            assert_eq!(err.field(), Some(named), "{field} = {x}: {err}");
            if !x.is_finite() {
                assert!(
                    matches!(err, ConfigError::NotFinite { .. }),
                    "{field} = {x}: {err}"
                );
            }
        }
    }
    // The timeouts: at most a minute.
    for (field, edit) in [
        (
            "measurement_timeout_ms",
            (|p, t| p.measurement_timeout_ms = t) as fn(&mut ControlParams, u32),
        ),
        ("measurement_stop_ms", |p, t| p.measurement_stop_ms = t),
        ("link_timeout_ms", |p, t| p.link_timeout_ms = t),
    ] {
        let mut p = ControlParams {
            measurement_stop_ms: TIMEOUT_MS_MAX,
            ..ControlParams::default()
        };
        edit(&mut p, TIMEOUT_MS_MAX);
        assert_eq!(validate(&p), Ok(()), "{field}");
        edit(&mut p, TIMEOUT_MS_MAX + 1);
        let err = validate(&p).unwrap_err();
        assert!(matches!(err, ConfigError::AboveMaximum { .. }), "{err}");
        assert_eq!(err.field(), Some(field));
    }
}

#[test]
fn segments_with_m_ki_3e38_or_taught_distance_1e_45_are_refused_and_counted() {
    type Edit = fn(&mut Segment, f32);
    let cases: [(&str, Edit, f32); 5] = [
        ("m_ki", |s, x| s.m_ki = x, 3.0e38),
        ("m_ki", |s, x| s.m_ki = x, -10.01),
        ("taught_distance_m", |s, x| s.taught_distance_m = x, 1.0e-45),
        ("taught_distance_m", |s, x| s.taught_distance_m = x, 1000.1),
        ("rotation_rad", |s, x| s.rotation_rad = x, 3.2),
    ];
    let mut plan = PlanWindow::new();
    for (field, edit, x) in cases {
        let mut s = segment(1);
        edit(&mut s, x);
        assert_eq!(plan.push(s), Err(PlanError::OutOfRange { field }), "{x}");
    }
    let setters: [Edit; 3] = [
        |s, x| s.m_ki = x,
        |s, x| s.taught_distance_m = x,
        |s, x| s.rotation_rad = x,
    ];
    for edit in setters {
        for x in NON_FINITE {
            let mut s = segment(1);
            edit(&mut s, x);
            assert_eq!(plan.push(s), Err(PlanError::BadValue), "{x}");
        }
    }
    assert!(plan.is_empty());
    // The bounds, and an unknown taught distance, are accepted.
    let good = [(10.0, 0.0, PI), (-10.0, 0.01, -PI), (0.0, 1000.0, 0.0)];
    for (i, (m_ki, taught_distance_m, rotation_rad)) in good.into_iter().enumerate() {
        let s = Segment {
            m_ki,
            taught_distance_m,
            rotation_rad,
            ..segment(1 + i as u16)
        };
        assert_eq!(plan.push(s), Ok(()), "{s:?}");
    }
    assert_eq!(
        PlanError::OutOfRange { field: "m_ki" }.to_string(),
        "segment refused: m_ki is outside its plausible range"
    );

    // Through a running node with the taught feedforward (where 1e-45 m divided the rotation):
    // refused, counted, and the route goes on with finite commands.
    let params = ControlParams {
        mode: ControlMode::FfRt,
        feedforward: Feedforward::TaughtArc,
        k_t: 0.1,
        ..ControlParams::default()
    };
    let (mut node, mut seq, mut now_us) = running_node(params);
    node.handle(HostToMcu::Segment(segment(1)), now_us); // a duplicate: refused, not implausible
    let next = node.controller().plan().next_index().unwrap();
    for bad in [
        Segment {
            m_ki: 3.0e38,
            ..segment(next)
        },
        Segment {
            taught_distance_m: 1.0e-45,
            ..segment(next)
        },
    ] {
        node.handle(HostToMcu::Segment(bad), now_us);
    }
    let stats = node.segment_stats();
    assert_eq!(stats.accepted, PLAN_CAPACITY as u32);
    assert_eq!(stats.implausible, 2);
    assert_eq!(stats.refused, 1);
    assert_eq!(node.controller().plan().next_index(), Some(next));
    for _ in 0..300 {
        let m = measurement(seq, node.controller().target_index());
        seq += 1;
        node.handle(HostToMcu::Measurement(m), now_us);
        tick_checked(&mut node, now_us);
        now_us += PERIOD_US;
    }
    assert_eq!(node.controller().state(), ControllerState::Running);
    assert_eq!(node.faults() & FaultCode::InvalidOutput.bit(), 0);
}

/// Floats as a fuzzer finds them: ordinary ones, the boundaries of f32 and of the ranges, and
/// any bit pattern.
fn extreme_f32() -> impl Strategy<Value = f32> {
    let specials = vec![
        f32::NAN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::MAX,
        f32::MIN,
        3.0e37,
        -3.0e37,
        3.0e38,
        1.0e-45,
        -1.0e-45,
        0.0,
        -0.0,
        1.0e3,
        -1.0e3,
        1.0e5,
        1.0e-3,
        10.0,
        -10.0,
        PI,
        -PI,
    ];
    prop_oneof![
        4 => -1.0f32..1.0,
        3 => proptest::sample::select(specials),
        1 => any::<f32>(),
    ]
}

/// One host message of the random stream.
#[derive(Clone, Debug)]
enum Op {
    /// A measurement for the current target (or the next one) with these floats.
    Measurement([f32; 4], bool, MeasurementFlags),
    /// A segment at the next index (or a stale one) with these floats.
    Segment([f32; 3], bool, bool),
    /// A Configure with one float field replaced.
    Configure(usize, f32),
    Start,
    Stop,
    Heartbeat,
    /// A late tick: this many extra periods pass first.
    Late(u8),
}

fn any_op() -> impl Strategy<Value = Op> {
    let floats4 = [extreme_f32(), extreme_f32(), extreme_f32(), extreme_f32()];
    let floats3 = [extreme_f32(), extreme_f32(), extreme_f32()];
    prop_oneof![
        8 => (floats4, any::<bool>(), 0u8..4).prop_map(|(x, other, flags)| {
            let flags = if flags == 0 {
                MeasurementFlags::invalid(MeasurementFlags::DEGENERATE)
            } else {
                MeasurementFlags::valid()
            };
            Op::Measurement(x, other, flags)
        }),
        3 => (floats3, any::<bool>(), any::<bool>()).prop_map(|(x, stale, last)| Op::Segment(x, stale, last)),
        1 => (0..CONFIG_FIELDS.len(), extreme_f32()).prop_map(|(i, x)| Op::Configure(i, x)),
        1 => Just(Op::Start),
        1 => Just(Op::Stop),
        1 => Just(Op::Heartbeat),
        1 => (1u8..5).prop_map(Op::Late),
    ]
}

/// The parameter sets the stream starts from: the paper's RT, FF+RT with each feedforward form
/// and the filter, and EG.
fn any_params() -> impl Strategy<Value = ControlParams> {
    (0u8..5).prop_map(|form| {
        let ff = ControlParams {
            mode: ControlMode::FfRt,
            k_t: 0.1,
            measurement_filter_s: 0.2,
            feedforward_blend: true,
            ..ControlParams::default()
        };
        match form {
            0 => ControlParams::default(),
            1 => ControlParams {
                feedforward: Feedforward::TaughtArc,
                ..ff
            },
            2 => ControlParams {
                feedforward: Feedforward::KeyRotationRamp,
                ..ff
            },
            3 => ControlParams {
                kind: MeasurementKind::Eg,
                measurement_filter_s: 0.1,
                ..ControlParams::default()
            },
            _ => ff,
        }
    })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Random messages with extreme floats into a configured, running node: every tick's wheel
    /// command is finite and within `max_wheel_radps`, and only known fault bits are raised.
    #[test]
    fn extreme_messages_never_give_a_bad_wheel_command(
        params in any_params(),
        ops in prop::collection::vec(any_op(), 1..200),
    ) {
        let (mut node, mut seq, mut now_us) = running_node(params);
        let known = FaultCode::ALL.iter().fold(0u16, |bits, c| bits | c.bit());
        for op in ops {
            let msg = match op {
                Op::Measurement([m, f2, f1_times_d, image_error_px], other, flags) => {
                    seq += 1;
                    let target = node.controller().target_index();
                    HostToMcu::Measurement(Measurement {
                        m,
                        f2,
                        f1_times_d,
                        image_error_px,
                        flags,
                        ..measurement(seq, if other { target.wrapping_add(1) } else { target })
                    })
                }
                Op::Segment([m_ki, taught_distance_m, rotation_rad], stale, last) => {
                    let next = node.controller().plan().next_index().unwrap_or(1);
                    HostToMcu::Segment(Segment {
                        index: if stale { next.saturating_sub(1) } else { next },
                        m_ki,
                        taught_distance_m,
                        rotation_rad,
                        last,
                    })
                }
                Op::Configure(i, x) => {
                    let mut p = params;
                    (CONFIG_FIELDS[i].1)(&mut p, x);
                    HostToMcu::Configure(p)
                }
                Op::Start => HostToMcu::Start,
                Op::Stop => HostToMcu::Stop,
                Op::Heartbeat => HostToMcu::Heartbeat,
                Op::Late(periods) => {
                    now_us += u64::from(periods) * PERIOD_US;
                    HostToMcu::Heartbeat
                }
            };
            node.handle(msg, now_us);
            let cmd = node.tick(now_us);
            let limit = node.controller().params().drive.max_wheel_radps * 1.0001;
            prop_assert!(cmd.left_radps.is_finite() && cmd.right_radps.is_finite(), "{:?}", cmd);
            prop_assert!(cmd.left_radps.abs() <= limit && cmd.right_radps.abs() <= limit, "{:?}", cmd);
            let s = node.controller().status();
            prop_assert!(s.v_law_mps.is_finite() && s.omega_law_radps.is_finite(), "{:?}", s);
            prop_assert!(s.omega_t_radps.is_finite() && s.m_d.is_finite(), "{:?}", s);
            // Plausible inputs keep the law inside the output check.
            prop_assert_eq!(node.faults() & FaultCode::InvalidOutput.bit(), 0);
            prop_assert_eq!(node.faults() & !known, 0);
            while node.pop_message().is_some() {}
            now_us += PERIOD_US;
        }
        let used = node.measurement_stats().used;
        prop_assert!(used >= 50, "the good start is counted: {}", used);
    }
}

#[test]
fn an_idle_node_refuses_a_start_after_a_refused_configure() {
    // A refused Configure leaves nothing to run: Start does nothing, the wheels stay at 0.
    let mut node = Node::new();
    let mut p = ControlParams::default();
    p.drive.max_wheel_radps = f32::INFINITY;
    node.handle(HostToMcu::Configure(p), 0);
    node.handle(HostToMcu::Segment(segment(1)), 0);
    node.handle(HostToMcu::Start, 0);
    assert_eq!(node.controller().state(), ControllerState::Idle);
    let cmd = node.tick(0);
    assert_eq!((cmd.left_radps, cmd.right_radps), (0.0, 0.0));
}

#[test]
fn the_newer_faults_are_known_with_the_next_bits() {
    let n = FaultCode::ALL.len();
    assert_eq!(
        FaultCode::ALL[n - 3..],
        [
            FaultCode::InvalidOutput,
            FaultCode::MeasurementLost,
            FaultCode::ClockBackwards
        ]
    );
    assert_eq!(FaultCode::InvalidOutput.bit(), 1 << 6);
    assert_eq!(FaultCode::MeasurementLost.bit(), 1 << 7);
    assert_eq!(FaultCode::ClockBackwards.bit(), 1 << 8);
}
