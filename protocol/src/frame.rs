//! One message <-> one frame on the byte stream.
//!
//! Wire form of a frame:
//!
//! ```text
//! COBS( postcard(message) ++ CRC-32/ISO-HDLC(postcard(message)) as 4 little-endian bytes ) ++ 0x00
//! ```
//!
//! COBS removes every `0x00` from the body, so `0x00` only ever appears as the frame delimiter and
//! a receiver can resynchronise at the next one after any corruption. The CRC is the one of
//! Ethernet/zlib (`CRC_32_ISO_HDLC` of the `crc` crate; computed by [`crate::crc32`]).
//!
//! Encoding nests postcard flavors as CRC( COBS( slice ) ): the CRC flavor (`crc32::CrcAppend`) sees the plain message
//! bytes and appends its 4 bytes, which then go through the COBS encoder. postcard's COBS flavor
//! writes the trailing `0x00` delimiter itself, so [`encode`] output is a complete frame.

use postcard::experimental::max_size::MaxSize;
use postcard::ser_flavors::{Cobs, Slice};
use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::crc32::{self, CrcAppend};
use crate::messages::{HostToMcu, McuToHost};

/// Bytes of the CRC appended to each message.
pub const CRC_LEN: usize = 4;

/// The frame delimiter.
pub const DELIMITER: u8 = 0x00;

/// Largest frame, delimiter included, for a message of at most `max_message_size` postcard bytes.
///
/// With n = `max_message_size + 4` (CRC) the COBS body takes at most `n + floor(n/254) + 1`
/// bytes: one code byte per started 254-byte run, and postcard's streaming encoder also opens a
/// (final, empty) block after a run of exactly 254 non-zero bytes. Plus 1 for the `0x00`
/// delimiter, which postcard's COBS flavor writes itself. This equals the textbook
/// `n + ceil(n/254) + 1` except when n is a multiple of 254, where it is one byte more (safe).
/// Saturates instead of overflowing.
pub const fn max_frame_len(max_message_size: usize) -> usize {
    let n = max_message_size.saturating_add(CRC_LEN);
    n.saturating_add(n / 254).saturating_add(2)
}

/// Largest frame host -> MCU, delimiter included (from `HostToMcu::POSTCARD_MAX_SIZE`).
pub const HOST_TO_MCU_MAX_FRAME: usize = max_frame_len(HostToMcu::POSTCARD_MAX_SIZE);

/// Largest frame MCU -> host, delimiter included (from `McuToHost::POSTCARD_MAX_SIZE`).
pub const MCU_TO_HOST_MAX_FRAME: usize = max_frame_len(McuToHost::POSTCARD_MAX_SIZE);

// Frames must fit small fixed UART buffers on the MCU and stay below one COBS run (254 bytes),
// so a frame has a single run of overhead. Today: 114 and 72 bytes (see tests/frame.rs).
const _: () = assert!(HOST_TO_MCU_MAX_FRAME <= 256);
const _: () = assert!(MCU_TO_HOST_MAX_FRAME <= 256);
const _: () = assert!(HostToMcu::POSTCARD_MAX_SIZE + CRC_LEN < 254);
const _: () = assert!(McuToHost::POSTCARD_MAX_SIZE + CRC_LEN < 254);
// The smallest frame (1-byte message, CRC, 1 COBS code byte, delimiter) is below both bounds.
const _: () = assert!(max_frame_len(1) == 7);
const _: () = assert!(HOST_TO_MCU_MAX_FRAME >= 7 && MCU_TO_HOST_MAX_FRAME >= 7);

/// Why a frame could not be encoded or decoded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameError {
    /// The output buffer is too small for the frame (size it with [`max_frame_len`]).
    BufferTooSmall,
    /// postcard refused to serialize the value (not produced by the vpf message types).
    Serialize,
    /// The body is not valid COBS (a code byte points past the end, or a `0x00` inside).
    Cobs,
    /// The CRC does not match, or the body is too short to carry message and CRC.
    Crc,
    /// The CRC matches but the bytes are not a message of the expected type (unknown variant,
    /// another protocol version, bytes left over after the message, or a form postcard reads
    /// but does not write, such as an overlong varint).
    Message,
}

impl core::fmt::Display for FrameError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.write_str(match self {
            FrameError::BufferTooSmall => "frame buffer too small",
            FrameError::Serialize => "message could not be serialized",
            FrameError::Cobs => "invalid COBS encoding",
            FrameError::Crc => "CRC mismatch or frame too short",
            FrameError::Message => "CRC valid but not a known message",
        })
    }
}

