//! Per-wheel speed control: a PI loop with feedforward and anti-windup turning a wheel speed
//! command into a duty, or open-loop duty = speed / max speed when the wheel has no encoder.
//!
//! The loop runs at its own rate, `speed_loop_hz` ([`SpeedLoopRate`]): a whole number of runs in
//! each control period, evenly spaced, the first one right after the control tick. Each run
//! reads the encoders, updates the duty and holds it until the next run (docs/method.md §10).

use embedded_hal::digital::OutputPin;
use embedded_hal::pwm::SetDutyCycle;

use crate::encoder::{EncoderSpeed, NoEncoder, WheelEncoder};
use crate::motor::{Motor, MotorError};

/// Default rate of the wheel speed loop [Hz]: ten runs in the default 100 Hz control period.
pub const SPEED_LOOP_HZ_DEFAULT: u32 = 1000;

/// Rates of the wheel speed loop a board accepts [Hz]: from the slowest control tick
/// ([`crate::config::TICK_HZ_RANGE`]) to 20 kHz (the PWM period of a motor driver).
pub const SPEED_LOOP_HZ_RANGE: core::ops::RangeInclusive<u32> = 20..=20_000;

/// Why a speed-loop rate does not fit a control rate.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SpeedLoopRateError {
    /// `speed_loop_hz` is outside [`SPEED_LOOP_HZ_RANGE`].
    OutOfRange {
        /// The rate given [Hz].
        speed_loop_hz: u32,
    },
    /// `speed_loop_hz` is not a whole multiple (at least 1) of the control rate.
    NotMultipleOfTick {
        /// The rate given [Hz].
        speed_loop_hz: u32,
        /// The control rate [Hz].
        tick_hz: u16,
    },
}

impl core::fmt::Display for SpeedLoopRateError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match *self {
            Self::OutOfRange { speed_loop_hz } => write!(
                f,
                "speed_loop_hz = {speed_loop_hz} must be in {}..={}",
                SPEED_LOOP_HZ_RANGE.start(),
                SPEED_LOOP_HZ_RANGE.end()
            ),
            Self::NotMultipleOfTick {
                speed_loop_hz,
                tick_hz,
            } => write!(
                f,
                "speed_loop_hz = {speed_loop_hz} must be a whole multiple of tick_hz = {tick_hz}"
            ),
        }
    }
}

/// The wheel speed loop's rate against the control rate: `runs_per_tick` runs of the loop in
/// every control period, `period_s` apart.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SpeedLoopRate {
    /// Runs of the speed loop in one control period (>= 1).
    pub runs_per_tick: u16,
    /// Time between two runs [s].
    pub period_s: f32,
}

impl SpeedLoopRate {
    /// The rate `speed_loop_hz` [Hz] for a control loop at `tick_hz` [Hz]: it must be in
    /// [`SPEED_LOOP_HZ_RANGE`] and a whole multiple of `tick_hz` (the one place both are checked).
    pub fn new(speed_loop_hz: u32, tick_hz: u16) -> Result<Self, SpeedLoopRateError> {
        if !SPEED_LOOP_HZ_RANGE.contains(&speed_loop_hz) {
            return Err(SpeedLoopRateError::OutOfRange { speed_loop_hz });
        }
        let tick = u32::from(tick_hz);
        let runs = speed_loop_hz.checked_div(tick).unwrap_or(0);
        match u16::try_from(runs) {
            Ok(runs) if runs >= 1 && runs as u32 * tick == speed_loop_hz => Ok(Self {
                runs_per_tick: runs,
                period_s: 1.0 / speed_loop_hz as f32,
            }),
            _ => Err(SpeedLoopRateError::NotMultipleOfTick {
                speed_loop_hz,
                tick_hz,
            }),
        }
    }

    /// The rate nearest `speed_loop_hz` that fits `tick_hz` (0 is taken as 1): the whole number
    /// of runs per tick nearest the ratio, at least 1. What a board runs when the host configures
    /// a control rate its speed-loop rate does not divide.
    pub fn nearest(speed_loop_hz: u32, tick_hz: u16) -> Self {
        let tick = u32::from(tick_hz.max(1));
        let runs = ((speed_loop_hz + tick / 2) / tick).clamp(1, u32::from(u16::MAX));
        Self {
            runs_per_tick: runs as u16,
            period_s: 1.0 / (runs * tick) as f32,
        }
    }
}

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

#[cfg(test)]
mod rate_tests {
    use super::*;

    #[test]
    fn the_rate_must_be_a_whole_multiple_of_the_tick_within_range() {
        let r = SpeedLoopRate::new(1000, 100).unwrap_or(SpeedLoopRate::nearest(1, 1));
        assert_eq!(r.runs_per_tick, 10);
        assert!((r.period_s - 1e-3).abs() < 1e-9);
        assert_eq!(
            SpeedLoopRate::new(1000, 30),
            Err(SpeedLoopRateError::NotMultipleOfTick {
                speed_loop_hz: 1000,
                tick_hz: 30
            })
        );
        // Slower than the tick is no rate of its own.
        assert!(SpeedLoopRate::new(50, 100).is_err());
        assert!(SpeedLoopRate::new(100, 100).is_ok());
        assert_eq!(
            SpeedLoopRate::new(30_000, 100),
            Err(SpeedLoopRateError::OutOfRange {
                speed_loop_hz: 30_000
            })
        );
        assert!(SpeedLoopRate::new(1000, 0).is_err());
    }

    #[test]
    fn the_nearest_rate_fits_any_tick() {
        let r = SpeedLoopRate::nearest(1000, 30);
        assert_eq!(r.runs_per_tick, 33);
        assert!((r.period_s - 1.0 / 990.0).abs() < 1e-9);
        assert_eq!(SpeedLoopRate::nearest(10, 100).runs_per_tick, 1);
        assert_eq!(SpeedLoopRate::nearest(1000, 0).runs_per_tick, 1000);
    }
}
