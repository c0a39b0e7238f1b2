//! QEMU's mps2-an386 running the board firmware: the process and its two UART sockets.
//!
//! `qemu-system-arm -M mps2-an386 -icount shift=N,sleep=off` with each UART on a Unix socket
//! chardev (`server=on,wait=on`: QEMU waits for the rig, so no byte is lost), semihosting on so
//! the board's exit code becomes QEMU's.

use std::io::{Read, Write};
use std::os::unix::net::UnixStream;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{Duration, Instant};

use super::error::HilError;

/// `-icount` shift: one instruction = 2^7 ns of virtual time.
pub const DEFAULT_ICOUNT_SHIFT: u8 = 7;
/// The board's SysTick period in virtual time (its 25 MHz processor clock) [ns].
pub const SYSTICK_NS: f64 = 40.0;

/// How to start the emulated board.
#[derive(Clone, Debug, PartialEq)]
pub struct QemuConfig {
    /// The emulator.
    pub qemu: PathBuf,
    /// The firmware ELF.
    pub firmware: PathBuf,
    /// `-icount shift=N`.
    pub icount_shift: u8,
    /// Longest wait for one answer of the board (the host's wall clock).
    pub io_timeout: Duration,
}

impl QemuConfig {
    /// The emulator from `VPF_QEMU` or the PATH, with `firmware`.
    pub fn new(firmware: PathBuf) -> Result<Self, HilError> {
        Ok(Self {
            qemu: find_qemu()?,
            firmware,
            icount_shift: DEFAULT_ICOUNT_SHIFT,
            io_timeout: Duration::from_secs(30),
        })
    }

    /// Instructions of `counts` SysTick counts under this `-icount` shift.
    pub fn instructions(&self, counts: u32) -> u32 {
        let ns_per_instruction = f64::from(1u32 << self.icount_shift.min(20));
        (f64::from(counts) * SYSTICK_NS / ns_per_instruction).round() as u32
    }
}

/// `qemu-system-arm`: `VPF_QEMU` if set, else the first on the PATH.
pub fn find_qemu() -> Result<PathBuf, HilError> {
    if let Some(p) = std::env::var_os("VPF_QEMU") {
        let p = PathBuf::from(p);
        return if p.is_file() {
            Ok(p)
        } else {
            Err(HilError::QemuNotFound(p.display().to_string()))
        };
    }
    let name = "qemu-system-arm";
    std::env::var_os("PATH")
        .iter()
        .flat_map(std::env::split_paths)
        .map(|d| d.join(name))
        .find(|p| p.is_file())
        .ok_or_else(|| HilError::QemuNotFound(name.into()))
}

/// Where `cargo board` puts the firmware image, under the workspace's target directory
/// (`CARGO_TARGET_DIR` when set).
pub fn default_firmware() -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR").map_or_else(
        || {
            Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("..")
                .join("target")
        },
        PathBuf::from,
    );
    target
        .join("thumbv7em-none-eabihf")
        .join("mcu")
        .join("vpf-board-mps2-an386")
}

/// A running emulated board.
pub struct QemuBoard {
    child: Child,
    dir: PathBuf,
    /// UART0: the host link.
    pub host: UnixStream,
    /// UART1: the plant port.
    pub plant: UnixStream,
    status: Option<ExitStatus>,
}

static RUN_COUNTER: AtomicU64 = AtomicU64::new(0);

