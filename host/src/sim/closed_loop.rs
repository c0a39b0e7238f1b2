//! The closed loop as a value: camera, host session, serial link, MCU and plant, each a named
//! step, advanced together by one event clock (microseconds). An event is the next controller
//! tick, camera frame, plant step or due measurement, whichever comes first; at each event the
//! steps run in the order of [`ClosedLoop::step`].

use super::accounting::{DirectionAccounting, LinkAccounting};
use super::error::SimError;
use super::estimator_figures::true_m;
use super::frame_log::FrameRow;
use super::link_faults::{FaultEvent, OutageTracker};
use super::mcu::{Mcu, McuPort};
use super::measure::measure;
use super::metrics::{summarise, RunSummaryInput};
use super::pixels::PixelCamera;
use super::plant::Plant;
use super::record_stream::{PlotSeries, RecordStream, PLOT_POINTS};
use super::recorder::Recorder;
use super::render::render;
use super::restarts::{
    add_decode_stats, add_resync, RestartEvent, RestartSchedule, SessionAccounting,
};
use super::run::{RunOutput, RunSetup, World};
use super::scenario::ScenarioName;
use crate::link::{Direction, SimLink};
use crate::session::{HostSession, Phase};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;
use std::time::Instant;
use vpf_protocol::{ControllerState, FaultCode, Measurement};

/// A controller standing in `Stopped` for this long ends the run [us]: longer than any stop the
/// session recovers from by itself in the scenarios (a link outage, lost features).
pub const STANDSTILL_END_US: u64 = 30_000_000;

/// Faults under which a stopped controller ends the run at once: only the operator can resume.
const FINAL_FAULTS: u16 = FaultCode::InvalidOutput.bit() | FaultCode::ClockBackwards.bit();

/// When each kind of event is next due.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EventClock {
    tick_hz: f64,
    camera_hz: f64,
    plant_step_us: u64,
    tick_k: u64,
    frame_k: u64,
    next_plant_us: u64,
    limit_us: u64,
}

impl EventClock {
    /// Time of the next controller tick [us].
    pub fn tick_us(&self) -> u64 {
        (self.tick_k as f64 * 1e6 / self.tick_hz).round() as u64
    }

    /// Time of the next camera frame [us].
    pub fn frame_us(&self) -> u64 {
        (self.frame_k as f64 * 1e6 / self.camera_hz).round() as u64
    }

    /// Controller tick period [s].
    pub fn tick_period_s(&self) -> f64 {
        1.0 / self.tick_hz
    }
}

/// The plant and the motor drivers' duties it holds between ticks.
struct PlantStep {
    plant: Plant,
    t_us: u64,
    left_duty: f64,
    right_duty: f64,
    /// The MCU's wheel speed loop runs between ticks (`Mcu::speed_loop_runs`).
    speed_runs: SpeedRuns,
}

/// When the wheel speed loop runs in the current control period: run k of n at
/// tick + round(k period / n), k = 1..n-1 (run 0 is the tick's).
#[derive(Clone, Copy, Debug, Default)]
struct SpeedRuns {
    tick_us: u64,
    period_us: f64,
    next: u16,
    runs: u16,
}

impl SpeedRuns {
    /// The time of the next run in this period, if any [us].
    fn next_us(&self) -> Option<u64> {
        (self.next < self.runs).then(|| {
            self.tick_us
                + (f64::from(self.next) * self.period_us / f64::from(self.runs)).round() as u64
        })
    }
}

/// The camera: frames rendered from the true pose, with their own noise stream.
struct CameraStep {
    rng: ChaCha8Rng,
    latency_us: u64,
}

/// The host: the protocol session and the measurements waiting for their processing latency.
struct HostStep {
    session: HostSession,
    pending: VecDeque<(u64, Measurement)>,
}

/// How a step left the loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Flow {
    /// Go on.
    Continue,
    /// The controller finished its route.
    Finished,
    /// The controller stopped after having run (a failsafe).
    Stopped,
    /// The next event is past the time limit.
    TimeUp,
}

/// One run's closed loop with the MCU `M`.
pub struct ClosedLoop<'a, M: Mcu> {
    world: &'a World,
    setup: &'a RunSetup,
    clock: EventClock,
    camera: CameraStep,
    host: HostStep,
    link: SimLink,
    port: McuPort,
    mcu: M,
    plant: PlantStep,
    recorder: Recorder<'a>,
    outages: OutageTracker,
    restarts: RestartSchedule,
    /// Since when the controller has been standing in `Stopped` [us].
    stopped_since_us: Option<u64>,
    /// The rendered camera and the replay front end (pixels mode).
    pixel_camera: Option<PixelCamera<'a>>,
}

