//! Sessions and resynchronisation at the node (method.md §7.13): `HelloAck` tells a host where
//! the route is, a new session id restarts the measurement numbering without touching the
//! route, the boot id is in every telemetry, and a resumed route never steers on a measurement
//! captured before its stop or older than the measurement timeout.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::bench::{measurement, segment, Bench, TICK_US};
use vpf_firmware::{MeasurementUse, Node, PLAN_CAPACITY};

const _: () = assert!(
    PLAN_CAPACITY < 20,
    "the tests send more segments than the window holds"
);
use vpf_protocol::{
    params_digest, ControlParams, ControllerState, HelloAck, HostToMcu, McuToHost, Measurement,
    PROTOCOL_VERSION,
};

fn hello(session_id: u32) -> HostToMcu {
    HostToMcu::Hello {
        protocol_version: PROTOCOL_VERSION,
        session_id,
    }
}

/// The `HelloAck` among the node's queued messages.
fn ack_of(node: &mut Node) -> HelloAck {
    let mut ack = None;
    while let Some(msg) = node.pop_message() {
        if let McuToHost::HelloAck(a) = msg {
            ack = Some(a);
        }
    }
    ack.expect("a HelloAck")
}

/// A node of boot id 42 running a 30-segment route, 20 of them sent, for 2 s with
/// measurements numbered 1.. in session 7.
fn running_node() -> (Node, u64, u32) {
    let mut node = Node::with_boot_id(42);
    let params = ControlParams::default();
    node.handle(hello(7), 0);
    node.handle(HostToMcu::Configure(params), 0);
    for i in 1..=20 {
        node.handle(HostToMcu::Segment(segment(i, 0.0, false)), 0);
    }
    node.handle(HostToMcu::Start, 0);
    let mut now_us = 0;
    let mut seq = 0;
    while now_us < 2_000_000 {
        if now_us % 30_000 == 0 {
            seq += 1;
            node.handle(
                HostToMcu::Measurement(measurement(seq, 1, 0.01, 50.0)),
                now_us,
            );
        }
        node.handle(HostToMcu::Heartbeat, now_us);
        node.tick(now_us);
        now_us += TICK_US;
    }
    assert_eq!(node.controller().state(), ControllerState::Running);
    (node, now_us, seq)
}

#[test]
fn hello_ack_tells_where_the_route_is() {
    let mut fresh = Node::with_boot_id(9);
    fresh.handle(hello(3), 0);
    let ack = ack_of(&mut fresh);
    assert_eq!(ack.protocol_version, PROTOCOL_VERSION);
    assert_eq!(usize::from(ack.plan_capacity), PLAN_CAPACITY);
    assert_eq!((ack.boot_id, ack.session_id), (9, 3));
    assert!(!ack.configured);
    assert_eq!(ack.params_digest, 0);
    assert_eq!(ack.state, ControllerState::Idle);
    assert_eq!(ack.next_segment_index, 0);

    let (mut node, now_us, _) = running_node();
    node.handle(hello(8), now_us);
    let ack = ack_of(&mut node);
    assert_eq!((ack.boot_id, ack.session_id), (42, 8));
    assert!(ack.configured);
    assert_eq!(ack.params_digest, params_digest(&ControlParams::default()));
    assert_eq!(ack.state, ControllerState::Running);
    assert_eq!(ack.target_index, 1);
    // The window (16) holds fewer than the 20 segments sent.
    assert_eq!(usize::from(ack.next_segment_index), PLAN_CAPACITY + 1);
    assert!(!ack.last_segment_received);
    assert_eq!(node.sessions(), 2);
    assert_eq!(node.telemetry().boot_id, 42);
}

#[test]
fn a_new_session_numbers_measurements_again_and_keeps_the_route() {
    let (mut node, mut now_us, last_seq) = running_node();
    assert!(last_seq > 50);
    let used = |node: &Node| node.measurement_stats().used;
    let old = |node: &Node| node.measurement_stats().old;
    // The old session's numbering: a low number is old.
    let before = old(&node);
    node.handle(HostToMcu::Measurement(measurement(1, 1, 0.0, 50.0)), now_us);
    assert_eq!(old(&node), before + 1);
    // The same session greeting again (a retry) changes nothing.
    node.handle(hello(7), now_us);
    node.handle(HostToMcu::Measurement(measurement(2, 1, 0.0, 50.0)), now_us);
    assert_eq!(old(&node), before + 2);
    // A restarted host: new id, numbering from 1 is taken; the route goes on untouched.
    now_us += TICK_US;
    node.handle(hello(1234), now_us);
    let taken = used(&node);
    node.handle(HostToMcu::Measurement(measurement(1, 1, 0.0, 50.0)), now_us);
    assert_eq!(used(&node), taken + 1);
    assert_eq!(node.controller().state(), ControllerState::Running);
    assert_eq!(node.controller().target_index(), 1);
    assert!(node.controller().status().t_segment_s > 1.5);
}

fn aged(seq: u32, age_us: u32) -> Measurement {
    Measurement {
        age_us,
        ..measurement(seq, 1, 0.02, 50.0)
    }
}

#[test]
fn a_resumed_route_refuses_measurements_captured_before_its_stop() {
    let two = [segment(1, 0.0, false), segment(2, 0.0, true)];
    let mut b = Bench::new(ControlParams::default(), &two);
    while b.t_s() < 1.0 {
        b.tick_with(&mut |_| Some((0.01, 50.0)));
    }
    // The stop begins at the latest tick's time; Start again 100 ms later, still stopping.
    let stop_us = b.now_us - TICK_US;
    b.c.stop();
    for _ in 0..10 {
        b.tick_with(&mut |_| None);
    }
    assert_eq!(b.c.state(), ControllerState::Stopping);
    assert!(b.c.start(b.now_us));
    let now_us = b.now_us;
    // Captured 50 ms before the stop began, within the 250 ms timeout by age: refused.
    let age_us = (now_us - stop_us + 50_000) as u32;
    assert!(age_us < 250_000);
    assert_eq!(
        b.c.measurement(&aged(1000, age_us), now_us),
        MeasurementUse::Stale
    );
    // Captured after the stop began, but older than the timeout on arrival: refused.
    let later = now_us + 200_000;
    assert_eq!(
        b.c.measurement(&aged(1001, 260_000), later),
        MeasurementUse::Stale
    );
    // Captured after the stop began and fresh: taken.
    assert_eq!(
        b.c.measurement(&aged(1002, 5_000), later),
        MeasurementUse::Used
    );
}

#[test]
fn a_late_frame_from_before_the_stop_does_not_resume_a_route_held_for_lost_measurements() {
    let two = [segment(1, 0.0, false), segment(2, 0.0, true)];
    let mut b = Bench::new(ControlParams::default(), &two);
    while b.t_s() < 1.0 {
        b.tick_with(&mut |_| Some((0.01, 50.0)));
    }
    // No frames until the measurement-loss stop begins.
    while b.c.state() == ControllerState::Running {
        b.tick_with(&mut |_| None);
    }
    let stop_us = b.now_us - TICK_US;
    // A late frame captured 40 ms before the stop (fresh by age): it does not resume.
    let age_us = (b.now_us - stop_us + 40_000) as u32;
    assert_eq!(
        b.c.measurement(&aged(5000, age_us), b.now_us),
        MeasurementUse::Stale
    );
    assert_eq!(b.c.state(), ControllerState::Stopping);
    // A frame captured now does.
    assert_eq!(
        b.c.measurement(&aged(5001, 0), b.now_us),
        MeasurementUse::Used
    );
    assert_eq!(b.c.state(), ControllerState::Running);
}
