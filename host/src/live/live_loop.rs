//! [`LiveLoop`]: one live run, stepped on the wall clock.
//!
//! Each [`LiveLoop::step`] moves the plant to now with the wheel command of the latest telemetry,
//! lets the [`HostSession`] read and answer what arrived (one read timeout of the port, about
//! 1 ms, paces the loop), records a new telemetry frame, then takes a camera frame when one is due
//! and sends the measurements whose processing latency has passed.

use super::telemetry_csv::TelemetryCsv;
use super::LiveError;
use crate::link::ByteLink;
use crate::session::{HostSession, Phase, RETRY_US};
use crate::sim::mcu::{ControllerProbe, McuTick};
use crate::sim::measure::measure;
use crate::sim::metrics::TickRecord;
use crate::sim::plant::Plant;
use crate::sim::reach::reached;
use crate::sim::recorder::{Recorder, SwitchEvent};
use crate::sim::render::render;
use crate::sim::run::{RunSetup, World};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::collections::VecDeque;
use std::io::Write;
use std::time::Instant;
use vpf_protocol::{ControllerState, Measurement, Telemetry};

/// How long a stop waits for the standstill telemetry [us].
pub const STOP_WAIT_US: u64 = 3_000_000;

/// How long the session set-up (Hello to Start) may take by default [us].
pub const HANDSHAKE_TIMEOUT_US: u64 = 10_000_000;

/// Wheel speed below which a wheel counts as standing still [rad/s].
pub const STANDSTILL_RADPS: f32 = 1e-3;

/// How a live run ended.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum LiveEnd {
    /// The controller reported Finished.
    Finished,
    /// A stop was requested (Ctrl-C); the telemetry then showed a standstill.
    StoppedOnRequest,
    /// The controller stopped by itself after having run (a failsafe or a fault).
    StoppedByController,
    /// The scenario's time limit passed.
    TimeUp,
}

/// What the loop shows while it runs.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LiveProgress {
    /// Time since the loop opened the session [s].
    pub t_s: f64,
    /// Controller state of the latest telemetry (None before any).
    pub state: Option<ControllerState>,
    /// Key image the controller heads for.
    pub target_index: u16,
    /// The route's last key image (key images 0..=last).
    pub last_key: u16,
    /// v of the wheel commands [m/s].
    pub v_mps: f32,
    /// omega of the wheel commands [rad/s].
    pub omega_radps: f32,
    /// Inliers of the latest measurement sent.
    pub inliers: u16,
    /// Active fault bits of the latest telemetry.
    pub faults: u16,
}

/// The summary of a live run (`summary.json`).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct LiveSummary {
    /// Scenario name.
    pub scenario: String,
    /// How the run ended.
    pub end: LiveEnd,
    /// Key images of the route, key 0 included.
    pub key_images_total: usize,
    /// Key images the simulated robot passed within the reach radius of.
    pub key_images_reached: usize,
    /// Time from the first Running telemetry to the last recorded one [s].
    pub duration_s: f64,
    /// Mean distance of the simulated robot to the taught path while running [m].
    pub mean_position_error_m: f64,
    /// Largest such distance [m].
    pub max_position_error_m: f64,
    /// Distance of the simulated robot's final pose to the last key image [m].
    pub final_distance_to_last_key_m: f64,
    /// Distance the simulated robot drove [m].
    pub distance_m: f64,
    /// Telemetry frames the host decoded.
    pub telemetry_frames: u64,
    /// Frames the host's decoder dropped (corrupted on the line).
    pub frames_dropped: u32,
    /// Frames the host sent.
    pub frames_sent: u64,
    /// Bytes the host sent.
    pub bytes_sent: u64,
    /// Camera frames measured.
    pub camera_frames: u64,
    /// Fault messages the controller sent, in order.
    pub faults: Vec<String>,
}

/// Everything a live run produced.
#[derive(Clone, Debug)]
pub struct LiveOutput {
    /// The summary.
    pub summary: LiveSummary,
    /// One record per telemetry frame while running (ground truth of the simulated robot).
    pub records: Vec<TickRecord>,
    /// Every switch the telemetry showed.
    pub switches: Vec<SwitchEvent>,
    /// The last telemetry frame.
    pub last_telemetry: Option<Telemetry>,
}

/// The stop in progress: when `Stop` was last sent.
#[derive(Clone, Copy, Debug)]
struct Stopping {
    first_sent_us: u64,
    last_sent_us: u64,
}

