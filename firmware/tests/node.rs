//! The protocol-facing Node through real frames: Hello/HelloAck, a whole session (segments on
//! request, telemetry rate, link-timeout fault), bad bytes counted, never a panic on any input.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use proptest::prelude::*;
use vpf_firmware::{Node, PLAN_CAPACITY};
use vpf_protocol::frame::{encode, HOST_TO_MCU_MAX_FRAME, MCU_TO_HOST_MAX_FRAME};
use vpf_protocol::{
    ControlParams, ControllerState, FaultCode, HelloAck, HostToMcu, McuToHost, McuToHostDecoder,
    Measurement, MeasurementFlags, Segment, PROTOCOL_VERSION,
};

fn frame(msg: &HostToMcu) -> Vec<u8> {
    let mut buf = [0u8; HOST_TO_MCU_MAX_FRAME];
    let n = encode(msg, &mut buf).unwrap();
    buf[..n].to_vec()
}

/// Everything the node has to send, decoded as the host would.
fn drain(node: &mut Node, host: &mut McuToHostDecoder) -> Vec<McuToHost> {
    let mut out = [0u8; 3 * MCU_TO_HOST_MAX_FRAME];
    let mut msgs = Vec::new();
    loop {
        let n = node.poll_tx(&mut out);
        if n == 0 {
            return msgs;
        }
        msgs.extend(host.feed(&out[..n]));
    }
}

/// The bits of every fault code.
fn all_fault_bits() -> u16 {
    FaultCode::ALL
        .iter()
        .fold(0, |bits, code| bits | code.bit())
}

#[test]
fn hello_round_trip_through_frames() {
    let mut node = Node::new();
    let mut host = McuToHostDecoder::new();
    node.receive(
        &frame(&HostToMcu::Hello {
            protocol_version: PROTOCOL_VERSION,
            session_id: 1,
        }),
        0,
    );
    assert_eq!(
        drain(&mut node, &mut host),
        vec![McuToHost::HelloAck(HelloAck {
            protocol_version: PROTOCOL_VERSION,
            plan_capacity: PLAN_CAPACITY as u16,
            boot_id: 0,
            session_id: 1,
            configured: false,
            params_digest: 0,
            state: ControllerState::Idle,
            target_index: 0,
            next_segment_index: 0,
            last_segment_received: false,
        })]
    );
    assert_eq!(host.dropped(), 0);
    // Another version: still answered (so the host sees ours), plus a fault.
    node.receive(
        &frame(&HostToMcu::Hello {
            protocol_version: 99,
            session_id: 1,
        }),
        10,
    );
    let msgs = drain(&mut node, &mut host);
    assert!(msgs.contains(&McuToHost::Fault {
        code: FaultCode::VersionMismatch
    }));
    assert!(matches!(msgs[0], McuToHost::HelloAck(_)));
    assert_ne!(node.faults() & FaultCode::VersionMismatch.bit(), 0);
}

#[test]
fn small_output_buffer_holds_frames_back() {
    let mut node = Node::new();
    node.receive(
        &frame(&HostToMcu::Hello {
            protocol_version: PROTOCOL_VERSION,
            session_id: 1,
        }),
        0,
    );
    let mut tiny = [0u8; 3];
    assert_eq!(node.poll_tx(&mut tiny), 0);
    let mut host = McuToHostDecoder::new();
    assert_eq!(
        drain(&mut node, &mut host).len(),
        1,
        "frame kept until it fits"
    );
}

