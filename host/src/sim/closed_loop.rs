//! The closed loop as a value: camera, host session, serial link, MCU and plant, each a named
//! step, advanced together by one event clock (microseconds). An event is the next controller
//! tick, camera frame, plant step or due measurement, whichever comes first; at each event the
//! steps run in the order of [`ClosedLoop::step`].

use super::accounting::{DirectionAccounting, LinkAccounting};
use super::error::SimError;
use super::link_faults::{FaultEvent, OutageTracker};
use super::mcu::{Mcu, McuPort};
use super::measure::measure;
use super::metrics::{summarise, RunSummaryInput};
use super::plant::Plant;
use super::recorder::Recorder;
use super::render::render;
use super::run::{RunOutput, RunSetup, World};
use super::scenario::ScenarioName;
use crate::link::{Direction, SimLink};
use crate::session::{HostSession, Phase};
use rand_chacha::ChaCha8Rng;
use std::collections::VecDeque;
use vpf_protocol::{ControllerState, FaultCode, Measurement};

/// A controller that stands stopped this long without running again ends the run [us]: time for
/// the host to resume it after a link outage, or for it to resume by itself when measurements
/// return.
pub const STOPPED_WAIT_US: u64 = 15_000_000;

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

/// The plant and the wheel command it holds between ticks.
struct PlantStep {
    plant: Plant,
    t_us: u64,
    left_radps: f64,
    right_radps: f64,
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
    /// The controller stopped after having run (a failsafe) and stood stopped for
    /// [`STOPPED_WAIT_US`].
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
    /// Since when the controller has stood stopped (its own state), after having run.
    stopped_since_us: Option<u64>,
}