/// One live run over the link `L`.
pub struct LiveLoop<'a, L: ByteLink> {
    world: &'a World,
    setup: &'a RunSetup,
    link: L,
    session: HostSession,
    started: Instant,
    plant: Plant,
    plant_t_us: u64,
    wheels_radps: (f64, f64),
    frame_rng: ChaCha8Rng,
    latency_us: u64,
    next_frame_k: u64,
    pending: VecDeque<(u64, Measurement)>,
    recorder: Recorder<'a>,
    log: Option<TelemetryCsv<Box<dyn Write + 'a>>>,
    last_tick: Option<u32>,
    last_target: Option<u16>,
    telemetry_frames: u64,
    inliers: u16,
    stopping: Option<Stopping>,
    handshake_timeout_us: u64,
}

impl<'a, L: ByteLink> LiveLoop<'a, L> {
    /// A run of `setup` in `world` with the controller behind `link`; the session opens now
    /// (Hello). The clock starts here.
    pub fn new(world: &'a World, setup: &'a RunSetup, mut link: L) -> Result<Self, LiveError> {
        let mut session = HostSession::new(setup.params, setup.memory.segments.clone());
        session.open(&mut link, 0).map_err(LiveError::Link)?;
        let sc = &world.scenario;
        Ok(Self {
            world,
            setup,
            link,
            session,
            started: Instant::now(),
            plant: setup.plant(world),
            plant_t_us: 0,
            wheels_radps: (0.0, 0.0),
            frame_rng: setup.frame_rng(),
            latency_us: (sc.rates.processing_latency_ms * 1e3).round() as u64,
            next_frame_k: 1,
            pending: VecDeque::new(),
            recorder: Recorder::new(
                &world.path,
                &setup.memory.keys,
                &setup.memory.segments,
                sc.start.s_m,
            ),
            log: None,
            last_tick: None,
            last_target: None,
            telemetry_frames: 0,
            inliers: 0,
            stopping: None,
            handshake_timeout_us: HANDSHAKE_TIMEOUT_US,
        })
    }

    /// Writes every telemetry frame to `out` as CSV ([`TelemetryCsv`]).
    pub fn log_telemetry(&mut self, out: Box<dyn Write + 'a>) -> Result<(), LiveError> {
        self.log = Some(TelemetryCsv::new(out).map_err(LiveError::Log)?);
        Ok(())
    }

    /// Changes how long the session set-up may take ([`HANDSHAKE_TIMEOUT_US`] by default).
    pub fn set_handshake_timeout_us(&mut self, timeout_us: u64) {
        self.handshake_timeout_us = timeout_us;
    }

    /// Time since the session opened [us].
    pub fn now_us(&self) -> u64 {
        u64::try_from(self.started.elapsed().as_micros()).unwrap_or(u64::MAX)
    }

    /// Asks for a stop: `Stop` goes out on the next step (and again every [`RETRY_US`]) until
    /// the telemetry shows a standstill.
    pub fn request_stop(&mut self) {
        if self.stopping.is_none() {
            self.stopping = Some(Stopping {
                first_sent_us: u64::MAX,
                last_sent_us: 0,
            });
        }
    }

    /// One pass of the loop at the current time; `Some` when the run has ended.
    pub fn step(&mut self) -> Result<Option<LiveEnd>, LiveError> {
        let now_us = self.now_us();
        self.plant_until(now_us);
        self.session
            .poll(&mut self.link, now_us)
            .map_err(LiveError::Link)?;
        let fresh = self.take_telemetry(now_us)?;
        if let Some(stop) = self.stopping {
            return self.stop_step(now_us, stop, fresh);
        }
        match self.session.controller_state() {
            Some(ControllerState::Finished) => return Ok(Some(LiveEnd::Finished)),
            Some(ControllerState::Stopped) if self.recorder.started() => {
                return Ok(Some(LiveEnd::StoppedByController))
            }
            _ => {}
        }
        let phase = self.session.phase();
        if phase != Phase::Started && now_us > self.handshake_timeout_us {
            return Err(LiveError::NoAnswer {
                phase,
                waited_s: now_us as f64 * 1e-6,
            });
        }
        if now_us > self.setup.limit_us {
            return Ok(Some(LiveEnd::TimeUp));
        }
        self.camera_frame(now_us);
        self.send_due_measurements(now_us)?;
        Ok(None)
    }

