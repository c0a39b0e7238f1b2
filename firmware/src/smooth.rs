//! Smooth (C1) blending functions: the singularity guard, the RT fade-out and the sigmoid
//! transitions of v and of the feedforward curvature (method.md §4: no steps in omega or v).

use crate::float::{f32_to_u64, u64_to_f32};

/// Hermite smoothstep: 0 for `x <= edge0`, 1 for `x >= edge1`, `3u^2 - 2u^3` in between
/// (u = (x - edge0)/(edge1 - edge0)); zero slope at both edges.
///
/// With `edge1 <= edge0` it degenerates to a step at `edge0` (1 for `x >= edge0`). NaN gives 0.
pub fn smoothstep(edge0: f32, edge1: f32, x: f32) -> f32 {
    if edge1 <= edge0 {
        return if x >= edge0 { 1.0 } else { 0.0 };
    }
    let u = (x - edge0) / (edge1 - edge0);
    if u >= 1.0 {
        1.0
    } else if u > 0.0 {
        u * u * (3.0 - 2.0 * u)
    } else {
        0.0
    }
}

/// Weight of the RT term from the TT singularity guard: 0 for |f2| <= `f2_guard`, a smoothstep
/// up to 1 at |f2| = 2 `f2_guard` (omega_t (14) divides by f2).
pub fn singularity_guard_weight(f2: f32, f2_guard: f32) -> f32 {
    smoothstep(f2_guard, 2.0 * f2_guard, f2.abs())
}

/// Weight of the RT term over the segment: 1 until `(1 - fade_fraction) tau`, then a smoothstep
/// down to exactly 0 at `t = tau`, 0 after. `fade_fraction = 0` is the paper's hard cut at tau.
pub fn rt_fade_weight(t_s: f32, tau_s: f32, fade_fraction: f32) -> f32 {
    let start_s = (1.0 - fade_fraction) * tau_s;
    if t_s >= tau_s {
        0.0
    } else {
        1.0 - smoothstep(start_s, tau_s, t_s)
    }
}

/// Weight of the RT term at the start of a segment: a smoothstep from 0 at the reference start
/// `t0_s` up to 1 at `t0_s + fade_fraction tau`. `fade_fraction = 0` gives 1 at once.
pub fn rt_fade_in_weight(t_s: f32, t0_s: f32, tau_s: f32, fade_fraction: f32) -> f32 {
    if fade_fraction <= 0.0 {
        return 1.0;
    }
    smoothstep(t0_s, t0_s + fade_fraction * tau_s, t_s)
}

/// A sigmoid (smoothstep) transition of one value from `from` to `to`, started at `start_us`
/// and lasting `duration_us`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition {
    from: f32,
    to: f32,
    start_us: u64,
    duration_us: u64,
}

impl Transition {
    /// A value that stays at `value`.
    pub const fn constant(value: f32) -> Self {
        Self {
            from: value,
            to: value,
            start_us: 0,
            duration_us: 0,
        }
    }

    /// A transition from `from` to `to` over `duration_s` from `start_us` on.
    pub fn new(from: f32, to: f32, start_us: u64, duration_s: f32) -> Self {
        Self {
            from,
            to,
            start_us,
            duration_us: seconds_to_us(duration_s),
        }
    }

    /// The value at `now_us` (`from` before the start, `to` after the end).
    pub fn value(&self, now_us: u64) -> f32 {
        let elapsed_us = now_us.saturating_sub(self.start_us);
        // After the end (most ticks) the weight is 1 without the float work: the same value.
        let w = if elapsed_us >= self.duration_us {
            1.0
        } else {
            smoothstep(0.0, u64_to_f32(self.duration_us), u64_to_f32(elapsed_us))
        };
        self.from + (self.to - self.from) * w
    }
}

/// Seconds to whole microseconds, saturating (negative and NaN give 0).
pub fn seconds_to_us(t_s: f32) -> u64 {
    // Saturates as `as` does: NaN -> 0, negative -> 0, huge -> u64::MAX.
    f32_to_u64(t_s * 1.0e6)
}

/// Microseconds to seconds.
pub fn us_to_seconds(t_us: u64) -> f32 {
    u64_to_f32(t_us) * 1.0e-6
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn smoothstep_edges_and_midpoint() {
        assert_eq!(smoothstep(1.0, 2.0, 0.5), 0.0);
        assert_eq!(smoothstep(1.0, 2.0, 2.5), 1.0);
        assert!((smoothstep(1.0, 2.0, 1.5) - 0.5).abs() < 1e-7);
        assert_eq!(smoothstep(1.0, 1.0, 1.0), 1.0);
        assert_eq!(smoothstep(1.0, 1.0, 0.99), 0.0);
        assert_eq!(smoothstep(0.0, 1.0, f32::NAN), 0.0);
    }

    #[test]
    fn guard_is_zero_near_the_singularity_and_one_away_from_it() {
        assert_eq!(singularity_guard_weight(0.04, 0.05), 0.0);
        assert_eq!(singularity_guard_weight(-0.05, 0.05), 0.0);
        assert!((singularity_guard_weight(-0.075, 0.05) - 0.5).abs() < 1e-6);
        assert_eq!(singularity_guard_weight(0.1, 0.05), 1.0);
        assert_eq!(singularity_guard_weight(-0.7, 0.05), 1.0);
    }

    #[test]
    fn fade_is_one_then_reaches_zero_exactly_at_tau() {
        let tau = 4.0;
        assert_eq!(rt_fade_weight(3.2, tau, 0.2), 1.0);
        assert!((rt_fade_weight(3.6, tau, 0.2) - 0.5).abs() < 1e-6);
        assert_eq!(rt_fade_weight(4.0, tau, 0.2), 0.0);
        assert_eq!(rt_fade_weight(5.0, tau, 0.2), 0.0);
        // Near tau the weight vanishes quadratically (zero slope): no jump at the end.
        assert!(rt_fade_weight(3.99, tau, 0.2) < 1e-3);
        // Without fade: the paper's hard cut.
        assert_eq!(rt_fade_weight(3.99, tau, 0.0), 1.0);
        assert_eq!(rt_fade_weight(4.0, tau, 0.0), 0.0);
    }

    #[test]
    fn transition_goes_from_to_smoothly() {
        let tr = Transition::new(0.2, 0.4, 1_000_000, 1.0);
        assert_eq!(tr.value(0), 0.2);
        assert_eq!(tr.value(1_000_000), 0.2);
        assert!((tr.value(1_500_000) - 0.3).abs() < 1e-6);
        assert_eq!(tr.value(2_000_000), 0.4);
        assert_eq!(tr.value(9_000_000), 0.4);
        // Largest per-10 ms change is the smoothstep's peak slope 1.5 * 0.2 / 1 s * 10 ms.
        let mut prev = tr.value(1_000_000);
        let mut max_step = 0.0f32;
        for i in 1..=100u64 {
            let v = tr.value(1_000_000 + i * 10_000);
            max_step = max_step.max((v - prev).abs());
            prev = v;
        }
        assert!(max_step <= 1.5 * 0.2 * 0.01 + 1e-6, "{max_step}");
        assert_eq!(Transition::constant(3.0).value(123), 3.0);
    }
}
