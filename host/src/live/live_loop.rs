//! [`LiveLoop`]: one live run, stepped on the wall clock.
//!
//! Each [`LiveLoop::step`] moves the plant to now with the wheel command of the latest telemetry,
//! lets the [`HostSession`] read and answer what arrived (one read timeout of the port, about
//! 1 ms, paces the loop), records a new telemetry frame, then takes a camera frame when one is due
//! and sends the measurements whose processing latency has passed.

pub use super::controller_link::{
    is_standstill, HANDSHAKE_TIMEOUT_US, STANDSTILL_RADPS, STOP_WAIT_US,
};
use super::controller_link::{ControllerLink, LiveRun};
use super::LiveError;
use crate::link::ByteLink;
use crate::sim::mcu::{ControllerProbe, McuTick};
use crate::sim::measure::measure;
use crate::sim::metrics::TickRecord;
use crate::sim::pixels::PixelCamera;
use crate::sim::plant::Plant;
use crate::sim::reach::reached;
use crate::sim::recorder::{Recorder, SwitchEvent};
use crate::sim::render::render;
use crate::sim::run::{RunSetup, World};
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::io::Write;
use vpf_protocol::{ControllerState, Telemetry};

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
    /// The image sequence ended (a run from images): `Stop` was sent and the telemetry then
    /// showed a standstill.
    ImagesEnded,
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

/// One live run over the link `L`.
pub struct LiveLoop<'a, L: ByteLink> {
    world: &'a World,
    setup: &'a RunSetup,
    ctl: ControllerLink<'a, L>,
    plant: Plant,
    plant_t_us: u64,
    wheels_radps: (f64, f64),
    frame_rng: ChaCha8Rng,
    next_frame_k: u64,
    recorder: Recorder<'a>,
    last_target: Option<u16>,
    /// The rendered camera and the replay front end (pixels mode).
    pixel_camera: Option<PixelCamera<'a>>,
}

impl<'a, L: ByteLink> LiveLoop<'a, L> {
    /// A run of `setup` in `world` with the controller behind `link`; the session opens now
    /// (Hello). The clock starts here.
    pub fn new(world: &'a World, setup: &'a RunSetup, link: L) -> Result<Self, LiveError> {
        let sc = &world.scenario;
        let latency_us = (sc.rates.processing_latency_ms * 1e3).round() as u64;
        let ctl = ControllerLink::open(
            setup.params,
            setup.session_segments(),
            link,
            latency_us,
            setup.limit_us,
        )?;
        Ok(Self {
            world,
            setup,
            ctl,
            plant: setup.plant(world),
            plant_t_us: 0,
            wheels_radps: (0.0, 0.0),
            frame_rng: setup.frame_rng(),
            next_frame_k: 1,
            recorder: Recorder::new(
                &world.path,
                &setup.memory.keys,
                &setup.memory.segments,
                sc.start.s_m,
            ),
            last_target: None,
            pixel_camera: PixelCamera::of_run(world, setup),
        })
    }

    /// Writes every telemetry frame to `out` as CSV.
    pub fn log_telemetry(&mut self, out: Box<dyn Write + 'a>) -> Result<(), LiveError> {
        self.ctl.log_telemetry(out)
    }

    /// Changes how long the session set-up may take ([`HANDSHAKE_TIMEOUT_US`] by default).
    pub fn set_handshake_timeout_us(&mut self, timeout_us: u64) {
        self.ctl.set_handshake_timeout_us(timeout_us);
    }

    /// Time since the session opened [us].
    pub fn now_us(&self) -> u64 {
        self.ctl.now_us()
    }

    /// Asks for a stop: `Stop` goes out until the telemetry shows a standstill.
    pub fn request_stop(&mut self) {
        self.ctl.request_stop();
    }

