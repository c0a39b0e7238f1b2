//! Test harness: an exact planar TT measurement model (method.md §3.2) and a unicycle (method.md §1)
//! closing the loop around the firmware's `Controller`.
#![allow(dead_code)]

pub mod bench;

use vpf_firmware::{Controller, WheelCommand};
use vpf_protocol::{ControlParams, ControllerState, Measurement, MeasurementFlags, Segment};

/// A planar pose (x, y, phi); phi = 0 drives along +y, phi > 0 is to the left.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub x: f64,
    pub y: f64,
    pub phi: f64,
}

impl Pose {
    pub fn new(x: f64, y: f64, phi: f64) -> Self {
        Self { x, y, phi }
    }

    /// This pose expressed in the frame of `frame` (frame at the origin, heading +y).
    pub fn in_frame_of(&self, frame: &Pose) -> Pose {
        let (dx, dy) = (self.x - frame.x, self.y - frame.y);
        let (s, c) = frame.phi.sin_cos();
        Pose::new(
            dx * c + dy * s,
            -dx * s + dy * c,
            wrap(self.phi - frame.phi),
        )
    }

    /// The origin of the target frame seen from a camera at this pose given in that frame:
    /// (t_x lateral right, t_y forward), method.md §3.2.
    pub fn target_seen(&self) -> (f64, f64) {
        let (s, c) = self.phi.sin_cos();
        (-self.x * c - self.y * s, self.x * s - self.y * c)
    }

    pub fn distance(&self, other: &Pose) -> f64 {
        (self.x - other.x).hypot(self.y - other.y)
    }

    /// Exact unicycle step (method.md §1): x' = -v sin phi, y' = v cos phi, phi' = omega.
    pub fn step(&mut self, v: f64, omega: f64, dt: f64) {
        if omega.abs() < 1e-9 {
            self.x -= v * self.phi.sin() * dt;
            self.y += v * self.phi.cos() * dt;
        } else {
            let phi1 = self.phi + omega * dt;
            self.x += v / omega * (phi1.cos() - self.phi.cos());
            self.y += v / omega * (phi1.sin() - self.phi.sin());
            self.phi = phi1;
        }
        self.phi = wrap(self.phi);
    }
}

pub fn wrap(a: f64) -> f64 {
    let mut a = a % std::f64::consts::TAU;
    if a > std::f64::consts::PI {
        a -= std::f64::consts::TAU;
    } else if a <= -std::f64::consts::PI {
        a += std::f64::consts::TAU;
    }
    a
}

/// TT measurement (m, f2) of the segment (previous key -> target key) for the robot at `robot`:
/// m = t_x2 / (-t_y1), f2 = t_y2 / (-t_y1) (method.md §3.2).
pub fn tt_measurement(previous_key: &Pose, target_key: &Pose, robot: &Pose) -> (f64, f64) {
    let (_, t_y1) = previous_key.in_frame_of(target_key).target_seen();
    let (t_x2, t_y2) = robot.in_frame_of(target_key).target_seen();
    (t_x2 / -t_y1, t_y2 / -t_y1)
}

/// Key-image curvature m_ki = t_x / t_y of key `key` seen from `previous_key` (method.md §3.3).
pub fn m_ki(previous_key: &Pose, key: &Pose) -> f64 {
    let (t_x, t_y) = previous_key.in_frame_of(key).target_seen();
    t_x / t_y
}

/// Keys on a left arc of radius `radius_m` starting at the origin heading +y, `spacings_m` apart.
pub fn arc_keys(radius_m: f64, spacings_m: &[f64]) -> Vec<Pose> {
    let mut s = 0.0;
    let mut keys = vec![Pose::new(0.0, 0.0, 0.0)];
    for d in spacings_m {
        s += d;
        let theta = s / radius_m;
        keys.push(Pose::new(
            -radius_m + radius_m * theta.cos(),
            radius_m * theta.sin(),
            theta,
        ));
    }
    keys
}

/// Deterministic N(0, 1) samples (xorshift + Box-Muller), so runs are reproducible.
pub struct Gauss(u64);

impl Gauss {
    pub fn new(seed: u64) -> Self {
        Self(seed.max(1))
    }
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 << 13;
        self.0 ^= self.0 >> 7;
        self.0 ^= self.0 << 17;
        ((self.0 >> 11) as f64 + 0.5) / (1u64 << 53) as f64
    }
    pub fn sample(&mut self) -> f64 {
        let (u1, u2) = (self.uniform(), self.uniform());
        (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
    }
}

