//! Checks of bad input shared by the fuzz targets (`fuzz/`) and the property tests
//! (`tests/tests/bad_input_props.rs`): each takes any bytes or text, runs one part of vpf on it
//! and returns what it exercised, or the [`Violation`] of the invariant it found. A panic of the
//! code under test is left to propagate (the fuzzer and the test harness both report it).
//!
//! * [`frames`]: the frame decoder (one-shot and streaming, both directions): no false accept.
//! * [`node_input`]: the firmware node on bytes, messages and ticks: bounded, finite output.
//! * [`scenario_input`]: the scenario loader: one-line errors naming the file and the field.

pub mod bytes;
pub mod frames;
pub mod node_input;
pub mod scenario_input;

/// A broken invariant, described.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Violation(pub String);

impl Violation {
    /// A violation described by `what`.
    pub fn new(what: impl Into<String>) -> Self {
        Self(what.into())
    }
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Violation {}
