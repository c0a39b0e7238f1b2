use super::*;
use crate::link::{Direction, SimLink, SimLinkConfig};
use crate::sim::mcu::McuPort;
use vpf_firmware::odometry::EncoderCounts;
use vpf_firmware::Node;

fn segments(n: u16) -> Vec<Segment> {
    (1..=n)
        .map(|index| Segment {
            index,
            m_ki: 0.0,
            taught_distance_m: 1.5,
            rotation_rad: 0.0,
            last: index == n,
        })
        .collect()
}

/// Runs host and node over a SimLink for `ms` milliseconds, 1 ms per step, 100 Hz ticks.
fn exchange(host: &mut HostSession, node: &mut Node, link: &mut SimLink, from_ms: u64, ms: u64) {
    let mut port = McuPort::new();
    for k in from_ms..from_ms + ms {
        let t = k * 1000;
        link.advance(t);
        port.deliver(link, node, t, |_, _| {});
        if k % 10 == 0 {
            port.tick(link, node, t, EncoderCounts::default());
        }
        host.poll(&mut link.host(), t).unwrap();
    }
}

#[test]
fn session_configures_streams_the_plan_and_starts() {
    let mut link = SimLink::new(SimLinkConfig::default()).unwrap();
    let mut node = Node::new();
    // More segments than the window holds: the rest follow on NeedSegments.
    let mut host = HostSession::new(ControlParams::default(), segments(40));
    host.open(&mut link.host(), 0).unwrap();
    exchange(&mut host, &mut node, &mut link, 0, 300);
    assert_eq!(host.phase(), Phase::Started);
    assert_eq!(node.controller().state(), ControllerState::Running);
    assert_eq!(host.controller_state(), Some(ControllerState::Running));
    assert_eq!(host.target_index(), 1);
    assert!(host.faults().is_empty());
    // Hello, Configure, the first window of segments, Start: each a frame the node decoded;
    // the host decoded everything the node sent.
    let decoded = u64::from(node.decode_stats().frames_ok);
    assert!(host.frames_sent() > 4, "{}", host.frames_sent());
    assert_eq!(host.frames_sent(), decoded);
    assert!(host.decode_stats().frames_ok > 0);
    assert_eq!(host.decode_stats().dropped(), 0);
}

#[test]
fn a_lost_hello_is_repeated() {
    let mut link = SimLink::new(SimLinkConfig::default()).unwrap();
    let mut node = Node::new();
    let mut host = HostSession::new(ControlParams::default(), segments(3));
    host.open(&mut link.host(), 0).unwrap();
    // The Hello is lost: read it away before the node sees it.
    link.advance(50_000);
    let mut sink = [0u8; 256];
    while link.recv(Direction::HostToMcu, &mut sink) > 0 {}
    exchange(&mut host, &mut node, &mut link, 50, 150);
    assert_eq!(host.phase(), Phase::Greeting);
    // After RETRY_US the Hello goes out again and the session completes.
    exchange(&mut host, &mut node, &mut link, 200, 400);
    assert_eq!(host.phase(), Phase::Started);
    assert_eq!(node.controller().state(), ControllerState::Running);
}

/// A valid measurement against `target` (on the path, m = 0).
fn on_path(target: u16) -> Measurement {
    Measurement {
        seq: 0,
        target_index: target,
        m: 0.0,
        f2: -0.5,
        f1_times_d: 0.0,
        image_error_px: 50.0,
        inliers: 40,
        age_us: 0,
        flags: vpf_protocol::MeasurementFlags::valid(),
    }
}

/// [`exchange`] with a camera: a measurement against the reported target every 30 ms once
/// started; while `outage(t_ms)` every byte on the line is lost, both ways.
fn exchange_fed(
    host: &mut HostSession,
    node: &mut Node,
    link: &mut SimLink,
    from_ms: u64,
    ms: u64,
    outage: impl Fn(u64) -> bool,
) {
    let mut port = McuPort::new();
    let mut sink = [0u8; 256];
    for k in from_ms..from_ms + ms {
        let t = k * 1000;
        link.advance(t);
        if outage(k) {
            while link.recv(Direction::HostToMcu, &mut sink) > 0 {}
            while link.recv(Direction::McuToHost, &mut sink) > 0 {}
        }
        port.deliver(link, node, t, |_, _| {});
        if k % 10 == 0 {
            port.tick(link, node, t, EncoderCounts::default());
        }
        host.poll(&mut link.host(), t).unwrap();
        if k % 30 == 0 && host.phase() == Phase::Started {
            let target = host.target_index();
            host.send_measurement(&mut link.host(), on_path(target))
                .unwrap();
        }
    }
}

