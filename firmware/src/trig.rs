//! Sine and cosine in `f32` alone, for the reference (13) on every tick: libm's `sinf`/`cosf`
//! compute in `f64`, which a Cortex-M4F (single-precision FPU) runs in software (about 1,250
//! instructions each); these take a few dozen (docs/method.md §9).
//!
//! Method: x = k pi/2 + r with k = round(2x/pi) and r in [-pi/4, pi/4], the subtraction in two
//! steps (Cody-Waite: pi/2 as two short `f32` parts plus a tail) so r keeps its accuracy; then odd and
//! even Taylor polynomials in r (sine to r^9, cosine to r^10, truncation below 2e-9 on
//! [-pi/4, pi/4]) and the quadrant k mod 4 picks and signs them.
//!
//! Error bound: |sin_cos(x) - (sin x, cos x)| <= [`MAX_ABS_ERROR`] for |x| <= [`REDUCTION_LIMIT`]
//! (rounding of the `f32` evaluation; checked against libm's `f64` functions on a dense grid in
//! the tests). Beyond that limit, and for a non-finite x, the result is (NaN, NaN), which the
//! controller's output check refuses (the phase of (13) stays in [0, pi]); no `f64` code is
//! linked.

use core::f32::consts::FRAC_2_PI;

/// The error bound of [`sin_cos`] on |x| <= [`REDUCTION_LIMIT`].
pub const MAX_ABS_ERROR: f32 = 3.0e-7;

/// Largest |x| reduced here: |k| < 2^11, so k times the first two parts of pi/2 is exact.
pub const REDUCTION_LIMIT: f32 = 3_000.0;

/// pi/2 in three parts (Cody-Waite): a head of 8 significant bits and a middle of 12, so k
/// times either is exact in `f32` for |k| < 2^11, and the `f32` tail.
const PIO2_HI: f32 = 1.570_312_5;
/// Second part of pi/2.
const PIO2_MID: f32 = 4.837_513e-4;
/// pi/2 - PIO2_HI - PIO2_MID.
const PIO2_LO: f32 = 7.549_79e-8;

/// sin r for |r| <= pi/4: r - r^3/3! + r^5/5! - r^7/7! + r^9/9!.
fn sin_kernel(r: f32) -> f32 {
    let r2 = r * r;
    let p = 1.0 / 362_880.0;
    let p = p * r2 - 1.0 / 5_040.0;
    let p = p * r2 + 1.0 / 120.0;
    let p = p * r2 - 1.0 / 6.0;
    r + r * r2 * p
}

/// cos r for |r| <= pi/4: 1 - r^2/2! + r^4/4! - r^6/6! + r^8/8! - r^10/10!.
fn cos_kernel(r: f32) -> f32 {
    let r2 = r * r;
    let p = -1.0 / 3_628_800.0;
    let p = p * r2 + 1.0 / 40_320.0;
    let p = p * r2 - 1.0 / 720.0;
    let p = p * r2 + 1.0 / 24.0;
    let p = p * r2 - 0.5;
    1.0 + r2 * p
}

/// (sin x, cos x) in `f32` arithmetic ((NaN, NaN) beyond [`REDUCTION_LIMIT`]), within [`MAX_ABS_ERROR`] for |x| <= [`REDUCTION_LIMIT`].
pub fn sin_cos(x: f32) -> (f32, f32) {
    if x.is_nan() || x.abs() > REDUCTION_LIMIT {
        return (f32::NAN, f32::NAN);
    }
    // Round half away from zero without libm: |k| <= 1,910.
    let kf = x * FRAC_2_PI;
    let k = if kf >= 0.0 {
        (kf + 0.5) as i32
    } else {
        (kf - 0.5) as i32
    };
    let k_f = k as f32;
    let r = ((x - k_f * PIO2_HI) - k_f * PIO2_MID) - k_f * PIO2_LO;
    let (s, c) = (sin_kernel(r), cos_kernel(r));
    match k & 3 {
        0 => (s, c),
        1 => (c, -s),
        2 => (-s, -c),
        _ => (-c, s),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The largest error against libm's f64 functions over `n` points of [from, to].
    fn max_error(from: f64, to: f64, n: usize) -> f32 {
        let mut worst = 0.0_f32;
        for i in 0..=n {
            let x = (from + (to - from) * i as f64 / n as f64) as f32;
            let (s, c) = sin_cos(x);
            let xd = f64::from(x);
            let es = (f64::from(s) - libm::sin(xd)).abs() as f32;
            let ec = (f64::from(c) - libm::cos(xd)).abs() as f32;
            worst = worst.max(es).max(ec);
        }
        worst
    }

    #[test]
    fn within_the_bound_on_the_reference_phase_and_a_wide_range() {
        // The phase of (13): [0, pi], densely.
        let e = max_error(0.0, core::f64::consts::PI, 1_000_000);
        assert!(e <= MAX_ABS_ERROR, "{e}");
        let e = max_error(
            -f64::from(REDUCTION_LIMIT),
            f64::from(REDUCTION_LIMIT),
            1_000_000,
        );
        assert!(e <= MAX_ABS_ERROR, "{e}");
    }

    #[test]
    fn exact_points_signs_and_nan_beyond_the_limit() {
        assert_eq!(sin_cos(0.0), (0.0, 1.0));
        let (s, c) = sin_cos(core::f32::consts::FRAC_PI_2);
        assert!((s - 1.0).abs() < 1e-7 && c.abs() < 1e-7);
        let (s, c) = sin_cos(-core::f32::consts::PI);
        assert!(s.abs() < 1e-6 && (c + 1.0).abs() < 1e-7);
        let (s, c) = sin_cos(1e6);
        assert!(s.is_nan() && c.is_nan());
        let (s, c) = sin_cos(f32::NAN);
        assert!(s.is_nan() && c.is_nan());
        let (s, _) = sin_cos(f32::INFINITY);
        assert!(s.is_nan());
    }
}
