//! Why each segment ended, as the controller tells it on `Status::last_switch_cause`, with a
//! scripted camera: the image error rising after tau gives `ImageError`, one that never rises
//! gives `Timeout` (at 1.1 tau, or past the taught distance), the route's last segment
//! `RouteEnd`; a `Configure` forgets the cause.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::bench::{segment, Bench};
use vpf_firmware::SwitchCause;
use vpf_protocol::{ControlParams, ControllerState, Segment, SwitchTiming};

fn three_segments() -> [Segment; 3] {
    [
        segment(1, 0.0, false),
        segment(2, 0.0, false),
        segment(3, 0.0, true),
    ]
}

/// Ticks to the first switch with `camera`; the cause told on that tick and the segment time
/// of the switch against tau.
fn first_switch(
    b: &mut Bench,
    camera: &mut dyn FnMut(f32) -> Option<(f32, f32)>,
) -> (Option<SwitchCause>, f32, f32) {
    assert_eq!(b.c.status().last_switch_cause, None, "no switch yet");
    let (t_switch_s, tau_s) = b.time_of_first_switch(camera);
    (b.c.status().last_switch_cause, t_switch_s, tau_s)
}

#[test]
fn an_image_error_rising_after_tau_is_told_as_image_error() {
    let mut b = Bench::new(ControlParams::default(), &three_segments());
    let (cause, t_s, tau_s) = first_switch(&mut b, &mut |t| Some((0.0, 100.0 + 10.0 * t)));
    assert_eq!(cause, Some(SwitchCause::ImageError));
    assert!(
        t_s > tau_s && t_s < 1.1 * tau_s,
        "{t_s} against tau {tau_s}"
    );
}

#[test]
fn an_image_error_that_never_rises_is_told_as_the_timeout() {
    let mut b = Bench::new(ControlParams::default(), &three_segments());
    let (cause, t_s, tau_s) = first_switch(&mut b, &mut |t| Some((0.0, 500.0 - 10.0 * t)));
    assert_eq!(cause, Some(SwitchCause::Timeout));
    assert!(t_s > 1.1 * tau_s, "{t_s} against 1.1 tau {}", 1.1 * tau_s);
}

#[test]
fn the_taught_distance_timeout_is_told_as_the_timeout() {
    let params = ControlParams {
        switch_timing: SwitchTiming::TaughtDistance,
        ..ControlParams::default()
    };
    let long = |index, last| Segment {
        taught_distance_m: 1.8,
        ..segment(index, 0.0, last)
    };
    let mut b = Bench::new(params, &[long(1, false), long(2, true)]);
    let (cause, t_s, tau_s) = first_switch(&mut b, &mut |t| Some((0.0, 500.0 - 10.0 * t)));
    assert_eq!(cause, Some(SwitchCause::Timeout));
    assert!(
        t_s > 1.1 * tau_s,
        "the distance form waits past 1.1 tau: {t_s}"
    );
}

#[test]
fn every_switch_tells_its_own_cause_and_the_last_is_the_route_end() {
    // Segment 1: rising error (image error); segment 2: falling (timeout); segment 3 is last.
    let mut b = Bench::new(ControlParams::default(), &three_segments());
    let mut causes = Vec::new();
    while b.c.state() == ControllerState::Running && b.t_s() < 30.0 {
        let target = b.c.target_index();
        let cmd = b.tick_with(&mut |t| {
            let rising = target == 1;
            Some((
                0.0,
                if rising {
                    100.0 + 10.0 * t
                } else {
                    500.0 - 10.0 * t
                },
            ))
        });
        if cmd.switched {
            causes.push(b.c.status().last_switch_cause);
        }
    }
    assert_eq!(
        causes,
        [
            Some(SwitchCause::ImageError),
            Some(SwitchCause::Timeout),
            Some(SwitchCause::RouteEnd)
        ]
    );
    assert_eq!(b.c.status().switches, 3);
    // The cause stays until the next switch, through the stop; a Configure forgets it.
    while b.c.state() == ControllerState::Stopping {
        b.tick_with(&mut |_| None);
    }
    assert_eq!(b.c.state(), ControllerState::Finished);
    assert_eq!(b.c.status().last_switch_cause, Some(SwitchCause::RouteEnd));
    b.c.configure(ControlParams::default()).unwrap();
    assert_eq!(b.c.status().last_switch_cause, None);
}
