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
    /// Length of the message (CRC removed) of the last frame that passed its CRC, at the
    /// start of `buf`.
    msg_len: usize,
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
            msg_len: 0,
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

    /// Takes bytes up to the end of the first valid frame among them: returns its message and
    /// the bytes after its delimiter, or `None` when `bytes` held no complete valid frame (all
    /// of them taken; a partial frame at the end is kept for the next call). Frames that are
    /// dropped on the way are counted as [`Decoder::push`] counts them.
    ///
    /// The same decoding as feeding the bytes one at a time through [`Decoder::push`], but a
    /// frame that lies whole in `bytes` is taken as a slice ([`Decoder::take_frame`]).
    #[inline]
    pub fn take<'b>(&mut self, mut bytes: &'b [u8]) -> Option<(T, &'b [u8])> {
        loop {
            let rest = self.take_frame(bytes)?;
            if let Some(msg) = self.decode_taken() {
                return Some((msg, rest));
            }
            bytes = rest;
        }
    }

    /// Takes bytes up to the end of the first frame among them that passes COBS and its CRC
    /// and returns the bytes after its delimiter (`None`: no such frame was complete, all bytes
    /// taken, a partial frame kept). The frame's message bytes are then [`Decoder::message`];
    /// the caller decodes them and reports the outcome with [`Decoder::count_message`] (which
    /// counts the frame as decoded or as an unknown message). Frames dropped for their COBS,
    /// CRC or size are counted here.
    ///
    /// A frame that lies whole in `bytes` is taken as a slice: its delimiter found by one scan,
    /// its COBS blocks copied into the buffer (the scan leaves no `0x00` inside them), its CRC
    /// computed over the decoded bytes (docs/method.md §9). The end of a frame begun in an
    /// earlier call goes byte by byte, as [`Decoder::push`] takes it.
    #[inline]
    pub fn take_frame<'b>(&mut self, mut bytes: &'b [u8]) -> Option<&'b [u8]> {
        loop {
            let Some(end) = find_delimiter(bytes) else {
                // No delimiter: the start (or more) of a frame, kept byte by byte.
                self.push_body(bytes);
                return None;
            };
            let (body, rest) = bytes.split_at(end);
            bytes = rest.get(1..).unwrap_or(&[]);
            let checked = if self.raw_len != 0 || self.discarding {
                self.push_body(body);
                self.close_frame()
            } else if body.is_empty() {
                false
            } else if body.len() > Self::BODY_CAPACITY {
                self.stats.oversize = self.stats.oversize.saturating_add(1);
                false
            } else {
                let result = self.unstuff(body).and_then(|len| self.check(len));
                self.count_frame(result)
            };
            if checked {
                return Some(bytes);
            }
        }
    }

    /// The message bytes (CRC checked, CRC removed) of the frame [`Decoder::take_frame`]
    /// returned last (empty before the first).
    pub fn message(&self) -> &[u8] {
        self.buf.get(..self.msg_len).unwrap_or(&[])
    }

    /// Counts the frame [`Decoder::take_frame`] returned: decoded into a message (`true`) or
    /// not a message of the expected type (`false`).
    pub fn count_message(&mut self, decoded: bool) {
        let counter = if decoded {
            &mut self.stats.frames_ok
        } else {
            &mut self.stats.unknown_message
        };
        *counter = counter.saturating_add(1);
    }

    /// Decodes and counts the frame taken last.
    #[inline(always)]
    fn decode_taken(&mut self) -> Option<T> {
        let result = frame::decode_body::<T>(self.message());
        self.count_message(result.is_ok());
        result.ok()
    }

    /// Bytes of a frame's body, not the delimiter, byte by byte.
    fn push_body(&mut self, body: &[u8]) {
        for &byte in body {
            if !self.discarding {
                self.push_encoded(byte);
            }
        }
    }

    /// COBS-decodes a whole frame body (no `0x00` in it, at most `N - 1` bytes) into `buf` and
    /// returns the decoded length; a block that points past the end is [`FrameError::Cobs`].
    fn unstuff(&mut self, body: &[u8]) -> Result<usize, FrameError> {
        let mut read = 0usize;
        let mut write = 0usize;
        while let Some(&code) = body.get(read) {
            let start = read + 1;
            read += usize::from(code);
            let data = body.get(start..read).ok_or(FrameError::Cobs)?;
            let dst = self
                .buf
                .get_mut(write..write + data.len())
                .ok_or(FrameError::Cobs)?;
            // Empty blocks (a run of zeros, such as a float 0.0) need no copy call.
            if !data.is_empty() {
                dst.copy_from_slice(data);
            }
            write += data.len();
            if code != 0xFF && read < body.len() {
                *self.buf.get_mut(write).ok_or(FrameError::Cobs)? = 0;
                write += 1;
            }
        }
        Ok(write)
    }

    /// Checks the CRC of the `len` decoded bytes in `buf` and keeps the message's length.
    fn check(&mut self, len: usize) -> Result<(), FrameError> {
        let decoded = self.buf.get(..len).ok_or(FrameError::Cobs)?;
        self.msg_len = frame::check_crc(decoded)?.len();
        Ok(())
    }

    /// Counts a frame that failed COBS or its CRC; true when it passed both (counted later,
    /// with its message).
    fn count_frame(&mut self, result: Result<(), FrameError>) -> bool {
        let counter = match result {
            Ok(()) => return true,
            Err(FrameError::Crc) => &mut self.stats.crc_errors,
            Err(FrameError::Message) => &mut self.stats.unknown_message,
            Err(FrameError::Cobs | FrameError::BufferTooSmall | FrameError::Serialize) => {
                &mut self.stats.cobs_errors
            }
        };
        *counter = counter.saturating_add(1);
        false
    }

    /// Takes one byte; returns the message when this byte is the delimiter closing a valid frame.
    pub fn push(&mut self, byte: u8) -> Option<T> {
        if byte != DELIMITER {
            if !self.discarding {
                self.push_encoded(byte);
            }
            return None;
        }
        if self.close_frame() {
            self.decode_taken()
        } else {
            None
        }
    }

    /// The delimiter after a frame taken byte by byte: true when the frame passed COBS and its
    /// CRC. Resets the frame state either way.
    fn close_frame(&mut self) -> bool {
        let len = core::mem::take(&mut self.len);
        let raw_len = core::mem::take(&mut self.raw_len);
        let block_left = core::mem::take(&mut self.block_left);
        self.zero_pending = false;
        if core::mem::take(&mut self.discarding) || raw_len == 0 {
            return false;
        }
        let result = if block_left != 0 {
            // A block that points past the end of the frame.
            Err(FrameError::Cobs)
        } else {
            self.check(len)
        };
        self.count_frame(result)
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

/// The index of the first `0x00` in `bytes`: four bytes at a time (a word has a zero byte
/// exactly when `(w - 0x01010101) & !w & 0x80808080` is not 0), then byte by byte in the word
/// that has it and in the tail.
#[inline(always)]
fn find_delimiter(bytes: &[u8]) -> Option<usize> {
    const _: () = assert!(DELIMITER == 0);
    let mut start = 0usize;
    let mut words = bytes.chunks_exact(4);
    for word in &mut words {
        let w = match word.first_chunk::<4>() {
            Some(w) => u32::from_le_bytes(*w),
            None => break,
        };
        if w.wrapping_sub(0x0101_0101) & !w & 0x8080_8080 != 0 {
            break;
        }
        start += 4;
    }
    let rest = bytes.get(start..)?;
    rest.iter().position(|&b| b == DELIMITER).map(|i| start + i)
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
    fn find_delimiter_finds_the_first_zero_anywhere() {
        for len in 0..20usize {
            assert_eq!(find_delimiter(&vec_of(len, None)), None);
            for at in 0..len {
                let bytes = vec_of(len, Some(at));
                assert_eq!(find_delimiter(&bytes), Some(at), "len {len} at {at}");
                // A second zero later changes nothing.
                let mut two = bytes.clone();
                two[len - 1] = 0;
                assert_eq!(find_delimiter(&two), Some(at));
            }
        }
        // Bytes that make the word test's borrow pass through (0x01 next to 0x80).
        assert_eq!(find_delimiter(&[0x01, 0x80, 0x01, 0x80, 0x00]), Some(4));
        assert_eq!(find_delimiter(&[0x80, 0x00, 0x01, 0x01]), Some(1));
    }

    /// `len` non-zero bytes (varied), with a zero at `zero`.
    fn vec_of(len: usize, zero: Option<usize>) -> heapless::Vec<u8, 32> {
        (0..len)
            .map(|i| {
                if Some(i) == zero {
                    0
                } else {
                    (i * 37 % 255 + 1) as u8
                }
            })
            .collect()
    }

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
