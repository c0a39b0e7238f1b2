//! Errors of the hardware-in-the-loop rig.

use std::fmt;
use std::path::PathBuf;

/// What went wrong starting or running the emulated board.
#[derive(Debug)]
pub enum HilError {
    /// `qemu-system-arm` is not on the PATH (nor where `VPF_QEMU` points).
    QemuNotFound(String),
    /// The firmware image does not exist.
    FirmwareNotFound(PathBuf),
    /// QEMU could not be started.
    Spawn(std::io::Error),
    /// QEMU's socket for a UART did not accept the connection in time.
    Connect {
        /// The UART's socket.
        path: PathBuf,
        /// Why (QEMU's error output when it exited).
        reason: String,
    },
    /// Reading or writing a UART socket failed, or the board did not answer in time.
    Io {
        /// What the rig was doing.
        doing: &'static str,
        /// The underlying error.
        source: std::io::Error,
    },
    /// The board sent something the plant port does not allow at this point.
    Protocol(String),
    /// The board turned its motors off and exited (a fault path).
    BoardExited {
        /// The fault path it reported, if any.
        fault: Option<vpf_protocol::plant_port::FaultPath>,
        /// QEMU's exit status (the semihosting exit code).
        status: Option<i32>,
    },
    /// The run on the board stopped early (the first error the rig met).
    Failed(String),
    /// The firmware image is not a readable 32-bit little-endian ELF.
    Elf {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        problem: String,
    },
    /// The simulated world failed (scenario, set-up, loop).
    Sim(crate::sim::SimError),
}

impl fmt::Display for HilError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::QemuNotFound(name) => write!(
                f,
                "{name} not found: install QEMU's ARM system emulator (Debian: apt-get install qemu-system-arm) or set VPF_QEMU"
            ),
            Self::FirmwareNotFound(p) => write!(
                f,
                "firmware image {} not found: build it with `cargo board` or pass --firmware",
                p.display()
            ),
            Self::Spawn(e) => write!(f, "starting qemu-system-arm: {e}"),
            Self::Connect { path, reason } => {
                write!(f, "connecting to QEMU's UART socket {}: {reason}", path.display())
            }
            Self::Io { doing, source } => write!(f, "{doing}: {source}"),
            Self::Protocol(what) => write!(f, "plant port: {what}"),
            Self::BoardExited { fault, status } => write!(
                f,
                "the board turned its motors off ({}) and exited with status {}",
                fault.map_or("no fault reported".into(), |x| format!("{x:?}")),
                status.map_or("unknown".into(), |s| s.to_string())
            ),
            Self::Failed(e) => write!(f, "the run on the emulated board failed: {e}"),
            Self::Elf { path, problem } => write!(f, "firmware image {}: {problem}", path.display()),
            Self::Sim(e) => write!(f, "{e}"),
        }
    }
}

impl std::error::Error for HilError {}

impl From<crate::sim::SimError> for HilError {
    fn from(e: crate::sim::SimError) -> Self {
        Self::Sim(e)
    }
}
