//! `f32` minimum, maximum and integer conversions written as comparisons and 32-bit
//! instructions: the Cortex-M4F has no `f32` min/max instruction (`f32::max` is a call to libm's
//! `fmaxf`, about 25 instructions) and no 64-bit integer <-> float conversion (`u64 as f32` is a
//! software routine of about 90). The results equal the `core` forms (tested).

/// The larger of `a` and `b`; the other one when one is NaN (as `f32::max`).
#[inline]
pub fn max_f32(a: f32, b: f32) -> f32 {
    if a.is_nan() || b > a {
        b
    } else {
        a
    }
}

/// The smaller of `a` and `b`; the other one when one is NaN (as `f32::min`).
#[inline]
pub fn min_f32(a: f32, b: f32) -> f32 {
    if a.is_nan() || b < a {
        b
    } else {
        a
    }
}

/// `t as f32` in 32-bit instructions when `t` fits in 32 bits: its two 16-bit halves convert
/// exactly and the one rounding of their sum is the correctly rounded `t as f32`. (Converting
/// the `u32` directly would be folded back into the 64-bit software conversion by the optimiser,
/// which sees the two are equal.)
#[inline]
pub fn u64_to_f32(t: u64) -> f32 {
    match u32::try_from(t) {
        Ok(t32) => f32::from((t32 >> 16) as u16) * 65_536.0 + f32::from(t32 as u16),
        Err(_) => t as f32,
    }
}

/// `x as u64` (saturating: NaN and negatives give 0), by the one-instruction `u32` conversion
/// when `x` is below 2^32 (the same value).
#[inline]
pub fn f32_to_u64(x: f32) -> u64 {
    if x < 4_294_967_296.0 {
        u64::from(x as u32)
    } else {
        x as u64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const SAMPLES: [f32; 12] = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        0.5,
        3.0e9,
        f32::MIN_POSITIVE,
        f32::MAX,
        f32::MIN,
        f32::INFINITY,
        f32::NEG_INFINITY,
        f32::NAN,
    ];

    #[test]
    fn min_and_max_equal_the_core_forms_nan_included() {
        for a in SAMPLES {
            for b in SAMPLES {
                let (max, min) = (max_f32(a, b), min_f32(a, b));
                assert!(
                    max == a.max(b) || (max.is_nan() && a.max(b).is_nan()),
                    "max({a}, {b}) = {max}"
                );
                assert!(
                    min == a.min(b) || (min.is_nan() && a.min(b).is_nan()),
                    "min({a}, {b}) = {min}"
                );
            }
        }
        assert_eq!(max_f32(f32::NAN, 2.0), 2.0);
        assert_eq!(max_f32(2.0, f32::NAN), 2.0);
        assert_eq!(min_f32(f32::NAN, 2.0), 2.0);
        assert_eq!(min_f32(2.0, f32::NAN), 2.0);
    }

    #[test]
    fn integer_conversions_equal_the_core_casts() {
        let ints = [
            0u64,
            1,
            999_999,
            16_777_217,
            u64::from(u32::MAX) - 1,
            u64::from(u32::MAX),
            u64::from(u32::MAX) + 1,
            1 << 40,
            u64::MAX,
        ];
        // A spread of 32-bit values (odd multiples: every rounding case of the sum).
        let spread = (0..200_000u64).map(|i| (i * 2_654_435_761) % (1 << 32));
        for t in ints.into_iter().chain(spread) {
            assert_eq!(u64_to_f32(t).to_bits(), (t as f32).to_bits(), "{t}");
        }
        let floats = [
            0.0f32,
            -0.0,
            -1.0,
            0.4,
            0.6,
            1.5e6,
            4_294_967_040.0,
            4_294_967_296.0,
            1.0e12,
            f32::MAX,
            f32::INFINITY,
            f32::NEG_INFINITY,
            f32::NAN,
        ];
        for x in floats {
            assert_eq!(f32_to_u64(x), x as u64, "{x}");
        }
    }
}
