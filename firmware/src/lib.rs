//! # vpf-firmware
//!
//! The on-line part of Algorithm 1 (SPEC 4) as pure, hardware-free `no_std` logic.
#![no_std]
#![deny(missing_docs)]
