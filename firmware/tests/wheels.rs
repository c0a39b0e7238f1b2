//! Wheel hardware side: Motor on embedded-hal mocks, encoder speed, PI anti-windup, servo modes.
#![allow(clippy::unwrap_used, clippy::expect_used, clippy::panic)]

use std::io::ErrorKind;

use embedded_hal_mock::eh1::digital::{Mock as PinMock, State, Transaction as PinTx};
use embedded_hal_mock::eh1::pwm::{Mock as PwmMock, Transaction as PwmTx};
use embedded_hal_mock::eh1::MockError;
use vpf_firmware::encoder::{EncoderSpeed, WheelEncoder};
use vpf_firmware::motor::{Motor, MotorError};
use vpf_firmware::speed_loop::{open_loop_duty, PiGains, SpeedPi, WheelServo};

#[test]
fn motor_sets_direction_then_duty() {
    let pwm = PwmMock::new(&[
        PwmTx::max_duty_cycle(1000),
        PwmTx::set_duty_cycle(500),
        PwmTx::max_duty_cycle(1000),
        PwmTx::set_duty_cycle(250),
        PwmTx::max_duty_cycle(1000),
        PwmTx::set_duty_cycle(1000),
        PwmTx::max_duty_cycle(1000),
        PwmTx::set_duty_cycle(0),
        PwmTx::set_duty_cycle(0),
    ]);
    let dir = PinMock::new(&[
        PinTx::set(State::High),
        PinTx::set(State::Low),
        PinTx::set(State::Low),
        PinTx::set(State::High),
    ]);
    let mut motor = Motor::new(pwm, dir);
    motor.set_duty(0.5).unwrap();
    motor.set_duty(-0.25).unwrap();
    motor.set_duty(-3.0).unwrap(); // clamped to full reverse
    motor.set_duty(f32::NAN).unwrap(); // NaN is 0
    motor.coast().unwrap();
    let (mut pwm, mut dir) = motor.release();
    pwm.done();
    dir.done();
}

#[test]
fn inverted_motor_and_errors() {
    let pwm = PwmMock::new(&[
        PwmTx::max_duty_cycle(255),
        PwmTx::set_duty_cycle(64),
        PwmTx::max_duty_cycle(255),
        PwmTx::set_duty_cycle(26).with_error(MockError::Io(ErrorKind::NotConnected)),
    ]);
    let dir = PinMock::new(&[
        PinTx::set(State::Low),
        PinTx::set(State::High),
        PinTx::set(State::Low).with_error(MockError::Io(ErrorKind::NotConnected)),
    ]);
    let mut motor = Motor::new(pwm, dir).inverted();
    motor.set_duty(0.25).unwrap(); // forward on an inverted motor: dir low; 0.25 * 255 = 63.75 -> 64
    assert!(matches!(motor.set_duty(-0.1), Err(MotorError::Pwm(_))));
    assert!(matches!(motor.set_duty(0.1), Err(MotorError::Direction(_))));
    let (mut pwm, mut dir) = motor.release();
    pwm.done();
    dir.done();
}

#[test]
fn encoder_speed_handles_wrap() {
    let mut s = EncoderSpeed::new(1000);
    assert_eq!(s.update(i32::MAX - 5, 0.01), 0.0);
    // 10 counts in 10 ms across the wrap: 1000 counts/s = 1 rev/s.
    let w = s.update(i32::MIN + 4, 0.01);
    assert!((w - std::f32::consts::TAU).abs() < 1e-3, "{w}");
    assert_eq!(s.update(i32::MIN + 4, 0.0), w);
}

/// A first-order wheel: speed' = (duty * max_speed * load - speed) / time_constant.
struct Wheel {
    speed_radps: f32,
    angle_rad: f64,
    load: f32,
}

impl Wheel {
    fn step(&mut self, duty: f32, dt: f32) {
        let target = duty * 12.0 * self.load;
        self.speed_radps += (target - self.speed_radps) * dt / 0.05;
        self.angle_rad += f64::from(self.speed_radps * dt);
    }
}

