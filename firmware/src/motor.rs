//! H-bridge motor driver on embedded-hal 1.0: a signed duty becomes a direction pin and a PWM duty.

use embedded_hal::digital::OutputPin;
use embedded_hal::pwm::SetDutyCycle;

/// A hardware error from the PWM channel or the direction pin.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MotorError<P, D> {
    /// The PWM channel failed.
    Pwm(P),
    /// The direction pin failed.
    Direction(D),
}

/// One motor: PWM magnitude plus a direction pin (high = forward unless inverted).
#[derive(Debug)]
pub struct Motor<PWM, DIR> {
    pwm: PWM,
    dir: DIR,
    inverted: bool,
}

impl<PWM: SetDutyCycle, DIR: OutputPin> Motor<PWM, DIR> {
    /// A motor whose forward direction is `dir` high.
    pub fn new(pwm: PWM, dir: DIR) -> Self {
        Self {
            pwm,
            dir,
            inverted: false,
        }
    }

    /// The same motor with forward on `dir` low (a motor mounted mirrored).
    pub fn inverted(mut self) -> Self {
        self.inverted = !self.inverted;
        self
    }

    /// Applies a signed duty in [-1, 1] (clamped; NaN is 0): the sign sets the direction pin,
    /// the magnitude the PWM duty, rounded to the channel's resolution.
    pub fn set_duty(&mut self, duty: f32) -> Result<(), MotorError<PWM::Error, DIR::Error>> {
        let duty = if duty.is_nan() {
            0.0
        } else {
            duty.clamp(-1.0, 1.0)
        };
        let forward = (duty >= 0.0) != self.inverted;
        if forward {
            self.dir.set_high().map_err(MotorError::Direction)?;
        } else {
            self.dir.set_low().map_err(MotorError::Direction)?;
        }
        let max = self.pwm.max_duty_cycle();
        // |duty| <= 1, so the product is within [0, max]; `as` truncates (after + 0.5: rounds
        // half up) and saturates anyway.
        let raw = (libm::fabsf(duty) * f32::from(max) + 0.5) as u16;
        self.pwm
            .set_duty_cycle(raw.min(max))
            .map_err(MotorError::Pwm)
    }

    /// Duty 0 (coast).
    pub fn coast(&mut self) -> Result<(), MotorError<PWM::Error, DIR::Error>> {
        self.pwm.set_duty_cycle_fully_off().map_err(MotorError::Pwm)
    }

    /// Gives the PWM channel and the direction pin back.
    pub fn release(self) -> (PWM, DIR) {
        (self.pwm, self.dir)
    }
}
