//! What the simulator writes down while the loop runs: one [`TickRecord`] per controller tick
//! while running or held for lost measurements (ground truth beside the controller's
//! internals), the switches, the closest approach to each key image and the fate of every
//! camera frame.

use super::accounting::FrameAccounting;
use super::mcu::McuTick;
use super::metrics::TickRecord;
use super::path::Path;
use super::pose::{wrap_angle, Pose};
use super::reach::ReachTracker;
use super::teach::KeyImage;
use vpf_protocol::{ControllerState, FaultCode, Measurement};

/// Half width of the closest-point search window around the previous arc length [m].
const CLOSEST_WINDOW_M: f64 = 2.0;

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

/// The records of one run.
pub struct Recorder<'a> {
    path: &'a Path,
    keys: &'a [KeyImage],
    /// One record per controller tick while running (and while held for lost measurements).
    pub records: Vec<TickRecord>,
    /// Every switch, in order.
    pub switches: Vec<SwitchEvent>,
    /// Record indices of the switches.
    pub switch_ticks: Vec<usize>,
    /// Closest approach to each key image.
    pub reach: ReachTracker,
    /// The fate of the camera frames.
    pub frames: FrameAccounting,
    start_us: Option<u64>,
    s_hint_m: f64,
    last_image_error_px: f64,
    last_m: f64,
    was_running: bool,
    finished: bool,
}

impl<'a> Recorder<'a> {
    /// A recorder of a run on `path` with the key images `keys`, starting near arc length
    /// `start_s_m`.
    pub fn new(path: &'a Path, keys: &'a [KeyImage], start_s_m: f64) -> Self {
        Self {
            path,
            keys,
            records: Vec::new(),
            switches: Vec::new(),
            switch_ticks: Vec::new(),
            reach: ReachTracker::new(keys.iter().map(|k| k.pose).collect()),
            frames: FrameAccounting::default(),
            start_us: None,
            s_hint_m: start_s_m,
            last_image_error_px: f64::NAN,
            last_m: f64::NAN,
            was_running: false,
            finished: false,
        }
    }

    /// A controller tick at `t_us` with the robot at `pose`.
    pub fn tick(&mut self, t_us: u64, pose: Pose, tick: &McuTick) {
        let p = &tick.probe;
        let measurement_lost = p.faults & FaultCode::MeasurementLost.bit() != 0;
        let measurement_timeout = p.faults & FaultCode::MeasurementTimeout.bit() != 0;
        let was_running =
            std::mem::replace(&mut self.was_running, p.state == ControllerState::Running);
        // A stop for lost measurements is a pause of the route, recorded tick by tick.
        let held = measurement_lost && self.start_us.is_some();
        let record = was_running || held || p.state == ControllerState::Running;
        let t0 = if record {
            *self.start_us.get_or_insert(t_us)
        } else {
            self.start_us.unwrap_or(t_us)
        };
        // The controller's own state, on every tick: the ticks after the last switch (Stopping,
        // then Finished) are not recorded.
        if p.state == ControllerState::Finished {
            self.finished = true;
        }
        // The approach counts on every tick from the start on (the stop after the last switch too).
        if self.start_us.is_some() {
            self.reach.observe(&pose, p.target_index);
        }
        if !record {
            return;
        }
        let t_s = (t_us - t0) as f64 * 1e-6;
        let c = self
            .path
            .closest(pose.x_m, pose.y_m, self.s_hint_m, CLOSEST_WINDOW_M);
        self.s_hint_m = c.s_m;
        // The law runs only while Running: on the tick that ends the route (or stops) it has no
        // output, which is not a step of the law.
        let law = |x: f64| {
            if p.state == ControllerState::Running {
                x
            } else {
                f64::NAN
            }
        };
        self.records.push(TickRecord {
            t_s,
            pose,
            s_m: c.s_m,
            position_error_m: c.distance_m,
            lateral_error_m: c.lateral_m,
            angular_error_rad: wrap_angle(pose.phi_rad - c.heading_rad),
            image_error_px: self.last_image_error_px,
            v_mps: p.v_mps,
            omega_radps: p.omega_radps,
            v_law_mps: law(p.v_law_mps),
            omega_law_radps: law(p.omega_law_radps),
            omega_t_radps: p.omega_t_radps,
            m: self.last_m,
            m_d: p.m_d,
            target_index: p.target_index,
            measurement_timeout,
            measurement_lost,
        });
        if p.switched {
            self.switch_ticks.push(self.records.len() - 1);
            let key = self.keys.get(usize::from(p.target_index));
            self.switches.push(SwitchEvent {
                t_s,
                key_index: p.target_index,
                key_s_m: key.map_or(f64::NAN, |k| k.s_m),
                robot_s_m: c.s_m,
                distance_m: key.map_or(f64::NAN, |k| {
                    (pose.x_m - k.pose.x_m).hypot(pose.y_m - k.pose.y_m)
                }),
            });
        }
    }

    /// A camera frame was measured.
    pub fn frame(&mut self, m: &Measurement) {
        let valid = m.flags.is_valid();
        if valid {
            self.last_image_error_px = f64::from(m.image_error_px);
            self.last_m = f64::from(m.m);
        }
        self.frames.taken(valid);
    }

    /// Time since the controller first ran, at `t_us` (0 before) [s].
    pub fn elapsed_s(&self, t_us: u64) -> f64 {
        self.start_us
            .map_or(0.0, |t0| t_us.saturating_sub(t0) as f64 * 1e-6)
    }

    /// Arc length of the robot's closest path point at the latest record (the start's before) [m].
    pub fn arc_length_m(&self) -> f64 {
        self.s_hint_m
    }

    /// The controller has been running.
    pub fn started(&self) -> bool {
        self.start_us.is_some()
    }

    /// The controller reached Finished on a tick (its own state, whether or not the host has
    /// heard of it yet).
    pub fn finished(&self) -> bool {
        self.finished
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::mcu::ControllerProbe;

    fn tick(state: ControllerState) -> McuTick {
        McuTick {
            left_radps: 0.0,
            right_radps: 0.0,
            probe: ControllerProbe {
                state,
                target_index: 1,
                switched: false,
                v_law_mps: 0.0,
                omega_law_radps: 0.0,
                omega_t_radps: 0.0,
                m_d: 0.0,
                v_mps: 0.0,
                omega_radps: 0.0,
                faults: 0,
            },
        }
    }

    #[test]
    fn finished_is_seen_after_the_unrecorded_stop() {
        let path = Path::paper_loop();
        let mut recorder = Recorder::new(&path, &[], 0.0);
        let states = [
            ControllerState::Running,
            ControllerState::Stopping,
            ControllerState::Stopping,
            ControllerState::Finished,
        ];
        for (k, state) in states.into_iter().enumerate() {
            assert!(!recorder.finished());
            recorder.tick(10_000 * k as u64, Pose::default(), &tick(state));
        }
        // Running and the first Stopping tick are recorded; the Finished tick is not, and counts.
        assert_eq!(recorder.records.len(), 2);
        assert!(recorder.finished());
    }
}
