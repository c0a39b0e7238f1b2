//! The board's fixed choices: link speed, loop rates and the drive train. Edit the drive-train
//! constants for your motors and encoders; everything else the host configures over the link.

use vpf_firmware::speed_loop::PiGains;

/// Baud rate of the host link on USART2 (the ST-LINK virtual COM port), 8N1.
pub const HOST_BAUD: u32 = 115_200;

/// Rate of the base tick (TIM5): the clock's resolution and the wheel speed loop's rate [Hz].
/// The controller ticks at its configured `tick_hz`, every `BASE_TICK_HZ / tick_hz` base ticks.
pub const BASE_TICK_HZ: u32 = 1_000;

/// Period of the base tick [s].
pub const BASE_TICK_S: f32 = 1.0 / BASE_TICK_HZ as f32;

/// PWM frequency of the motor drivers (TIM1), above hearing [Hz].
pub const PWM_HZ: u32 = 20_000;

/// Encoder counts per wheel revolution, after the timer's 4x quadrature decoding: here 11 lines
/// on the motor shaft, 4 edges each, behind a 30:1 gearbox.
pub const ENCODER_COUNTS_PER_REV: u32 = 11 * 4 * 30;

/// Wheel speed at full duty (no load) [rad/s]: the feedforward of the speed loop.
pub const WHEEL_MAX_SPEED_RADPS: f32 = 30.0;

/// Gains of the wheel speed loop (PI with feedforward, `vpf_firmware::speed_loop`).
pub const SPEED_GAINS: PiGains = PiGains { kp: 0.02, ki: 0.4 };

/// The right motor is mounted mirrored: forward is its direction pin low.
pub const RIGHT_MOTOR_INVERTED: bool = true;

/// The right encoder counts down when its wheel turns forward (mirrored like its motor).
pub const RIGHT_ENCODER_INVERTED: bool = true;

/// Base ticks caught up at most after the main loop was held up; older ones are skipped.
pub const MAX_CATCH_UP_TICKS: u32 = 10;
