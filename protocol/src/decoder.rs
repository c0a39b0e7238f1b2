//! Streaming frame decoder: bytes in any chunking, whole valid messages out.
//!
//! The decoder COBS-decodes the bytes between two `0x00` delimiters as they arrive into a fixed
//! `[u8; N]` buffer (the same decoding as [`frame::decode`], in one pass over the bytes) and
//! decodes the message with [`frame::decode_message`] when the delimiter arrives. Whatever is wrong with a frame
//! (COBS, CRC, unknown message, longer than `N`), it is dropped and counted, and decoding resumes
//! with the byte after the next `0x00`: a receiver that starts mid-frame loses (and counts) that
//! first partial frame only. Empty frames (consecutive delimiters) are skipped silently, so a
//! sender may lead each frame with a `0x00` to cut short any garbage before it.

use core::marker::PhantomData;

use serde::de::DeserializeOwned;
use serde::Serialize;

use crate::frame::{self, FrameError, DELIMITER, HOST_TO_MCU_MAX_FRAME, MCU_TO_HOST_MAX_FRAME};
use crate::messages::{HostToMcu, McuToHost};

/// Counters of a [`Decoder`]; every counter saturates at `u32::MAX`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct DecodeStats {
    /// Frames decoded into a message.
    pub frames_ok: u32,
    /// Frames whose CRC did not match, including frames too short to carry a CRC.
    pub crc_errors: u32,
    /// Frames that were not valid COBS.
    pub cobs_errors: u32,
    /// Frames with a valid CRC that are not a message of the expected type (or not its
    /// canonical encoding).
    pub unknown_message: u32,
    /// Frames longer than the decoder's `N` bytes (delimiter included).
    pub oversize: u32,
}

impl DecodeStats {
    /// Sum of the error counters (everything but `frames_ok`), saturating.
    pub const fn dropped(&self) -> u32 {
        self.crc_errors
            .saturating_add(self.cobs_errors)
            .saturating_add(self.unknown_message)
            .saturating_add(self.oversize)
    }
}

/// Streaming decoder of frames carrying `T`, accepting frames of at most `N` bytes (delimiter
/// included, as counted by [`frame::max_frame_len`]). Holds `N` bytes of buffer; no allocation.
pub struct Decoder<T, const N: usize> {
    /// The frame's COBS-decoded bytes so far.
    buf: [u8; N],
    /// Decoded bytes in `buf`.
    len: usize,
    /// Encoded bytes of the current frame so far (the frame's size against `N`).
    raw_len: usize,
    /// Data bytes left in the current COBS block (0: the next byte is a code byte).
    block_left: u8,
    /// The current block stands for its data and a `0x00`, written once another block follows
    /// (the frame's last block has no `0x00` after it).
    zero_pending: bool,
    /// The current frame outgrew `buf`: skip to the next delimiter.
    discarding: bool,
    stats: DecodeStats,
    _msg: PhantomData<fn() -> T>,
}

/// Decoder the MCU runs on the bytes from the host.
pub type HostToMcuDecoder = Decoder<HostToMcu, HOST_TO_MCU_MAX_FRAME>;

/// Decoder the host runs on the bytes from the MCU.
pub type McuToHostDecoder = Decoder<McuToHost, MCU_TO_HOST_MAX_FRAME>;

impl<T: DeserializeOwned + Serialize, const N: usize> Decoder<T, N> {
    /// Bytes of a frame body (between delimiters) that fit: `N` minus the delimiter.
    const BODY_CAPACITY: usize = N.saturating_sub(1);

    /// An empty decoder with zeroed counters.
    pub const fn new() -> Self {
        Self {
            buf: [0u8; N],
            len: 0,
            raw_len: 0,
            block_left: 0,
            zero_pending: false,
            discarding: false,
            stats: DecodeStats {
                frames_ok: 0,
                crc_errors: 0,
                cobs_errors: 0,
                unknown_message: 0,
                oversize: 0,
            },
            _msg: PhantomData,
        }
    }

    /// Takes one byte; returns the message when this byte is the delimiter closing a valid frame.
    pub fn push(&mut self, byte: u8) -> Option<T> {
        if byte != DELIMITER {
            if !self.discarding {
                self.push_encoded(byte);
            }
            return None;
        }
        let len = core::mem::take(&mut self.len);
        let raw_len = core::mem::take(&mut self.raw_len);
        let block_left = core::mem::take(&mut self.block_left);
        self.zero_pending = false;
        if core::mem::take(&mut self.discarding) || raw_len == 0 {
            return None;
        }
        let result = match self.buf.get(..len) {
            // A block that points past the end of the frame.
            _ if block_left != 0 => Err(FrameError::Cobs),
            Some(decoded) => frame::decode_message::<T>(decoded),
            None => Err(FrameError::Cobs),
        };
        let counter = match result {
            Ok(_) => &mut self.stats.frames_ok,
            Err(FrameError::Crc) => &mut self.stats.crc_errors,
            Err(FrameError::Message) => &mut self.stats.unknown_message,
            Err(FrameError::Cobs | FrameError::BufferTooSmall | FrameError::Serialize) => {
                &mut self.stats.cobs_errors
            }
        };
        *counter = counter.saturating_add(1);
        result.ok()
    }

