//! What the simulator writes down while the loop runs: one [`TickRecord`] per controller tick
//! while running or held for lost measurements (ground truth beside the controller's
//! internals), the switches, the closest approach to each key image and the fate of every
//! camera frame.
//!
//! Each switch is recorded with its cause, the robot's errors against the taught path at that
//! moment (along the path against the key image left, lateral, heading), and m(0) of the segment
//! it starts: the m of the first measurement for the new target the controller held.

use super::accounting::FrameAccounting;
use super::estimator_figures::EstimatorLog;
use super::mcu::{McuTick, MeasurementFate};
use super::metrics::TickRecord;
use super::path::Path;
use super::pose::{wrap_angle, Pose};
use super::reach::ReachTracker;
use super::record_stream::RecordStream;
use super::teach::KeyImage;
use vpf_firmware::SwitchCause;
use vpf_protocol::{ControllerState, FaultCode, Measurement, Segment};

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
    /// Why the segment ended (`None` when the MCU did not tell).
    pub cause: Option<SwitchCause>,
    /// `robot_s_m - key_s_m` [m]: > 0 the robot switched past the key image (late), < 0 short
    /// of it (early).
    pub along_path_error_m: f64,
    /// Signed lateral offset from the taught path at the switch, positive to its right [m].
    pub lateral_error_m: f64,
    /// Heading minus the path tangent at the switch, wrapped to (-pi, pi] [rad].
    pub heading_error_rad: f64,
    /// m(0) of the segment the switch starts: m of the first measurement for the new target the
    /// controller held [-]; NaN until one arrives, and after the route end.
    pub m0: f64,
    /// m_ki of the segment the switch starts [-]; NaN after the route end.
    pub m_ki: f64,
}

/// The records of one run.
pub struct Recorder<'a> {
    path: &'a Path,
    keys: &'a [KeyImage],
    segments: &'a [Segment],
    /// One record per controller tick while running (and while held for lost measurements);
    /// empty when the records are streamed ([`Recorder::stream_to`]).
    pub records: Vec<TickRecord>,
    /// Where the records go instead of `records`, when streamed.
    pub stream: Option<RecordStream>,
    /// Every switch, in order.
    pub switches: Vec<SwitchEvent>,
    /// Record indices of the switches.
    pub switch_ticks: Vec<usize>,
    /// Closest approach to each key image.
    pub reach: ReachTracker,
    /// The fate of the camera frames.
    pub frames: FrameAccounting,
    /// What the frames told of the estimator.
    pub estimator: EstimatorLog,
    start_us: Option<u64>,
    /// Records made so far (kept or streamed).
    ticks: usize,
    s_hint_m: f64,
    /// The switch whose new segment has had no measurement held yet.
    awaiting_m0: Option<usize>,
    last_image_error_px: f64,
    last_m: f64,
    was_running: bool,
    finished: bool,
}

impl<'a> Recorder<'a> {
    /// A recorder of a run on `path` with the key images `keys` and the plan's `segments`,
    /// starting near arc length `start_s_m`.
    pub fn new(
        path: &'a Path,
        keys: &'a [KeyImage],
        segments: &'a [Segment],
        start_s_m: f64,
    ) -> Self {
        Self {
            path,
            keys,
            segments,
            records: Vec::new(),
            stream: None,
            switches: Vec::new(),
            switch_ticks: Vec::new(),
            reach: ReachTracker::new(keys.iter().map(|k| k.pose).collect()),
            frames: FrameAccounting::default(),
            estimator: EstimatorLog::default(),
            start_us: None,
            ticks: 0,
            s_hint_m: start_s_m,
            awaiting_m0: None,
            last_image_error_px: f64::NAN,
            last_m: f64::NAN,
            was_running: false,
            finished: false,
        }
    }

    /// From now on the records go to `stream` (written, summed up, decimated) instead of
    /// `records`: host memory no longer grows with the route.
    pub fn stream_to(&mut self, stream: RecordStream) {
        self.stream = Some(stream);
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
        let record = TickRecord {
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
        };
        match self.stream.as_mut() {
            Some(stream) => stream.push(&record, p.switched),
            None => self.records.push(record),
        }
        self.ticks += 1;
        if p.switched {
            self.switch_ticks.push(self.ticks - 1);
            let key = self.keys.get(usize::from(p.target_index));
            let key_s_m = key.map_or(f64::NAN, |k| k.s_m);
            let route_end = p.switch_cause == Some(SwitchCause::RouteEnd);
            let next = p.target_index.checked_add(1);
            let m_ki = self
                .segments
                .iter()
                .find(|seg| Some(seg.index) == next)
                .filter(|_| !route_end)
                .map_or(f64::NAN, |seg| f64::from(seg.m_ki));
            self.awaiting_m0 = (!route_end).then_some(self.switches.len());
            self.switches.push(SwitchEvent {
                t_s,
                key_index: p.target_index,
                key_s_m,
                robot_s_m: c.s_m,
                distance_m: key.map_or(f64::NAN, |k| {
                    (pose.x_m - k.pose.x_m).hypot(pose.y_m - k.pose.y_m)
                }),
                cause: p.switch_cause,
                along_path_error_m: c.s_m - key_s_m,
                lateral_error_m: c.lateral_m,
                heading_error_rad: wrap_angle(pose.phi_rad - c.heading_rad),
                m0: f64::NAN,
                m_ki,
            });
        }
    }

