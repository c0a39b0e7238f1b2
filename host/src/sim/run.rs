//! One closed-loop run on a simulated microsecond clock: camera frames at their rate, rendered
//! from the true pose, the host estimator, measurement frames over the [`SimLink`] to the real
//! firmware [`Node`] ticking at its own rate, wheel commands into the plant.
//!
//! Every random choice comes from the run's seed, one ChaCha8 stream per purpose, so a run is
//! reproducible and changing one source (say the pixel noise) leaves the others (the key spacing)
//! unchanged.

use super::error::SimError;
use super::host::{HostSession, Phase};
use super::measure::{measure, EstimatorConfig};
use super::metrics::{summarise, Metrics, RunSummaryInput, TickRecord};
use super::plant::Plant;
use super::pose::{wrap_angle, Pose};
use super::render::render;
use super::scenario::{Scenario, ScenarioName};
use super::teach::{teach, Memory, TeachDrive, STREAM_ODOMETRY};
use crate::geometry::{EstimatorKind, MeasurementOptions};
use crate::link::{Direction, SimLink, SimLinkConfig};
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;
use vpf_firmware::law::speed_mps;
use vpf_firmware::Node;
use vpf_protocol::{ControlParams, ControllerState, Measurement, Segment};

/// Seed streams, one per purpose.
const STREAM_KEYS: u64 = 1;
const STREAM_KEY_NOISE: u64 = 2;
const STREAM_FRAME_NOISE: u64 = 3;
const STREAM_WHEEL_NOISE: u64 = 4;

/// Half width of the closest-point search window around the previous arc length [m].
const CLOSEST_WINDOW_M: f64 = 2.0;
/// Simulated time allowed for the session set-up on top of the route's limit [s].
const SETUP_ALLOWANCE_S: f64 = 5.0;
/// Conditioning below which an estimate is flagged degenerate (only truly singular fits).
const MIN_CONDITIONING: f64 = 1e-9;

pub use super::world::World;

/// Per-run overrides.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RunOptions {
    /// Seed (default: the scenario's).
    pub seed: Option<u64>,
    /// Use only the first keys (a shortened run).
    pub max_keys: Option<usize>,
    /// Pixel noise of current and key images (a sweep level); an explicit key noise stays.
    pub pixel_sigma_px: Option<f64>,
}

/// The controller leaving a key image (a segment switch).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SwitchEvent {
    /// Time since Start [s].
    pub t_s: f64,
    /// The key image the controller was heading for.
    pub key_index: u16,
    /// Arc length of that key image [m].
    pub key_s_m: f64,
    /// Arc length of the robot's closest path point at the switch [m].
    pub robot_s_m: f64,
    /// Distance between the robot and the key image's pose [m].
    pub distance_m: f64,
}

/// Everything a run produced.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// The summary.
    pub metrics: Metrics,
    /// One record per controller tick while running.
    pub records: Vec<TickRecord>,
    /// The key images' poses.
    pub key_poses: Vec<Pose>,
    /// The plan.
    pub segments: Vec<Segment>,
    /// Every switch, in order.
    pub switches: Vec<SwitchEvent>,
}

fn stream(seed: u64, s: u64) -> ChaCha8Rng {
    let mut r = ChaCha8Rng::seed_from_u64(seed);
    r.set_stream(s);
    r
}

/// Nominal duration of the route: each key spacing at the speed (16) of its segment [s].
pub fn nominal_duration_s(params: &ControlParams, memory: &Memory) -> f64 {
    memory
        .segments
        .iter()
        .map(|seg| {
            let i = usize::from(seg.index);
            let spacing = memory.keys[i].s_m - memory.keys[i - 1].s_m;
            let v = f64::from(speed_mps(
                params.v_min_mps,
                params.v_max_mps,
                params.d_min_m,
                params.sigma,
                seg.m_ki,
            ));
            spacing / v.max(1e-3)
        })
        .sum()
}

fn estimator_config(scenario: &Scenario, params: &ControlParams) -> EstimatorConfig {
    let opts = |full: bool| MeasurementOptions {
        estimator: if full {
            EstimatorKind::Full
        } else {
            EstimatorKind::Planar
        },
        ransac: scenario
            .estimator
            .ransac
            .then(|| MeasurementOptions::robust().ransac)
            .flatten(),
    };
    EstimatorConfig {
        kind: params.kind,
        tt: opts(scenario.estimator.full_tensor),
        eg: opts(scenario.estimator.full_essential),
        min_conditioning: MIN_CONDITIONING,
    }
}

fn loop_err(what: &str, e: impl std::fmt::Display) -> SimError {
    SimError::Loop(format!("{what}: {e}"))
}