/// Encodes `msg` as one frame into `out` and returns the frame length, trailing `0x00` included.
///
/// `out` of [`max_frame_len`]`(T::POSTCARD_MAX_SIZE)` bytes always suffices. On error the content
/// of `out` is unspecified.
pub fn encode<T: Serialize>(msg: &T, out: &mut [u8]) -> Result<usize, FrameError> {
    let cobs = Cobs::try_new(Slice::new(out)).map_err(ser_error)?;
    let flavor = CrcAppend::new(cobs);
    let frame =
        postcard::serialize_with_flavor::<T, _, &mut [u8]>(msg, flavor).map_err(ser_error)?;
    Ok(frame.len())
}

fn ser_error(e: postcard::Error) -> FrameError {
    match e {
        postcard::Error::SerializeBufferFull => FrameError::BufferTooSmall,
        _ => FrameError::Serialize,
    }
}

/// Decodes one frame in place: COBS-decodes `frame` (one trailing `0x00` delimiter is allowed and
/// ignored), then [`decode_message`] on the decoded bytes. `frame` is overwritten with them.
pub fn decode<T: DeserializeOwned + Serialize>(frame: &mut [u8]) -> Result<T, FrameError> {
    let body = match frame.split_last_mut() {
        Some((&mut DELIMITER, body)) => body,
        _ => frame,
    };
    let len = cobs_decode_in_place(body)?;
    let decoded = body.get(..len).ok_or(FrameError::Cobs)?;
    decode_message(decoded)
}

/// Decodes the COBS-decoded bytes of one frame (message and CRC): checks the CRC, then
/// deserializes exactly one `T` from the rest, which must be the canonical postcard encoding of
/// that `T`.
///
/// The CRC is checked before deserializing so that a corrupted frame is always reported as
/// [`FrameError::Crc`] and [`FrameError::Message`] means a genuinely foreign message. The
/// wire form is postcard's own, canonical only: postcard also reads overlong varints (`84 00` is
/// variant 4, like `04`), which no encoder writes; such a body is refused as
/// [`FrameError::Message`], so a frame decodes only when it is byte for byte what [`encode`]
/// makes of its message.
///
/// The canonical check compares lengths only, which is equivalent: every other form postcard
/// accepts is a field with an overlong varint (a bool or an `Option` tag other than 0 or 1, a
/// varint whose last byte overflows its type and an unknown enum variant are errors), and an
/// overlong varint is longer than the shortest one. So a body that decodes to a message whose
/// canonical encoding has the same length is that encoding, byte for byte.
///
/// Always inlined: the message is then built where the stream decoder hands it on, not moved out
/// of a call (on the MCU: 4 to 8 instructions less per measurement frame, 64 bytes of flash).
#[inline(always)]
pub fn decode_message<T: DeserializeOwned + Serialize>(decoded: &[u8]) -> Result<T, FrameError> {
    decode_body(check_crc(decoded)?)
}

/// The message bytes of a COBS-decoded frame (message and CRC) whose CRC matches: the first
/// half of [`decode_message`]. Too short to carry a message and a CRC is [`FrameError::Crc`].
#[inline(always)]
pub fn check_crc(decoded: &[u8]) -> Result<&[u8], FrameError> {
    let split = decoded.len().checked_sub(CRC_LEN).ok_or(FrameError::Crc)?;
    let (message, crc_bytes) = decoded.split_at(split);
    if message.is_empty() {
        return Err(FrameError::Crc);
    }
    let mut crc_le = [0u8; CRC_LEN];
    crc_le.copy_from_slice(crc_bytes);
    if crc32::checksum(message) != u32::from_le_bytes(crc_le) {
        return Err(FrameError::Crc);
    }
    Ok(message)
}

/// Deserializes exactly one `T` from `message` (CRC already checked), which must be its
/// canonical postcard encoding: the second half of [`decode_message`].
#[inline(always)]
pub fn decode_body<T: DeserializeOwned + Serialize>(message: &[u8]) -> Result<T, FrameError> {
    let msg = match postcard::take_from_bytes::<T>(message) {
        Ok((msg, [])) => msg,
        _ => return Err(FrameError::Message),
    };
    match postcard::serialize_with_flavor::<T, _, usize>(&msg, SerializedLen(0)) {
        Ok(len) if len == message.len() => Ok(msg),
        _ => Err(FrameError::Message),
    }
}

/// A postcard flavor that stores nothing and counts the bytes it is given: the length of a
/// value's canonical encoding.
struct SerializedLen(usize);

impl postcard::ser_flavors::Flavor for SerializedLen {
    /// The bytes serialized.
    type Output = usize;

