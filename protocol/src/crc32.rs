//! CRC-32/ISO-HDLC (Ethernet, zlib: reflected polynomial 0x04C11DB7, init and xorout
//! 0xFFFFFFFF), the frame's CRC, computed four bytes at a time with one 256-entry table.
//!
//! A reflected CRC register takes a little-endian word XORed into it and then four table steps
//! `crc = T[crc & 0xFF] ^ (crc >> 8)`, the same as four byte steps: three instructions a byte
//! on the M4F instead of eight in a byte loop (docs/method.md §9). Checked against the `crc`
//! crate's implementation in the tests.

use postcard::ser_flavors::Flavor;

/// The reflected polynomial.
const POLY_REFLECTED: u32 = 0xEDB8_8320;

/// T[i]: the register after eight steps from `i`.
static TABLE: [u32; 256] = table();

const fn table() -> [u32; 256] {
    let mut t = [0u32; 256];
    let mut i = 0;
    while i < 256 {
        let mut c = i as u32;
        let mut k = 0;
        while k < 8 {
            c = if c & 1 != 0 {
                POLY_REFLECTED ^ (c >> 1)
            } else {
                c >> 1
            };
            k += 1;
        }
        t[i] = c;
        i += 1;
    }
    t
}

/// One byte step.
#[inline(always)]
fn step(crc: u32) -> u32 {
    // The index is below 256: never out of bounds.
    TABLE.get((crc & 0xFF) as usize).copied().unwrap_or(0) ^ (crc >> 8)
}

/// The register after `bytes`, from `crc` (not inverted: `!0` at the start of a message).
#[inline(never)]
pub(crate) fn update(mut crc: u32, bytes: &[u8]) -> u32 {
    let mut words = bytes.chunks_exact(4);
    for word in &mut words {
        if let Some(w) = word.first_chunk::<4>() {
            crc ^= u32::from_le_bytes(*w);
        }
        crc = step(step(step(step(crc))));
    }
    for &b in words.remainder() {
        crc = step(crc ^ u32::from(b));
    }
    crc
}

/// CRC-32/ISO-HDLC of `bytes`.
#[inline]
pub fn checksum(bytes: &[u8]) -> u32 {
    !update(!0, bytes)
}

/// A postcard flavor that passes the serialized bytes on to `F` and appends their CRC (4
/// bytes, little-endian) when finalized.
pub(crate) struct CrcAppend<F> {
    inner: F,
    crc: u32,
}

impl<F> CrcAppend<F> {
    /// Appends the CRC of what is serialized into `inner`.
    pub(crate) fn new(inner: F) -> Self {
        Self { inner, crc: !0 }
    }
}

impl<F: Flavor> Flavor for CrcAppend<F> {
    type Output = F::Output;

    fn try_push(&mut self, byte: u8) -> postcard::Result<()> {
        self.try_extend(&[byte])
    }

    fn try_extend(&mut self, data: &[u8]) -> postcard::Result<()> {
        // Byte by byte: the pieces are a few bytes (a float, a varint), and the code is small.
        for &b in data {
            self.crc = step(self.crc ^ u32::from(b));
        }
        self.inner.try_extend(data)
    }

    fn finalize(mut self) -> postcard::Result<F::Output> {
        self.inner.try_extend(&(!self.crc).to_le_bytes())?;
        self.inner.finalize()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    #[test]
    fn agrees_with_the_crc_crate_on_every_length_and_offset() {
        let reference = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
        let data: [u8; 300] = core::array::from_fn(|i| (i * 131 % 251) as u8 ^ (i >> 3) as u8);
        for start in 0..8 {
            for end in start..data.len() {
                let bytes = &data[start..end];
                assert_eq!(checksum(bytes), reference.checksum(bytes), "{start}..{end}");
            }
        }
        assert_eq!(checksum(b"123456789"), 0xCBF4_3926);
        assert_eq!(checksum(&[]), 0);
    }

    #[test]
    fn pushing_and_extending_give_the_same_crc() {
        let data = *b"a longer message for the flavor";
        let (mut out_a, mut out_b) = ([0u8; 64], [0u8; 64]);
        let mut pushed = CrcAppend::new(postcard::ser_flavors::Slice::new(&mut out_a));
        for &b in &data {
            pushed.try_push(b).unwrap();
        }
        let mut extended = CrcAppend::new(postcard::ser_flavors::Slice::new(&mut out_b));
        extended.try_extend(&data[..5]).unwrap();
        extended.try_extend(&data[5..]).unwrap();
        let (a, b) = (pushed.finalize().unwrap(), extended.finalize().unwrap());
        assert_eq!(a, b);
        assert_eq!(a[data.len()..], checksum(&data).to_le_bytes());
    }
}
