//! The wheel motors and their encoders (method.md §10), one model for the simulator's plant and
//! the HIL rig's: a DC motor behind an H-bridge, driven by a duty in [-1, 1] (the voltage limit:
//! full duty is the supply), with a first-order lag, Coulomb and viscous friction, and an
//! incremental encoder that counts whole steps of the wheel's angle.
//!
//! With u the duty (times the motor's `strength`), omega the wheel speed:
//!
//! tau domega/dt = omega_free (u - c sgn(omega) - b omega) - omega
//!
//! omega_free is the wheel speed at full duty without friction, c the Coulomb friction and b the
//! viscous friction, both as the duty they take. At rest the wheel breaks away only when
//! |u| > c (the dead band). Within a step of constant u and one direction of turning the
//! equation is linear and integrated exactly: omega tends to omega_ss = omega_free (u - c sgn) /
//! (1 + omega_free b) with the time constant tau / (1 + omega_free b); a wheel that comes to
//! rest within a step stays there unless the duty breaks it away.

use serde::{Deserialize, Serialize};

use vpf_firmware::speed_loop::{SpeedLoopRate, SPEED_LOOP_HZ_DEFAULT};

use super::error::SimError;
use super::scenario::checks::{non_negative, positive};

/// `[motor]`: the motors, the encoders, and the wheel speed loop of the simulated board. Units in
/// the names; the defaults are a small geared DC motor that follows its duty within tens of
/// milliseconds, so the paper scenarios run as with ideal wheels.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MotorSection {
    /// Time constant tau of the motor with the wheel (no friction) [s]; 0: the wheel follows
    /// the duty at once.
    pub time_constant_s: f64,
    /// Wheel speed at full duty without friction, omega_free [rad/s]; also the feedforward of the
    /// board's speed loop (duty = speed / omega_free).
    pub free_speed_radps: f64,
    /// Coulomb friction c, as the duty it takes [-]: the dead band of a wheel at rest.
    pub coulomb_friction_duty: f64,
    /// Viscous friction b, as the duty it takes per wheel speed [1/(rad/s)].
    pub viscous_friction_duty_per_radps: f64,
    /// Torque of the left motor relative to the model (a weaker motor < 1) [-].
    pub left_strength: f64,
    /// Torque of the right motor relative to the model [-].
    pub right_strength: f64,
    /// Encoder counts per wheel revolution (after quadrature decoding).
    pub counts_per_rev: u32,
    /// Counts of the left encoder per true wheel angle, relative to `counts_per_rev` [-]
    /// (a worn wheel or steady slip: 1.02 reads 2 % too far).
    pub left_encoder_scale: f64,
    /// The same for the right encoder [-].
    pub right_encoder_scale: f64,
    /// Proportional gain of the board's wheel speed loop [duty per rad/s].
    pub speed_kp: f64,
    /// Integral gain of the board's wheel speed loop [duty per rad].
    pub speed_ki: f64,
    /// Rate of the board's wheel speed loop [Hz]: a whole multiple of `rates.controller_hz`
    /// (`vpf_firmware::speed_loop::SpeedLoopRate`); the plant is sub-stepped at it.
    pub speed_loop_hz: u32,
}

impl Default for MotorSection {
    fn default() -> Self {
        Self {
            time_constant_s: 0.02,
            free_speed_radps: 15.0,
            coulomb_friction_duty: 0.02,
            viscous_friction_duty_per_radps: 0.002,
            left_strength: 1.0,
            right_strength: 1.0,
            counts_per_rev: 65536,
            left_encoder_scale: 1.0,
            right_encoder_scale: 1.0,
            speed_kp: 0.4,
            speed_ki: 15.0,
            speed_loop_hz: SPEED_LOOP_HZ_DEFAULT,
        }
    }
}

