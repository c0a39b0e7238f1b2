use super::*;
use crate::link::{Direction, SimLink, SimLinkConfig};
use crate::sim::mcu::McuPort;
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
            port.tick(link, node, t);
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
