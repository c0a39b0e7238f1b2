//! # vpf-host
//!
//! The laptop side of vpf. Data flows one way:
//! images -> features -> [`geometry`] -> measurement -> [`link`] -> controller (firmware) -> wheels.
//!
//! * [`camera`]: the unified (generic) camera model of method.md §2, calibration and mounting.
//! * [`geometry`]: estimators on unit rays: essential matrix, trifocal tensor, RANSAC, measurements.
//! * [`hil`]: hardware in the loop: the firmware on an emulated board (QEMU) behind the closed loop.
//! * [`link`]: byte links to the MCU: an in-memory simulated serial line and a real serial port.
//! * [`session`]: the host side of the protocol session (sim, hardware in the loop, live).
//! * [`sim`]: the closed-loop simulator (scene, path, plant, metrics, plots, scenarios).
//! * [`vision`]: synthetic camera images (textured worlds ray-cast through the camera model).
//! * [`live`]: the simulated world against a real controller on a serial port, in wall-clock time.
#![deny(missing_docs)]
// No unwrap or expect outside tests: data from outside (files, the link, arguments) gives an error.
#![cfg_attr(
    not(test),
    deny(clippy::unwrap_used, clippy::expect_used, clippy::panic)
)]

pub mod camera;
pub mod geometry;
pub mod hil;
pub mod link;
pub mod live;
pub mod memory;

pub mod session;
pub mod sim;
pub mod vision;