impl MotorSection {
    /// Checks every value; an error names `origin` and the field.
    pub fn check(&self, origin: &str) -> Result<(), SimError> {
        non_negative(origin, "motor.time_constant_s", self.time_constant_s)?;
        positive(origin, "motor.free_speed_radps", self.free_speed_radps)?;
        let fractions = [
            ("motor.coulomb_friction_duty", self.coulomb_friction_duty),
            (
                "motor.viscous_friction_duty_per_radps",
                self.viscous_friction_duty_per_radps,
            ),
        ];
        for (field, v) in fractions {
            non_negative(origin, field, v)?;
            if v >= 1.0 {
                return Err(SimError::field(origin, field, format!("= {v} must be < 1")));
            }
        }
        for (field, v) in [
            ("motor.left_strength", self.left_strength),
            ("motor.right_strength", self.right_strength),
            ("motor.left_encoder_scale", self.left_encoder_scale),
            ("motor.right_encoder_scale", self.right_encoder_scale),
        ] {
            positive(origin, field, v)?;
        }
        if !(16..=1_000_000).contains(&self.counts_per_rev) {
            return Err(SimError::field(
                origin,
                "motor.counts_per_rev",
                format!("= {} must be in 16..=1000000", self.counts_per_rev),
            ));
        }
        non_negative(origin, "motor.speed_kp", self.speed_kp)?;
        non_negative(origin, "motor.speed_ki", self.speed_ki)?;
        Ok(())
    }

    /// Checks `speed_loop_hz` against the control rate `controller_hz` (the firmware's rule,
    /// [`SpeedLoopRate::new`]); an error names `origin` and the field.
    pub fn check_speed_loop(&self, origin: &str, controller_hz: u16) -> Result<(), SimError> {
        SpeedLoopRate::new(self.speed_loop_hz, controller_hz)
            .map(|_| ())
            .map_err(|e| SimError::field(origin, "motor.speed_loop_hz", e.to_string()))
    }

    /// Ideal wheels: no lag, no friction (the duty sets the speed at once), exact encoders.
    pub fn ideal(free_speed_radps: f64) -> Self {
        Self {
            time_constant_s: 0.0,
            free_speed_radps,
            coulomb_friction_duty: 0.0,
            viscous_friction_duty_per_radps: 0.0,
            ..Self::default()
        }
    }

    /// The model of the left (`false`) or right (`true`) wheel.
    pub fn wheel(&self, right: bool) -> (Motor, Encoder) {
        let (strength, scale) = if right {
            (self.right_strength, self.right_encoder_scale)
        } else {
            (self.left_strength, self.left_encoder_scale)
        };
        (
            Motor {
                tau_s: self.time_constant_s,
                free_speed_radps: self.free_speed_radps,
                coulomb_duty: self.coulomb_friction_duty,
                viscous_duty_per_radps: self.viscous_friction_duty_per_radps,
                strength,
                speed_radps: 0.0,
                angle_rad: 0.0,
            },
            Encoder {
                counts_per_rad: f64::from(self.counts_per_rev) * scale / std::f64::consts::TAU,
            },
        )
    }
}

/// One wheel's motor: its speed and angle under a duty.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motor {
    tau_s: f64,
    free_speed_radps: f64,
    coulomb_duty: f64,
    viscous_duty_per_radps: f64,
    strength: f64,
    speed_radps: f64,
    angle_rad: f64,
}

impl Motor {
    /// Wheel speed [rad/s].
    pub fn speed_radps(&self) -> f64 {
        self.speed_radps
    }

    /// Wheel angle turned since the start [rad].
    pub fn angle_rad(&self) -> f64 {
        self.angle_rad
    }

    /// The wheel turns at `speed_radps` for `dt_s`, whatever the duty (a wheel whose motion is
    /// given, not modelled).
    pub fn turn(&mut self, speed_radps: f64, dt_s: f64) {
        if dt_s > 0.0 && speed_radps.is_finite() {
            self.speed_radps = speed_radps;
            self.angle_rad += speed_radps * dt_s;
        }
    }

    /// Speed approached and rate 1/time constant while turning in direction `sign`: omega_ss
    /// and lambda of the module's equation.
    fn target(&self, duty: f64, sign: f64) -> (f64, f64) {
        let gain = 1.0 + self.free_speed_radps * self.viscous_duty_per_radps;
        let drive = duty - self.coulomb_duty * sign;
        (self.free_speed_radps * drive / gain, gain / self.tau_s)
    }

    /// The direction a wheel at rest breaks away in under `duty`, 0 within the dead band.
    fn breakaway(&self, duty: f64) -> f64 {
        if duty.abs() > self.coulomb_duty {
            duty.signum()
        } else {
            0.0
        }
    }

