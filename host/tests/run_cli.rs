//! The `vpf run` command as a process: its usage errors (exit status 2, one line naming the
//! port or the field), and Ctrl-C (SIGINT) during a route over a pseudo-terminal, which must
//! end in standstill telemetry and a clean exit.

use serialport::{SerialPort, TTYPort};
use std::path::Path;
use std::process::{Command, Output, Stdio};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use vpf_firmware::Node;
use vpf_host::link::{ByteLink, SerialLink};
use vpf_protocol::ControllerState;

fn vpf(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_vpf"))
        .args(args)
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

fn assert_usage_error(out: &Output, names: &str) {
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{stderr}");
    assert_eq!(stderr.trim_end().lines().count(), 1, "{stderr}");
    assert!(stderr.contains(names), "{stderr}");
}

#[test]
fn bad_ports_scenarios_and_arguments_exit_with_status_2() {
    let port = "/dev/no-such-port-vpf";
    assert_usage_error(
        &vpf(&["run", "--port", port, "--scenario", "paper-6.2-rt"]),
        port,
    );
    assert_usage_error(
        &vpf(&["run", "--port", port, "--scenario", "no-such-scenario"]),
        "no-such-scenario",
    );
    // A scenario file with a value out of range, and one missing a field.
    let live_short = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/live-short.toml");
    let text = std::fs::read_to_string(live_short).unwrap();
    let bad = std::env::temp_dir().join(format!("vpf-run-bad-{}.toml", std::process::id()));
    std::fs::write(
        &bad,
        text.replace("min_spacing_m = 0.7", "min_spacing_m = -1.0"),
    )
    .unwrap();
    let out = vpf(&["run", "--port", port, "--scenario", bad.to_str().unwrap()]);
    assert_usage_error(&out, "keys.min_spacing_m");
    std::fs::write(&bad, text.replace("max_spacing_m = 0.8", "")).unwrap();
    let out = vpf(&["run", "--port", port, "--scenario", bad.to_str().unwrap()]);
    assert_usage_error(&out, "max_spacing_m");
    std::fs::remove_file(&bad).ok();
    assert_usage_error(
        &vpf(&[
            "run",
            "--port",
            port,
            "--scenario",
            "paper-6.2-rt",
            "--baud",
            "0",
        ]),
        "--baud",
    );
    assert_usage_error(
        &vpf(&[
            "run",
            "--port",
            port,
            "--scenario",
            "paper-6.2-rt",
            "--keys",
            "1",
        ]),
        "--keys",
    );
    // clap's own usage errors (a missing or malformed argument) exit with 2 as well.
    assert_eq!(
        vpf(&["run", "--scenario", "paper-6.2-rt"]).status.code(),
        Some(2)
    );
    assert_eq!(
        vpf(&["run", "--port", port, "--scenario", "x", "--baud", "fast"])
            .status
            .code(),
        Some(2)
    );
}

/// The firmware node on the master end of a pty, ticking at 100 Hz on the wall clock until
/// `done`; returns its final state and last wheel command.
fn controller(master: TTYPort, done: Arc<AtomicBool>) -> (ControllerState, (f32, f32)) {
    let mut port = SerialLink::from_port(Box::new(master), "pty master").unwrap();
    let mut node = Node::new();
    let start = Instant::now();
    let (mut rx, mut tx) = ([0u8; 256], [0u8; 512]);
    let mut next_tick_us = 0;
    let mut wheels = (0.0, 0.0);
    while !done.load(Ordering::Relaxed) {
        let Ok(n) = port.read(&mut rx) else { break };
        let now = start.elapsed().as_micros() as u64;
        node.receive(&rx[..n], now);
        if next_tick_us <= now {
            let cmd = node.tick(now);
            wheels = (cmd.left_radps, cmd.right_radps);
            next_tick_us += 10_000;
            let n = node.poll_tx(&mut tx);
            if port.write(&tx[..n]).is_err() {
                break;
            }
        }
    }
    (node.controller().state(), wheels)
}

#[test]
fn ctrl_c_stops_the_robot_and_the_last_telemetry_is_a_standstill() {
    let (master, slave) = TTYPort::pair().unwrap();
    let path = slave.name().unwrap();
    let done = Arc::new(AtomicBool::new(false));
    let flag = done.clone();
    let node = std::thread::spawn(move || controller(master, flag));
    let out_dir = std::env::temp_dir().join(format!("vpf-run-sigint-{}", std::process::id()));
    let scenario = Path::new(env!("CARGO_MANIFEST_DIR")).join("../tests/data/live-short.toml");
    let child = Command::new(env!("CARGO_BIN_EXE_vpf"))
        .args(["run", "--port", &path, "--scenario"])
        .arg(&scenario)
        .arg("--out")
        .arg(&out_dir)
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Wait until the robot is under way (telemetry in Running), then Ctrl-C.
    let telemetry = out_dir.join("telemetry.csv");
    let started = Instant::now();
    let running = || {
        std::fs::read_to_string(&telemetry)
            .map(|t| t.lines().filter(|l| l.contains(",running,")).count() >= 10)
            .unwrap_or(false)
    };
    while !running() && started.elapsed() < Duration::from_secs(20) {
        std::thread::sleep(Duration::from_millis(50));
    }
    assert!(running(), "no Running telemetry within 20 s");
    let kill = Command::new("sh")
        .args(["-c", &format!("kill -INT {}", child.id())])
        .status()
        .unwrap();
    assert!(kill.success());
    let out = child.wait_with_output().unwrap();
    done.store(true, Ordering::Relaxed);
    drop(slave);
    let (state, wheels) = node.join().unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stderr}");
    assert!(stderr.contains("stopped on request"), "{stderr}");
    assert_eq!(state, ControllerState::Stopped);
    assert_eq!(wheels, (0.0, 0.0));
    let text = std::fs::read_to_string(&telemetry).unwrap();
    let last: Vec<&str> = text.lines().last().unwrap().split(',').collect();
    assert_eq!(last[2], "stopped", "{last:?}");
    assert_eq!((last[11], last[12]), ("0.0000", "0.0000"), "{last:?}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out_dir.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(summary["end"], "stopped_on_request");
    assert!(out_dir.join("trajectory.csv").exists());
    std::fs::remove_dir_all(&out_dir).ok();
}