/// One controller tick as recorded by [`RouteSim`].
#[derive(Clone, Copy, Debug)]
pub struct Sample {
    pub t_s: f64,
    pub target: u16,
    pub state: ControllerState,
    pub cmd: WheelCommand,
    pub t_segment_s: f32,
    pub tau_s: f32,
    pub m_true: f64,
    pub m_d: f32,
    pub omega_t: f32,
    pub omega_law: f32,
    pub pose: Pose,
}

/// Closed loop: key poses, the controller, a camera at `camera_hz` producing exact TT
/// measurements (plus optional noise on m) against the current target, and a unicycle.
pub struct RouteSim {
    pub keys: Vec<Pose>,
    pub controller: Controller,
    pub pose: Pose,
    pub now_us: u64,
    pub tick_us: u64,
    pub camera_period_us: u64,
    pub next_camera_us: u64,
    pub seq: u32,
    pub m_noise: f64,
    pub noise: Gauss,
    pub px_per_m: f64,
    pub log: Vec<Sample>,
}

impl RouteSim {
    /// Configures `params`, streams every segment of `keys` (key 0 is the start) and starts.
    pub fn new(params: ControlParams, keys: Vec<Pose>, start: Pose) -> Self {
        let mut controller = Controller::new();
        controller.configure(params).expect("valid params");
        for i in 1..keys.len() {
            let segment = Segment {
                index: i as u16,
                m_ki: m_ki(&keys[i - 1], &keys[i]) as f32,
                taught_distance_m: 1.5,
                rotation_rad: 0.0,
                last: i + 1 == keys.len(),
            };
            controller.push_segment(segment).expect("plan has room");
        }
        assert!(controller.start(0));
        Self {
            keys,
            controller,
            pose: start,
            now_us: 0,
            tick_us: 1_000_000 / u64::from(params.tick_hz),
            camera_period_us: 33_333,
            next_camera_us: 0,
            seq: 0,
            m_noise: 0.0,
            noise: Gauss::new(7),
            px_per_m: 100.0,
            log: Vec::new(),
        }
    }

    /// The measurement the camera gives now against key `target`.
    pub fn measure(&mut self, target: u16) -> Measurement {
        let t = usize::from(target).min(self.keys.len() - 1);
        let (m, f2) = tt_measurement(&self.keys[t.max(1) - 1], &self.keys[t], &self.pose);
        self.seq += 1;
        Measurement {
            seq: self.seq,
            target_index: target,
            m: (m + self.m_noise * self.noise.sample()) as f32,
            f2: f2 as f32,
            f1_times_d: 0.0,
            image_error_px: (self.px_per_m * self.pose.distance(&self.keys[t])) as f32,
            inliers: 12,
            age_us: 0,
            flags: MeasurementFlags::valid(),
        }
    }

    /// One tick: camera frame if due, link heartbeat, controller tick, unicycle step.
    pub fn step(&mut self) -> Sample {
        if self.now_us >= self.next_camera_us {
            self.next_camera_us += self.camera_period_us;
            let target = self.controller.target_index();
            let m = self.measure(target);
            self.controller.measurement(&m, self.now_us);
        }
        self.controller.link_activity(self.now_us);
        let cmd = self.controller.tick(self.now_us);
        let status = *self.controller.status();
        let target = status.target_index;
        let t = usize::from(target).clamp(1, self.keys.len() - 1);
        let (m_true, _) = tt_measurement(&self.keys[t - 1], &self.keys[t], &self.pose);
        let sample = Sample {
            t_s: self.now_us as f64 * 1e-6,
            target,
            state: status.state,
            cmd,
            t_segment_s: status.t_segment_s,
            tau_s: self.controller.segment_plan().map_or(0.0, |p| p.tau_s),
            m_true,
            m_d: status.m_d,
            omega_t: status.omega_t_radps,
            omega_law: status.omega_law_radps,
            pose: self.pose,
        };
        let dt = self.tick_us as f64 * 1e-6;
        self.pose
            .step(f64::from(cmd.v_mps), f64::from(cmd.omega_radps), dt);
        self.now_us += self.tick_us;
        self.log.push(sample);
        sample
    }

    /// Steps until the controller is no longer running or `max_s` elapsed.
    pub fn run(&mut self, max_s: f64) {
        while (self.now_us as f64) * 1e-6 < max_s {
            let s = self.step();
            if !matches!(s.state, ControllerState::Running) && s.cmd.v_mps == 0.0 {
                break;
            }
        }
    }
}
