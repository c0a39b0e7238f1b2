//! The host link (UART0) is cut mid-route on the emulated board: the firmware's link failsafe
//! stops the motors within its bound (the link timeout, then the emergency deceleration of a
//! link loss from the wheel speed limit, plus two ticks).

mod hil_common;

use vpf_host::hil::BoardMcu;
use vpf_host::sim::closed_loop::{ClosedLoop, Flow};

#[test]
fn cutting_the_host_link_stops_the_motors_within_the_failsafe_bound() {
    let Some(qemu) = hil_common::qemu() else {
        return;
    };
    let (world, setup) = hil_common::paper_rt_setup(8);
    let cut_us = 8_000_000;
    let p = &setup.params;
    let tick_us = 1_000_000 / u64::from(p.tick_hz);
    // The link-loss stop uses the emergency deceleration (the larger of the two limits).
    let decel_radps2 = p
        .drive
        .max_wheel_accel_radps2
        .max(p.drive.link_loss_decel_radps2);
    let decel_us =
        (f64::from(p.drive.max_wheel_radps) / f64::from(decel_radps2) * 1e6).ceil() as u64;
    let bound_us = u64::from(p.link_timeout_ms) * 1000 + decel_us + 2 * tick_us;
    let mut mcu = BoardMcu::start(qemu).unwrap_or_else(|e| panic!("{e}"));
    mcu.cut_host_link_at(cut_us);
    let log = mcu.log();
    let mut closed_loop = ClosedLoop::new(&world, &setup, mcu).unwrap_or_else(|e| panic!("{e}"));
    while closed_loop.next_event_us() < cut_us + bound_us + 500_000 {
        let flow = closed_loop.step().unwrap_or_else(|e| panic!("{e}"));
        assert_eq!(flow, Flow::Continue, "the route cannot end while cut");
    }
    let log = log.borrow();
    assert_eq!(log.error, None);
    // Commanded to move, or a motor driver still driving.
    let moving = |t: &&vpf_host::hil::BoardTick| {
        let r = &t.report;
        r.left_radps != 0.0 || r.right_radps != 0.0 || r.left_duty != 0.0 || r.right_duty != 0.0
    };
    let before: Vec<_> = log
        .ticks
        .iter()
        .filter(|t| t.loop_time_us < cut_us)
        .collect();
    assert!(
        before.iter().rev().take(10).all(moving),
        "the robot drives when the link is cut"
    );
    let last_moving_us = log
        .ticks
        .iter()
        .filter(moving)
        .map(|t| t.loop_time_us)
        .max()
        .unwrap_or(0);
    assert!(
        last_moving_us >= cut_us,
        "it still drives right after the cut"
    );
    assert!(
        last_moving_us <= cut_us + bound_us,
        "motors stopped {} ms after the cut, bound {} ms",
        (last_moving_us - cut_us) / 1000,
        bound_us / 1000
    );
    let after: Vec<_> = log
        .ticks
        .iter()
        .filter(|t| t.loop_time_us > cut_us + bound_us)
        .collect();
    assert!(after.len() > 10 && !after.iter().any(moving));
}
