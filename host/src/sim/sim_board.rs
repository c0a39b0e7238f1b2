//! The in-process board: the firmware [`Node`] with the wheel hardware a board has, so the
//! simulator drives the firmware as a board does (method.md §10). Each tick the board reads its
//! encoders (the plant's counts, through [`WheelEncoder`]), hands the wheel travel to the node
//! ([`Node::tick_with_odometry`]), and runs the firmware's wheel speed loop
//! ([`WheelServo`]: PI on the encoder speed) whose duty reaches the plant through the
//! `embedded-hal` [`SetDutyCycle`] and [`OutputPin`] of the motor drivers. The speed loop runs
//! at its own rate (`[motor] speed_loop_hz`, [`SpeedLoopRate`]): once with the tick and again
//! between ticks, on the encoder counts of the plant sub-stepped to each run
//! ([`Mcu::speed_loop_run`]).

use std::cell::Cell;
use std::convert::Infallible;
use std::rc::Rc;

use embedded_hal::digital::{ErrorType as PinErrorType, OutputPin};
use embedded_hal::pwm::{ErrorType as PwmErrorType, SetDutyCycle};
use vpf_firmware::encoder::WheelEncoder;
use vpf_firmware::motor::Motor;
use vpf_firmware::node::MeasurementStats;
use vpf_firmware::odometry::{EncoderCounts, WheelOdometry};
use vpf_firmware::speed_loop::{PiGains, SpeedLoopRate, WheelServo};
use vpf_firmware::Node;
use vpf_protocol::DecodeStats;

use super::mcu::{node_tick, Mcu, McuTick};
use super::motor::MotorSection;

/// PWM resolution of the simulated motor drivers (a 20 kHz PWM on an 84 MHz timer).
pub const PWM_MAX_DUTY: u16 = 4200;

/// What the board's pins hold between the firmware and the plant.
#[derive(Debug, Default)]
struct WheelPins {
    duty: Cell<u16>,
    forward: Cell<bool>,
    count: Cell<i32>,
}

impl WheelPins {
    /// The signed duty of the driver [-1, 1].
    fn signed_duty(&self) -> f64 {
        let magnitude = f64::from(self.duty.get()) / f64::from(PWM_MAX_DUTY);
        if self.forward.get() {
            magnitude
        } else {
            -magnitude
        }
    }
}

/// The PWM channel of one motor driver.
#[derive(Debug)]
pub struct SimPwm(Rc<WheelPins>);

impl PwmErrorType for SimPwm {
    type Error = Infallible;
}

impl SetDutyCycle for SimPwm {
    fn max_duty_cycle(&self) -> u16 {
        PWM_MAX_DUTY
    }

    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Infallible> {
        self.0.duty.set(duty.min(PWM_MAX_DUTY));
        Ok(())
    }
}

/// The direction pin of one motor driver (high: forward).
#[derive(Debug)]
pub struct SimDirection(Rc<WheelPins>);

impl PinErrorType for SimDirection {
    type Error = Infallible;
}

impl OutputPin for SimDirection {
    fn set_low(&mut self) -> Result<(), Infallible> {
        self.0.forward.set(false);
        Ok(())
    }

    fn set_high(&mut self) -> Result<(), Infallible> {
        self.0.forward.set(true);
        Ok(())
    }
}

/// The encoder of one wheel: the plant's count at the tick.
#[derive(Debug)]
pub struct SimEncoder(Rc<WheelPins>);

impl WheelEncoder for SimEncoder {
    fn count(&mut self) -> i32 {
        self.0.count.get()
    }
}

type Servo = WheelServo<SimPwm, SimDirection, SimEncoder>;

/// One wheel of the board: the servo and the pins it drives.
struct BoardWheel {
    servo: Servo,
    pins: Rc<WheelPins>,
}

impl BoardWheel {
    fn new(motor: &MotorSection) -> Self {
        let pins = Rc::new(WheelPins::default());
        let driver = Motor::new(SimPwm(Rc::clone(&pins)), SimDirection(Rc::clone(&pins)));
        let servo = WheelServo::closed_loop(
            driver,
            SimEncoder(Rc::clone(&pins)),
            motor.counts_per_rev,
            PiGains {
                kp: motor.speed_kp as f32,
                ki: motor.speed_ki as f32,
            },
            motor.free_speed_radps as f32,
        );
        Self { servo, pins }
    }
}