#[test]
fn bad_bytes_are_counted_and_reported() {
    let mut node = Node::new();
    let mut host = McuToHostDecoder::new();
    let mut corrupted = frame(&HostToMcu::Heartbeat);
    corrupted[1] ^= 0x40;
    let mut bytes = vec![0x13, 0x37, 0x00];
    bytes.extend(&corrupted);
    bytes.extend(frame(&HostToMcu::Heartbeat));
    node.receive(&bytes, 0);
    let stats = node.decode_stats();
    assert_eq!(stats.frames_ok, 1);
    assert_eq!(stats.dropped(), 2);
    assert_ne!(node.faults() & FaultCode::BadFrames.bit(), 0);
    let mut msgs = Vec::new();
    for i in 0..10 {
        node.tick(i * 10_000);
        msgs.extend(drain(&mut node, &mut host));
    }
    assert!(msgs.contains(&McuToHost::Fault {
        code: FaultCode::BadFrames
    }));
    let telemetry: Vec<_> = msgs
        .iter()
        .filter_map(|m| match m {
            McuToHost::Telemetry(t) => Some(*t),
            _ => None,
        })
        .collect();
    assert_eq!(telemetry.len(), 1);
    assert_ne!(telemetry[0].faults & FaultCode::BadFrames.bit(), 0);
    // Reported once: the bit clears after the telemetry that carried it.
    assert_eq!(node.faults() & FaultCode::BadFrames.bit(), 0);
}

#[test]
fn bad_configure_is_answered_with_a_fault() {
    let mut node = Node::new();
    let mut host = McuToHostDecoder::new();
    let bad = ControlParams {
        v_min_mps: 1.0,
        v_max_mps: 0.5,
        ..ControlParams::default()
    };
    node.receive(&frame(&HostToMcu::Configure(bad)), 0);
    assert_eq!(
        drain(&mut node, &mut host),
        vec![McuToHost::Fault {
            code: FaultCode::BadConfig
        }]
    );
    assert!(!node.controller().is_configured());
}