    /// While stopping: repeat `Stop` until a telemetry frame received after it shows a
    /// standstill, or give up after [`STOP_WAIT_US`].
    fn stop_step(
        &mut self,
        now_us: u64,
        mut stop: Stopping,
        fresh: Option<Telemetry>,
    ) -> Result<Option<LiveEnd>, LiveError> {
        if stop.first_sent_us != u64::MAX {
            if fresh.is_some_and(|t| is_standstill(&t)) {
                return Ok(Some(LiveEnd::StoppedOnRequest));
            }
            let waited_us = now_us.saturating_sub(stop.first_sent_us);
            if waited_us > STOP_WAIT_US {
                return Err(LiveError::NoStandstill {
                    waited_s: waited_us as f64 * 1e-6,
                });
            }
        }
        if stop.first_sent_us == u64::MAX || now_us.saturating_sub(stop.last_sent_us) >= RETRY_US {
            self.session.stop(&mut self.link).map_err(LiveError::Link)?;
            stop.first_sent_us = stop.first_sent_us.min(now_us);
            stop.last_sent_us = now_us;
        }
        self.stopping = Some(stop);
        Ok(None)
    }

    /// Steps until the run ends; a stop is requested as soon as `stop_requested` turns true.
    /// `on_progress` sees the progress after each new telemetry frame.
    pub fn run(
        &mut self,
        stop_requested: &std::sync::atomic::AtomicBool,
        mut on_progress: impl FnMut(&LiveProgress),
    ) -> Result<LiveEnd, LiveError> {
        let mut seen = self.telemetry_frames;
        loop {
            if stop_requested.load(std::sync::atomic::Ordering::Relaxed) {
                self.request_stop();
            }
            if let Some(end) = self.step()? {
                on_progress(&self.progress());
                return Ok(end);
            }
            if self.telemetry_frames != seen {
                seen = self.telemetry_frames;
                on_progress(&self.progress());
            }
        }
    }

    /// The plant moves with the wheel command of the latest telemetry (the real board's wheels
    /// are not in the simulated world: its wheels follow the command).
    fn plant_until(&mut self, t_us: u64) {
        let step_us = self.world.scenario.rates.plant_step_us.max(1);
        while self.plant_t_us < t_us {
            let dt_us = (t_us - self.plant_t_us).min(step_us);
            let (left, right) = self.wheels_radps;
            self.plant
                .step_wheel_speeds(left, right, dt_us as f64 * 1e-6);
            self.plant_t_us += dt_us;
        }
    }

    /// A telemetry frame not seen before: logged, recorded, its wheel command into the plant.
    fn take_telemetry(&mut self, now_us: u64) -> Result<Option<Telemetry>, LiveError> {
        let Some(t) = self.session.telemetry().copied() else {
            return Ok(None);
        };
        if self.last_tick == Some(t.tick) {
            return Ok(None);
        }
        self.last_tick = Some(t.tick);
        self.telemetry_frames += 1;
        if let Some(log) = self.log.as_mut() {
            log.row(now_us as f64 * 1e-6, &t).map_err(LiveError::Log)?;
        }
        self.wheels_radps = (
            f64::from(t.wheel_left_radps),
            f64::from(t.wheel_right_radps),
        );
        // A switch shows as a new target, the end of the route as the last key image's segment
        // stopping; the record names the key image left, as the simulator's does.
        let previous = self.last_target.replace(t.target_index);
        let new_target = previous.is_some_and(|p| p != t.target_index);
        let route_end = usize::from(t.target_index) + 1 == self.setup.memory.keys.len()
            && matches!(
                t.state,
                ControllerState::Stopping | ControllerState::Finished
            )
            && self.recorder.started()
            && !self.route_end_recorded();
        let switched = new_target || route_end;
        let left_index = match previous {
            Some(p) if new_target => p,
            _ => t.target_index,
        };
        let tick = McuTick {
            left_radps: self.wheels_radps.0,
            right_radps: self.wheels_radps.1,
            // Telemetry carries no duties.
            left_duty: 0.0,
            right_duty: 0.0,
            probe: ControllerProbe {
                state: t.state,
                target_index: left_index,
                switched,
                v_law_mps: f64::from(t.v_law_mps),
                omega_law_radps: f64::from(t.omega_law_radps),
                omega_t_radps: f64::from(t.omega_t_radps),
                m_d: f64::from(t.m_d),
                v_mps: f64::from(t.v_mps),
                omega_radps: f64::from(t.omega_radps),
                faults: t.faults,
                // Telemetry does not say why a segment ended.
                switch_cause: None,
                odometry_m: None,
            },
        };
        self.recorder.tick(now_us, self.plant.pose(), &tick);
        Ok(Some(t))
    }

    /// The end of the route was already recorded as a switch from the last key image.
    fn route_end_recorded(&self) -> bool {
        let last = self.setup.memory.keys.len().saturating_sub(1);
        self.recorder
            .switches
            .last()
            .is_some_and(|s| usize::from(s.key_index) == last)
    }

