//! Per-wheel speed control: a PI loop with feedforward and anti-windup turning a wheel speed
//! command into a duty, or open-loop duty = speed / max speed when the wheel has no encoder.

use embedded_hal::digital::OutputPin;
use embedded_hal::pwm::SetDutyCycle;

use crate::encoder::{EncoderSpeed, NoEncoder, WheelEncoder};
use crate::motor::{Motor, MotorError};

/// PI gains of the wheel speed loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PiGains {
    /// Proportional gain [duty per rad/s].
    pub kp: f32,
    /// Integral gain [duty per rad].
    pub ki: f32,
}

/// PI speed controller: duty = speed / max speed (feedforward) + kp e + ki integral(e), clamped to
/// [-1, 1]. Anti-windup by conditional integration: the integral only moves when the output is
/// not saturated or when the error drives it out of saturation, and ki * integral stays in [-1, 1].
#[derive(Clone, Copy, Debug)]
pub struct SpeedPi {
    gains: PiGains,
    max_speed_radps: f32,
    integral_rad: f32,
}

impl SpeedPi {
    /// A loop for a wheel that reaches `max_speed_radps` at full duty.
    pub fn new(gains: PiGains, max_speed_radps: f32) -> Self {
        Self {
            gains,
            max_speed_radps,
            integral_rad: 0.0,
        }
    }

    /// One update: duty in [-1, 1] for `target_radps` given `measured_radps`, `dt_s` after the last.
    pub fn update(&mut self, target_radps: f32, measured_radps: f32, dt_s: f32) -> f32 {
        let error = target_radps - measured_radps;
        if !error.is_finite() {
            return 0.0;
        }
        let base = open_loop_duty(target_radps, self.max_speed_radps) + self.gains.kp * error;
        let candidate_rad = self.integral_rad + error * dt_s.max(0.0);
        let unclamped = base + self.gains.ki * candidate_rad;
        // Integrate unless saturated with the error pushing further into saturation.
        let winding_up = (unclamped > 1.0 && error > 0.0) || (unclamped < -1.0 && error < 0.0);
        if !winding_up {
            self.integral_rad = candidate_rad;
        }
        if self.gains.ki > 0.0 {
            let limit_rad = 1.0 / self.gains.ki;
            self.integral_rad = self.integral_rad.clamp(-limit_rad, limit_rad);
        }
        (base + self.gains.ki * self.integral_rad).clamp(-1.0, 1.0)
    }

    /// The integral state [rad].
    pub fn integral_rad(&self) -> f32 {
        self.integral_rad
    }

    /// Clears the integral.
    pub fn reset(&mut self) {
        self.integral_rad = 0.0;
    }
}

/// Open-loop duty for a speed: speed / max speed, clamped to [-1, 1] (0 for a bad max).
pub fn open_loop_duty(target_radps: f32, max_speed_radps: f32) -> f32 {
    if max_speed_radps > 0.0 && target_radps.is_finite() {
        (target_radps / max_speed_radps).clamp(-1.0, 1.0)
    } else {
        0.0
    }
}

/// Encoder feedback of a wheel: the encoder, its speed estimate and the PI loop.
#[derive(Debug)]
struct Feedback<ENC> {
    encoder: ENC,
    speed: EncoderSpeed,
    pi: SpeedPi,
}

/// One wheel: motor plus closed-loop (encoder + PI) or open-loop speed control.
#[derive(Debug)]
pub struct WheelServo<PWM, DIR, ENC = NoEncoder> {
    motor: Motor<PWM, DIR>,
    feedback: Option<Feedback<ENC>>,
    max_speed_radps: f32,
}

impl<PWM: SetDutyCycle, DIR: OutputPin> WheelServo<PWM, DIR, NoEncoder> {
    /// A wheel without encoder: duty = speed / `max_speed_radps`.
    pub fn open_loop(motor: Motor<PWM, DIR>, max_speed_radps: f32) -> Self {
        Self {
            motor,
            feedback: None,
            max_speed_radps,
        }
    }
}

impl<PWM: SetDutyCycle, DIR: OutputPin, ENC: WheelEncoder> WheelServo<PWM, DIR, ENC> {
    /// A wheel with an encoder of `counts_per_rev` counts per wheel revolution and a PI loop.
    pub fn closed_loop(
        motor: Motor<PWM, DIR>,
        encoder: ENC,
        counts_per_rev: u32,
        gains: PiGains,
        max_speed_radps: f32,
    ) -> Self {
        Self {
            motor,
            feedback: Some(Feedback {
                encoder,
                speed: EncoderSpeed::new(counts_per_rev),
                pi: SpeedPi::new(gains, max_speed_radps),
            }),
            max_speed_radps,
        }
    }

    /// Drives the wheel toward `target_radps` for the next `dt_s`; returns the duty applied.
    /// A target of exactly 0 (the controller stands still) gives duty 0 and clears the
    /// integral: the wheel rests instead of hunting around 0 in the friction's dead band.
    pub fn update(
        &mut self,
        target_radps: f32,
        dt_s: f32,
    ) -> Result<f32, MotorError<PWM::Error, DIR::Error>> {
        let duty = match self.feedback.as_mut() {
            Some(fb) => {
                let measured_radps = fb.speed.update(fb.encoder.count(), dt_s);
                if target_radps == 0.0 {
                    fb.pi.reset();
                    0.0
                } else {
                    fb.pi.update(target_radps, measured_radps, dt_s)
                }
            }
            None => open_loop_duty(target_radps, self.max_speed_radps),
        };
        self.motor.set_duty(duty)?;
        Ok(duty)
    }

    /// Reads the wheel's encoder now (None without encoder): the count a board hands to
    /// [`crate::odometry::WheelOdometry`] before the controller's tick.
    pub fn count(&mut self) -> Option<i32> {
        self.feedback.as_mut().map(|fb| fb.encoder.count())
    }

    /// The measured wheel speed [rad/s] (None without encoder).
    pub fn measured_radps(&self) -> Option<f32> {
        self.feedback.as_ref().map(|fb| fb.speed.speed_radps())
    }
}