    /// The controller decoded measurement `m` and did `fate` with it: the frame is counted, and
    /// the first one held for the target after a switch is that segment's m(0).
    pub fn delivered(&mut self, m: &Measurement, fate: MeasurementFate) {
        if m.flags.is_valid() {
            self.frames.decoded(fate);
        }
        if fate != MeasurementFate::Used {
            return;
        }
        let Some(event) = self.awaiting_m0.and_then(|i| self.switches.get_mut(i)) else {
            return;
        };
        if m.target_index > event.key_index {
            event.m0 = f64::from(m.m);
            self.awaiting_m0 = None;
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
            left_duty: 0.0,
            right_duty: 0.0,
            probe: ControllerProbe {
                state,
                target_index: 1,
                switched: false,
                switch_cause: None,
                v_law_mps: 0.0,
                omega_law_radps: 0.0,
                omega_t_radps: 0.0,
                m_d: 0.0,
                v_mps: 0.0,
                omega_radps: 0.0,
                faults: 0,
                odometry_m: None,
            },
        }
    }

    fn held(seq: u32, target_index: u16, m: f32) -> Measurement {
        Measurement {
            seq,
            target_index,
            m,
            f2: -0.5,
            f1_times_d: 0.0,
            image_error_px: 5.0,
            inliers: 20,
            age_us: 0,
            flags: vpf_protocol::MeasurementFlags::valid(),
        }
    }

    #[test]
    fn a_switch_is_recorded_with_its_cause_errors_and_the_next_m0() {
        let path = Path::paper_loop();
        let (s0, s1) = (0.0, 1.5);
        let keys: Vec<KeyImage> = [s0, s1]
            .iter()
            .map(|&s_m| KeyImage {
                s_m,
                pose: path.pose_at(s_m),
                frame: crate::sim::render::Frame::default(),
            })
            .collect();
        let segments = [
            Segment {
                index: 1,
                m_ki: 0.03,
                taught_distance_m: 1.5,
                rotation_rad: 0.0,
                last: false,
            },
            Segment {
                index: 2,
                m_ki: -0.07,
                taught_distance_m: 1.5,
                rotation_rad: 0.0,
                last: true,
            },
        ];
        let mut recorder = Recorder::new(&path, &keys, &segments, 0.0);
        // The robot 0.2 m short of key 1 and 0.05 m to the right of the path, turned by 0.1 rad.
        let pose = path.pose_at(s1 - 0.2).offset(0.05, 0.0, 0.1);
        for k in 0..10u64 {
            let s_m = 0.13 * k as f64;
            recorder.tick(
                10_000 * k,
                path.pose_at(s_m),
                &tick(ControllerState::Running),
            );
        }
        let mut switching = tick(ControllerState::Running);
        switching.probe.switched = true;
        switching.probe.switch_cause = Some(SwitchCause::Timeout);
        recorder.tick(100_000, pose, &switching);
        let e = recorder.switches[0];
        assert_eq!((e.key_index, e.cause), (1, Some(SwitchCause::Timeout)));
        assert!((e.along_path_error_m - (e.robot_s_m - e.key_s_m)).abs() < 1e-12);
        assert!((e.along_path_error_m + 0.2).abs() < 0.02, "{e:?}");
        assert!(
            e.lateral_error_m.abs() > 0.03 && e.heading_error_rad.abs() > 0.05,
            "{e:?}"
        );
        assert!((e.m_ki + 0.07).abs() < 1e-6 && e.m0.is_nan());
        // A measurement still for the key left, or one not held, is not m(0); the first held
        // for the new target is, and a later one does not replace it.
        recorder.delivered(&held(1, 1, 0.5), MeasurementFate::Used);
        recorder.delivered(&held(2, 2, 0.4), MeasurementFate::Stale);
        recorder.delivered(&held(3, 2, -0.02), MeasurementFate::Used);
        recorder.delivered(&held(4, 2, 0.9), MeasurementFate::Used);
        assert!((recorder.switches[0].m0 + 0.02).abs() < 1e-6);
        assert_eq!(recorder.frames.used, 3);
        // The route end starts no segment: no m_ki, and no m(0) is taken after it.
        let mut end = tick(ControllerState::Stopping);
        end.probe.target_index = 2;
        end.probe.switched = true;
        end.probe.switch_cause = Some(SwitchCause::RouteEnd);
        recorder.tick(110_000, pose, &end);
        recorder.delivered(&held(5, 3, 0.3), MeasurementFate::Used);
        let last = recorder.switches[1];
        assert!(last.m_ki.is_nan() && last.m0.is_nan(), "{last:?}");
    }

    #[test]
    fn finished_is_seen_after_the_unrecorded_stop() {
        let path = Path::paper_loop();
        let mut recorder = Recorder::new(&path, &[], &[], 0.0);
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