#[test]
fn a_restarted_host_resumes_the_route_without_configuring_it_again() {
    let mut link = SimLink::new(SimLinkConfig::default()).unwrap();
    let mut node = Node::with_boot_id(11);
    let mut host = HostSession::new(ControlParams::default(), segments(40));
    host.open(&mut link.host(), 0).unwrap();
    exchange_fed(&mut host, &mut node, &mut link, 0, 6_000, |_| false);
    let target = node.controller().target_index();
    assert!(target >= 2, "switched at least once: {target}");
    let used_before = node.measurement_stats().used;
    let refused_before = node.segment_stats().refused;
    // The old host is gone; a new process (new session id) greets after 50 ms.
    let mut host = HostSession::new(ControlParams::default(), segments(40)).with_session_id(2);
    host.open(&mut link.host(), 6_050_000).unwrap();
    exchange_fed(&mut host, &mut node, &mut link, 6_050, 3_000, |_| false);
    let resync = host.resync_stats();
    assert_eq!(resync.adopted, 1, "{resync:?}");
    assert_eq!(resync.configures, 0, "no Configure: {resync:?}");
    assert_eq!(node.sessions(), 2);
    assert_eq!(node.controller().state(), ControllerState::Running);
    assert!(node.controller().target_index() >= target);
    // Its measurements, numbered from 1 again, steer.
    assert!(node.measurement_stats().used > used_before + 50);
    assert_eq!(
        node.segment_stats().refused,
        refused_before,
        "nothing re-sent the node holds"
    );
}

#[test]
fn an_mcu_reset_is_seen_and_the_route_is_uploaded_again_from_the_current_target() {
    let mut link = SimLink::new(SimLinkConfig::default()).unwrap();
    let mut node = Node::with_boot_id(1);
    let mut host = HostSession::new(ControlParams::default(), segments(40));
    host.open(&mut link.host(), 0).unwrap();
    exchange_fed(&mut host, &mut node, &mut link, 0, 6_000, |_| false);
    let target = node.controller().target_index();
    assert!(target >= 2, "switched at least once: {target}");
    // The MCU restarts (a new boot id); the host keeps running.
    let mut node = Node::with_boot_id(2);
    exchange_fed(&mut host, &mut node, &mut link, 6_000, 2_000, |_| false);
    let resync = host.resync_stats();
    assert_eq!(resync.mcu_resets, 1, "{resync:?}");
    assert_eq!(resync.configures, 2, "{resync:?}");
    assert_eq!(node.controller().state(), ControllerState::Running);
    assert_eq!(node.controller().target_index(), target);
    assert_eq!(
        node.controller().plan().front().map(|s| s.index),
        Some(target)
    );
    assert!(node.measurement_stats().used > 30);
}

#[test]
fn after_a_link_outage_longer_than_the_timeout_the_route_resumes() {
    let mut link = SimLink::new(SimLinkConfig::default()).unwrap();
    let mut node = Node::new();
    let mut host = HostSession::new(ControlParams::default(), segments(40));
    host.open(&mut link.host(), 0).unwrap();
    exchange_fed(&mut host, &mut node, &mut link, 0, 2_000, |_| false);
    assert_eq!(node.controller().state(), ControllerState::Running);
    // 1.5 s without a byte either way: the controller stops for the link.
    exchange_fed(&mut host, &mut node, &mut link, 2_000, 1_500, |_| true);
    assert_eq!(node.controller().state(), ControllerState::Stopped);
    assert_ne!(node.faults() & FaultCode::LinkTimeout.bit(), 0);
    assert_eq!(host.resync_stats().restarts, 0);
    // The link is back: the host starts it again.
    exchange_fed(&mut host, &mut node, &mut link, 3_500, 1_000, |_| false);
    assert_eq!(node.controller().state(), ControllerState::Running);
    assert_eq!(node.faults() & FaultCode::LinkTimeout.bit(), 0);
    assert_eq!(host.resync_stats().restarts, 1);
    // A stop the host asked for is not undone.
    host.stop(&mut link.host()).unwrap();
    exchange_fed(&mut host, &mut node, &mut link, 4_500, 2_000, |_| false);
    assert_eq!(node.controller().state(), ControllerState::Stopped);
    assert_eq!(host.resync_stats().restarts, 1);
}