    /// Advances by `dt_s` under `duty` (clamped to [-1, 1], the voltage limit; not finite is 0).
    pub fn step(&mut self, duty: f64, dt_s: f64) {
        if dt_s.is_nan() || dt_s <= 0.0 {
            return;
        }
        let duty = if duty.is_finite() {
            duty.clamp(-1.0, 1.0) * self.strength
        } else {
            0.0
        };
        if self.tau_s <= 0.0 {
            let sign = self.breakaway(duty);
            let speed = if sign == 0.0 {
                0.0
            } else {
                self.target(duty, sign).0
            };
            self.speed_radps = speed;
            self.angle_rad += speed * dt_s;
            return;
        }
        let mut left_s = dt_s;
        // At most: turning, coming to rest, breaking away again.
        for _ in 0..3 {
            if left_s <= 0.0 {
                break;
            }
            let w0 = self.speed_radps;
            let sign = if w0 != 0.0 {
                w0.signum()
            } else {
                self.breakaway(duty)
            };
            if sign == 0.0 {
                return;
            }
            let (w_ss, lambda) = self.target(duty, sign);
            // Time until the speed reaches 0, if it heads there (w_ss on the other side).
            let stop_s = if w_ss * sign < 0.0 && w0 != 0.0 {
                ((w0 - w_ss) / (-w_ss)).ln() / lambda
            } else if w_ss * sign < 0.0 {
                // From rest towards the other side: cannot happen (breakaway picked sign).
                0.0
            } else {
                f64::INFINITY
            };
            let h = left_s.min(stop_s);
            let decay = (-lambda * h).exp();
            self.angle_rad += w_ss * h + (w0 - w_ss) * (1.0 - decay) / lambda;
            self.speed_radps = if h >= stop_s {
                0.0
            } else {
                w_ss + (w0 - w_ss) * decay
            };
            left_s -= h;
        }
    }
}

/// One wheel's incremental encoder.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Encoder {
    counts_per_rad: f64,
}

