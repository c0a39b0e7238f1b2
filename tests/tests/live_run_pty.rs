//! `vpf run`'s loop over a real pseudo-terminal pair: the host end is the live loop on the
//! master side, the controller is the host-built firmware `Node` in a thread on the slave side,
//! reading its port, ticking on the wall clock, writing its frames back and driving a plant of
//! its own with its wheel commands.

use serialport::TTYPort;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use vpf_host::link::SerialLink;
use vpf_host::live::live_loop::is_standstill;
use vpf_host::live::{LiveEnd, LiveLoop};
use vpf_host::sim::run::{prepare, RunOptions, RunSetup, World};
use vpf_host::sim::scenario::Scenario;
use vpf_protocol::ControllerState;
use vpf_tests::pty_controller::{spawn_controller, ControllerEnd, SharedBuf, ONE_AT_A_TIME};

fn short_route() -> (World, RunSetup) {
    let file = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/live-short.toml");
    let (scenario, base) = Scenario::load(&file.display().to_string()).unwrap();
    let world = World::build(&scenario, &base).unwrap();
    let setup = prepare(&world, &RunOptions::default()).unwrap();
    assert!(setup.memory.keys.len() >= 9, "{}", setup.memory.keys.len());
    (world, setup)
}

/// A live run over a pseudo-terminal pair; `stop_at_key` asks for a stop once the controller
/// heads for that key image.
fn live_run(
    stop_at_key: Option<u16>,
) -> (
    vpf_host::live::LiveOutput,
    LiveEnd,
    ControllerEnd,
    RunSetup,
    Duration,
) {
    // One live run at a time: each runs on the wall clock and must not starve the other.
    let _one_at_a_time = ONE_AT_A_TIME.lock().unwrap_or_else(|e| e.into_inner());
    let (world, setup) = short_route();
    let (master, slave) = TTYPort::pair().unwrap();
    let done = Arc::new(AtomicBool::new(false));
    let controller = spawn_controller(slave, world.robot.wheels.wheel_radius_m, done.clone());
    let link = SerialLink::from_port(Box::new(master), "pty master").unwrap();
    let started = Instant::now();
    let mut live = LiveLoop::new(&world, &setup, link).unwrap();
    let log = Arc::new(std::sync::Mutex::new(Vec::new()));
    live.log_telemetry(Box::new(SharedBuf(log.clone())))
        .unwrap();
    let stop = AtomicBool::new(false);
    let end = live
        .run(&stop, |p| {
            if stop_at_key.is_some_and(|k| p.target_index >= k) {
                stop.store(true, Ordering::Relaxed);
            }
        })
        .unwrap();
    let elapsed = started.elapsed();
    // Let the controller run on a little before the host closes its end: what it does after
    // the host's last look counts too.
    std::thread::sleep(Duration::from_millis(300));
    done.store(true, Ordering::Relaxed);
    let out = live.finish(end).unwrap();
    let mcu = controller.join().unwrap();
    let csv = String::from_utf8(log.lock().unwrap().clone()).unwrap();
    assert_eq!(
        csv.lines().count() as u64,
        out.summary.telemetry_frames + 1,
        "one telemetry.csv line per frame"
    );
    (out, end, mcu, setup, elapsed)
}

#[test]
fn a_short_route_completes_over_a_pty_pair() {
    let (out, end, mcu, setup, elapsed) = live_run(None);
    let s = &out.summary;
    eprintln!("live run over a pty: {elapsed:?}, {s:?}, controller {mcu:?}");
    assert_eq!(end, LiveEnd::Finished);
    assert_eq!(mcu.state, ControllerState::Finished);
    assert_eq!(s.key_images_total, setup.memory.keys.len());
    assert_eq!(s.key_images_reached, s.key_images_total, "{s:?}");
    assert!(s.final_distance_to_last_key_m < 0.3, "{s:?}");
    assert!(s.mean_position_error_m < 0.1, "{s:?}");
    assert!(s.faults.is_empty(), "{s:?}");
    assert_eq!(s.frames_dropped, 0);
    // The route's length, driven by both plants: the simulated robot on the host (from the
    // telemetry's wheel commands) and the controller's own (from every tick's command).
    let keys = &setup.memory.keys;
    let route_m = keys[keys.len() - 1].s_m - keys[0].s_m;
    assert!(
        (s.distance_m - route_m).abs() < 0.15 * route_m,
        "{s:?} {route_m}"
    );
    assert!(
        (mcu.distance_m - s.distance_m).abs() < 0.1 * route_m,
        "{mcu:?} {s:?}"
    );
    // The controller's odometry, in its telemetry, is the distance its wheels drove.
    let last = out.last_telemetry.unwrap();
    assert!(
        (f64::from(last.odometry_m) - mcu.distance_m).abs() < 0.05 * route_m,
        "{last:?} {mcu:?}"
    );
    // Wall-clock time: ticks at the controller's rate, telemetry at 10 Hz.
    assert!(mcu.ticks as f64 >= 0.9 * 100.0 * s.duration_s, "{mcu:?}");
    assert!(
        s.telemetry_frames as f64 >= 0.8 * 10.0 * s.duration_s,
        "{s:?}"
    );
    assert!(elapsed < Duration::from_secs(30), "{elapsed:?}");
}

#[test]
fn a_stop_request_ends_in_standstill_telemetry() {
    let (out, end, mcu, setup, _) = live_run(Some(3));
    let s = &out.summary;
    eprintln!("stopped live run: {s:?}, controller {mcu:?}");
    assert_eq!(end, LiveEnd::StoppedOnRequest);
    let last = out.last_telemetry.unwrap();
    assert!(is_standstill(&last), "{last:?}");
    assert_eq!(last.state, ControllerState::Stopped);
    assert_eq!(mcu.state, ControllerState::Stopped);
    assert_eq!(mcu.wheels_radps, (0.0, 0.0));
    // It stopped on the way: past key 2, well before the end.
    let keys = &setup.memory.keys;
    let route_m = keys[keys.len() - 1].s_m - keys[0].s_m;
    assert!(
        s.key_images_reached >= 2 && s.key_images_reached < keys.len(),
        "{s:?}"
    );
    assert!(mcu.distance_m < 0.7 * route_m, "{mcu:?} {route_m}");
}

#[test]
fn a_silent_port_is_reported_after_the_handshake_timeout() {
    let (world, setup) = short_route();
    let (master, _slave) = TTYPort::pair().unwrap();
    let link = SerialLink::from_port(Box::new(master), "pty master").unwrap();
    let mut live = LiveLoop::new(&world, &setup, link).unwrap();
    live.set_handshake_timeout_us(300_000);
    let started = Instant::now();
    let err = live.run(&AtomicBool::new(false), |_| {}).unwrap_err();
    assert!(started.elapsed() < Duration::from_secs(2));
    let text = err.to_string();
    assert!(text.contains("did not start within 0.3 s"), "{text}");
    assert!(text.contains("Greeting"), "{text}");
}
