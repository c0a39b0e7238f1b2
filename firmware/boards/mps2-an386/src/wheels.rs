//! The board's wheel hardware, as the rig presents it on the plant port: a motor driver per
//! wheel (a PWM duty register and a direction bit, behind `embedded-hal`'s `SetDutyCycle` and
//! `OutputPin`), an encoder per wheel (a count register the plant's `Go` packets fill), and the
//! firmware's wheel speed loop (`vpf_firmware::speed_loop`) and odometry between them. The
//! `Tick` packet carries the duty registers to the plant.
//!
//! The drive-train constants match the simulator's `[motor]` defaults, which `vpf hil` checks.

use core::convert::Infallible;
use core::sync::atomic::{AtomicBool, AtomicI32, AtomicU16, Ordering};

use embedded_hal::digital::{ErrorType as PinErrorType, OutputPin};
use embedded_hal::pwm::{ErrorType as PwmErrorType, SetDutyCycle};
use vpf_firmware::encoder::WheelEncoder;
use vpf_firmware::motor::Motor;
use vpf_firmware::odometry::{EncoderCounts, WheelOdometry, WheelTravel};
use vpf_firmware::speed_loop::{PiGains, WheelServo};

/// Encoder counts per wheel revolution (a 1024-line encoder, 4 edges, behind a 16:1 gearbox).
pub const ENCODER_COUNTS_PER_REV: u32 = 65536;
/// Wheel speed at full duty (no load) [rad/s]: the feedforward of the speed loop.
pub const WHEEL_FREE_SPEED_RADPS: f32 = 15.0;
/// Gains of the wheel speed loop (for its rate, [`SPEED_LOOP_HZ`]).
pub const SPEED_GAINS: PiGains = PiGains { kp: 0.4, ki: 15.0 };
/// Rate of the wheel speed loop [Hz]: the plant's `Run` packets pace the runs between ticks.
pub const SPEED_LOOP_HZ: u32 = vpf_firmware::speed_loop::SPEED_LOOP_HZ_DEFAULT;
/// Resolution of the duty registers.
pub const PWM_MAX_DUTY: u16 = 4200;

/// The registers of one wheel.
pub struct WheelRegisters {
    duty: AtomicU16,
    forward: AtomicBool,
    count: AtomicI32,
}

impl WheelRegisters {
    const fn new() -> Self {
        Self {
            duty: AtomicU16::new(0),
            forward: AtomicBool::new(true),
            count: AtomicI32::new(0),
        }
    }

    /// The signed duty the driver holds [-1, 1].
    pub fn signed_duty(&self) -> f32 {
        let magnitude = f32::from(self.duty.load(Ordering::Relaxed)) / f32::from(PWM_MAX_DUTY);
        if self.forward.load(Ordering::Relaxed) {
            magnitude
        } else {
            -magnitude
        }
    }

    /// The encoder count the plant reported.
    pub fn set_count(&self, count: i32) {
        self.count.store(count, Ordering::Relaxed);
    }

    /// Duty 0.
    pub fn off(&self) {
        self.duty.store(0, Ordering::Relaxed);
    }
}

/// The left wheel's registers.
pub static LEFT: WheelRegisters = WheelRegisters::new();
/// The right wheel's registers.
pub static RIGHT: WheelRegisters = WheelRegisters::new();

/// Both duty registers to 0 (the fault paths).
pub fn motors_off() {
    LEFT.off();
    RIGHT.off();
}

/// A duty register as a PWM channel.
pub struct PortPwm(&'static WheelRegisters);

impl PwmErrorType for PortPwm {
    type Error = Infallible;
}

impl SetDutyCycle for PortPwm {
    fn max_duty_cycle(&self) -> u16 {
        PWM_MAX_DUTY
    }

    fn set_duty_cycle(&mut self, duty: u16) -> Result<(), Infallible> {
        self.0.duty.store(duty.min(PWM_MAX_DUTY), Ordering::Relaxed);
        Ok(())
    }
}

/// A direction bit as an output pin (high: forward).
pub struct PortDirection(&'static WheelRegisters);

impl PinErrorType for PortDirection {
    type Error = Infallible;
}

impl OutputPin for PortDirection {
    fn set_low(&mut self) -> Result<(), Infallible> {
        self.0.forward.store(false, Ordering::Relaxed);
        Ok(())
    }

    fn set_high(&mut self) -> Result<(), Infallible> {
        self.0.forward.store(true, Ordering::Relaxed);
        Ok(())
    }
}

/// A count register as an encoder.
pub struct PortEncoder(&'static WheelRegisters);

impl WheelEncoder for PortEncoder {
    fn count(&mut self) -> i32 {
        self.0.count.load(Ordering::Relaxed)
    }
}

type Servo = WheelServo<PortPwm, PortDirection, PortEncoder>;

fn servo(registers: &'static WheelRegisters) -> Servo {
    WheelServo::closed_loop(
        Motor::new(PortPwm(registers), PortDirection(registers)),
        PortEncoder(registers),
        ENCODER_COUNTS_PER_REV,
        SPEED_GAINS,
        WHEEL_FREE_SPEED_RADPS,
    )
}

/// Both wheels: speed loops and odometry.
pub struct Wheels {
    left: Servo,
    right: Servo,
    odometry: WheelOdometry,
}

impl Wheels {
    /// The wheels at rest.
    pub fn new() -> Self {
        Self {
            left: servo(&LEFT),
            right: servo(&RIGHT),
            odometry: WheelOdometry::new(ENCODER_COUNTS_PER_REV),
        }
    }

    /// Reads the encoders: the wheel travel since the previous reading.
    pub fn travel(&mut self) -> WheelTravel {
        let counts = EncoderCounts {
            left: self.left.count().unwrap_or(0),
            right: self.right.count().unwrap_or(0),
        };
        self.odometry.update(counts)
    }

    /// One step of both speed loops toward the commanded speeds [rad/s], `dt_s` after the last.
    pub fn update(&mut self, left_radps: f32, right_radps: f32, dt_s: f32) {
        // The registers cannot fail (`Infallible`).
        let _ = self.left.update(left_radps, dt_s);
        let _ = self.right.update(right_radps, dt_s);
    }
}