impl Encoder {
    /// The cumulative count at wheel angle `angle_rad`: whole steps (rounded towards minus
    /// infinity, as edges are counted), wrapping at the `i32` range like a hardware counter.
    pub fn count(&self, angle_rad: f64) -> i32 {
        let steps = (angle_rad * self.counts_per_rad).floor();
        // The i64 holds any count a run reaches; the cast to i32 wraps as the counter does.
        (steps as i64) as i32
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn section() -> MotorSection {
        MotorSection {
            time_constant_s: 0.05,
            free_speed_radps: 10.0,
            coulomb_friction_duty: 0.05,
            viscous_friction_duty_per_radps: 0.01,
            ..MotorSection::default()
        }
    }

    fn run(motor: &mut Motor, duty: f64, t_s: f64, dt_s: f64) {
        let steps = (t_s / dt_s).round() as usize;
        for _ in 0..steps {
            motor.step(duty, dt_s);
        }
    }

    #[test]
    fn the_step_response_is_first_order_with_the_closed_form_values() {
        let (mut m, _) = section().wheel(false);
        // omega_ss = 10 (0.5 - 0.05) / (1 + 10 * 0.01) = 4.0909; time constant 0.05 / 1.1.
        let w_ss = 10.0 * 0.45 / 1.1;
        let tc = 0.05 / 1.1;
        run(&mut m, 0.5, tc, tc / 1000.0);
        let expected = w_ss * (1.0 - (-1.0f64).exp());
        assert!((m.speed_radps() - expected).abs() < 1e-3, "{m:?}");
        // The angle is the integral of the speed: w_ss (t - tc (1 - e^-t/tc)).
        let angle = w_ss * (tc - tc * (1.0 - (-1.0f64).exp()));
        assert!((m.angle_rad() - angle).abs() < 1e-4, "{m:?}");
        run(&mut m, 0.5, 1.0, 1e-3);
        assert!((m.speed_radps() - w_ss).abs() < 1e-6);
        // A coarse step gives the same (the integration is exact per step).
        let (mut coarse, _) = section().wheel(false);
        run(&mut coarse, 0.5, tc, tc);
        assert!((coarse.speed_radps() - expected).abs() < 1e-9);
    }

    #[test]
    fn a_wheel_at_rest_stays_within_the_dead_band() {
        let (mut m, _) = section().wheel(false);
        run(&mut m, 0.049, 1.0, 1e-3);
        assert_eq!(m.speed_radps(), 0.0);
        assert_eq!(m.angle_rad(), 0.0);
        run(&mut m, -0.06, 1.0, 1e-3);
        // Just outside: omega_ss = 10 (-0.06 + 0.05) / 1.1.
        assert!((m.speed_radps() + 0.1 / 1.1).abs() < 1e-6, "{m:?}");
    }

    #[test]
    fn friction_brings_a_coasting_wheel_to_rest_and_it_stays() {
        let (mut m, _) = section().wheel(false);
        run(&mut m, 1.0, 0.5, 1e-3);
        run(&mut m, 0.0, 0.5, 1e-2);
        assert_eq!(m.speed_radps(), 0.0, "{m:?}");
        let angle = m.angle_rad();
        run(&mut m, 0.0, 0.5, 1e-2);
        assert_eq!(m.angle_rad(), angle);
    }

    #[test]
    fn full_duty_is_the_voltage_limit() {
        let (mut m, _) = section().wheel(false);
        run(&mut m, 5.0, 1.0, 1e-3);
        let limit = 10.0 * 0.95 / 1.1;
        assert!((m.speed_radps() - limit).abs() < 1e-6, "{m:?}");
        run(&mut m, f64::NAN, 0.001, 1e-3);
        assert!(m.speed_radps() < limit);
    }

    #[test]
    fn a_weaker_motor_is_slower_under_the_same_duty() {
        let weak = MotorSection {
            right_strength: 0.5,
            ..section()
        };
        let (mut l, _) = weak.wheel(false);
        let (mut r, _) = weak.wheel(true);
        run(&mut l, 0.5, 1.0, 1e-3);
        run(&mut r, 0.5, 1.0, 1e-3);
        assert!((r.speed_radps() - 10.0 * 0.2 / 1.1).abs() < 1e-6);
        assert!(l.speed_radps() > 2.0 * r.speed_radps());
    }

    #[test]
    fn ideal_wheels_follow_the_duty_at_once() {
        let (mut m, _) = MotorSection::ideal(12.0).wheel(false);
        m.step(0.25, 0.5);
        assert_eq!(m.speed_radps(), 3.0);
        assert!((m.angle_rad() - 1.5).abs() < 1e-12);
    }

    #[test]
    fn encoders_count_whole_steps_and_wrap() {
        let s = MotorSection {
            counts_per_rev: 1000,
            right_encoder_scale: 1.02,
            ..MotorSection::default()
        };
        let (_, left) = s.wheel(false);
        let (_, right) = s.wheel(true);
        let turn = std::f64::consts::TAU;
        assert_eq!(left.count(turn * 0.5), 500);
        assert_eq!(left.count(-turn * 0.0005), -1);
        assert_eq!(right.count(turn * 1.0001), 1020);
        // 2^31 counts on: the counter wraps.
        let far = (f64::from(i32::MAX) + 11.0) / 1000.0 * turn;
        assert_eq!(left.count(far), i32::MIN + 10);
    }

    #[test]
    fn bad_values_name_the_field() {
        let bad = MotorSection {
            coulomb_friction_duty: 1.5,
            ..MotorSection::default()
        };
        let e = bad.check("x.toml").map(|_| ()).unwrap_err().to_string();
        assert!(e.contains("motor.coulomb_friction_duty"), "{e}");
        let bad = MotorSection {
            counts_per_rev: 1,
            ..MotorSection::default()
        };
        let e = bad.check("x.toml").map(|_| ()).unwrap_err().to_string();
        assert!(e.contains("motor.counts_per_rev"), "{e}");
        assert!(MotorSection::default().check("x.toml").is_ok());
        let e = MotorSection::default()
            .check_speed_loop("x.toml", 30)
            .map(|_| ())
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("motor.speed_loop_hz") && e.contains("multiple"),
            "{e}"
        );
        assert!(MotorSection::default()
            .check_speed_loop("x.toml", 100)
            .is_ok());
    }
}
