//! # vpf-protocol
//!
//! Messages exchanged between the vpf host (camera, estimator) and the motor-controller MCU
//! (the controller of method.md §4), and their framing on a byte stream.
//!
//! * [`messages`]: the serde message types, versioned by [`PROTOCOL_VERSION`].
//! * [`frame`]: encoding one message into one frame: postcard, CRC-32 appended, COBS, `0x00` delimiter.
//!* [`digest`]: a digest of a configuration, to resume a session.
//! * [`plant_port`]: the plant port of a hardware-in-the-loop rig (wheel commands out, encoder counts in).
//! * [`measurement_wire`]: a `Measurement` frame read straight into a caller's slot (the MCU's
//!   fast path).
//! * [`decoder`]: a streaming decoder that takes arbitrary chunks, yields whole valid messages and
//!   drops and counts bad frames.
//!
//! Largest frames, delimiter included: [`HOST_TO_MCU_MAX_FRAME`] = 114 bytes (a `Configure`),
//! [`MCU_TO_HOST_MAX_FRAME`] = 72 bytes (a `Telemetry`); checked at compile time to fit 256.
//!
//! `no_std`, allocation-free, never panics on any input.
#![no_std]
#![deny(missing_docs)]

pub mod crc32;
pub mod decoder;
pub mod digest;
pub mod frame;
pub mod measurement_wire;
pub mod messages;
pub mod plant_port;

pub use decoder::{DecodeStats, Decoder, HostToMcuDecoder, McuToHostDecoder};
pub use digest::params_digest;
pub use frame::{
    decode, encode, max_frame_len, FrameError, HOST_TO_MCU_MAX_FRAME, MCU_TO_HOST_MAX_FRAME,
};
pub use messages::*;
