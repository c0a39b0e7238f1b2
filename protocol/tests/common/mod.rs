//! Shared fixtures of the protocol tests: one sample of every message variant with non-trivial
//! values, and proptest strategies for arbitrary valid messages.
#![allow(dead_code)]

use proptest::prelude::*;
use vpf_protocol::*;

/// Encodes one message into a fresh `Vec` (the frame, delimiter included).
pub fn frame_of<T: serde::Serialize>(msg: &T) -> Vec<u8> {
    let mut out = [0u8; 512];
    let n = encode(msg, &mut out).expect("fixture messages fit 512 bytes");
    out[..n].to_vec()
}

/// Every `HostToMcu` variant, with values away from defaults and zero.
pub fn host_samples() -> Vec<HostToMcu> {
    let params = ControlParams {
        mode: ControlMode::FfRt,
        kind: MeasurementKind::Eg,
        v_min_mps: 0.15,
        v_max_mps: 0.55,
        d_min_m: 1.25,
        sigma: 0.3,
        k_m: -1.5,
        feedforward: Feedforward::TaughtArc,
        feedforward_blend: true,
        k_t: 0.8,
        k_t_recovery_deviation: 0.12,
        reference_fraction: 0.6,
        measurement_filter_s: 0.08,
        k_times_tau: 11.0,
        f2_guard: 0.07,
        rt_fade_fraction: 0.25,
        rt_fade_in_fraction: 0.1,
        switch_timeout_factor: 1.2,
        switch_timing: SwitchTiming::TaughtDistance,
        switch_rise_px: 1.25,
        v_transition_s: 0.75,
        tick_hz: 250,
        drive: DriveParams {
            wheel_radius_m: 0.1,
            track_width_m: 0.41,
            max_wheel_radps: 9.5,
            max_wheel_accel_radps2: 6.25,
            link_loss_decel_radps2: 55.5,
        },
        measurement_timeout_ms: 300,
        measurement_stop_ms: 1200,
        link_timeout_ms: 150,
    };
    vec![
        HostToMcu::Hello {
            protocol_version: PROTOCOL_VERSION,
            session_id: 0x9e37_79b9,
        },
        HostToMcu::Configure(params),
        HostToMcu::Configure(ControlParams::default()),
        HostToMcu::Segment(Segment {
            index: 17,
            m_ki: -0.0421,
            taught_distance_m: 1.5,
            rotation_rad: 0.0,
            last: false,
        }),
        HostToMcu::Segment(Segment {
            index: 300,
            m_ki: 0.5,
            taught_distance_m: 1.5,
            rotation_rad: 0.0,
            last: true,
        }),
        HostToMcu::Measurement(Measurement {
            seq: 123_456,
            target_index: 9,
            m: -0.0125,
            f2: 1.75,
            f1_times_d: 0.031,
            image_error_px: 12.5,
            inliers: 87,
            age_us: 41_000,
            flags: MeasurementFlags::valid(),
        }),
        HostToMcu::Measurement(Measurement {
            seq: u32::MAX,
            target_index: u16::MAX,
            m: f32::NEG_INFINITY,
            f2: f32::MIN_POSITIVE,
            f1_times_d: -0.0,
            image_error_px: f32::MAX,
            inliers: 3,
            age_us: 7,
            flags: MeasurementFlags::invalid(
                MeasurementFlags::DEGENERATE | MeasurementFlags::STALE,
            ),
        }),
        HostToMcu::Start,
        HostToMcu::Stop,
        HostToMcu::Heartbeat,
        HostToMcu::Resume {
            target_index: 23,
            t_segment_s: 2.75,
        },
    ]
}