/// The firmware node on a board with two motor drivers and two encoders.
pub struct SimBoard {
    node: Node,
    motor: MotorSection,
    left: BoardWheel,
    right: BoardWheel,
    odometry: WheelOdometry,
    /// Time of the last run of the wheel speed loop [us].
    last_run_us: Option<u64>,
    /// The wheel speed command of the last tick (left, right) [rad/s].
    command_radps: (f32, f32),
}

impl SimBoard {
    /// A board booted with boot id 0 whose wheel speed loop and encoders are those of `motor`.
    pub fn new(motor: &MotorSection) -> Self {
        Self::with_boot_id(motor, 0)
    }

    /// A board booted with `boot_id`.
    pub fn with_boot_id(motor: &MotorSection, boot_id: u32) -> Self {
        Self {
            node: Node::with_boot_id(boot_id),
            motor: *motor,
            left: BoardWheel::new(motor),
            right: BoardWheel::new(motor),
            odometry: WheelOdometry::new(motor.counts_per_rev),
            last_run_us: None,
            command_radps: (0.0, 0.0),
        }
    }

    /// The firmware node.
    pub fn node(&self) -> &Node {
        &self.node
    }

    /// The wheel speeds the board's encoders measured on the last tick [rad/s].
    pub fn measured_radps(&self) -> (f32, f32) {
        (
            self.left.servo.measured_radps().unwrap_or(0.0),
            self.right.servo.measured_radps().unwrap_or(0.0),
        )
    }

    /// The speed loop's rate at the controller's tick rate now: `[motor] speed_loop_hz`, or the
    /// nearest that fits a tick rate it does not divide (as a board does).
    pub fn speed_loop_rate(&self) -> SpeedLoopRate {
        let tick_hz = self.node.controller().params().tick_hz;
        SpeedLoopRate::new(self.motor.speed_loop_hz, tick_hz)
            .unwrap_or_else(|_| SpeedLoopRate::nearest(self.motor.speed_loop_hz, tick_hz))
    }

    /// One run of both speed loops at `now_us` toward the node's last wheel command, the
    /// encoders reading `encoders`; the duties the drivers then hold.
    fn run_speed_loop(&mut self, now_us: u64, encoders: EncoderCounts) -> (f64, f64) {
        self.left.pins.count.set(encoders.left);
        self.right.pins.count.set(encoders.right);
        let period_s = self.speed_loop_rate().period_s;
        let dt_s = self
            .last_run_us
            .map_or(period_s, |last| now_us.saturating_sub(last) as f32 * 1e-6);
        self.last_run_us = Some(now_us);
        let (left_radps, right_radps) = self.command_radps;
        // The drivers cannot fail (`Infallible`).
        let _ = self.left.servo.update(left_radps, dt_s);
        let _ = self.right.servo.update(right_radps, dt_s);
        let duties = (self.left.pins.signed_duty(), self.right.pins.signed_duty());
        self.node.set_wheel_duties(duties.0 as f32, duties.1 as f32);
        duties
    }
}

impl Mcu for SimBoard {
    fn receive(&mut self, bytes: &[u8], now_us: u64) {
        self.node.receive(bytes, now_us);
    }

    fn tick(&mut self, now_us: u64, encoders: EncoderCounts) -> McuTick {
        self.left.pins.count.set(encoders.left);
        self.right.pins.count.set(encoders.right);
        // Read the encoders before the controller, as a board does.
        let counts = EncoderCounts {
            left: self.left.servo.count().unwrap_or(0),
            right: self.right.servo.count().unwrap_or(0),
        };
        let travel = self.odometry.update(counts);
        let mut tick = node_tick(&mut self.node, |node| {
            node.tick_with_odometry(now_us, travel)
        });
        self.command_radps = (tick.left_radps as f32, tick.right_radps as f32);
        (tick.left_duty, tick.right_duty) = self.run_speed_loop(now_us, encoders);
        tick
    }

    fn speed_loop_runs(&self) -> u16 {
        self.speed_loop_rate().runs_per_tick
    }

    fn speed_loop_run(&mut self, now_us: u64, encoders: EncoderCounts) -> Option<(f64, f64)> {
        Some(self.run_speed_loop(now_us, encoders))
    }

    fn poll_tx(&mut self, out: &mut [u8]) -> usize {
        self.node.poll_tx(out)
    }

    fn decode_stats(&self) -> DecodeStats {
        self.node.decode_stats()
    }

    fn measurement_stats(&self) -> MeasurementStats {
        self.node.measurement_stats()
    }

    fn reset(&mut self, boot_id: u32) -> bool {
        *self = Self::with_boot_id(&self.motor, boot_id);
        true
    }
}

#[cfg(test)]
#[path = "sim_board_tests.rs"]
mod tests;
