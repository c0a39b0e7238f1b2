//! A cursor that turns any byte string into values, so that every input of a fuzzer or of a
//! property test is a meaningful sequence of operations (an exhausted input reads zeros).

/// Reads values from the front of a byte string; past its end every read gives 0.
#[derive(Clone, Debug)]
pub struct ByteCursor<'a> {
    data: &'a [u8],
}

/// Floats a fuzzer should meet often: the boundaries of `f32` and of the plausibility ranges.
const SPECIAL_F32: [f32; 24] = [
    f32::NAN,
    f32::INFINITY,
    f32::NEG_INFINITY,
    f32::MAX,
    f32::MIN,
    f32::MIN_POSITIVE,
    f32::EPSILON,
    1.0e-45,
    -1.0e-45,
    0.0,
    -0.0,
    3.0e37,
    -3.0e37,
    3.0e38,
    1.0e3,
    -1.0e3,
    1.001e3,
    1.0e5,
    1.0e-3,
    10.0,
    -10.0,
    core::f32::consts::PI,
    -core::f32::consts::PI,
    1.0e4,
];

impl<'a> ByteCursor<'a> {
    /// A cursor at the start of `data`.
    pub fn new(data: &'a [u8]) -> Self {
        Self { data }
    }

    /// True when every byte has been read.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// The next byte (0 past the end).
    pub fn u8(&mut self) -> u8 {
        match self.data.split_first() {
            Some((&b, rest)) => {
                self.data = rest;
                b
            }
            None => 0,
        }
    }

    /// The next two bytes, little-endian.
    pub fn u16(&mut self) -> u16 {
        u16::from_le_bytes([self.u8(), self.u8()])
    }

    /// The next four bytes, little-endian.
    pub fn u32(&mut self) -> u32 {
        u32::from_le_bytes(self.array())
    }

    /// The next `N` bytes.
    pub fn array<const N: usize>(&mut self) -> [u8; N] {
        let mut out = [0u8; N];
        for b in &mut out {
            *b = self.u8();
        }
        out
    }

    /// The next `n` bytes (fewer at the end of the input).
    pub fn take(&mut self, n: usize) -> &'a [u8] {
        let (head, rest) = self.data.split_at(n.min(self.data.len()));
        self.data = rest;
        head
    }

    /// Everything left.
    pub fn rest(&mut self) -> &'a [u8] {
        self.take(self.data.len())
    }

    /// A float as a fuzzer should try them: a selector byte picks a small ordinary value
    /// (-2 to 2 in steps of 1/32), a special value, or any bit pattern.
    pub fn f32(&mut self) -> f32 {
        match self.u8() {
            s @ 0..=127 => (f32::from(s) - 64.0) / 32.0,
            s @ 128..=191 => SPECIAL_F32[usize::from(s - 128) % SPECIAL_F32.len()],
            _ => f32::from_bits(self.u32()),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_past_the_end_give_zeros() {
        let mut c = ByteCursor::new(&[1, 2, 3]);
        assert_eq!(c.u16(), 0x0201);
        assert_eq!(c.u32(), 3);
        assert!(c.is_empty());
        assert_eq!(c.take(5), &[] as &[u8]);
        let mut c = ByteCursor::new(&[0, 200, 0, 0, 0xC0, 0x7F]);
        assert_eq!(c.f32(), -2.0);
        assert!(c.f32().is_nan());
    }
}