impl<'a, M: Mcu> ClosedLoop<'a, M> {
    /// The loop of `setup` in `world` with `mcu` behind the link; the host opens the session.
    pub fn new(world: &'a World, setup: &'a RunSetup, mcu: M) -> Result<Self, SimError> {
        let sc = &world.scenario;
        let mut link = SimLink::new(setup.link.clone()).map_err(SimError::Link)?;
        let mut session = HostSession::new(setup.params, setup.memory.segments.clone());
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
                left_radps: 0.0,
                right_radps: 0.0,
            },
            recorder: Recorder::new(&world.path, &setup.memory.keys, sc.start.s_m),
            outages: OutageTracker::new(&setup.link.outages),
            stopped_since_us: None,
        })
    }

    /// Time of the next event [us].
    pub fn next_event_us(&self) -> u64 {
        self.clock
            .tick_us()
            .min(self.clock.frame_us())
            .min(self.clock.next_plant_us)
            .min(self.host.pending.front().map_or(u64::MAX, |p| p.0))
    }

    /// Advances the loop to its next event.
    pub fn step(&mut self) -> Result<Flow, SimError> {
        let t = self.next_event_us();
        if t > self.clock.limit_us {
            return Ok(Flow::TimeUp);
        }
        self.plant_until(t);
        self.link.advance(t);
        self.mcu_receive(t);
        if t >= self.clock.tick_us() {
            self.mcu_tick(t);
        }
        self.host_poll(t)?;
        // The host's view first; the controller's own state when the host has not heard yet
        // (its Finished telemetry lost or still on the line).
        let finished = self.host.session.controller_state() == Some(ControllerState::Finished)
            || self.recorder.finished();
        if finished {
            return Ok(Flow::Finished);
        }
        if self
            .stopped_since_us
            .is_some_and(|since| t.saturating_sub(since) >= STOPPED_WAIT_US)
        {
            return Ok(Flow::Stopped);
        }
        if t >= self.clock.frame_us() {
            self.camera_frame(t);
        }
        self.send_due_measurements(t)?;
        Ok(Flow::Continue)
    }

    /// The plant moves with the wheel command held since the last tick.
    fn plant_until(&mut self, t_us: u64) {
        let p = &mut self.plant;
        let step_us = self.clock.plant_step_us;
        while p.t_us < t_us {
            let dt_us = (t_us - p.t_us).min(step_us);
            p.plant
                .step(p.left_radps, p.right_radps, dt_us as f64 * 1e-6);
            p.t_us += dt_us;
        }
        let (left, right) = p.plant.wheel_speeds_radps();
        self.outages.wheels(t_us, left, right);
        if t_us >= self.clock.next_plant_us {
            self.clock.next_plant_us += step_us;
        }
    }

    /// The bytes that reached the MCU, frame by frame; the fate of each measurement is counted.
    fn mcu_receive(&mut self, t_us: u64) {
        let bytes_before = self.link.stats(Direction::HostToMcu).bytes_delivered;
        let frames_before = self.mcu.decode_stats().frames_ok;
        let frames = &mut self.recorder.frames;
        self.port
            .deliver(&mut self.link, &mut self.mcu, t_us, |m, fate| {
                if m.flags.is_valid() {
                    frames.decoded(fate);
                }
            });
        let bytes = self.link.stats(Direction::HostToMcu).bytes_delivered - bytes_before;
        let decoded = self
            .mcu
            .decode_stats()
            .frames_ok
            .wrapping_sub(frames_before);
        self.outages.mcu_received(t_us, bytes, u64::from(decoded));
    }

    /// The MCU's tick: a new wheel command, its frames onto the link, a record.
    fn mcu_tick(&mut self, t_us: u64) {
        self.clock.tick_k += 1;
        let tick = self.port.tick(&mut self.link, &mut self.mcu, t_us);
        self.plant.left_radps = tick.left_radps;
        self.plant.right_radps = tick.right_radps;
        self.recorder.tick(t_us, self.plant.plant.pose(), &tick);
        let state = tick.probe.state;
        self.outages.controller_state(t_us, state);
        self.stopped_since_us = match state {
            ControllerState::Stopped if self.recorder.started() => {
                Some(self.stopped_since_us.unwrap_or(t_us))
            }
            _ => None,
        };
    }

    /// The host reads the MCU's frames and answers them.
    fn host_poll(&mut self, t_us: u64) -> Result<(), SimError> {
        self.host
            .session
            .poll(&mut self.link.host(), t_us)
            .map_err(SimError::Session)
    }

    /// A camera frame from the true pose, measured against the controller's target and queued
    /// for sending after the processing latency. Past the last key image (the robot is
    /// stopping) there is nothing to measure.
    fn camera_frame(&mut self, t_us: u64) {
        self.clock.frame_k += 1;
        let session = &self.host.session;
        let target = session.target_index();
        let keys = &self.setup.memory.keys;
        if session.phase() != Phase::Started || target < 1 || usize::from(target) >= keys.len() {
            return;
        }
        let w = self.world;
        let frame = render(
            &w.camera,
            &w.scene,
            &self.plant.plant.pose(),
            self.setup.camera_height_m,
            self.setup.pixel_sigma_px,
            &mut self.camera.rng,
        );
        let mut m = measure(&self.setup.estimator, keys, target, &frame);
        m.age_us = u32::try_from(self.camera.latency_us).unwrap_or(u32::MAX);
        self.recorder.frame(&m);
        self.host
            .pending
            .push_back((t_us + self.camera.latency_us, m));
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
            recorder,
            outages,
            ..
        } = self;
        let events = |faults: &[(u64, FaultCode)]| -> Vec<FaultEvent> {
            faults
                .iter()
                .map(|&(t_us, code)| FaultEvent {
                    code,
                    t_s: t_us as f64 * 1e-6,
                })
                .collect()
        };
        let mut frames = recorder.frames;
        frames.not_sent = host.pending.iter().filter(|p| p.1.flags.is_valid()).count() as u64;
        let link_accounting = LinkAccounting {
            host_to_mcu: DirectionAccounting::new(
                &link.stats(Direction::HostToMcu),
                host.session.frames_sent(),
                &mcu.decode_stats(),
            ),
            mcu_to_host: DirectionAccounting::new(
                &link.stats(Direction::McuToHost),
                port.frames_sent(),
                &host.session.decode_stats(),
            ),
        };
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
            distance_m: plant.plant.distance_m(),
            frames,
            link: link_accounting,
            tick_period_s: clock.tick_period_s(),
            switch_window_s: sc.metrics.switch_window_s,
            settled_from_key: sc.metrics.settled_from_key,
            link_outages: outages.reports(),
            firmware_faults: events(port.faults_sent()),
            faults_received_by_host: events(
                &host
                    .session
                    .faults()
                    .iter()
                    .map(|e| (e.t_us, e.code))
                    .collect::<Vec<_>>(),
            ),
        };
        let metrics = summarise(&recorder.records, &info);
        RunOutput {
            metrics,
            key_closest_m: info.key_closest_m,
            key_s_m: setup.memory.keys.iter().map(|k| k.s_m).collect(),
            records: recorder.records,
            key_poses: setup.memory.keys.iter().map(|k| k.pose).collect(),
            segments: setup.memory.segments.clone(),
            key_odometry: setup.memory.odometry.clone(),
            switches: recorder.switches,
        }
    }
}
