//! A real serial port as a [`ByteLink`] (the `serialport` crate, 8N1, no flow control).
//!
//! Reads wait at most the read timeout (1 ms by default) and return `Ok(0)` when nothing came.
//! Writes hand every byte to the OS (retrying while its buffer is full, up to
//! [`SerialLink::WRITE_DEADLINE`]) without waiting for the bytes to leave the wire.

use std::fmt;
use std::io::{self, Read, Write};
use std::time::{Duration, Instant};

use serialport::SerialPort;

use super::ByteLink;

/// A serial port could not be opened or configured.
#[derive(Debug)]
pub struct SerialLinkError {
    /// The port's path or name.
    pub port: String,
    /// What was being done, e.g. "open at 115200 baud".
    pub action: String,
    /// The cause reported by `serialport`.
    pub source: serialport::Error,
}

impl fmt::Display for SerialLinkError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "serial port {}: cannot {}: {}",
            self.port, self.action, self.source
        )
    }
}

impl std::error::Error for SerialLinkError {
    fn source(&self) -> Option<&(dyn std::error::Error + 'static)> {
        Some(&self.source)
    }
}

/// A serial port to the MCU.
pub struct SerialLink {
    port: Box<dyn SerialPort>,
    name: String,
}

impl SerialLink {
    /// Read timeout set by [`SerialLink::open`] and [`SerialLink::from_port`].
    pub const DEFAULT_READ_TIMEOUT: Duration = Duration::from_millis(1);

    /// How long [`ByteLink::write`] keeps retrying while the OS buffer is full.
    pub const WRITE_DEADLINE: Duration = Duration::from_millis(500);

    /// Opens `path` (e.g. `/dev/ttyACM0`) at `baud`, 8N1, no flow control.
    pub fn open(path: &str, baud: u32) -> Result<Self, SerialLinkError> {
        let port = serialport::new(path, baud)
            .timeout(Self::DEFAULT_READ_TIMEOUT)
            .open()
            .map_err(|source| SerialLinkError {
                port: path.to_owned(),
                action: format!("open at {baud} baud"),
                source,
            })?;
        Ok(Self {
            port,
            name: path.to_owned(),
        })
    }

    /// Wraps an already open port (e.g. one end of `serialport::TTYPort::pair()`), setting the
    /// default read timeout. `name` is used in error messages.
    pub fn from_port(
        mut port: Box<dyn SerialPort>,
        name: impl Into<String>,
    ) -> Result<Self, SerialLinkError> {
        let name = name.into();
        port.set_timeout(Self::DEFAULT_READ_TIMEOUT)
            .map_err(|source| SerialLinkError {
                port: name.clone(),
                action: "set the read timeout".to_owned(),
                source,
            })?;
        Ok(Self { port, name })
    }

    /// The port's path or name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Changes the longest wait of a read that finds nothing (also bounds each write attempt).
    pub fn set_read_timeout(&mut self, timeout: Duration) -> Result<(), SerialLinkError> {
        self.port
            .set_timeout(timeout)
            .map_err(|source| SerialLinkError {
                port: self.name.clone(),
                action: format!("set the read timeout to {timeout:?}"),
                source,
            })
    }

    fn io_error(&self, e: &io::Error, what: &str) -> io::Error {
        io::Error::new(e.kind(), format!("serial port {}: {what}: {e}", self.name))
    }
}

/// Errors that only mean "not now".
fn is_transient(e: &io::Error) -> bool {
    matches!(
        e.kind(),
        io::ErrorKind::TimedOut | io::ErrorKind::WouldBlock | io::ErrorKind::Interrupted
    )
}

impl ByteLink for SerialLink {
    fn write(&mut self, bytes: &[u8]) -> io::Result<()> {
        let start = Instant::now();
        let mut rest = bytes;
        while !rest.is_empty() {
            match self.port.write(rest) {
                Ok(0) => {
                    return Err(self.io_error(&io::ErrorKind::WriteZero.into(), "write"));
                }
                Ok(n) => rest = rest.get(n..).unwrap_or_default(),
                Err(e) if is_transient(&e) && start.elapsed() < Self::WRITE_DEADLINE => {}
                Err(e) => {
                    let what = format!(
                        "write ({} of {} bytes sent)",
                        bytes.len() - rest.len(),
                        bytes.len()
                    );
                    return Err(self.io_error(&e, &what));
                }
            }
        }
        Ok(())
    }

