//! # vpf-host
//!
//! The laptop side of vpf: geometry on the unit sphere, the simulator and the `vpf` command.
#![deny(missing_docs)]
