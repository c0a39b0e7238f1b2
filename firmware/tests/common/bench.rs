//! A controller driven tick by tick with a scripted camera (no plant): for the rule tests.

use vpf_firmware::odometry::WheelTravel;
use vpf_firmware::{Controller, WheelCommand};
use vpf_protocol::{ControlParams, ControllerState, Measurement, MeasurementFlags, Segment};

pub const TICK_US: u64 = 10_000; // 100 Hz (the default tick_hz)
pub const CAMERA_EVERY: u64 = 3; // a measurement every 30 ms

pub fn segment(index: u16, m_ki: f32, last: bool) -> Segment {
    Segment {
        index,
        m_ki,
        taught_distance_m: 0.0,
        rotation_rad: 0.0,
        last,
    }
}

pub fn measurement(seq: u32, target_index: u16, m: f32, image_error_px: f32) -> Measurement {
    Measurement {
        seq,
        target_index,
        m,
        f2: -0.5,
        f1_times_d: 0.0,
        image_error_px,
        inliers: 20,
        age_us: 0,
        flags: MeasurementFlags::valid(),
    }
}

/// A controller driven tick by tick with a scripted camera; the link is kept alive unless
/// `link_alive` is false.
pub struct Bench {
    pub c: Controller,
    pub now_us: u64,
    pub ticks: u64,
    pub seq: u32,
    pub last_camera_us: u64,
    pub link_alive: bool,
    /// With encoders: the wheels turn this fraction of their command (1: as commanded), and
    /// the controller gets that travel ([`Controller::tick_with_odometry`]). None: no encoders.
    pub wheel_scale: Option<f32>,
    /// The command of the last tick, held by the wheels until this one.
    pub last_cmd: WheelCommand,
}

impl Bench {
    pub fn new(params: ControlParams, segments: &[Segment]) -> Self {
        let mut c = Controller::new();
        c.configure(params).unwrap();
        for s in segments {
            c.push_segment(*s).unwrap();
        }
        assert_eq!(c.state(), ControllerState::Ready);
        assert!(c.start(0));
        Self {
            c,
            now_us: 0,
            ticks: 0,
            seq: 0,
            last_camera_us: 0,
            link_alive: true,
            wheel_scale: None,
            last_cmd: WheelCommand::default(),
        }
    }

    pub fn t_s(&self) -> f32 {
        self.now_us as f32 * 1e-6
    }

    /// One tick; `camera(t_segment_s)` gives (m, image error) or None for no frame.
    pub fn tick_with(&mut self, camera: &mut dyn FnMut(f32) -> Option<(f32, f32)>) -> WheelCommand {
        if self.ticks.rem_euclid(CAMERA_EVERY) == 0 {
            if let Some((m, e)) = camera(self.c.status().t_segment_s) {
                self.seq += 1;
                self.last_camera_us = self.now_us;
                let target = self.c.target_index();
                self.c
                    .measurement(&measurement(self.seq, target, m, e), self.now_us);
            }
        }
        if self.link_alive {
            self.c.link_activity(self.now_us);
        }
        let cmd = match self.wheel_scale {
            Some(scale) => {
                let dt_s = if self.ticks == 0 {
                    0.0
                } else {
                    TICK_US as f32 * 1e-6
                };
                let travel = WheelTravel {
                    left_rad: self.last_cmd.left_radps * scale * dt_s,
                    right_rad: self.last_cmd.right_radps * scale * dt_s,
                };
                self.c.tick_with_odometry(self.now_us, travel)
            }
            None => self.c.tick(self.now_us),
        };
        self.last_cmd = cmd;
        self.ticks += 1;
        self.now_us += TICK_US;
        cmd
    }

    /// Ticks until the first switch; returns the segment time of the tick before it and tau.
    pub fn time_of_first_switch(
        &mut self,
        camera: &mut dyn FnMut(f32) -> Option<(f32, f32)>,
    ) -> (f32, f32) {
        let tau_s = self.c.segment_plan().unwrap().tau_s;
        for _ in 0..2_000 {
            let t_before_s = self.c.status().t_segment_s;
            if self.tick_with(camera).switched {
                // The switching tick first advanced the segment time by one tick.
                return (t_before_s + TICK_US as f32 * 1e-6, tau_s);
            }
        }
        panic!("no switch");
    }
}