impl QemuBoard {
    /// Starts QEMU with `config` and connects both UARTs.
    pub fn start(config: &QemuConfig) -> Result<Self, HilError> {
        if !config.firmware.is_file() {
            return Err(HilError::FirmwareNotFound(config.firmware.clone()));
        }
        let n = RUN_COUNTER.fetch_add(1, Ordering::Relaxed);
        let dir = std::env::temp_dir().join(format!("vpf-hil-{}-{n}", std::process::id()));
        std::fs::create_dir_all(&dir).map_err(|source| HilError::Io {
            doing: "creating the socket directory",
            source,
        })?;
        let (s0, s1, log) = (dir.join("uart0"), dir.join("uart1"), dir.join("qemu.log"));
        let log_file = std::fs::File::create(&log).map_err(|source| HilError::Io {
            doing: "creating QEMU's log",
            source,
        })?;
        let chardev =
            |id: &str, p: &Path| format!("socket,id={id},path={},server=on,wait=on", p.display());
        let child = Command::new(&config.qemu)
            .args(["-M", "mps2-an386", "-cpu", "cortex-m4"])
            .args(["-display", "none", "-monitor", "none"])
            .args([
                "-icount",
                &format!("shift={},sleep=off", config.icount_shift),
            ])
            .args(["-semihosting-config", "enable=on,target=native"])
            .args(["-chardev", &chardev("u0", &s0)])
            .args(["-chardev", &chardev("u1", &s1)])
            .args(["-serial", "chardev:u0", "-serial", "chardev:u1"])
            .arg("-kernel")
            .arg(&config.firmware)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(Stdio::from(log_file))
            .spawn()
            .map_err(HilError::Spawn)?;
        let mut board = Self {
            child,
            dir,
            host: UnixStream::pair()
                .map_err(|source| HilError::Io {
                    doing: "socket pair",
                    source,
                })?
                .0,
            plant: UnixStream::pair()
                .map_err(|source| HilError::Io {
                    doing: "socket pair",
                    source,
                })?
                .0,
            status: None,
        };
        board.host = board.connect(&s0, &log)?;
        board.plant = board.connect(&s1, &log)?;
        for s in [&board.host, &board.plant] {
            s.set_read_timeout(Some(config.io_timeout))
                .map_err(|source| HilError::Io {
                    doing: "setting a read timeout",
                    source,
                })?;
        }
        Ok(board)
    }

    fn connect(&mut self, path: &Path, log: &Path) -> Result<UnixStream, HilError> {
        let t0 = Instant::now();
        loop {
            if let Ok(s) = UnixStream::connect(path) {
                return Ok(s);
            }
            if let Ok(Some(status)) = self.child.try_wait() {
                self.status = Some(status);
                let reason = std::fs::read_to_string(log).unwrap_or_default();
                return Err(HilError::Connect {
                    path: path.into(),
                    reason: format!("QEMU exited ({status}): {}", reason.trim()),
                });
            }
            if t0.elapsed() > Duration::from_secs(20) {
                return Err(HilError::Connect {
                    path: path.into(),
                    reason: "no socket after 20 s".into(),
                });
            }
            std::thread::sleep(Duration::from_millis(10));
        }
    }

    /// Writes all of `bytes` to UART0.
    pub fn write_host(&mut self, bytes: &[u8]) -> Result<(), HilError> {
        self.host.write_all(bytes).map_err(|source| HilError::Io {
            doing: "writing to the board's UART0",
            source,
        })
    }

    /// Reads exactly `out.len()` bytes from UART0.
    pub fn read_host(&mut self, out: &mut [u8]) -> Result<(), HilError> {
        self.host.read_exact(out).map_err(|source| HilError::Io {
            doing: "reading the board's UART0",
            source,
        })
    }

    /// Waits up to `timeout` for QEMU to exit; its exit code (None if killed by a signal or
    /// still running).
    pub fn wait_exit(&mut self, timeout: Duration) -> Option<i32> {
        if let Some(s) = self.status {
            return s.code();
        }
        let t0 = Instant::now();
        while t0.elapsed() < timeout {
            if let Ok(Some(s)) = self.child.try_wait() {
                self.status = Some(s);
                return s.code();
            }
            std::thread::sleep(Duration::from_millis(5));
        }
        None
    }
}

impl Drop for QemuBoard {
    fn drop(&mut self) {
        if self.status.is_none() {
            let _ = self.child.kill();
            let _ = self.child.wait();
        }
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}
