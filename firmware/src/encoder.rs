//! Wheel encoders: our small trait (embedded-hal 1.0 has none) and speed from count differences.

use core::f32::consts::TAU;

/// A quadrature (or any incremental) wheel encoder.
pub trait WheelEncoder {
    /// Cumulative count since power-up, wrapping at the `i32` range; positive forward.
    fn count(&mut self) -> i32;
}

/// Stands in for a wheel without an encoder (open-loop drive); it always reads 0.
#[derive(Clone, Copy, Debug, Default)]
pub struct NoEncoder;

impl WheelEncoder for NoEncoder {
    fn count(&mut self) -> i32 {
        0
    }
}

/// Wheel speed from successive counts.
#[derive(Clone, Copy, Debug)]
pub struct EncoderSpeed {
    rad_per_count: f32,
    last_count: Option<i32>,
    speed_radps: f32,
}

impl EncoderSpeed {
    /// For an encoder with `counts_per_rev` counts per wheel revolution (0 is taken as 1).
    pub fn new(counts_per_rev: u32) -> Self {
        Self {
            rad_per_count: TAU / counts_per_rev.max(1) as f32,
            last_count: None,
            speed_radps: 0.0,
        }
    }

    /// Takes the count read now, `dt_s` after the previous one, and returns the wheel speed
    /// [rad/s] (0 on the first call; the previous speed when `dt_s <= 0`). Wrapping-safe.
    pub fn update(&mut self, count: i32, dt_s: f32) -> f32 {
        if let Some(last) = self.last_count {
            if dt_s > 0.0 {
                let delta = count.wrapping_sub(last);
                self.speed_radps = delta as f32 * self.rad_per_count / dt_s;
            }
        }
        self.last_count = Some(count);
        self.speed_radps
    }

    /// The last speed [rad/s].
    pub fn speed_radps(&self) -> f32 {
        self.speed_radps
    }
}