/// Every `McuToHost` variant (and every fault code), with non-trivial values.
pub fn mcu_samples() -> Vec<McuToHost> {
    let mut v = vec![
        McuToHost::HelloAck(HelloAck {
            protocol_version: PROTOCOL_VERSION,
            plan_capacity: 32,
            boot_id: 0xdead_beef,
            session_id: 0x9e37_79b9,
            configured: true,
            params_digest: 0x1234_5678,
            state: ControllerState::Stopped,
            target_index: 321,
            next_segment_index: 337,
            last_segment_received: true,
        }),
        McuToHost::Telemetry(Telemetry {
            tick: 98_765,
            state: ControllerState::Running,
            target_index: 12,
            t_segment_s: 3.25,
            v_mps: 0.31,
            omega_radps: -0.12,
            v_law_mps: 0.33,
            omega_law_radps: 0.07,
            omega_t_radps: -0.05,
            m_d: 0.0123,
            wheel_left_radps: 4.1,
            wheel_right_radps: 3.4,
            odometry_m: 12.75,
            left_duty: 0.31,
            right_duty: -0.27,
            faults: FaultCode::MeasurementTimeout.bit() | FaultCode::BadFrames.bit(),
            boot_id: u32::MAX,
        }),
        McuToHost::NeedSegments { from_index: 513 },
    ];
    for state in [
        ControllerState::Idle,
        ControllerState::Ready,
        ControllerState::Stopping,
        ControllerState::Stopped,
        ControllerState::Finished,
    ] {
        v.push(McuToHost::Telemetry(Telemetry {
            tick: 1,
            state,
            target_index: 1,
            t_segment_s: 0.01,
            v_mps: 0.2,
            omega_radps: 0.0,
            v_law_mps: 0.33,
            omega_law_radps: 0.07,
            omega_t_radps: 0.0,
            m_d: -1.0,
            wheel_left_radps: 2.5,
            wheel_right_radps: 2.5,
            odometry_m: 0.0,
            left_duty: 0.0,
            right_duty: 1.0,
            faults: 0,
            boot_id: 3,
        }));
    }
    for code in FaultCode::ALL {
        v.push(McuToHost::Fault { code });
    }
    v
}

/// Finite or infinite `f32` (no NaN, so `PartialEq` round trips are meaningful).
pub fn any_f32() -> impl Strategy<Value = f32> {
    use proptest::num::f32 as f;
    f::POSITIVE | f::NEGATIVE | f::NORMAL | f::SUBNORMAL | f::ZERO | f::INFINITE
}

fn any_params() -> impl Strategy<Value = ControlParams> {
    let floats = prop::array::uniform11(any_f32());
    let drive = prop::array::uniform5(any_f32()).prop_map(|d| DriveParams {
        wheel_radius_m: d[0],
        track_width_m: d[1],
        max_wheel_radps: d[2],
        max_wheel_accel_radps2: d[3],
        link_loss_decel_radps2: d[4],
    });
    (
        any::<bool>(),
        any::<bool>(),
        floats,
        any::<u16>(),
        drive,
        any::<u32>(),
        any::<u32>(),
    )
        .prop_map(
            |(ff, eg, f, tick_hz, drive, meas_ms, link_ms)| ControlParams {
                mode: if ff {
                    ControlMode::FfRt
                } else {
                    ControlMode::Rt
                },
                kind: if eg {
                    MeasurementKind::Eg
                } else {
                    MeasurementKind::Tt
                },
                v_min_mps: f[0],
                v_max_mps: f[1],
                d_min_m: f[2],
                sigma: f[3],
                k_m: f[4],
                feedforward: if eg {
                    Feedforward::PaperKm
                } else {
                    Feedforward::TaughtArc
                },
                feedforward_blend: ff,
                k_t: f[5],
                k_t_recovery_deviation: f[7],
                reference_fraction: f[3],
                measurement_filter_s: f[10],
                k_times_tau: f[6],
                f2_guard: f[7],
                rt_fade_fraction: f[8],
                rt_fade_in_fraction: f[8],
                switch_timeout_factor: f[9],
                switch_timing: if eg {
                    SwitchTiming::Paper
                } else if ff {
                    SwitchTiming::KeyCrossing
                } else {
                    SwitchTiming::TaughtDistance
                },
                switch_rise_px: f[9],
                v_transition_s: f[10],
                tick_hz,
                drive,
                measurement_timeout_ms: meas_ms,
                measurement_stop_ms: meas_ms.saturating_mul(4),
                link_timeout_ms: link_ms,
            },
        )
}