/// Runs the scenario of `world` once.
pub fn run(world: &World, opts: &RunOptions) -> Result<RunOutput, SimError> {
    let sc = &world.scenario;
    let seed = opts.seed.unwrap_or(sc.seed);
    let params = world.base_params;
    let est = estimator_config(sc, &params);
    let sigma_px = opts.pixel_sigma_px.unwrap_or(sc.noise.pixel_sigma_px);
    let key_sigma_px = sc.noise.key_pixel_sigma_px.unwrap_or(sigma_px);
    let cam_h = sc.camera.height_m.unwrap_or(0.0);

    // Teach: key images and the plan.
    let count = opts
        .max_keys
        .map_or(sc.keys.count, |k| k.min(sc.keys.count));
    let key_s = world.path.key_positions(
        &mut stream(seed, STREAM_KEYS),
        sc.keys.min_spacing_m,
        sc.keys.max_spacing_m,
        count,
    )?;
    let drive = TeachDrive {
        path: &world.path,
        scene: &world.scene,
        camera: &world.camera,
        camera_height_m: cam_h,
        key_s_m: &key_s,
        key_sigma_px,
        odometry: world.odometry,
    };
    let memory = teach(
        &drive,
        &est.tt,
        &est.eg,
        &mut stream(seed, STREAM_KEY_NOISE),
        &mut stream(seed, STREAM_ODOMETRY),
    )?;
    let params = world.control_params(&memory)?;
    let n_keys = memory.keys.len();
    let nominal_s = nominal_duration_s(&params, &memory);
    let limit_s = if sc.time_limit_s > 0.0 {
        sc.time_limit_s
    } else {
        2.0 * nominal_s
    } + SETUP_ALLOWANCE_S;
    let limit_us = (limit_s * 1e6) as u64;

    // The loop's parts.
    let start = world.start;
    let mut plant = Plant::new(
        start,
        world.robot.wheels,
        world.robot.actuators,
        stream(seed, STREAM_WHEEL_NOISE),
    );
    let mut frame_rng = stream(seed, STREAM_FRAME_NOISE);
    let line = world.line;
    let mut link =
        SimLink::new(SimLinkConfig::symmetric(line, seed)).map_err(|e| loop_err("link", e))?;
    let mut node = Node::new();
    let mut host = HostSession::new(params, memory.segments.clone());
    host.open(&mut link.host(), 0)
        .map_err(|e| loop_err("host", e))?;

    let tick_hz = f64::from(sc.rates.controller_hz.max(1));
    let tick_at = |k: u64| (k as f64 * 1e6 / tick_hz).round() as u64;
    let frame_at = |k: u64| (k as f64 * 1e6 / sc.rates.camera_hz).round() as u64;
    let latency_us = (sc.rates.processing_latency_ms * 1e3).round() as u64;
    let step_us = sc.rates.plant_step_us;

    let (mut tick_k, mut frame_k) = (0u64, 0u64);
    let mut t_plant_us = 0u64;
    let mut next_plant_us = step_us;
    let mut cmd = (0.0f64, 0.0f64);
    let mut pending: VecDeque<(u64, Measurement)> = VecDeque::new();
    let mut rx_buf = [0u8; 1024];
    let mut tx_buf = [0u8; 1024];

    let mut records: Vec<TickRecord> = Vec::new();
    let mut start_us: Option<u64> = None;
    let mut s_hint = sc.start.s_m;
    let mut last_image_error = f64::NAN;
    let mut last_m = f64::NAN;
    let (mut frames, mut frames_dropped) = (0u64, 0u64);
    let mut switch_ticks = Vec::new();
    let mut switch_events: Vec<SwitchEvent> = Vec::new();
    let mut finished = false;
    let mut distance_m = 0.0;

    loop {
        let t = tick_at(tick_k)
            .min(frame_at(frame_k))
            .min(next_plant_us)
            .min(pending.front().map_or(u64::MAX, |p| p.0));
        if t > limit_us {
            break;
        }
        // The plant moves with the wheel command held since the last tick.
        while t_plant_us < t {
            let dt_us = (t - t_plant_us).min(step_us);
            plant.step(cmd.0, cmd.1, dt_us as f64 * 1e-6);
            t_plant_us += dt_us;
        }
        if t >= next_plant_us {
            next_plant_us += step_us;
        }
        link.advance(t);

        // MCU: bytes in, then its tick.
        loop {
            let n = link.recv(Direction::HostToMcu, &mut rx_buf);
            if n == 0 {
                break;
            }
            node.receive(&rx_buf[..n], t);
        }
        if t >= tick_at(tick_k) {
            tick_k += 1;
            let before = node.controller().target_index();
            let was_running = node.controller().state() == ControllerState::Running;
            let wc = node.tick(t);
            cmd = (f64::from(wc.left_radps), f64::from(wc.right_radps));
            let n = node.poll_tx(&mut tx_buf);
            link.send(Direction::McuToHost, &tx_buf[..n]);
            let state = node.controller().state();
            if was_running || state == ControllerState::Running {
                let t0 = *start_us.get_or_insert(t);
                let pose = plant.pose();
                let c = world
                    .path
                    .closest(pose.x_m, pose.y_m, s_hint, CLOSEST_WINDOW_M);
                s_hint = c.s_m;
                let st = node.controller().status();
                distance_m = plant.distance_m();
                records.push(TickRecord {
                    t_s: (t - t0) as f64 * 1e-6,
                    pose,
                    s_m: c.s_m,
                    position_error_m: c.distance_m,
                    lateral_error_m: c.lateral_m,
                    angular_error_rad: wrap_angle(pose.phi_rad - c.heading_rad),
                    image_error_px: last_image_error,
                    v_mps: f64::from(wc.v_mps),
                    omega_radps: f64::from(wc.omega_radps),
                    omega_t_radps: f64::from(st.omega_t_radps),
                    m: last_m,
                    m_d: f64::from(st.m_d),
                    target_index: before,
                });
                if wc.switched {
                    switch_ticks.push(records.len() - 1);
                    let key = memory.keys.get(usize::from(before));
                    switch_events.push(SwitchEvent {
                        t_s: (t - t0) as f64 * 1e-6,
                        key_index: before,
                        key_s_m: key.map_or(f64::NAN, |k| k.s_m),
                        robot_s_m: c.s_m,
                        distance_m: key.map_or(f64::NAN, |k| {
                            (pose.x_m - k.pose.x_m).hypot(pose.y_m - k.pose.y_m)
                        }),
                    });
                }
                if state == ControllerState::Finished {
                    finished = true;
                }
            }
        }

        // Host: read the MCU's frames and answer them.
        host.poll(&mut link.host(), t)
            .map_err(|e| loop_err("host", e))?;
        match host.controller_state() {
            Some(ControllerState::Finished) => finished = true,
            Some(ControllerState::Stopped) if start_us.is_some() => break,
            _ => {}
        }
        if finished {
            break;
        }

        // Camera frame: render from the true pose, estimate, queue for sending.
        if t >= frame_at(frame_k) {
            frame_k += 1;
            let target = host.target_index();
            // Past the last key image (the robot is stopping) there is nothing to measure.
            if host.phase() == Phase::Started && target >= 1 && usize::from(target) < n_keys {
                frames += 1;
                let f = render(
                    &world.camera,
                    &world.scene,
                    &plant.pose(),
                    cam_h,
                    sigma_px,
                    &mut frame_rng,
                );
                let mut m = measure(&est, &memory.keys, target, &f);
                m.age_us = u32::try_from(latency_us).unwrap_or(u32::MAX);
                if m.flags.is_valid() {
                    last_image_error = f64::from(m.image_error_px);
                    last_m = f64::from(m.m);
                } else {
                    frames_dropped += 1;
                }
                pending.push_back((t + latency_us, m));
            }
        }
        while pending.front().is_some_and(|p| p.0 <= t) {
            if let Some((_, m)) = pending.pop_front() {
                host.send_measurement(&mut link.host(), m)
                    .map_err(|e| loop_err("host", e))?;
            }
        }
    }

    let lost = link.stats(Direction::HostToMcu).bytes_dropped_queue_full;
    if lost > 0 {
        // A measurement frame cut by a full queue is dropped by the decoder; count it once per frame.
        frames_dropped += u64::from(node.decode_stats().dropped());
    }
    let key_images_reached = (1 + switch_events.len()).min(n_keys);
    let metrics = summarise(
        &records,
        &RunSummaryInput {
            scenario: sc.name.clone(),
            measurement: sc.controller.measurement.name().into(),
            controller: sc.controller.mode.name().into(),
            seed,
            pixel_noise_px: sigma_px,
            finished,
            key_images_total: n_keys,
            key_images_reached,
            switch_distances_m: switch_events.iter().map(|e| e.distance_m).collect(),
            switch_ticks,
            distance_m,
            frames,
            frames_dropped,
            tick_period_s: 1.0 / tick_hz,
            switch_window_s: sc.metrics.switch_window_s,
            settled_from_key: sc.metrics.settled_from_key,
        },
    );
    Ok(RunOutput {
        metrics,
        records,
        key_poses: memory.keys.iter().map(|k| k.pose).collect(),
        segments: memory.segments,
        switches: switch_events,
    })
}
