//! Checks of the frame decoder on any input: it never panics and never accepts a message that
//! was not sent.
//!
//! What a false accept can be, and how each is checked ([`check_frames`] picks one mode per
//! input from its first byte):
//! * raw bytes: a frame that decodes (one-shot or by the stream decoder) must be exactly the
//!   frame the encoder makes for that message, so it is a genuine valid frame (its CRC matched
//!   on its own bytes, not by a flaw of the decoder);
//! * a message body framed here with its own CRC and COBS: the framing delivers exactly the
//!   bodies that are postcard's canonical encoding of a message (no refusal of one, no message
//!   where postcard refuses the bytes or leaves some over), and refuses as an unknown message
//!   the bodies postcard reads but would not write (overlong varints: `84 00` for `04`),
//!   counted in [`FrameOutcome::non_canonical`];
//! * a valid frame with bytes flipped: every message the stream decoder yields is the one sent
//!   and only from an unchanged frame (a change the CRC missed would be a false accept).

use crc::{Crc, CRC_32_ISO_HDLC};
use serde::de::DeserializeOwned;
use serde::Serialize;
use vpf_protocol::frame::{decode, encode, FrameError};
use vpf_protocol::{
    Decoder, HostToMcu, HostToMcuDecoder, McuToHost, HOST_TO_MCU_MAX_FRAME, MCU_TO_HOST_MAX_FRAME,
};

use super::bytes::ByteCursor;
use super::Violation;

/// The CRC of every frame (the protocol's: CRC-32/ISO-HDLC, little-endian after the message).
static CRC32: Crc<u32> = Crc::<u32>::new(&CRC_32_ISO_HDLC);

/// What one input exercised.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FrameOutcome {
    /// Messages decoded (any mode, both directions).
    pub accepted: u32,
    /// Frames refused.
    pub refused: u32,
    /// Bodies postcard reads but that are not its canonical form of their message (refused).
    pub non_canonical: u32,
    /// Corrupted frames fed to the stream decoder.
    pub corrupted: u32,
}

/// One frame around any `body`: body, its CRC-32 (little-endian), COBS, `0x00`.
pub fn frame_body(body: &[u8]) -> Vec<u8> {
    let mut plain = body.to_vec();
    plain.extend_from_slice(&CRC32.checksum(body).to_le_bytes());
    let mut out = vec![0u8];
    let mut code_at = 0;
    let mut code = 1u8;
    for &b in &plain {
        if b != 0 {
            out.push(b);
            code += 1;
        }
        if b == 0 || code == 0xFF {
            out[code_at] = code;
            code_at = out.len();
            out.push(0);
            code = 1;
        }
    }
    out[code_at] = code;
    out.push(0);
    out
}

/// The protocol's frame of `msg`.
pub fn frame_of<T: Serialize>(msg: &T) -> Result<Vec<u8>, Violation> {
    let mut out = [0u8; 512];
    let n = encode(msg, &mut out).map_err(|e| Violation::new(format!("encode failed: {e}")))?;
    Ok(out[..n].to_vec())
}

/// postcard's plain bytes of `msg` (no CRC, no COBS).
pub fn body_of<T: Serialize>(msg: &T) -> Result<Vec<u8>, Violation> {
    let mut out = [0u8; 512];
    postcard::to_slice(msg, &mut out)
        .map(|b| b.to_vec())
        .map_err(|e| Violation::new(format!("postcard refused to serialize: {e}")))
}

/// Runs one input through the decoders of both directions (see the module doc).
pub fn check_frames(data: &[u8]) -> Result<FrameOutcome, Violation> {
    let mut c = ByteCursor::new(data);
    let mut outcome = FrameOutcome::default();
    match c.u8() % 3 {
        0 => {
            let raw = c.rest();
            let chunk = usize::from(raw.first().copied().unwrap_or(1)).max(1);
            raw_frame::<HostToMcu, HOST_TO_MCU_MAX_FRAME>(raw, chunk, &mut outcome)?;
            raw_frame::<McuToHost, MCU_TO_HOST_MAX_FRAME>(raw, chunk, &mut outcome)?;
        }
        1 => {
            let body = c.rest();
            framed_body::<HostToMcu, HOST_TO_MCU_MAX_FRAME>(body, &mut outcome)?;
            framed_body::<McuToHost, MCU_TO_HOST_MAX_FRAME>(body, &mut outcome)?;
        }
        _ => corrupted_frame(&mut c, &mut outcome)?,
    }
    Ok(outcome)
}

/// Raw bytes, one-shot and streamed in chunks of `chunk` bytes.
fn raw_frame<T, const N: usize>(
    raw: &[u8],
    chunk: usize,
    outcome: &mut FrameOutcome,
) -> Result<(), Violation>
where
    T: DeserializeOwned + Serialize + core::fmt::Debug,
{
    let mut buf = raw.to_vec();
    match decode::<T>(&mut buf) {
        Ok(msg) => {
            outcome.accepted += 1;
            let expected = frame_of(&msg)?;
            let given = raw.strip_suffix(&[0]).unwrap_or(raw);
            if given != &expected[..expected.len() - 1] {
                return Err(Violation::new(format!(
                    "false accept: {raw:02x?} decoded to {msg:?}, whose frame is {expected:02x?}"
                )));
            }
        }
        Err(_) => outcome.refused += 1,
    }
    let mut dec = Decoder::<T, N>::new();
    let mut since_delimiter: Vec<u8> = Vec::new();
    for piece in raw.chunks(chunk) {
        for &b in piece {
            let got = dec.push(b);
            if b != 0 {
                since_delimiter.push(b);
                continue;
            }
            let body = core::mem::take(&mut since_delimiter);
            if let Some(msg) = got {
                outcome.accepted += 1;
                let expected = frame_of(&msg)?;
                if body[..] != expected[..expected.len() - 1] {
                    return Err(Violation::new(format!(
                        "false accept by the stream decoder: {body:02x?} gave {msg:?}"
                    )));
                }
            }
        }
    }
    Ok(())
}

