//! The live program's loop: the simulated world (camera, estimator, plant) against a real
//! controller behind a byte link (a serial port), in wall-clock time.
//!
//! The host side is the same [`HostSession`] as in the simulator: it greets the controller,
//! configures it, streams the plan window as the controller asks and starts it. The camera renders
//! frames from the simulated robot's pose at its rate; their measurements go to the controller
//! after the processing latency. The controller's wheel commands come back in its telemetry and
//! drive the simulated plant (held between two telemetry frames). A stop request sends `Stop`
//! and waits for telemetry showing the robot at a standstill.
//!
//! * [`controller_link`]: the controller's side of a live run, shared by both loops.
//! * [`live_loop`]: the loop in the simulated world ([`LiveLoop`]) and its result.
//! * [`image_loop`], [`image_setup`]: the loop from a visual memory and an image sequence
//!   ([`ImageLoop`]) and its set-up.
//! * [`telemetry_csv`]: every telemetry frame as a CSV line.
//!
//! [`HostSession`]: crate::session::HostSession

use std::fmt;
use std::io;

pub mod controller_link;
pub mod image_loop;
pub mod image_setup;
pub mod live_loop;
pub mod telemetry_csv;

pub use controller_link::{ControllerLink, LiveRun};
pub use image_loop::{ImageLoop, ImageRunSetup, ImageSummary};
pub use live_loop::{LiveEnd, LiveLoop, LiveOutput, LiveProgress, LiveSummary};
pub use telemetry_csv::TelemetryCsv;

/// What can end a live run early.
#[derive(Debug)]
pub enum LiveError {
    /// The link failed (a read or write on the port).
    Link(io::Error),
    /// The telemetry log could not be written.
    Log(io::Error),
    /// The controller did not complete the session set-up (Hello, Configure, plan, Start) in
    /// time: nothing answers on the port, or at another baud rate.
    NoAnswer {
        /// The session phase reached.
        phase: crate::session::Phase,
        /// How long the loop waited [s].
        waited_s: f64,
    },
    /// After `Stop`, no telemetry showed a standstill within the wait [s].
    NoStandstill {
        /// How long the loop waited [s].
        waited_s: f64,
    },
}

impl fmt::Display for LiveError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Link(e) => write!(f, "link to the controller: {e}"),
            Self::Log(e) => write!(f, "telemetry log: {e}"),
            Self::NoAnswer { phase, waited_s } => write!(
                f,
                "the controller did not start within {waited_s:.1} s (session phase {phase:?}): \
                 is it connected, running the vpf firmware, at this baud rate?"
            ),
            Self::NoStandstill { waited_s } => write!(
                f,
                "Stop sent, but no telemetry showed the robot standing still within {waited_s:.1} s"
            ),
        }
    }
}

impl std::error::Error for LiveError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        match self {
            Self::Link(e) | Self::Log(e) => Some(e),
            Self::NoAnswer { .. } | Self::NoStandstill { .. } => None,
        }
    }
}
