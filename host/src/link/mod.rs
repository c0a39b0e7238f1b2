//! Byte links between the host and the MCU.
