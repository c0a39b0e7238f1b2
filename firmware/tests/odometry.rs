//! Where the controller's odometry comes from: with wheel travel reported
//! (`tick_with_odometry`) everything distance-indexed follows the wheels, not the command.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

mod common;

use common::bench::{segment, Bench, TICK_US};
use vpf_firmware::odometry::WheelTravel;
use vpf_firmware::Controller;
use vpf_protocol::{ControlParams, Segment, SwitchTiming};

fn long_segments() -> [Segment; 2] {
    let long = |last| Segment {
        taught_distance_m: 1.8,
        rotation_rad: 0.0,
        ..segment(if last { 2 } else { 1 }, 0.0, last)
    };
    [long(false), long(true)]
}

fn taught() -> ControlParams {
    ControlParams {
        switch_timing: SwitchTiming::TaughtDistance,
        ..ControlParams::default()
    }
}

/// Falling image error: only the taught-distance timeout ends the segment.
fn falling(t: f32) -> Option<(f32, f32)> {
    Some((0.0, 500.0 - 10.0 * t))
}

#[test]
fn taught_distance_switching_counts_the_distance_the_wheels_drove() {
    let mut by_command = Bench::new(taught(), &long_segments());
    let (t_command, _) = by_command.time_of_first_switch(&mut falling);
    // Encoders that see the commanded motion: the same switch, within a tick.
    let mut exact = Bench::new(taught(), &long_segments());
    exact.wheel_scale = Some(1.0);
    let (t_exact, _) = exact.time_of_first_switch(&mut falling);
    assert!(
        (t_exact - t_command).abs() <= 0.011,
        "{t_exact} vs {t_command}"
    );
    // Wheels that turn at 60 % of their command (a weak motor at its limit, slip): the switch
    // waits until the wheels drove 1.1 * 1.8 m. A controller counting its command would switch
    // at t_command.
    let mut slow = Bench::new(taught(), &long_segments());
    slow.wheel_scale = Some(0.6);
    let (t_slow, _) = slow.time_of_first_switch(&mut falling);
    let v = slow.c.segment_plan().unwrap().v_mps;
    let ramp_s = taught().v_transition_s;
    eprintln!("switch by command {t_command:.3} s, wheels at 60 % {t_slow:.3} s (v {v:.3})");
    assert!(t_slow > 1.1 * 1.8 / (0.6 * v), "{t_slow}");
    assert!(t_slow < 1.1 * 1.8 / (0.6 * v) + ramp_s, "{t_slow}");
    assert!(t_slow > 1.5 * t_command, "{t_slow} vs {t_command}");
}

#[test]
fn the_status_distance_is_the_measured_travel() {
    let mut b = Bench::new(taught(), &long_segments());
    b.wheel_scale = Some(0.5);
    let mut commanded_m = 0.0f32;
    for _ in 0..300 {
        let cmd = b.tick_with(&mut falling);
        commanded_m += cmd.v_mps * TICK_US as f32 * 1e-6;
    }
    let odometry_m = b.c.status().odometry_m;
    assert!(b.c.odometry_measured());
    // Half the command, but one tick behind it (the travel of a tick is reported at the next).
    let last_tick_m = b.last_cmd.v_mps * TICK_US as f32 * 1e-6;
    let expected_m = 0.5 * (commanded_m - last_tick_m);
    assert!(
        (odometry_m - expected_m).abs() < 1e-3,
        "{odometry_m} vs {expected_m}"
    );
    // Without encoders the status counts the command.
    let mut c = Bench::new(taught(), &long_segments());
    for _ in 0..300 {
        c.tick_with(&mut falling);
    }
    assert!(!c.c.odometry_measured());
    assert!((c.c.status().odometry_m - (commanded_m - last_tick_m)).abs() < 1e-3);
}

#[test]
fn travel_on_a_tick_that_took_no_time_is_carried_to_the_next() {
    let mut c = Controller::new();
    c.configure(ControlParams::default()).unwrap();
    let travel = WheelTravel {
        left_rad: 0.1,
        right_rad: 0.1,
    };
    let _ = c.tick_with_odometry(0, WheelTravel::ZERO);
    let _ = c.tick_with_odometry(10_000, travel);
    let _ = c.tick_with_odometry(10_000, travel);
    let _ = c.tick_with_odometry(20_000, travel);
    let r = ControlParams::default().drive.wheel_radius_m;
    // 0.3 rad on both wheels in all.
    assert!(
        (c.status().odometry_m - 0.3 * r).abs() < 1e-5,
        "{}",
        c.status().odometry_m
    );
    // Travel that is not finite is ignored.
    let _ = c.tick_with_odometry(
        30_000,
        WheelTravel {
            left_rad: f32::NAN,
            right_rad: 0.1,
        },
    );
    assert!(c.status().odometry_m.is_finite());
}