impl<'a, M: Mcu> ClosedLoop<'a, M> {
    /// The loop of `setup` in `world` with `mcu` behind the link; the host opens the session.
    pub fn new(world: &'a World, setup: &'a RunSetup, mcu: M) -> Result<Self, SimError> {
        let sc = &world.scenario;
        let restarts = RestartSchedule::new(
            sc.restarts.host_restarts(&sc.origin)?,
            sc.restarts.mcu_resets(&sc.origin)?,
        );
        let mut link = SimLink::new(setup.link.clone()).map_err(SimError::Link)?;
        let mut session = HostSession::new(setup.params, setup.session_segments());
        session
            .open(&mut link.host(), 0)
            .map_err(SimError::Session)?;
        Ok(Self {
            world,
            setup,
            clock: EventClock {
                tick_hz: f64::from(sc.rates.controller_hz.max(1)),
                camera_hz: sc.rates.camera_hz,
                plant_step_us: sc.rates.plant_step_us,
                tick_k: 0,
                frame_k: 0,
                next_plant_us: sc.rates.plant_step_us,
                limit_us: setup.limit_us,
            },
            camera: CameraStep {
                rng: setup.frame_rng(),
                latency_us: (sc.rates.processing_latency_ms * 1e3).round() as u64,
            },
            host: HostStep {
                session,
                pending: VecDeque::new(),
            },
            link,
            port: McuPort::new(),
            mcu,
            plant: PlantStep {
                plant: setup.plant(world),
                t_us: 0,
                left_duty: 0.0,
                right_duty: 0.0,
                speed_runs: SpeedRuns::default(),
            },
            recorder: Recorder::new(
                &world.path,
                &setup.memory.keys,
                &setup.memory.segments,
                sc.start.s_m,
            ),
            outages: OutageTracker::new(&setup.link.outages),
            restarts,
            stopped_since_us: None,
            pixel_camera: PixelCamera::of_run(world, setup),
        })
    }

    /// Time of the next event [us].
    pub fn next_event_us(&self) -> u64 {
        self.clock
            .tick_us()
            .min(self.clock.frame_us())
            .min(self.clock.next_plant_us)
            .min(self.host.pending.front().map_or(u64::MAX, |p| p.0))
            .min(self.restarts.next_us())
    }

    /// Advances the loop to its next event.
    pub fn step(&mut self) -> Result<Flow, SimError> {
        let t = self.next_event_us();
        if t > self.clock.limit_us {
            return Ok(Flow::TimeUp);
        }
        self.plant_until(t);
        self.link.advance(t);
        self.apply_restarts(t)?;
        self.mcu_receive(t);
        if t >= self.clock.tick_us() {
            self.mcu_tick(t);
        }
        self.host_poll(t)?;
        if let Some(end) = self.end_of_run(t) {
            return Ok(end);
        }
        if t >= self.clock.frame_us() {
            self.camera_frame(t);
        }
        self.send_due_measurements(t)?;
        Ok(Flow::Continue)
    }

    /// `Finished` when the controller finished: the host's view first, the controller's own
    /// state when the host has not heard yet (its Finished telemetry lost or still on the line).
    /// `Stopped` when, after having run, it stands in `Stopped` under a fault only the operator
    /// clears, or for [`STANDSTILL_END_US`] (a stop the session did not recover from).
    fn end_of_run(&mut self, t_us: u64) -> Option<Flow> {
        let telemetry = self.host.session.telemetry().copied();
        match telemetry.map(|t| (t.state, t.faults)) {
            Some((ControllerState::Finished, _)) => return Some(Flow::Finished),
            Some((ControllerState::Stopped, faults)) if self.recorder.started() => {
                let since_us = *self.stopped_since_us.get_or_insert(t_us);
                if faults & FINAL_FAULTS != 0 || t_us - since_us >= STANDSTILL_END_US {
                    return Some(Flow::Stopped);
                }
            }
            _ => self.stopped_since_us = None,
        }
        self.recorder.finished().then_some(Flow::Finished)
    }

