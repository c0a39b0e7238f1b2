//! The two wheels: a motor driver each (TIM1 PWM channel plus a direction pin, through
//! `vpf_firmware::motor`), a quadrature encoder each (TIM2 32-bit, TIM3 16-bit), the wheel
//! speed loop of `vpf_firmware::speed_loop` and the odometry of `vpf_firmware::odometry`.

use stm32f4xx_hal::gpio::{Output, PushPull, PB6, PC7};
use stm32f4xx_hal::hal_02::Qei as _;
use stm32f4xx_hal::pac::{TIM1, TIM2, TIM3};
use stm32f4xx_hal::qei::Qei;
use stm32f4xx_hal::timer::PwmChannel;
use vpf_firmware::encoder::WheelEncoder;
use vpf_firmware::motor::Motor;
use vpf_firmware::odometry::{EncoderCounts, WheelOdometry, WheelTravel};
use vpf_firmware::speed_loop::WheelServo;

use crate::schedule::Count16;
use crate::settings::{
    ENCODER_COUNTS_PER_REV, RIGHT_ENCODER_INVERTED, RIGHT_MOTOR_INVERTED, SPEED_GAINS,
    WHEEL_MAX_SPEED_RADPS,
};

/// The left wheel's encoder: TIM2 (32-bit) on PA0/PA1.
pub struct LeftEncoder(pub Qei<TIM2>);

impl WheelEncoder for LeftEncoder {
    fn count(&mut self) -> i32 {
        // The 32-bit counter wraps like an i32.
        self.0.count() as i32
    }
}

/// The right wheel's encoder: TIM3 (16-bit) on PA6/PA7, extended to 32 bits.
pub struct RightEncoder {
    /// The timer in encoder mode.
    pub qei: Qei<TIM3>,
    /// Its count extended.
    pub total: Count16,
}

impl WheelEncoder for RightEncoder {
    fn count(&mut self) -> i32 {
        let c = self.total.update(self.qei.count());
        if RIGHT_ENCODER_INVERTED {
            c.wrapping_neg()
        } else {
            c
        }
    }
}

type LeftServo = WheelServo<PwmChannel<TIM1, 0>, PC7<Output<PushPull>>, LeftEncoder>;
type RightServo = WheelServo<PwmChannel<TIM1, 1>, PB6<Output<PushPull>>, RightEncoder>;

/// Both wheels under speed control, and their odometry.
pub struct Wheels {
    left: LeftServo,
    right: RightServo,
    odometry: WheelOdometry,
}

impl Wheels {
    /// The wheels on their PWM channels (enabled, duty 0), direction pins and encoders.
    pub fn new(
        left: (PwmChannel<TIM1, 0>, PC7<Output<PushPull>>, LeftEncoder),
        right: (PwmChannel<TIM1, 1>, PB6<Output<PushPull>>, RightEncoder),
    ) -> Self {
        let left_motor = Motor::new(left.0, left.1);
        let right_motor = Motor::new(right.0, right.1);
        let right_motor = if RIGHT_MOTOR_INVERTED {
            right_motor.inverted()
        } else {
            right_motor
        };
        Self {
            left: WheelServo::closed_loop(
                left_motor,
                left.2,
                ENCODER_COUNTS_PER_REV,
                SPEED_GAINS,
                WHEEL_MAX_SPEED_RADPS,
            ),
            right: WheelServo::closed_loop(
                right_motor,
                right.2,
                ENCODER_COUNTS_PER_REV,
                SPEED_GAINS,
                WHEEL_MAX_SPEED_RADPS,
            ),
            odometry: WheelOdometry::new(ENCODER_COUNTS_PER_REV),
        }
    }

    /// Reads both encoders: how far each wheel turned since the previous call (the controller's
    /// odometry, `vpf_firmware::Node::tick_with_odometry`).
    pub fn travel(&mut self) -> WheelTravel {
        let counts = EncoderCounts {
            left: self.left.count().unwrap_or(0),
            right: self.right.count().unwrap_or(0),
        };
        self.odometry.update(counts)
    }

    /// One step of both speed loops toward the commanded wheel speeds [rad/s], `dt_s` after
    /// the last; returns the signed duties applied (left, right). The HAL's PWM and pins cannot
    /// fail (their error type is `Infallible`).
    pub fn update(&mut self, left_radps: f32, right_radps: f32, dt_s: f32) -> (f32, f32) {
        (
            self.left.update(left_radps, dt_s).unwrap_or(0.0),
            self.right.update(right_radps, dt_s).unwrap_or(0.0),
        )
    }

    /// The measured wheel speeds [rad/s].
    pub fn measured_radps(&self) -> (f32, f32) {
        (
            self.left.measured_radps().unwrap_or(0.0),
            self.right.measured_radps().unwrap_or(0.0),
        )
    }
}