    /// One pass of the loop at the current time; `Some` when the run has ended.
    pub fn step(&mut self) -> Result<Option<LiveEnd>, LiveError> {
        let now_us = self.ctl.now_us();
        self.plant_until(now_us);
        let fresh = self.ctl.poll(now_us)?;
        if let Some(t) = fresh {
            self.take_telemetry(now_us, &t);
        }
        if let Some(end) = self.ctl.end(now_us, fresh)? {
            return Ok(Some(end));
        }
        self.camera_frame(now_us);
        let valid = self.ctl.send_due(now_us)?;
        for _ in 0..valid {
            self.recorder.frames.sent_valid();
        }
        Ok(None)
    }

    /// Steps until the run ends; a stop is requested as soon as `stop_requested` turns true.
    /// `on_progress` sees the progress after each new telemetry frame.
    pub fn run(
        &mut self,
        stop_requested: &std::sync::atomic::AtomicBool,
        on_progress: impl FnMut(&super::LiveProgress),
    ) -> Result<LiveEnd, LiveError> {
        super::controller_link::run_until_end(self, stop_requested, on_progress)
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

    /// A telemetry frame not seen before: recorded, its wheel command into the plant.
    fn take_telemetry(&mut self, now_us: u64, t: &Telemetry) {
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
            left_duty: f64::from(t.left_duty),
            right_duty: f64::from(t.right_duty),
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
                odometry_m: Some(f64::from(t.odometry_m)),
            },
        };
        self.recorder.tick(now_us, self.plant.pose(), &tick);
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
        let keys = &self.setup.memory.keys;
        let Some(target) = self.ctl.measuring_target(keys.len()) else {
            return;
        };
        let pose = self.plant.pose();
        let (m, next) = match self.pixel_camera.as_mut() {
            Some(camera) => {
                let f = camera.frame(&pose, target);
                (f.replay.measurement, f.replay.next)
            }
            None => {
                let w = self.world;
                let frame = render(
                    &w.camera,
                    &w.scene,
                    &pose,
                    self.setup.camera_height_m,
                    self.setup.pixel_sigma_px,
                    &mut self.frame_rng,
                );
                (measure(&self.setup.estimator, keys, target, &frame), None)
            }
        };
        self.recorder.frame(&m);
        self.ctl.queue(now_us, m);
        if let Some(n) = next {
            self.recorder.frame(&n);
            self.ctl.queue(now_us, n);
        }
    }

    /// What the loop shows now.
    pub fn progress(&self) -> super::LiveProgress {
        self.ctl.progress(self.setup.memory.keys.len())
    }

    /// The session (phase, faults, counters).
    pub fn session(&self) -> &crate::session::HostSession {
        self.ctl.session()
    }

    /// The simulated robot.
    pub fn plant(&self) -> &Plant {
        &self.plant
    }

    /// The run's summary and records; flushes the telemetry log.
    pub fn finish(mut self, end: LiveEnd) -> Result<LiveOutput, LiveError> {
        self.ctl.finish_log()?;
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
            telemetry_frames: self.ctl.telemetry_frames(),
            frames_dropped: self.ctl.session().frames_dropped(),
            frames_sent: self.ctl.session().frames_sent(),
            bytes_sent: self.ctl.session().bytes_sent(),
            camera_frames: self.recorder.frames.frames,
            faults: self.ctl.faults_text(),
        };
        Ok(LiveOutput {
            summary,
            records,
            switches: self.recorder.switches,
            last_telemetry: self.ctl.session().telemetry().copied(),
        })
    }
}

impl<L: ByteLink> LiveRun for LiveLoop<'_, L> {
    fn step(&mut self) -> Result<Option<LiveEnd>, LiveError> {
        LiveLoop::step(self)
    }
    fn request_stop(&mut self) {
        LiveLoop::request_stop(self);
    }
    fn progress(&self) -> super::LiveProgress {
        LiveLoop::progress(self)
    }
    fn telemetry_frames(&self) -> u64 {
        self.ctl.telemetry_frames()
    }
}
