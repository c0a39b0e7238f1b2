//! The controller of the live-run tests: the host-built firmware `Node` in a thread on the slave
//! side of a pseudo-terminal pair, reading its port, ticking on the wall clock, writing its frames
//! back and driving a plant of its own with its wheel commands.

use serialport::TTYPort;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::thread::JoinHandle;
use std::time::Instant;
use vpf_firmware::Node;
use vpf_host::link::{ByteLink, SerialLink};
use vpf_protocol::ControllerState;

/// One live run at a time: each runs on the wall clock and must not starve another.
pub static ONE_AT_A_TIME: std::sync::Mutex<()> = std::sync::Mutex::new(());

/// What the controller's side saw by the end.
#[derive(Debug)]
pub struct ControllerEnd {
    /// The controller's state at the end.
    pub state: ControllerState,
    /// Distance its own plant drove with the wheel commands [m].
    pub distance_m: f64,
    /// The last wheel commands [rad/s].
    pub wheels_radps: (f32, f32),
    /// Ticks run.
    pub ticks: u64,
}

/// The firmware node behind the slave end, on the wall clock, until `done`.
pub fn spawn_controller(
    slave: TTYPort,
    wheel_radius_m: f64,
    done: Arc<AtomicBool>,
) -> JoinHandle<ControllerEnd> {
    std::thread::spawn(move || {
        let mut port = SerialLink::from_port(Box::new(slave), "pty slave").unwrap();
        let mut node = Node::new();
        let start = Instant::now();
        let now_us = || start.elapsed().as_micros() as u64;
        let (mut rx, mut tx) = ([0u8; 256], [0u8; 512]);
        let (mut next_tick_us, mut last_tick_us) = (0u64, 0u64);
        let mut wheels = (0.0f32, 0.0f32);
        let (mut distance_m, mut ticks) = (0.0f64, 0u64);
        while !done.load(Ordering::Relaxed) {
            // One read waits at most the port's 1 ms timeout; an error is the host closing
            // its end.
            let Ok(n) = port.read(&mut rx) else { break };
            node.receive(&rx[..n], now_us());
            // A tick when one is due, at the time it runs: the node's clock never goes back.
            let now = now_us();
            if next_tick_us <= now {
                let period_us = 1_000_000 / u64::from(node.controller().params().tick_hz.max(1));
                // The wheels held the last command since the last tick.
                let held_s = now.saturating_sub(last_tick_us) as f64 * 1e-6;
                distance_m += wheel_radius_m * 0.5 * f64::from(wheels.0 + wheels.1).abs() * held_s;
                let cmd = node.tick(now);
                wheels = (cmd.left_radps, cmd.right_radps);
                ticks += 1;
                last_tick_us = now;
                next_tick_us += period_us;
                let n = node.poll_tx(&mut tx);
                if port.write(&tx[..n]).is_err() {
                    break;
                }
            }
        }
        ControllerEnd {
            state: node.controller().state(),
            distance_m,
            wheels_radps: wheels,
            ticks,
        }
    })
}

/// A `Write` into a shared buffer (the test reads the telemetry log back).
pub struct SharedBuf(pub Arc<std::sync::Mutex<Vec<u8>>>);

impl std::io::Write for SharedBuf {
    fn write(&mut self, buf: &[u8]) -> std::io::Result<usize> {
        self.0.lock().unwrap().extend_from_slice(buf);
        Ok(buf.len())
    }
    fn flush(&mut self) -> std::io::Result<()> {
        Ok(())
    }
}
