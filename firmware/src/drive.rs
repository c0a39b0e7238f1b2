//! Differential drive: body speeds (v, omega) <-> wheel speeds, with the wheel speed and
//! acceleration limits of [`DriveParams`].
//!
//! Forward: w_l = (v - omega b/2)/r, w_r = (v + omega b/2)/r (omega > 0 turns left, method.md §1),
//! with r the wheel radius and b the track width. Inverse (odometry): v = r (w_l + w_r)/2,
//! omega = r (w_r - w_l)/b.

use libm::fabsf;

use crate::float::max_f32;
use vpf_protocol::DriveParams;

/// A pair of wheel speeds [rad/s].
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct WheelSpeeds {
    /// Left wheel [rad/s].
    pub left_radps: f32,
    /// Right wheel [rad/s].
    pub right_radps: f32,
}

impl WheelSpeeds {
    /// Both wheels standing still.
    pub const ZERO: Self = Self {
        left_radps: 0.0,
        right_radps: 0.0,
    };

    /// True when both wheel speeds are finite numbers.
    pub fn is_finite(&self) -> bool {
        self.left_radps.is_finite() && self.right_radps.is_finite()
    }

    /// True when both are finite and neither magnitude exceeds `max_radps`.
    pub fn within(&self, max_radps: f32) -> bool {
        self.is_finite() && self.max_abs_radps() <= max_radps
    }

    /// The larger of the two magnitudes [rad/s].
    pub fn max_abs_radps(&self) -> f32 {
        max_f32(fabsf(self.left_radps), fabsf(self.right_radps))
    }

    /// Both wheels multiplied by `factor`.
    fn scaled(self, factor: f32) -> Self {
        Self {
            left_radps: self.left_radps * factor,
            right_radps: self.right_radps * factor,
        }
    }
}

/// Body speeds of the robot.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BodySpeeds {
    /// Translational speed [m/s].
    pub v_mps: f32,
    /// Rotational speed, > 0 to the left [rad/s].
    pub omega_radps: f32,
}

/// Wheel speeds for (v, omega), no limits applied. Non-finite inputs give zero speeds.
pub fn wheels_from_body(params: &DriveParams, v_mps: f32, omega_radps: f32) -> WheelSpeeds {
    if !v_mps.is_finite() || !omega_radps.is_finite() {
        return WheelSpeeds::ZERO;
    }
    let half_track_m = 0.5 * params.track_width_m;
    WheelSpeeds {
        left_radps: (v_mps - omega_radps * half_track_m) / params.wheel_radius_m,
        right_radps: (v_mps + omega_radps * half_track_m) / params.wheel_radius_m,
    }
}

/// Body speeds of given wheel speeds (odometry).
pub fn body_from_wheels(params: &DriveParams, wheels: WheelSpeeds) -> BodySpeeds {
    let r = params.wheel_radius_m;
    BodySpeeds {
        v_mps: 0.5 * r * (wheels.left_radps + wheels.right_radps),
        omega_radps: r * (wheels.right_radps - wheels.left_radps) / params.track_width_m,
    }
}

/// Scales both wheels by one factor so neither exceeds `max_wheel_radps`: the curvature
/// omega / v is kept (only the speed along the path drops). A non-finite wheel speed (NaN, or
/// infinite after an overflow) has no direction to keep: both wheels are 0 then (scaling an
/// infinity would give 0 * inf = NaN).
pub fn saturate(params: &DriveParams, wheels: WheelSpeeds) -> WheelSpeeds {
    if !wheels.is_finite() {
        return WheelSpeeds::ZERO;
    }
    let peak_radps = wheels.max_abs_radps();
    if peak_radps > params.max_wheel_radps && peak_radps > 0.0 {
        wheels.scaled(params.max_wheel_radps / peak_radps)
    } else {
        wheels
    }
}

/// Moves `current` toward `target` by at most `max_wheel_accel_radps2 * dt_s` per wheel.
/// The change of both wheels is scaled by one factor, so the wheel with the larger change is at
/// the limit and the other keeps its proportion: a stop from (w_l, w_r) keeps the curvature.
pub fn limit_acceleration(
    params: &DriveParams,
    current: WheelSpeeds,
    target: WheelSpeeds,
    dt_s: f32,
) -> WheelSpeeds {
    let step_radps = params.max_wheel_accel_radps2 * max_f32(dt_s, 0.0);
    let change = WheelSpeeds {
        left_radps: target.left_radps - current.left_radps,
        right_radps: target.right_radps - current.right_radps,
    };
    let peak_radps = change.max_abs_radps();
    if peak_radps <= step_radps {
        return target;
    }
    let change = change.scaled(step_radps / peak_radps);
    WheelSpeeds {
        left_radps: current.left_radps + change.left_radps,
        right_radps: current.right_radps + change.right_radps,
    }
}