    /// One byte of a frame's COBS body (not the delimiter): a code byte opens a block, a data
    /// byte is stored. The decoded bytes never outnumber the encoded ones (each block has a code
    /// byte), so a frame that fits in `N` encoded fits decoded.
    fn push_encoded(&mut self, byte: u8) {
        if self.raw_len >= Self::BODY_CAPACITY {
            // Counted once, when the frame first overflows.
            self.stats.oversize = self.stats.oversize.saturating_add(1);
            self.discarding = true;
            self.len = 0;
            self.raw_len = 0;
            self.block_left = 0;
            self.zero_pending = false;
            return;
        }
        self.raw_len += 1;
        let stored = if self.block_left == 0 {
            self.block_left = byte - 1;
            let zero = core::mem::replace(&mut self.zero_pending, byte != 0xFF);
            if !zero {
                return;
            }
            0
        } else {
            self.block_left -= 1;
            byte
        };
        if let Some(slot) = self.buf.get_mut(self.len) {
            *slot = stored;
            self.len += 1;
        }
    }

    /// Takes a chunk of bytes and yields the messages it completes, in order.
    ///
    /// The iterator is lazy: bytes are consumed only as it is advanced, so drive it to the end
    /// (e.g. `for msg in dec.feed(chunk) { .. }`); bytes left when it is dropped are not seen.
    pub fn feed<'a>(&'a mut self, chunk: &'a [u8]) -> impl Iterator<Item = T> + 'a
    where
        T: 'a,
    {
        chunk.iter().filter_map(move |&b| self.push(b))
    }

    /// The counters so far.
    pub const fn stats(&self) -> DecodeStats {
        self.stats
    }

    /// Frames dropped so far (sum of the error counters, saturating).
    pub const fn dropped(&self) -> u32 {
        self.stats.dropped()
    }

    /// Forgets a partly received frame (e.g. after a link reset); the counters are kept.
    pub fn reset(&mut self) {
        self.len = 0;
        self.raw_len = 0;
        self.block_left = 0;
        self.zero_pending = false;
        self.discarding = false;
    }
}

impl<T: DeserializeOwned + Serialize, const N: usize> Default for Decoder<T, N> {
    fn default() -> Self {
        Self::new()
    }
}

#[cfg(test)]
#[allow(clippy::unwrap_used)]
mod tests {
    use super::*;
    use crate::frame::encode;

    #[test]
    fn counters_saturate() {
        let mut dec = Decoder::<u8, 8>::new();
        dec.stats.crc_errors = u32::MAX;
        dec.stats.oversize = u32::MAX - 1;
        assert_eq!(dec.dropped(), u32::MAX);
        dec.feed(&[0x02, 0x11, 0x00]).for_each(drop);
        assert_eq!(dec.stats().crc_errors, u32::MAX);
        dec.feed(&[1; 20]).for_each(drop);
        dec.feed(&[1; 20]).for_each(drop);
        assert_eq!(dec.stats().oversize, u32::MAX);
        dec.feed(&[0]).for_each(drop);
        dec.stats.frames_ok = u32::MAX;
        let mut out = [0u8; 16];
        let n = encode(&7u8, &mut out).unwrap();
        assert_eq!(dec.feed(&out[..n]).next(), Some(7));
        assert_eq!(dec.stats().frames_ok, u32::MAX);
    }

    #[test]
    fn a_frame_of_exactly_n_bytes_fits_and_one_more_is_oversize() {
        let mut out = [0u8; 16];
        let n = encode(&0x0234_5678u32, &mut out).unwrap();
        // 4 varint bytes + 4 CRC + 1 COBS code + 1 delimiter.
        assert_eq!(n, 10);
        assert_eq!(n, frame::max_frame_len(4));
        let mut tight = Decoder::<u32, 10>::new();
        assert_eq!(tight.feed(&out[..n]).next(), Some(0x0234_5678));
        let mut short = Decoder::<u32, 9>::new();
        assert_eq!(short.feed(&out[..n]).next(), None);
        assert_eq!(short.stats().oversize, 1);
        assert_eq!(short.dropped(), 1);
        // Resynchronised: the same frame again is still too long, counted once more.
        assert_eq!(short.feed(&out[..n]).next(), None);
        assert_eq!(short.stats().oversize, 2);
    }

    #[test]
    fn reset_drops_a_partial_frame_without_counting() {
        let mut out = [0u8; 16];
        let n = encode(&42u16, &mut out).unwrap();
        let mut dec = Decoder::<u16, 16>::new();
        assert_eq!(dec.feed(&out[..n - 2]).count(), 0);
        dec.reset();
        assert_eq!(
            dec.feed(&out[..n]).collect::<heapless::Vec<u16, 2>>()[..],
            [42]
        );
        assert_eq!(dec.stats().dropped(), 0);
    }
}
