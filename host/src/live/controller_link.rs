//! [`ControllerLink`]: the controller's side of a live run, shared by the run in the simulated
//! world ([`super::LiveLoop`]) and the run from a visual memory and images
//! ([`super::ImageLoop`]).
//!
//! It owns the port and the [`HostSession`] on the wall clock: it opens the session, reads and
//! answers what arrives, logs each new telemetry frame, holds the measurements until their
//! processing latency has passed, and decides when the run ends: the controller finished or
//! stopped by itself, the set-up did not complete in time, the time limit passed, or a requested
//! stop was answered by a standstill.

use super::telemetry_csv::TelemetryCsv;
use super::{LiveEnd, LiveError, LiveProgress};
use crate::link::ByteLink;
use crate::session::{HostSession, Phase, RETRY_US};
use std::collections::VecDeque;
use std::io::Write;
use std::time::Instant;
use vpf_protocol::{ControlParams, ControllerState, Measurement, Segment, Telemetry};

/// How long a stop waits for the standstill telemetry [us].
pub const STOP_WAIT_US: u64 = 3_000_000;

/// How long the session set-up (Hello to Start) may take by default [us].
pub const HANDSHAKE_TIMEOUT_US: u64 = 10_000_000;

/// Wheel speed below which a wheel counts as standing still [rad/s].
pub const STANDSTILL_RADPS: f32 = 1e-3;

/// The stop in progress: when `Stop` was last sent.
#[derive(Clone, Copy, Debug)]
struct Stopping {
    first_sent_us: u64,
    last_sent_us: u64,
}

/// The controller behind the link `L`, as a live run sees it.
pub struct ControllerLink<'a, L: ByteLink> {
    link: L,
    session: HostSession,
    started: Instant,
    latency_us: u64,
    limit_us: u64,
    pending: VecDeque<(u64, Measurement)>,
    log: Option<TelemetryCsv<Box<dyn Write + 'a>>>,
    last_tick: Option<u32>,
    telemetry_frames: u64,
    inliers: u16,
    ran: bool,
    stopping: Option<Stopping>,
    handshake_timeout_us: u64,
}