/// A body framed here: the decoder gives what postcard gives.
fn framed_body<T, const N: usize>(body: &[u8], outcome: &mut FrameOutcome) -> Result<(), Violation>
where
    T: DeserializeOwned + Serialize + core::fmt::Debug,
{
    let mut frame = frame_body(body);
    let plain = match postcard::take_from_bytes::<T>(body) {
        Ok((msg, [])) => Some(msg),
        _ => None,
    };
    let fits = frame.len() <= N;
    let streamed: Vec<T> = Decoder::<T, N>::new().feed(&frame).collect();
    let one_shot = decode::<T>(&mut frame);
    match (plain, one_shot) {
        (Some(expected), Ok(msg)) => {
            outcome.accepted += 1;
            let (want, got) = (body_of(&expected)?, body_of(&msg)?);
            if want != got {
                return Err(Violation::new(format!(
                    "the frame of {body:02x?} decoded to {msg:?}, postcard reads {expected:?}"
                )));
            }
            if got != body {
                return Err(Violation::new(format!(
                    "false accept: {body:02x?} is not the canonical form {got:02x?} of {msg:?}"
                )));
            }
            let streamed_ok = match streamed.as_slice() {
                [one] => body_of(one)? == got,
                [] => !fits,
                _ => false,
            };
            if !streamed_ok {
                return Err(Violation::new(format!(
                    "the stream decoder gave {streamed:?} for the frame of {msg:?} ({} bytes, \
                     limit {N})",
                    frame_body(body).len()
                )));
            }
        }
        (Some(expected), Err(FrameError::Message)) if body_of(&expected)? != body => {
            outcome.non_canonical += 1;
            outcome.refused += 1;
            if !streamed.is_empty() {
                return Err(Violation::new(format!(
                    "the stream decoder took the non-canonical {body:02x?} as {streamed:?}"
                )));
            }
        }
        (Some(expected), Err(e)) => {
            return Err(Violation::new(format!(
                "a well-framed body of {expected:?} was refused: {e}"
            )))
        }
        (None, Ok(msg)) => {
            return Err(Violation::new(format!(
                "false accept: {body:02x?} is no message for postcard, the decoder gave {msg:?}"
            )))
        }
        (None, Err(FrameError::Message)) => {
            outcome.refused += 1;
            if !streamed.is_empty() {
                return Err(Violation::new(format!(
                    "false accept by the stream decoder: {body:02x?} gave {streamed:?}"
                )));
            }
        }
        (None, Err(_)) if body.is_empty() => outcome.refused += 1,
        (None, Err(e)) => {
            return Err(Violation::new(format!(
                "a well-framed body {body:02x?} was refused as {e:?}, not as an unknown message"
            )))
        }
    }
    Ok(())
}

/// A valid frame (of a message read from the input, or a `Heartbeat`) with bytes changed.
fn corrupted_frame(c: &mut ByteCursor<'_>, outcome: &mut FrameOutcome) -> Result<(), Violation> {
    let len = usize::from(c.u8());
    let sent = match postcard::take_from_bytes::<HostToMcu>(c.take(len)) {
        Ok((msg, _)) => msg,
        Err(_) => HostToMcu::Heartbeat,
    };
    let original = frame_of(&sent)?;
    let mut frame = original.clone();
    let flips = 1 + usize::from(c.u8() % 8);
    for _ in 0..flips {
        let at = usize::from(c.u8()) % (frame.len() - 1);
        let mask = c.u8().max(1);
        frame[at] ^= mask;
    }
    outcome.corrupted += 1;
    let mut dec = HostToMcuDecoder::new();
    let mut stream = vec![0u8];
    stream.extend_from_slice(&frame);
    let got: Vec<HostToMcu> = dec.feed(&stream).collect();
    let want = body_of(&sent)?;
    for msg in &got {
        outcome.accepted += 1;
        if body_of(msg)? != want || frame != original {
            return Err(Violation::new(format!(
                "false accept of a corrupted frame: sent {sent:?} as {original:02x?}, changed to \
                 {frame:02x?}, decoded {msg:?}"
            )));
        }
    }
    if got.is_empty() {
        outcome.refused += 1;
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn frame_body_is_the_protocol_framing() {
        let msg = HostToMcu::Hello {
            protocol_version: 3,
            session_id: 77,
        };
        assert_eq!(frame_body(&body_of(&msg).unwrap()), frame_of(&msg).unwrap());
    }

    #[test]
    fn a_flipped_byte_is_refused() {
        // mode 2, a 0-byte message (Heartbeat), one flip at byte 1 with mask 0x01.
        let outcome = check_frames(&[2, 0, 0, 1, 1]).unwrap();
        assert_eq!((outcome.corrupted, outcome.refused), (1, 1));
    }
}