#[test]
fn session_streams_segments_sends_telemetry_and_faults_on_link_loss() {
    let mut node = Node::new();
    let mut host = McuToHostDecoder::new();
    let mut now: u64 = 0;
    let total_segments: u16 = 40;
    let send = |node: &mut Node, msg: HostToMcu, now: u64| node.receive(&frame(&msg), now);

    send(
        &mut node,
        HostToMcu::Hello {
            protocol_version: PROTOCOL_VERSION,
            session_id: 1,
        },
        now,
    );
    send(
        &mut node,
        HostToMcu::Configure(ControlParams::default()),
        now,
    );
    let msgs = drain(&mut node, &mut host);
    assert!(
        msgs.contains(&McuToHost::NeedSegments { from_index: 0 }),
        "{msgs:?}"
    );
    // Answer NeedSegments as a host would: the window holds the segments from the current
    // target (telemetry) up to `from_index`, so it has room for CAP - (from - target) more.
    let fill = |node: &mut Node, from: u16, target: u16, now: u64| {
        let (first, room) = if from == 0 {
            node.receive(&frame(&HostToMcu::PlanFrom { first_index: 1 }), now);
            (1, PLAN_CAPACITY as u16)
        } else {
            (from, PLAN_CAPACITY as u16 - (from - target))
        };
        for index in (first..first + room).take_while(|&i| i <= total_segments) {
            let s = Segment {
                index,
                m_ki: 0.01,
                taught_distance_m: 1.5,
                rotation_rad: 0.0,
                last: index == total_segments,
            };
            node.receive(&frame(&HostToMcu::Segment(s)), now);
        }
    };
    fill(&mut node, 0, 0, now);
    assert_eq!(node.controller().plan().len(), PLAN_CAPACITY);
    assert_eq!(node.controller().state(), ControllerState::Ready);
    send(&mut node, HostToMcu::Start, now);

    // 12 s at 100 Hz with a 30 Hz camera; answer NeedSegments; count telemetry per second.
    let mut seq = 0;
    let mut telemetry_ticks = Vec::new();
    let mut switch_ticks = Vec::new();
    let mut last_target = 1;
    for tick in 0..1200u32 {
        if tick % 3 == 0 {
            seq += 1;
            let m = Measurement {
                seq,
                target_index: node.controller().target_index(),
                m: 0.0,
                f2: -0.5,
                f1_times_d: 0.0,
                image_error_px: 100.0,
                inliers: 30,
                age_us: 0,
                flags: MeasurementFlags::valid(),
            };
            send(&mut node, HostToMcu::Measurement(m), now);
        }
        let cmd = node.tick(now);
        if cmd.switched {
            switch_ticks.push(tick + 1); // Telemetry::tick counts ticks from 1
        }
        for msg in drain(&mut node, &mut host) {
            match msg {
                McuToHost::NeedSegments { from_index } => {
                    fill(&mut node, from_index, last_target, now)
                }
                McuToHost::Telemetry(t) => {
                    telemetry_ticks.push(t.tick);
                    assert_eq!(t.state, ControllerState::Running);
                    assert!(t.target_index >= last_target);
                    last_target = t.target_index;
                    assert_eq!(t.faults, 0, "faults {:#x}", t.faults);
                }
                other => panic!("unexpected {other:?}"),
            }
        }
        now += 10_000;
    }
    assert!(switch_ticks.len() >= 2, "switches {switch_ticks:?}");
    // One every 10 ticks (10 Hz) on a fixed schedule, plus one on each switch tick.
    let periodic = telemetry_ticks.iter().filter(|&&t| t % 10 == 0).count();
    assert_eq!(periodic, 120);
    assert_eq!(
        telemetry_ticks.len(),
        120 + switch_ticks.iter().filter(|&&t| t % 10 != 0).count()
    );
    assert!(switch_ticks.iter().all(|t| telemetry_ticks.contains(t)));
    // The window was refilled after every switch: full again, contiguous from the target.
    assert_eq!(node.controller().plan().len(), PLAN_CAPACITY);
    assert_eq!(
        node.controller().plan().front().map(|s| s.index),
        Some(node.controller().target_index())
    );
    assert_eq!(last_target, node.controller().target_index());

    // Link silent: after 200 ms a LinkTimeout fault, and the robot stops.
    let mut faults = Vec::new();
    let mut stopped_at = None;
    for i in 0..200u64 {
        let cmd = node.tick(now);
        for msg in drain(&mut node, &mut host) {
            if let McuToHost::Fault { code } = msg {
                faults.push((i, code));
            }
        }
        if stopped_at.is_none() && cmd.left_radps == 0.0 && cmd.right_radps == 0.0 {
            stopped_at = Some(i);
        }
        now += 10_000;
    }
    assert_eq!(
        faults.first().map(|f| f.1),
        Some(FaultCode::LinkTimeout),
        "{faults:?}"
    );
    // The last message (a measurement on tick 1197) was 30 ms before the silence began: the
    // fault comes on the first tick more than 200 ms after it.
    let silent_for_ms = 30 + faults[0].0 * 10;
    assert_eq!(silent_for_ms, 210, "link fault after {silent_for_ms} ms");
    assert!(stopped_at.is_some());
    assert_eq!(node.controller().state(), ControllerState::Stopped);
    assert_eq!(host.dropped(), 0);
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    /// Any bytes, any chunking, ticks in between, any output buffer: no panic, and the node
    /// keeps answering a valid Hello afterwards.
    #[test]
    fn random_bytes_never_panic(
        chunks in prop::collection::vec(prop::collection::vec(any::<u8>(), 0..200), 0..20),
        out_len in 0usize..200,
    ) {
        let mut node = Node::new();
        let mut now = 0u64;
        let mut out = vec![0u8; out_len];
        for chunk in &chunks {
            node.receive(chunk, now);
            let _ = node.tick(now);
            let _ = node.poll_tx(&mut out);
            now += 10_000;
        }
        let stats = node.decode_stats();
        prop_assert!(stats.frames_ok + stats.dropped() <= chunks.iter().map(|c| c.len() as u32).sum::<u32>());
        // A delimiter ends whatever garbage was pending, then a Hello is answered.
        let mut hello = vec![0u8];
        hello.extend(frame(&HostToMcu::Hello { protocol_version: PROTOCOL_VERSION, session_id: 1 }));
        node.receive(&hello, now);
        let mut host = McuToHostDecoder::new();
        let msgs = drain(&mut node, &mut host);
        prop_assert!(msgs.iter().any(|m| matches!(m, McuToHost::HelloAck(_))), "{:?}", msgs);
    }

    /// Random but well-framed host messages (any parameters, indices, values, order): no panic,
    /// wheel commands stay finite and within the wheel speed limit.
    #[test]
    fn random_messages_keep_commands_bounded(
        ops in prop::collection::vec((0u8..7, any::<u16>(), any::<f32>(), any::<u32>()), 0..300),
    ) {
        let mut node = Node::new();
        let mut now = 0u64;
        let mut out = [0u8; 4 * MCU_TO_HOST_MAX_FRAME];
        for (kind, index, x, seq) in ops {
            let msg = match kind {
                0 => HostToMcu::Configure(ControlParams { d_min_m: x.abs().min(5.0), ..ControlParams::default() }),
                1 => HostToMcu::Segment(Segment { index: index % 8, m_ki: x, taught_distance_m: 0.0, rotation_rad: 0.0, last: seq % 5 == 0 }),
                2 => HostToMcu::Start,
                3 => HostToMcu::Stop,
                4 => HostToMcu::Heartbeat,
                _ => HostToMcu::Measurement(Measurement {
                    seq,
                    target_index: index % 8,
                    m: x,
                    f2: f32::from_bits(seq),
                    f1_times_d: x,
                    image_error_px: x,
                    inliers: index,
                    age_us: seq,
                    flags: MeasurementFlags((seq & 0xff) as u8),
                }),
            };
            node.receive(&frame(&msg), now);
            let cmd = node.tick(now);
            let limit = node.controller().params().drive.max_wheel_radps * 1.0001;
            prop_assert!(cmd.left_radps.is_finite() && cmd.right_radps.is_finite());
            prop_assert!(cmd.left_radps.abs() <= limit && cmd.right_radps.abs() <= limit);
            // Only bits of known fault codes are ever raised.
            prop_assert_eq!(node.faults() & !all_fault_bits(), 0);
            let _ = node.poll_tx(&mut out);
            now += 10_000;
        }
    }
}