    fn read(&mut self, out: &mut [u8]) -> io::Result<usize> {
        if out.is_empty() {
            return Ok(0);
        }
        match self.port.read(out) {
            Ok(n) => Ok(n),
            Err(e) if is_transient(&e) => Ok(0),
            Err(e) => Err(self.io_error(&e, "read")),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::link::fixtures::telemetry;
    use crate::link::{pump, write_frame};
    use serialport::TTYPort;
    use vpf_protocol::{ControlParams, HostToMcu, HostToMcuDecoder, McuToHost, McuToHostDecoder};

    fn pair() -> (SerialLink, SerialLink) {
        let (master, slave) = TTYPort::pair().unwrap();
        (
            SerialLink::from_port(Box::new(master), "pty master").unwrap(),
            SerialLink::from_port(Box::new(slave), "pty slave").unwrap(),
        )
    }

    /// Pumps `link` until `want` messages arrived or 5 s passed.
    fn collect<T: serde::de::DeserializeOwned + serde::Serialize, const N: usize>(
        link: &mut SerialLink,
        dec: &mut vpf_protocol::Decoder<T, N>,
        want: usize,
    ) -> Vec<T> {
        let mut got = Vec::new();
        let start = Instant::now();
        while got.len() < want && start.elapsed() < Duration::from_secs(5) {
            pump(link, dec, |m| got.push(m)).unwrap();
        }
        got
    }

    #[test]
    fn frames_cross_a_pty_pair_both_ways() {
        let (mut host, mut mcu) = pair();
        // MCU -> host: 200 telemetry frames (~8 KiB), more than a pty buffers at once is fine
        // since the writer retries.
        let sent: Vec<McuToHost> = (0..200).map(telemetry).collect();
        for m in &sent {
            write_frame(&mut mcu, m).unwrap();
        }
        let mut dec = McuToHostDecoder::new();
        let got = collect(&mut host, &mut dec, sent.len());
        assert_eq!(got, sent);
        assert_eq!(dec.dropped(), 0);

        // Host -> MCU: the largest message.
        let cfg = HostToMcu::Configure(ControlParams::default());
        write_frame(&mut host, &cfg).unwrap();
        write_frame(&mut host, &HostToMcu::Start).unwrap();
        let mut dec = HostToMcuDecoder::new();
        let got = collect(&mut mcu, &mut dec, 2);
        assert_eq!(got, vec![cfg, HostToMcu::Start]);
    }

    #[test]
    fn reading_an_idle_port_returns_zero_after_the_short_timeout() {
        let (mut host, _mcu) = pair();
        let mut buf = [0u8; 16];
        let start = Instant::now();
        assert_eq!(host.read(&mut buf).unwrap(), 0);
        assert!(start.elapsed() < Duration::from_millis(200));
        assert_eq!(host.read(&mut []).unwrap(), 0);
    }

    #[test]
    fn open_by_path_works_on_a_pty_and_errors_name_the_port() {
        let (master, slave) = TTYPort::pair().unwrap();
        let path = slave.name().unwrap();
        let mut host = SerialLink::from_port(Box::new(master), "pty master").unwrap();
        let mut mcu = SerialLink::open(&path, 115_200).unwrap();
        assert_eq!(mcu.name(), path);
        drop(slave);
        write_frame(&mut mcu, &telemetry(9)).unwrap();
        let mut dec = McuToHostDecoder::new();
        assert_eq!(collect(&mut host, &mut dec, 1), vec![telemetry(9)]);

        let err = SerialLink::open("/dev/does-not-exist-vpf", 115_200)
            .err()
            .unwrap();
        let text = err.to_string();
        assert!(text.contains("/dev/does-not-exist-vpf"), "{text}");
        assert!(text.contains("115200"), "{text}");
    }
}