/// A request (v, omega) that is not finite, or whose wheel speeds overflow.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NonFiniteRequest {
    /// The command sent instead: the deceleration towards 0.
    pub wheels: WheelSpeeds,
}

/// The drive stage of the controller: holds the last wheel command and applies both limits.
#[derive(Clone, Copy, Debug)]
pub struct DiffDrive {
    params: DriveParams,
    wheels: WheelSpeeds,
    /// Stopping after a link loss: the acceleration limit is the larger of
    /// `max_wheel_accel_radps2` and `link_loss_decel_radps2`.
    link_loss_stop: bool,
}

impl DiffDrive {
    /// A drive at rest.
    pub const fn new(params: DriveParams) -> Self {
        Self {
            params,
            wheels: WheelSpeeds::ZERO,
            link_loss_stop: false,
        }
    }

    /// Switches the emergency deceleration of a link-loss stop on or off.
    pub fn set_link_loss_stop(&mut self, on: bool) {
        self.link_loss_stop = on;
    }

    /// The acceleration limit in force [rad/s^2].
    pub fn accel_limit_radps2(&self) -> f32 {
        if self.link_loss_stop {
            max_f32(
                self.params.max_wheel_accel_radps2,
                self.params.link_loss_decel_radps2,
            )
        } else {
            self.params.max_wheel_accel_radps2
        }
    }

    /// Its geometry and limits.
    pub fn params(&self) -> &DriveParams {
        &self.params
    }

    /// Next wheel command for (v, omega): inverse kinematics, speed saturation (curvature kept),
    /// then the acceleration limit over `dt_s`. A non-finite request is not followed: see
    /// [`DiffDrive::try_command`]; the command is then the deceleration towards 0.
    pub fn command(&mut self, v_mps: f32, omega_radps: f32, dt_s: f32) -> WheelSpeeds {
        match self.try_command(v_mps, omega_radps, dt_s) {
            Ok(wheels) => wheels,
            Err(NonFiniteRequest { wheels }) => wheels,
        }
    }

    /// [`DiffDrive::command`], telling a non-finite request apart: when v or omega is NaN or
    /// infinite, or their wheel speeds overflow, the wheels decelerate towards 0 within the
    /// acceleration limit and the error carries that command. The command is always finite.
    pub fn try_command(
        &mut self,
        v_mps: f32,
        omega_radps: f32,
        dt_s: f32,
    ) -> Result<WheelSpeeds, NonFiniteRequest> {
        let raw = wheels_from_body(&self.params, v_mps, omega_radps);
        let finite = v_mps.is_finite() && omega_radps.is_finite() && raw.is_finite();
        let target = if finite {
            saturate(&self.params, raw)
        } else {
            WheelSpeeds::ZERO
        };
        let limits = DriveParams {
            max_wheel_accel_radps2: self.accel_limit_radps2(),
            ..self.params
        };
        let next = limit_acceleration(&limits, self.wheels, target, dt_s);
        // The held command is finite by construction; never let anything else be held.
        self.wheels = if next.is_finite() {
            next
        } else {
            WheelSpeeds::ZERO
        };
        if finite {
            Ok(self.wheels)
        } else {
            Err(NonFiniteRequest {
                wheels: self.wheels,
            })
        }
    }

    /// Scales the held command into the wheel speed limit (curvature kept); a non-finite one
    /// becomes 0.
    pub fn clamp_to_limits(&mut self) {
        self.wheels = saturate(&self.params, self.wheels);
    }

    /// The last wheel command.
    pub fn wheels(&self) -> WheelSpeeds {
        self.wheels
    }

    /// Body speeds of the last wheel command.
    pub fn body(&self) -> BodySpeeds {
        body_from_wheels(&self.params, self.wheels)
    }

    /// True when both wheels are commanded to 0.
    pub fn is_stopped(&self) -> bool {
        self.wheels == WheelSpeeds::ZERO
    }
}