#[test]
fn telemetry_carries_the_odometry_and_the_wheel_duties_through_frames() {
    use vpf_firmware::odometry::WheelTravel;
    let mut node = Node::new();
    let mut host = McuToHostDecoder::new();
    node.receive(&frame(&HostToMcu::Configure(ControlParams::default())), 0);
    drain(&mut node, &mut host);
    // Not running: the controller still counts what the encoders report. 0.5 rad on each
    // wheel per 10 ms tick, 10 ticks (one telemetry period at 100 Hz).
    let travel = WheelTravel {
        left_rad: 0.5,
        right_rad: 0.5,
    };
    node.set_wheel_duties(0.25, -0.5);
    let mut telemetry = Vec::new();
    for k in 1..=10u64 {
        node.tick_with_odometry(k * 10_000, travel);
        telemetry.extend(
            drain(&mut node, &mut host)
                .into_iter()
                .filter_map(|m| match m {
                    McuToHost::Telemetry(t) => Some(t),
                    _ => None,
                }),
        );
    }
    let t = telemetry.last().expect("a telemetry frame in one period");
    assert_eq!((t.left_duty, t.right_duty), (0.25, -0.5));
    let status_odometry_m = node.controller().status().odometry_m;
    assert_eq!(t.odometry_m, status_odometry_m);
    // The frame carries the encoders' distance, not 0: 0.5 rad x r = 0.04125 m per tick.
    let expected_m = 0.5 * ControlParams::default().drive.wheel_radius_m * 10.0;
    assert!(
        (t.odometry_m - expected_m).abs() < 1e-4,
        "odometry {} m, expected {expected_m} m",
        t.odometry_m
    );
}