/// Arbitrary valid host -> MCU messages.
pub fn any_host_msg() -> impl Strategy<Value = HostToMcu> {
    prop_oneof![
        (any::<u16>(), any::<u32>()).prop_map(|(v, session_id)| HostToMcu::Hello {
            protocol_version: v,
            session_id,
        }),
        any_params().prop_map(HostToMcu::Configure),
        (any::<u16>(), any_f32(), any::<bool>()).prop_map(|(index, m_ki, last)| {
            HostToMcu::Segment(Segment {
                index,
                m_ki,
                taught_distance_m: 0.0,
                rotation_rad: 0.0,
                last,
            })
        }),
        (
            any::<u32>(),
            any::<u16>(),
            prop::array::uniform4(any_f32()),
            any::<u16>(),
            any::<u32>(),
            any::<u8>()
        )
            .prop_map(|(seq, target_index, f, inliers, age_us, flags)| {
                HostToMcu::Measurement(Measurement {
                    seq,
                    target_index,
                    m: f[0],
                    f2: f[1],
                    f1_times_d: f[2],
                    image_error_px: f[3],
                    inliers,
                    age_us,
                    flags: MeasurementFlags(flags),
                })
            }),
        Just(HostToMcu::Start),
        Just(HostToMcu::Stop),
        Just(HostToMcu::Heartbeat),
        (any::<u16>(), any_f32()).prop_map(|(target_index, t_segment_s)| HostToMcu::Resume {
            target_index,
            t_segment_s,
        }),
    ]
}

fn any_state() -> impl Strategy<Value = ControllerState> {
    prop_oneof![
        Just(ControllerState::Idle),
        Just(ControllerState::Ready),
        Just(ControllerState::Running),
        Just(ControllerState::Stopping),
        Just(ControllerState::Stopped),
        Just(ControllerState::Finished),
    ]
}

fn any_fault() -> impl Strategy<Value = FaultCode> {
    proptest::sample::select(FaultCode::ALL.to_vec())
}

/// Arbitrary valid MCU -> host messages.
pub fn any_mcu_msg() -> impl Strategy<Value = McuToHost> {
    prop_oneof![
        (
            (any::<u16>(), any::<u16>(), any::<u32>(), any::<u32>()),
            (any::<bool>(), any::<u32>(), any_state()),
            (any::<u16>(), any::<u16>(), any::<bool>()),
        )
            .prop_map(
                |(
                    (protocol_version, plan_capacity, boot_id, session_id),
                    (configured, params_digest, state),
                    (target_index, next_segment_index, last_segment_received),
                )| {
                    McuToHost::HelloAck(HelloAck {
                        protocol_version,
                        plan_capacity,
                        boot_id,
                        session_id,
                        configured,
                        params_digest,
                        state,
                        target_index,
                        next_segment_index,
                        last_segment_received,
                    })
                },
            ),
        (
            any::<u32>(),
            any_state(),
            any::<u16>(),
            prop::array::uniform7(any_f32()),
            any::<u16>(),
            any::<u32>(),
            prop::array::uniform3(any_f32()),
        )
            .prop_map(|(tick, state, target_index, f, faults, boot_id, g)| {
                McuToHost::Telemetry(Telemetry {
                    tick,
                    state,
                    target_index,
                    t_segment_s: f[0],
                    v_mps: f[1],
                    omega_radps: f[2],
                    v_law_mps: f[1] + 0.5,
                    omega_law_radps: f[2] * 2.0,
                    omega_t_radps: f[3],
                    m_d: f[4],
                    wheel_left_radps: f[5],
                    wheel_right_radps: f[6],
                    odometry_m: g[0],
                    left_duty: g[1],
                    right_duty: g[2],
                    faults,
                    boot_id,
                })
            }),
        any::<u16>().prop_map(|from_index| McuToHost::NeedSegments { from_index }),
        any_fault().prop_map(|code| McuToHost::Fault { code }),
    ]
}

/// Splits `bytes` into consecutive chunks whose lengths cycle through `sizes` (each >= 1).
pub fn chunks<'a>(bytes: &'a [u8], sizes: &[usize]) -> Vec<&'a [u8]> {
    let mut out = Vec::new();
    let mut rest = bytes;
    let mut i = 0;
    while !rest.is_empty() {
        let n = sizes
            .get(i % sizes.len().max(1))
            .copied()
            .unwrap_or(1)
            .clamp(1, rest.len());
        let (head, tail) = rest.split_at(n);
        out.push(head);
        rest = tail;
        i += 1;
    }
    out
}
