//! A `Measurement` frame read straight into a caller's slot: the MCU's fast path for its most
//! frequent frame (docs/method.md §9).
//!
//! postcard writes an enum as its variant index (a varint) followed by the variant's fields in
//! declaration order; a `Measurement` is `seq` (varint u32), `target_index` (varint u16), `m`,
//! `f2`, `f1_times_d`, `image_error_px` (4 little-endian bytes each), `inliers` (varint u16),
//! `age_us` (varint u32) and `flags` (one byte). [`decode_measurement`] reads exactly that and
//! accepts only the canonical form (no overlong varint, no varint beyond its type, no byte
//! left over), so it decodes a message exactly when [`frame::decode_body`]`::<HostToMcu>`
//! decodes it to a `HostToMcu::Measurement`, to the same value (a property test checks it on
//! random and corrupted messages), without building a `HostToMcu` (over 100 bytes, copied at
//! every move on the MCU) or running serde.
//!
//! [`frame::decode_body`]: crate::frame::decode_body

use crate::frame::FrameError;
use crate::messages::{Measurement, MeasurementFlags};

/// postcard's variant index of `HostToMcu::Measurement`: the first byte of its message.
pub const MEASUREMENT_VARIANT: u8 = 3;

/// A measurement with every field zero: a slot for [`decode_measurement`].
pub const EMPTY_MEASUREMENT: Measurement = Measurement {
    seq: 0,
    target_index: 0,
    m: 0.0,
    f2: 0.0,
    f1_times_d: 0.0,
    image_error_px: 0.0,
    inliers: 0,
    age_us: 0,
    flags: MeasurementFlags(0),
};

/// When `message` (the CRC-checked bytes of a frame host -> MCU) is a `HostToMcu::Measurement`,
/// reads it into `slot` and returns `Some(Ok(()))`, or `Some(Err(FrameError::Message))` when
/// its fields are not a canonical measurement (`slot` is then unspecified); `None` for any
/// other variant (`slot` untouched).
#[inline(always)]
pub fn decode_measurement(
    message: &[u8],
    slot: &mut Measurement,
) -> Option<Result<(), FrameError>> {
    match message.split_first() {
        Some((&MEASUREMENT_VARIANT, fields)) => Some(read_fields(fields, slot)),
        _ => None,
    }
}

#[inline(always)]
fn read_fields(fields: &[u8], slot: &mut Measurement) -> Result<(), FrameError> {
    let mut r = Reader { bytes: fields };
    slot.seq = r.varint_u32()?;
    slot.target_index = r.varint_u16()?;
    slot.m = r.f32()?;
    slot.f2 = r.f32()?;
    slot.f1_times_d = r.f32()?;
    slot.image_error_px = r.f32()?;
    slot.inliers = r.varint_u16()?;
    slot.age_us = r.varint_u32()?;
    slot.flags = MeasurementFlags(r.byte()?);
    if r.bytes.is_empty() {
        Ok(())
    } else {
        Err(FrameError::Message)
    }
}

/// The unread bytes of a message.
struct Reader<'a> {
    bytes: &'a [u8],
}

impl Reader<'_> {
    fn byte(&mut self) -> Result<u8, FrameError> {
        let (&b, rest) = self.bytes.split_first().ok_or(FrameError::Message)?;
        self.bytes = rest;
        Ok(b)
    }

    fn f32(&mut self) -> Result<f32, FrameError> {
        let (head, rest) = self
            .bytes
            .split_first_chunk::<4>()
            .ok_or(FrameError::Message)?;
        self.bytes = rest;
        Ok(f32::from_le_bytes(*head))
    }

    /// A canonical varint of at most `max_bytes` bytes whose last byte is at most `max_last`
    /// when it is the `max_bytes`-th (postcard's bound of the type).
    #[inline(always)]
    fn varint(&mut self, max_bytes: u32, max_last: u8) -> Result<u32, FrameError> {
        // The one-byte form (values below 128) first: no loop.
        if let Some((&b, rest)) = self.bytes.split_first() {
            if b < 0x80 {
                self.bytes = rest;
                return Ok(u32::from(b));
            }
        }
        self.long_varint(max_bytes, max_last)
    }

    /// [`Reader::varint`] of two bytes or more (one copy of the loop for both types).
    #[inline(never)]
    fn long_varint(&mut self, max_bytes: u32, max_last: u8) -> Result<u32, FrameError> {
        let mut value = 0u32;
        for i in 0..max_bytes {
            let b = self.byte()?;
            if i + 1 == max_bytes && b > max_last {
                return Err(FrameError::Message);
            }
            value |= u32::from(b & 0x7F) << (7 * i);
            if b & 0x80 == 0 {
                // A last byte 0 after the first is an overlong form.
                return if b == 0 && i > 0 {
                    Err(FrameError::Message)
                } else {
                    Ok(value)
                };
            }
        }
        Err(FrameError::Message)
    }

    fn varint_u32(&mut self) -> Result<u32, FrameError> {
        self.varint(5, 0x0F)
    }

    fn varint_u16(&mut self) -> Result<u16, FrameError> {
        self.varint(3, 0x03).map(|v| v as u16)
    }
}