impl<'a, L: ByteLink> ControllerLink<'a, L> {
    /// Opens the session (Hello) with `params` and the plan `segments` over `link`; the clock
    /// starts here. Measurements go out `latency_us` after their frame; the run ends at
    /// `limit_us`.
    pub fn open(
        params: ControlParams,
        segments: Vec<Segment>,
        mut link: L,
        latency_us: u64,
        limit_us: u64,
    ) -> Result<Self, LiveError> {
        let mut session = HostSession::new(params, segments);
        session.open(&mut link, 0).map_err(LiveError::Link)?;
        Ok(Self {
            link,
            session,
            started: Instant::now(),
            latency_us,
            limit_us,
            pending: VecDeque::new(),
            log: None,
            last_tick: None,
            telemetry_frames: 0,
            inliers: 0,
            ran: false,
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

    /// Reads and answers what arrived by `now_us`; a telemetry frame not seen before is logged
    /// and returned.
    pub fn poll(&mut self, now_us: u64) -> Result<Option<Telemetry>, LiveError> {
        self.session
            .poll(&mut self.link, now_us)
            .map_err(LiveError::Link)?;
        let Some(t) = self.session.telemetry().copied() else {
            return Ok(None);
        };
        if self.last_tick == Some(t.tick) {
            return Ok(None);
        }
        self.last_tick = Some(t.tick);
        self.telemetry_frames += 1;
        self.ran |= t.state == ControllerState::Running;
        if let Some(log) = self.log.as_mut() {
            log.row(now_us as f64 * 1e-6, &t).map_err(LiveError::Log)?;
        }
        Ok(Some(t))
    }

    /// Whether the run has ended at `now_us`, `fresh` the telemetry frame [`Self::poll`] just
    /// returned. While a stop is requested this sends `Stop` as needed.
    pub fn end(
        &mut self,
        now_us: u64,
        fresh: Option<Telemetry>,
    ) -> Result<Option<LiveEnd>, LiveError> {
        if let Some(stop) = self.stopping {
            return self.stop_step(now_us, stop, fresh);
        }
        match self.session.controller_state() {
            Some(ControllerState::Finished) => return Ok(Some(LiveEnd::Finished)),
            Some(ControllerState::Stopped) if self.ran => {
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
        if now_us > self.limit_us {
            return Ok(Some(LiveEnd::TimeUp));
        }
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

    /// The key image the controller heads for, when the session runs and the target is a key
    /// image of a route of `keys` key images (1..keys): the target to measure against.
    pub fn measuring_target(&self, keys: usize) -> Option<u16> {
        let target = self.session.target_index();
        (self.session.phase() == Phase::Started && target >= 1 && usize::from(target) < keys)
            .then_some(target)
    }

    /// Holds `m`, taken from a frame at `taken_us`, until its processing latency has passed.
    pub fn queue(&mut self, taken_us: u64, m: Measurement) {
        self.pending.push_back((taken_us, m));
    }

    /// Sends the measurements whose latency has passed at `now_us`, aged by the time since their
    /// frame; returns how many of them were valid.
    pub fn send_due(&mut self, now_us: u64) -> Result<u64, LiveError> {
        let mut valid = 0;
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
            valid += u64::from(m.flags.is_valid());
        }
        Ok(valid)
    }

    /// What the loop shows now, on a route of `keys` key images.
    pub fn progress(&self, keys: usize) -> LiveProgress {
        let t = self.session.telemetry();
        LiveProgress {
            t_s: self.now_us() as f64 * 1e-6,
            state: t.map(|t| t.state),
            target_index: self.session.target_index(),
            last_key: u16::try_from(keys.saturating_sub(1)).unwrap_or(u16::MAX),
            v_mps: t.map_or(0.0, |t| t.v_mps),
            omega_radps: t.map_or(0.0, |t| t.omega_radps),
            inliers: self.inliers,
            faults: t.map_or(0, |t| t.faults),
        }
    }

    /// Telemetry frames seen so far.
    pub fn telemetry_frames(&self) -> u64 {
        self.telemetry_frames
    }

    /// Whether the controller has reported `Running`.
    pub fn ran(&self) -> bool {
        self.ran
    }

    /// The session (phase, faults, counters).
    pub fn session(&self) -> &HostSession {
        &self.session
    }

    /// The faults the controller sent, in order, as text.
    pub fn faults_text(&self) -> Vec<String> {
        self.session
            .faults()
            .iter()
            .map(|f| format!("{:?} at {:.3} s", f.code, f.t_us as f64 * 1e-6))
            .collect()
    }

    /// Flushes the telemetry log; the session stays readable.
    pub fn finish_log(&mut self) -> Result<(), LiveError> {
        match self.log.take() {
            Some(log) => log.finish().map(|_| ()).map_err(LiveError::Log),
            None => Ok(()),
        }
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

/// Steps `run` until it ends; a stop is requested as soon as `stop_requested` turns true.
/// `on_progress` sees the progress after each new telemetry frame and at the end.
pub fn run_until_end<R: LiveRun>(
    run: &mut R,
    stop_requested: &std::sync::atomic::AtomicBool,
    mut on_progress: impl FnMut(&LiveProgress),
) -> Result<LiveEnd, LiveError> {
    let mut seen = run.telemetry_frames();
    loop {
        if stop_requested.load(std::sync::atomic::Ordering::Relaxed) {
            run.request_stop();
        }
        if let Some(end) = run.step()? {
            on_progress(&run.progress());
            return Ok(end);
        }
        if run.telemetry_frames() != seen {
            seen = run.telemetry_frames();
            on_progress(&run.progress());
        }
    }
}

/// A live run stepped on the wall clock.
pub trait LiveRun {
    /// One pass of the loop at the current time; `Some` when the run has ended.
    fn step(&mut self) -> Result<Option<LiveEnd>, LiveError>;
    /// Asks for a stop ([`ControllerLink::request_stop`]).
    fn request_stop(&mut self);
    /// What the loop shows now.
    fn progress(&self) -> LiveProgress;
    /// Telemetry frames seen so far.
    fn telemetry_frames(&self) -> u64;
}
