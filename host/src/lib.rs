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
#![deny(missing_docs)]

pub mod camera;
pub mod geometry;
pub mod hil;
pub mod link;
pub mod session;
pub mod sim;