    /// The host restarts and MCU resets due at `t_us` (`[restarts]`).
    fn apply_restarts(&mut self, t_us: u64) -> Result<(), SimError> {
        for event in self.restarts.due(t_us) {
            match event {
                RestartEvent::HostDown => {
                    let r = &mut self.restarts.retired_hosts;
                    let pending = std::mem::take(&mut self.host.pending);
                    r.measurements_lost +=
                        pending.iter().filter(|p| p.1.flags.is_valid()).count() as u64;
                    let s = &self.host.session;
                    r.frames_sent += s.frames_sent();
                    r.decode = add_decode_stats(&r.decode, &s.decode_stats());
                    r.resync = add_resync(&r.resync, &s.resync_stats());
                    r.faults.extend_from_slice(s.faults());
                }
                RestartEvent::HostUp { session_id } => {
                    let segments = self.setup.session_segments();
                    let mut session =
                        HostSession::new(self.setup.params, segments).with_session_id(session_id);
                    session
                        .open(&mut self.link.host(), t_us)
                        .map_err(SimError::Session)?;
                    self.host.session = session;
                    self.stopped_since_us = None;
                }
                RestartEvent::McuDown => {
                    let retired = &mut self.restarts.retired_mcu_decode;
                    *retired = add_decode_stats(retired, &self.mcu.decode_stats());
                    // A board without power drives no motor.
                    self.plant.left_duty = 0.0;
                    self.plant.right_duty = 0.0;
                    self.port.discard_rx(&mut self.link);
                }
                RestartEvent::McuUp { boot_id } => {
                    if !self.mcu.reset(boot_id) {
                        let origin = &self.world.scenario.origin;
                        let field = "restarts.mcu_reset_at_s";
                        return Err(SimError::field(
                            origin,
                            field,
                            "asks for a reset of an MCU that cannot be reset from the simulator",
                        ));
                    }
                    self.port.discard_rx(&mut self.link);
                }
            }
        }
        Ok(())
    }

    /// The plant moves with the duties held since the last tick, sub-stepped at the runs of
    /// the MCU's wheel speed loop, each of which reads the encoders and sets new duties.
    fn plant_until(&mut self, t_us: u64) {
        let p = &mut self.plant;
        let step_us = self.clock.plant_step_us;
        let mcu_up = !self.restarts.mcu_down();
        loop {
            if let Some(run_us) = p.speed_runs.next_us().filter(|&r| r <= p.t_us) {
                p.speed_runs.next += 1;
                let encoders = p.plant.encoder_counts();
                let duties = if mcu_up {
                    self.mcu.speed_loop_run(run_us, encoders)
                } else {
                    None
                };
                if let Some((left, right)) = duties {
                    p.left_duty = left;
                    p.right_duty = right;
                }
                continue;
            }
            if p.t_us >= t_us {
                break;
            }
            let mut end_us = t_us.min(p.t_us + step_us);
            if let Some(run_us) = p.speed_runs.next_us() {
                end_us = end_us.min(run_us);
            }
            let dt_us = end_us - p.t_us;
            p.plant.step(p.left_duty, p.right_duty, dt_us as f64 * 1e-6);
            p.t_us = end_us;
        }
        let (left, right) = p.plant.wheel_speeds_radps();
        self.outages.wheels(t_us, left, right);
        if t_us >= self.clock.next_plant_us {
            self.clock.next_plant_us += step_us;
        }
    }

    /// The bytes that reached the MCU, frame by frame; the fate of each measurement is counted.
    fn mcu_receive(&mut self, t_us: u64) {
        if self.restarts.mcu_down() {
            self.port.discard_rx(&mut self.link);
            return;
        }
        let recorder = &mut self.recorder;
        let bytes_before = self.link.stats(Direction::HostToMcu).bytes_delivered;
        let frames_before = self.mcu.decode_stats().frames_ok;
        self.port
            .deliver(&mut self.link, &mut self.mcu, t_us, |m, fate| {
                recorder.delivered(m, fate);
            });
        let bytes = self.link.stats(Direction::HostToMcu).bytes_delivered - bytes_before;
        let decoded = self
            .mcu
            .decode_stats()
            .frames_ok
            .wrapping_sub(frames_before);
        self.outages.mcu_received(t_us, bytes, u64::from(decoded));
    }