    fn try_push(&mut self, _byte: u8) -> postcard::Result<()> {
        self.0 = self.0.saturating_add(1);
        Ok(())
    }

    fn try_extend(&mut self, data: &[u8]) -> postcard::Result<()> {
        self.0 = self.0.saturating_add(data.len());
        Ok(())
    }

    fn finalize(self) -> postcard::Result<usize> {
        Ok(self.0)
    }
}

/// COBS-decodes `buf` in place (no delimiter in it) and returns the decoded length (<= input).
///
/// Each block is a code byte `c` (1..=255) followed by `c - 1` data bytes; a block with `c < 255`
/// stands for its data followed by a `0x00`, except the last block of the frame.
fn cobs_decode_in_place(buf: &mut [u8]) -> Result<usize, FrameError> {
    let len = buf.len();
    let mut read = 0usize;
    let mut write = 0usize;
    while read < len {
        let code = buf.get(read).copied().ok_or(FrameError::Cobs)?;
        if code == DELIMITER {
            return Err(FrameError::Cobs);
        }
        read += 1;
        let run = usize::from(code - 1);
        let end = read + run;
        if end > len {
            return Err(FrameError::Cobs);
        }
        if buf
            .get(read..end)
            .is_some_and(|data| data.contains(&DELIMITER))
        {
            return Err(FrameError::Cobs);
        }
        // write <= read - 1 always (each block consumes a code byte), so this copies backwards.
        buf.copy_within(read..end, write);
        write += run;
        read = end;
        if code != 0xFF && read < len {
            *buf.get_mut(write).ok_or(FrameError::Cobs)? = 0;
            write += 1;
        }
    }
    Ok(write)
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;

    fn decode_raw(bytes: &[u8]) -> Result<([u8; 300], usize), FrameError> {
        let mut buf = [0u8; 300];
        let n = bytes.len().min(300);
        buf[..n].copy_from_slice(&bytes[..n]);
        let len = cobs_decode_in_place(&mut buf[..n])?;
        Ok((buf, len))
    }

    #[test]
    fn cobs_decodes_textbook_examples() {
        // Wikipedia's COBS examples, delimiter stripped.
        let (b, n) = decode_raw(&[0x01, 0x01]).unwrap();
        assert_eq!(&b[..n], &[0x00]);
        let (b, n) = decode_raw(&[0x01, 0x01, 0x01]).unwrap();
        assert_eq!(&b[..n], &[0x00, 0x00]);
        let (b, n) = decode_raw(&[0x03, 0x11, 0x22, 0x02, 0x33]).unwrap();
        assert_eq!(&b[..n], &[0x11, 0x22, 0x00, 0x33]);
        let (b, n) = decode_raw(&[0x05, 0x11, 0x22, 0x33, 0x44]).unwrap();
        assert_eq!(&b[..n], &[0x11, 0x22, 0x33, 0x44]);
        let (b, n) = decode_raw(&[0x02, 0x11, 0x01, 0x01, 0x01]).unwrap();
        assert_eq!(&b[..n], &[0x11, 0x00, 0x00, 0x00]);
        // 254 non-zero bytes: one full block then an empty final block.
        let mut enc = [0u8; 256];
        enc[0] = 0xFF;
        for (i, e) in enc[1..255].iter_mut().enumerate() {
            *e = (i % 255 + 1) as u8;
        }
        enc[255] = 0x01;
        let (b, n) = decode_raw(&enc).unwrap();
        assert_eq!(n, 254);
        assert_eq!(&b[..n], &enc[1..255]);
    }

    #[test]
    fn cobs_rejects_truncated_blocks_and_inner_zeros() {
        assert_eq!(decode_raw(&[0x03, 0x11]).err(), Some(FrameError::Cobs));
        assert_eq!(decode_raw(&[0xFF]).err(), Some(FrameError::Cobs));
        assert_eq!(
            decode_raw(&[0x02, 0x11, 0x00]).err(),
            Some(FrameError::Cobs)
        );
        assert_eq!(
            decode_raw(&[0x03, 0x00, 0x11]).err(),
            Some(FrameError::Cobs)
        );
    }

    #[test]
    fn max_frame_len_counts_the_extra_block_after_a_full_run() {
        // n = 250 + 4 = 254: one full run, the empty final block and the delimiter.
        assert_eq!(max_frame_len(250), 254 + 1 + 1 + 1);
        assert_eq!(max_frame_len(249), 253 + 1 + 1);
        assert_eq!(max_frame_len(usize::MAX), usize::MAX);
        // A 248-byte slice is 250 postcard bytes (varint length 0xF8 0x01, then the data): with a
        // CRC free of zeros (checked) the frame really takes all 257 bytes.
        let data = [0x5Au8; 248];
        let msg: &[u8] = &data;
        let mut out = [0u8; 300];
        let n = encode(&msg, &mut out).unwrap();
        let mut plain = [0u8; 250];
        plain[0] = 0xF8;
        plain[1] = 0x01;
        plain[2..].copy_from_slice(&data);
        assert!(!crc32::checksum(&plain).to_le_bytes().contains(&0));
        assert_eq!(n, max_frame_len(250));
        let back: heapless::Vec<u8, 256> = decode(&mut out[..n]).unwrap();
        assert_eq!(&back[..], &data[..]);
    }

    #[test]
    fn an_overlong_varint_is_refused_though_postcard_reads_it() {
        // `04` (variant 4 of an enum, here the value 4 of a u32) written overlong as `84 00`.
        let mut out = [0u8; 16];
        let n = encode(&4u32, &mut out).unwrap();
        assert_eq!(decode::<u32>(&mut out[..n]), Ok(4));
        let body = [0x84u8, 0x00];
        assert_eq!(postcard::from_bytes::<u32>(&body), Ok(4));
        let mut plain = [0u8; 6];
        plain[..2].copy_from_slice(&body);
        plain[2..].copy_from_slice(&crc32::checksum(&body).to_le_bytes());
        // COBS by hand: one zero inside (`00` of the varint), none in this CRC (checked).
        assert!(!plain[2..].contains(&0));
        let mut frame = [
            0x02, 0x84, 0x05, plain[2], plain[3], plain[4], plain[5], 0x00,
        ];
        assert_eq!(decode::<u32>(&mut frame), Err(FrameError::Message));
    }

    /// COBS by hand (test helper): `plain` has fewer than 254 bytes.
    fn cobs(plain: &[u8]) -> heapless::Vec<u8, 300> {
        let mut out = heapless::Vec::new();
        for block in plain.split(|&b| b == 0) {
            out.push(block.len() as u8 + 1).unwrap();
            out.extend_from_slice(block).unwrap();
        }
        out.push(0).unwrap();
        out
    }

    #[test]
    fn an_overlong_varint_inside_a_message_is_refused_by_both_decoders() {
        use crate::{HostToMcu, HostToMcuDecoder, Measurement, MeasurementFlags};
        let msg = HostToMcu::Measurement(Measurement {
            seq: 5,
            target_index: 3,
            m: 0.25,
            f1_times_d: 0.0,
            f2: -0.5,
            image_error_px: 1.5,
            inliers: 40,
            flags: MeasurementFlags(1),
            age_us: 20_000,
        });
        let mut out = [0u8; 128];
        let n = encode(&msg, &mut out).unwrap();
        let canonical = out[..n].to_vec();
        let mut plain = [0u8; 128];
        let len = cobs_decode_in_place(&mut out[..n - 1]).unwrap();
        plain[..len].copy_from_slice(&out[..len]);
        // The body: variant, then seq = 5 as `05`; written overlong as `85 00` (postcard reads it).
        let body = &plain[..len - CRC_LEN];
        assert_eq!(body[1], 0x05);
        let mut long = heapless::Vec::<u8, 128>::new();
        long.extend_from_slice(&body[..1]).unwrap();
        long.extend_from_slice(&[0x85, 0x00]).unwrap();
        long.extend_from_slice(&body[2..]).unwrap();
        assert_eq!(postcard::from_bytes::<HostToMcu>(&long), Ok(msg));
        let crc = crc32::checksum(&long).to_le_bytes();
        long.extend_from_slice(&crc).unwrap();
        let mut frame = cobs(&long);
        let mut dec = HostToMcuDecoder::new();
        assert_eq!(dec.feed(&frame).next(), None);
        assert_eq!(dec.stats().unknown_message, 1);
        assert_eq!(decode::<HostToMcu>(&mut frame), Err(FrameError::Message));
        // The canonical frame of the same message decodes in both.
        assert_eq!(dec.feed(&canonical).next(), Some(msg));
        assert_eq!(decode::<HostToMcu>(&mut canonical.clone()), Ok(msg));
    }

    #[test]
    fn encode_reports_a_small_buffer() {
        let data = [1u8; 10];
        let msg: &[u8] = &data;
        let mut out = [0u8; 12];
        assert_eq!(encode(&msg, &mut out), Err(FrameError::BufferTooSmall));
        assert_eq!(encode(&msg, &mut []), Err(FrameError::BufferTooSmall));
    }
}