#[test]
fn pi_tracks_and_does_not_wind_up() {
    let gains = PiGains { kp: 0.05, ki: 1.0 };
    let dt = 0.001;
    // With a 60 % load the open-loop duty is not enough: the integral makes up the rest.
    let mut pi = SpeedPi::new(gains, 12.0);
    let mut wheel = Wheel {
        speed_radps: 0.0,
        angle_rad: 0.0,
        load: 0.6,
    };
    for _ in 0..2000 {
        let duty = pi.update(5.0, wheel.speed_radps, dt);
        wheel.step(duty, dt);
    }
    assert!(
        (wheel.speed_radps - 5.0).abs() < 0.05,
        "{}",
        wheel.speed_radps
    );

    // Unreachable target (needs duty 1.67): saturated for 3 s. The integral must stay bounded ...
    for _ in 0..3000 {
        let duty = pi.update(12.0, wheel.speed_radps, dt);
        wheel.step(duty, dt);
        assert!(gains.ki * pi.integral_rad() <= 1.0 + 1e-6);
    }
    assert!((wheel.speed_radps - 7.2).abs() < 0.05);
    // ... so that when the target drops back the duty leaves saturation at once and the speed
    // settles quickly (a wound-up integral would hold full duty for seconds).
    let mut first_unsaturated = None;
    for i in 0..1000 {
        let duty = pi.update(4.0, wheel.speed_radps, dt);
        if duty < 1.0 && first_unsaturated.is_none() {
            first_unsaturated = Some(i);
        }
        wheel.step(duty, dt);
    }
    assert!(
        first_unsaturated.unwrap() <= 1,
        "stayed saturated {first_unsaturated:?} ms"
    );
    assert!(
        (wheel.speed_radps - 4.0).abs() < 0.05,
        "{}",
        wheel.speed_radps
    );
}

/// Encoder of the simulated wheel: 2000 counts per revolution.
struct SimEncoder<'a>(&'a std::cell::Cell<f64>);

impl WheelEncoder for SimEncoder<'_> {
    fn count(&mut self) -> i32 {
        (self.0.get() / std::f64::consts::TAU * 2000.0).floor() as i64 as i32
    }
}

/// A PWM channel that accepts everything (max duty 10000).
struct Pwm(u16);
impl embedded_hal::pwm::ErrorType for Pwm {
    type Error = core::convert::Infallible;
}
impl embedded_hal::pwm::SetDutyCycle for Pwm {
    fn max_duty_cycle(&self) -> u16 {
        10_000
    }
    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Self::Error> {
        self.0 = duty;
        Ok(())
    }
}
struct Pin;
impl embedded_hal::digital::ErrorType for Pin {
    type Error = core::convert::Infallible;
}
impl embedded_hal::digital::OutputPin for Pin {
    fn set_low(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
    fn set_high(&mut self) -> Result<(), Self::Error> {
        Ok(())
    }
}

#[test]
fn servo_closed_loop_tracks_open_loop_scales() {
    let angle = std::cell::Cell::new(0.0f64);
    let mut wheel = Wheel {
        speed_radps: 0.0,
        angle_rad: 0.0,
        load: 0.8,
    };
    let mut servo = WheelServo::closed_loop(
        Motor::new(Pwm(0), Pin),
        SimEncoder(&angle),
        2000,
        PiGains { kp: 0.05, ki: 1.0 },
        12.0,
    );
    let dt = 0.002;
    for _ in 0..1500 {
        let duty = servo.update(-6.0, dt).unwrap();
        wheel.step(duty, dt);
        angle.set(wheel.angle_rad);
    }
    assert!(
        (wheel.speed_radps + 6.0).abs() < 0.1,
        "{}",
        wheel.speed_radps
    );
    assert!((servo.measured_radps().unwrap() + 6.0).abs() < 0.3);

    let mut open = WheelServo::open_loop(Motor::new(Pwm(0), Pin), 12.0);
    assert!((open.update(3.0, dt).unwrap() - 0.25).abs() < 1e-6);
    assert_eq!(open.update(30.0, dt).unwrap(), 1.0);
    assert_eq!(open.measured_radps(), None);
    assert_eq!(open_loop_duty(1.0, 0.0), 0.0);
}
