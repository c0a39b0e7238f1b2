//! # vpf-protocol
//!
//! Messages exchanged between the vpf host (camera, estimator) and the motor-controller MCU
//! (the controller of SPEC section 4), and their framing on a byte stream.
//!
//! * [`messages`]: the serde message types, versioned by [`PROTOCOL_VERSION`].
//! * [`frame`]: encoding one message into one frame: postcard, CRC-32 appended, COBS, `0x00` delimiter.
//! * [`decoder`]: a streaming decoder that takes arbitrary chunks, yields whole valid messages and
//!   drops and counts bad frames.
//!
//! `no_std`, allocation-free, never panics on any input.
#![no_std]
#![deny(missing_docs)]

pub mod messages;
pub use messages::*;