    /// The MCU's tick: it reads the encoders, sets new duties, its frames go onto the link, a
    /// record.
    fn mcu_tick(&mut self, t_us: u64) {
        self.clock.tick_k += 1;
        if self.restarts.mcu_down() {
            return;
        }
        let encoders = self.plant.plant.encoder_counts();
        let tick = self
            .port
            .tick(&mut self.link, &mut self.mcu, t_us, encoders);
        self.plant.left_duty = tick.left_duty;
        self.plant.right_duty = tick.right_duty;
        self.plant.speed_runs = SpeedRuns {
            tick_us: t_us,
            period_us: 1e6 / self.clock.tick_hz,
            next: 1,
            runs: self.mcu.speed_loop_runs().max(1),
        };
        self.recorder.tick(t_us, self.plant.plant.pose(), &tick);
        self.outages.controller_state(t_us, tick.probe.state);
    }

    /// The host reads the MCU's frames and answers them.
    fn host_poll(&mut self, t_us: u64) -> Result<(), SimError> {
        if self.restarts.host_down() {
            return Ok(());
        }
        self.host
            .session
            .poll(&mut self.link.host(), t_us)
            .map_err(SimError::Session)
    }

    /// A camera frame from the true pose, less the points the vision faults hide, measured
    /// against the controller's target and queued for sending after the processing latency.
    /// Past the last key image (the robot is stopping) there is nothing to measure.
    fn camera_frame(&mut self, t_us: u64) {
        self.clock.frame_k += 1;
        if self.restarts.host_down() {
            return;
        }
        let session = &self.host.session;
        let target = session.target_index();
        let keys = &self.setup.memory.keys;
        if session.phase() != Phase::Started || target < 1 || usize::from(target) >= keys.len() {
            return;
        }
        let pose = self.plant.plant.pose();
        let mut tracked = None;
        let (mut m, wall_ms, next) = match self.pixel_camera.as_mut() {
            Some(camera) => {
                let f = camera.frame(&pose, target);
                self.recorder.estimator.rendered(f.render_ms);
                tracked = Some(f.replay.tracked);
                (f.replay.measurement, f.measure_ms, f.replay.next)
            }
            None => {
                let w = self.world;
                let mut frame = render(
                    &w.camera,
                    &w.scene,
                    &pose,
                    self.setup.camera_height_m,
                    self.setup.pixel_sigma_px,
                    &mut self.camera.rng,
                );
                self.setup.vision_faults.apply(
                    &mut frame,
                    self.recorder.elapsed_s(t_us),
                    self.recorder.arc_length_m(),
                );
                let started = Instant::now();
                let m = measure(&self.setup.estimator, keys, target, &frame);
                (m, started.elapsed().as_secs_f64() * 1e3, None)
            }
        };
        let i = usize::from(target);
        let truth = match (i.checked_sub(1).and_then(|p| keys.get(p)), keys.get(i)) {
            (Some(previous), Some(key)) => {
                true_m(self.setup.estimator.kind, &previous.pose, &key.pose, &pose)
            }
            _ => None,
        };
        self.recorder.estimator.frame(&m, wall_ms, truth);
        if let (Some(tracked), Some(key)) = (tracked, keys.get(i)) {
            self.recorder.estimator.row(FrameRow::of(
                self.recorder.elapsed_s(t_us),
                &m,
                tracked,
                truth,
                &pose,
                &key.pose,
                next.as_ref(),
            ));
        }
        m.age_us = u32::try_from(self.camera.latency_us).unwrap_or(u32::MAX);
        self.recorder.frame(&m);
        self.host
            .pending
            .push_back((t_us + self.camera.latency_us, m));
        // The next target's measurement goes out after the current one's; it counts as a frame
        // of its own in the frame accounting.
        if let Some(mut n) = next {
            n.age_us = m.age_us;
            self.recorder.frames.taken(n.flags.is_valid());
            self.host
                .pending
                .push_back((t_us + self.camera.latency_us, n));
        }
    }

    /// The measurements whose latency has passed go onto the link.
    fn send_due_measurements(&mut self, t_us: u64) -> Result<(), SimError> {
        while self.host.pending.front().is_some_and(|p| p.0 <= t_us) {
            if let Some((_, m)) = self.host.pending.pop_front() {
                self.host
                    .session
                    .send_measurement(&mut self.link.host(), m)
                    .map_err(SimError::Session)?;
                if m.flags.is_valid() {
                    self.recorder.frames.sent_valid();
                }
            }
        }
        Ok(())
    }

