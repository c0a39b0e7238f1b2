//! Wheel odometry (method.md §10): encoder counts become wheel rotations, and wheel rotations over
//! a tick become the body speeds the controller's distance-indexed parts use (the EG distance,
//! the distance-indexed feedforward, taught-distance switching and the segment's distance clock).
//!
//! Counts are cumulative `i32` readings that wrap; only differences of successive readings are
//! used, so a wrap costs nothing. A board without encoders ([`crate::encoder::NoEncoder`]) does
//! not call the odometry: the controller then takes the distance from its own wheel command.

use core::f32::consts::TAU;

use vpf_protocol::DriveParams;

use crate::drive::{body_from_wheels, BodySpeeds, WheelSpeeds};

/// Cumulative encoder readings of both wheels [counts], positive forward, wrapping at the `i32`
/// range.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct EncoderCounts {
    /// Left wheel [counts].
    pub left: i32,
    /// Right wheel [counts].
    pub right: i32,
}

/// How far each wheel turned over an interval [rad], positive forward.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelTravel {
    /// Left wheel [rad].
    pub left_rad: f32,
    /// Right wheel [rad].
    pub right_rad: f32,
}

impl WheelTravel {
    /// Neither wheel turned.
    pub const ZERO: Self = Self {
        left_rad: 0.0,
        right_rad: 0.0,
    };

    /// True when both rotations are finite numbers.
    pub fn is_finite(&self) -> bool {
        self.left_rad.is_finite() && self.right_rad.is_finite()
    }

    /// Both rotations added up.
    pub fn plus(self, other: Self) -> Self {
        Self {
            left_rad: self.left_rad + other.left_rad,
            right_rad: self.right_rad + other.right_rad,
        }
    }

    /// The mean wheel speeds over `dt_s` [rad/s]; `None` when `dt_s` is not positive or a
    /// result is not finite.
    pub fn speeds_over(self, dt_s: f32) -> Option<WheelSpeeds> {
        let positive = dt_s > 0.0;
        if !positive {
            return None;
        }
        let speeds = WheelSpeeds {
            left_radps: self.left_rad / dt_s,
            right_radps: self.right_rad / dt_s,
        };
        speeds.is_finite().then_some(speeds)
    }
}

/// What the body did over an interval.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodyTravel {
    /// Distance along the heading [m] (negative backwards).
    pub distance_m: f32,
    /// Heading change, > 0 to the left [rad].
    pub heading_rad: f32,
}

/// The body's travel for the wheels' `travel`: distance r (a_l + a_r) / 2 and heading change
/// r (a_r - a_l) / b, with r the wheel radius and b the track width (method.md §1).
pub fn body_travel(params: &DriveParams, travel: WheelTravel) -> BodyTravel {
    let r = params.wheel_radius_m;
    BodyTravel {
        distance_m: 0.5 * r * (travel.left_rad + travel.right_rad),
        heading_rad: r * (travel.right_rad - travel.left_rad) / params.track_width_m,
    }
}

/// The body speeds of the wheels' `travel` over `dt_s`; `None` when they cannot be formed.
pub fn body_speeds(params: &DriveParams, travel: WheelTravel, dt_s: f32) -> Option<BodySpeeds> {
    let body = body_from_wheels(params, travel.speeds_over(dt_s)?);
    (body.v_mps.is_finite() && body.omega_radps.is_finite()).then_some(body)
}

/// Turns successive encoder readings into wheel travel.
#[derive(Clone, Copy, Debug)]
pub struct WheelOdometry {
    rad_per_count: f32,
    last: Option<EncoderCounts>,
}

impl WheelOdometry {
    /// For encoders of `counts_per_rev` counts per wheel revolution (0 is taken as 1).
    pub fn new(counts_per_rev: u32) -> Self {
        Self {
            rad_per_count: TAU / counts_per_rev.max(1) as f32,
            last: None,
        }
    }

    /// The wheel travel since the previous reading (zero on the first). Wrapping-safe: the
    /// difference of two readings is taken modulo 2^32, so a counter that wrapped between them
    /// gives the right travel (as long as a wheel turns less than 2^31 counts between readings).
    pub fn update(&mut self, counts: EncoderCounts) -> WheelTravel {
        let travel = match self.last {
            Some(last) => WheelTravel {
                left_rad: counts.left.wrapping_sub(last.left) as f32 * self.rad_per_count,
                right_rad: counts.right.wrapping_sub(last.right) as f32 * self.rad_per_count,
            },
            None => WheelTravel::ZERO,
        };
        self.last = Some(counts);
        travel
    }

    /// Forgets the last reading: the next [`WheelOdometry::update`] gives zero travel.
    pub fn reset(&mut self) {
        self.last = None;
    }

    /// Wheel rotation of one count [rad].
    pub fn rad_per_count(&self) -> f32 {
        self.rad_per_count
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> DriveParams {
        DriveParams {
            wheel_radius_m: 0.1,
            track_width_m: 0.4,
            ..DriveParams::default()
        }
    }

    #[test]
    fn counts_become_wheel_angles() {
        let mut odo = WheelOdometry::new(1000);
        assert_eq!(
            odo.update(EncoderCounts { left: 5, right: -7 }),
            WheelTravel::ZERO
        );
        let t = odo.update(EncoderCounts {
            left: 505,
            right: 993,
        });
        // 500 counts = half a turn, 1000 counts = a whole one.
        assert!((t.left_rad - 0.5 * TAU).abs() < 1e-5, "{t:?}");
        assert!((t.right_rad - TAU).abs() < 1e-5, "{t:?}");
    }

    #[test]
    fn a_wrapping_counter_gives_the_right_travel() {
        let mut odo = WheelOdometry::new(4096);
        let _ = odo.update(EncoderCounts {
            left: i32::MAX - 10,
            right: i32::MIN + 10,
        });
        let t = odo.update(EncoderCounts {
            left: i32::MIN + 9,
            right: i32::MAX - 9,
        });
        let count = odo.rad_per_count();
        // Left 20 counts forward across the top, right 20 back across the bottom.
        assert!((t.left_rad - 20.0 * count).abs() < 1e-6, "{t:?}");
        assert!((t.right_rad + 20.0 * count).abs() < 1e-6, "{t:?}");
    }

    #[test]
    fn body_travel_and_speeds_follow_the_differential_drive() {
        let p = params();
        // Left 1 rad, right 3 rad: distance 0.1 * 2 = 0.2 m, heading 0.1 * 2 / 0.4 = 0.5 rad.
        let t = WheelTravel {
            left_rad: 1.0,
            right_rad: 3.0,
        };
        let b = body_travel(&p, t);
        assert!((b.distance_m - 0.2).abs() < 1e-6 && (b.heading_rad - 0.5).abs() < 1e-6);
        let s = body_speeds(&p, t, 0.5).unwrap_or_default();
        assert!((s.v_mps - 0.4).abs() < 1e-6 && (s.omega_radps - 1.0).abs() < 1e-6);
        assert_eq!(body_speeds(&p, t, 0.0), None);
        assert_eq!(body_speeds(&p, t, f32::NAN), None);
    }

    #[test]
    fn a_reset_starts_from_the_next_reading() {
        let mut odo = WheelOdometry::new(100);
        let _ = odo.update(EncoderCounts { left: 0, right: 0 });
        odo.reset();
        assert_eq!(
            odo.update(EncoderCounts {
                left: 50,
                right: 50
            }),
            WheelTravel::ZERO
        );
    }
}