    /// A camera frame from the simulated pose when one is due, measured against the controller's
    /// target and queued for its processing latency. Frames missed while the loop was held up
    /// are skipped, not caught up.
    fn camera_frame(&mut self, now_us: u64) {
        let hz = self.world.scenario.rates.camera_hz;
        let due_us = (self.next_frame_k as f64 * 1e6 / hz).round() as u64;
        if now_us < due_us {
            return;
        }
        self.next_frame_k = (now_us as f64 * hz / 1e6).floor() as u64 + 1;
        let target = self.session.target_index();
        let keys = &self.setup.memory.keys;
        if self.session.phase() != Phase::Started || target < 1 || usize::from(target) >= keys.len()
        {
            return;
        }
        let w = self.world;
        let frame = render(
            &w.camera,
            &w.scene,
            &self.plant.pose(),
            self.setup.camera_height_m,
            self.setup.pixel_sigma_px,
            &mut self.frame_rng,
        );
        let m = measure(&self.setup.estimator, keys, target, &frame);
        self.recorder.frame(&m);
        self.pending.push_back((now_us, m));
    }

    /// Measurements whose latency has passed go out, aged by the time since their frame.
    fn send_due_measurements(&mut self, now_us: u64) -> Result<(), LiveError> {
        while let Some(&(taken_us, mut m)) = self.pending.front() {
            if now_us < taken_us + self.latency_us {
                break;
            }
            self.pending.pop_front();
            m.age_us = u32::try_from(now_us - taken_us).unwrap_or(u32::MAX);
            self.inliers = m.inliers;
            self.session
                .send_measurement(&mut self.link, m)
                .map_err(LiveError::Link)?;
            if m.flags.is_valid() {
                self.recorder.frames.sent_valid();
            }
        }
        Ok(())
    }

    /// What the loop shows now.
    pub fn progress(&self) -> LiveProgress {
        let t = self.session.telemetry();
        LiveProgress {
            t_s: self.now_us() as f64 * 1e-6,
            state: t.map(|t| t.state),
            target_index: self.session.target_index(),
            last_key: u16::try_from(self.setup.memory.keys.len().saturating_sub(1))
                .unwrap_or(u16::MAX),
            v_mps: t.map_or(0.0, |t| t.v_mps),
            omega_radps: t.map_or(0.0, |t| t.omega_radps),
            inliers: self.inliers,
            faults: t.map_or(0, |t| t.faults),
        }
    }

    /// The session (phase, faults, counters).
    pub fn session(&self) -> &HostSession {
        &self.session
    }

    /// The simulated robot.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The run's summary and records; flushes the telemetry log.
    pub fn finish(self, end: LiveEnd) -> Result<LiveOutput, LiveError> {
        if let Some(log) = self.log {
            log.finish().map_err(LiveError::Log)?;
        }
        let records = self.recorder.records;
        let errors: Vec<f64> = records.iter().map(|r| r.position_error_m).collect();
        let mean = if errors.is_empty() {
            f64::NAN
        } else {
            errors.iter().sum::<f64>() / errors.len() as f64
        };
        let sc = &self.world.scenario;
        let reach = &self.recorder.reach;
        let final_pose = self.plant.pose();
        let summary = LiveSummary {
            scenario: sc.name.clone(),
            end,
            key_images_total: self.setup.memory.keys.len(),
            key_images_reached: reached(reach.closest_m(), sc.metrics.reach_radius_m)
                .iter()
                .filter(|r| **r)
                .count(),
            duration_s: records.last().map_or(0.0, |r| r.t_s),
            mean_position_error_m: mean,
            max_position_error_m: errors.iter().copied().fold(f64::NAN, f64::max),
            final_distance_to_last_key_m: reach.distance_to_last_m(&final_pose),
            distance_m: self.plant.distance_m(),
            telemetry_frames: self.telemetry_frames,
            frames_dropped: self.session.frames_dropped(),
            frames_sent: self.session.frames_sent(),
            bytes_sent: self.session.bytes_sent(),
            camera_frames: self.recorder.frames.frames,
            faults: self
                .session
                .faults()
                .iter()
                .map(|f| format!("{:?} at {:.3} s", f.code, f.t_us as f64 * 1e-6))
                .collect(),
        };
        Ok(LiveOutput {
            summary,
            records,
            switches: self.recorder.switches,
            last_telemetry: self.session.telemetry().copied(),
        })
    }
}

/// The telemetry shows the robot standing still: not moving in its state machine, both wheel
/// commands zero.
pub fn is_standstill(t: &Telemetry) -> bool {
    !matches!(
        t.state,
        ControllerState::Running | ControllerState::Stopping
    ) && t.wheel_left_radps.abs() < STANDSTILL_RADPS
        && t.wheel_right_radps.abs() < STANDSTILL_RADPS
}