    /// From now on the tick records are streamed to `stream` instead of kept.
    pub fn stream_records(&mut self, stream: RecordStream) {
        self.recorder.stream_to(stream);
    }

    /// Steps until the controller finishes or stops, or the time limit.
    pub fn run_to_end(&mut self) -> Result<Flow, SimError> {
        loop {
            match self.step()? {
                Flow::Continue => {}
                end => return Ok(end),
            }
        }
    }

    /// The run's outputs: records, switches and the summary.
    pub fn finish(self, finished: bool) -> RunOutput {
        let Self {
            world,
            setup,
            clock,
            host,
            link,
            port,
            mcu,
            plant,
            mut recorder,
            outages,
            restarts,
            pixel_camera,
            ..
        } = self;
        let events = |faults: &mut dyn Iterator<Item = (u64, FaultCode)>| -> Vec<FaultEvent> {
            faults
                .map(|(t_us, code)| FaultEvent {
                    code,
                    t_s: t_us as f64 * 1e-6,
                })
                .collect()
        };
        let retired = &restarts.retired_hosts;
        let mut frames = recorder.frames;
        frames.not_sent = host.pending.iter().filter(|p| p.1.flags.is_valid()).count() as u64
            + retired.measurements_lost;
        let s = &host.session;
        let link_accounting = LinkAccounting {
            host_to_mcu: DirectionAccounting::new(
                &link.stats(Direction::HostToMcu),
                retired.frames_sent + s.frames_sent(),
                &add_decode_stats(&restarts.retired_mcu_decode, &mcu.decode_stats()),
            ),
            mcu_to_host: DirectionAccounting::new(
                &link.stats(Direction::McuToHost),
                port.frames_sent(),
                &add_decode_stats(&retired.decode, &s.decode_stats()),
            ),
        };
        let session = SessionAccounting::new(
            &add_resync(&retired.resync, &s.resync_stats()),
            restarts.host_sessions(),
            restarts.mcu_boots(),
        );
        let sc = &world.scenario;
        let final_pose = plant.plant.pose();
        let info = RunSummaryInput {
            scenario: sc.name.clone(),
            measurement: sc.controller.measurement.name().into(),
            controller: sc.controller.mode.name().into(),
            seed: setup.seed,
            pixel_noise_px: setup.pixel_sigma_px,
            finished,
            key_closest_m: recorder.reach.closest_m().to_vec(),
            final_distance_to_last_key_m: recorder.reach.distance_to_last_m(&final_pose),
            reach_radius_m: sc.metrics.reach_radius_m,
            switch_distances_m: recorder.switches.iter().map(|e| e.distance_m).collect(),
            switch_ticks: recorder.switch_ticks,
            switches: recorder.switches,
            distance_m: plant.plant.distance_m(),
            frames,
            link: link_accounting,
            session,
            tick_period_s: clock.tick_period_s(),
            switch_window_s: sc.metrics.switch_window_s,
            settled_from_key: sc.metrics.settled_from_key,
            link_outages: outages.reports(),
            firmware_faults: events(&mut port.faults_sent().iter().copied()),
            estimator: recorder
                .estimator
                .figures()
                .with_tracking(pixel_camera.map(|c| c.figures())),
            faults_received_by_host: events(
                &mut retired
                    .faults
                    .iter()
                    .chain(s.faults())
                    .map(|e| (e.t_us, e.code)),
            ),
        };
        let frame_rows = recorder.estimator.take_rows();
        let streamed = recorder.stream.take().map(|stream| stream.finish(&info));
        let (metrics, plot_series, trajectory) = match streamed {
            Some(done) => (done.metrics, done.plot_series, done.trajectory),
            None => (
                summarise(&recorder.records, &info),
                PlotSeries::of(&recorder.records, PLOT_POINTS),
                None,
            ),
        };
        RunOutput {
            plot_series,
            trajectory,
            metrics,
            key_closest_m: info.key_closest_m,
            key_s_m: setup.memory.keys.iter().map(|k| k.s_m).collect(),
            records: recorder.records,
            key_poses: setup.memory.keys.iter().map(|k| k.pose).collect(),
            segments: setup.memory.segments.clone(),
            key_odometry: setup.memory.odometry.clone(),
            switches: info.switches,
            frames: frame_rows,
        }
    }
}
