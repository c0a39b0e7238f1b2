//! # vpf-firmware
//!
//! The on-line part of Algorithm 1 (method.md §4) as pure, hardware-free `no_std` logic: no allocation,
//! no panics, all `f32` (libm), driven by an explicit clock in microseconds so host tests and the
//! simulator run exactly what a board runs.
//!
//! * [`law`]: the formulas (11)-(18) and the extensions' weights.
//! * [`smooth`]: smooth weights and transitions (guard, RT fade-out, v blending).
//! * [`config`]: validation of `Configure`.
//! * [`plausibility`]: the plausible range of every value the host sends.
//! * [`plan`]: the streamed plan window.
//! * [`feedforward`]: the taught, distance-indexed feedforward of FF+RT.
//! * [`controller`]: the controller (its module doc maps Algorithm 1 to the code).
//! * `segment`: run-time state of the segment being followed (reference, held measurement, RT).
//! * [`status`]: what the controller reports (wheel command, status, measurement use).
//! * [`switching`]: the switching rule and the image-error rise count.
//! * [`failsafe`]: the link and measurement timeouts.
//! * `gain_memo`: the measurement filter's gain remembered by measurement interval.
//! * `omega_bar`: the feedforward omega_bar of FF+RT on every tick.
//! * [`float`]: f32 min/max and u64 <-> f32 conversions without library calls.
//! * [`trig`]: f32-only sine and cosine for (13), with a stated error bound.
//! * [`drive`]: differential-drive kinematics and wheel limits.
//! * [`motor`], [`encoder`], [`speed_loop`]: the wheel hardware side (embedded-hal).
//! * [`odometry`]: encoder counts to wheel travel and body speeds (the controller's odometry).
//! * [`node`]: the protocol-facing layer a board (or the simulator) runs.
//! * [`boot`]: the boot id a board keeps across resets.
#![no_std]
#![deny(missing_docs)]
// No indexing that could panic: `get()` everywhere.
#![deny(clippy::indexing_slicing)]

pub mod boot;
pub mod config;
pub mod controller;
pub mod drive;
pub mod encoder;
pub mod failsafe;
pub mod feedforward;
pub mod float;
mod gain_memo;
pub mod law;
pub mod motor;
pub mod node;
pub mod odometry;
mod omega_bar;
pub mod plan;
pub mod plausibility;
mod segment;
pub mod smooth;
pub mod speed_loop;
pub mod status;
pub mod switching;
pub mod trig;

pub use controller::{Controller, MeasurementUse, Status, WheelCommand};
pub use node::Node;
pub use plan::PLAN_CAPACITY;
pub use switching::SwitchCause;
