//! The robot: a unicycle (1) on two wheels, each turned by its motor model under the duty of the
//! board's motor driver and read by its encoder ([`super::motor`]), with seeded wheel-speed noise
//! (slip the encoders do not see).

use super::motor::{Encoder, Motor, MotorSection};
use super::pose::Pose;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};
use vpf_firmware::odometry::EncoderCounts;

/// Drive geometry of the simulated robot.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Wheels {
    /// Wheel radius r [m].
    pub wheel_radius_m: f64,
    /// Track width b [m].
    pub track_width_m: f64,
}

impl Wheels {
    /// Body speeds of wheel speeds: v = r (w_l + w_r)/2, omega = r (w_r - w_l)/b.
    pub fn body_from_wheels(&self, left_radps: f64, right_radps: f64) -> (f64, f64) {
        let r = self.wheel_radius_m;
        (
            0.5 * r * (left_radps + right_radps),
            r * (right_radps - left_radps) / self.track_width_m,
        )
    }
}

/// Imperfections of the ground contact.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct PlantConfig {
    /// Standard deviation of Gaussian noise added to each wheel's ground speed at each step
    /// [rad/s]: slip the encoders do not see.
    pub wheel_noise_radps: f64,
}

/// One wheel: its motor and its encoder.
#[derive(Clone, Copy, Debug)]
struct Wheel {
    motor: Motor,
    encoder: Encoder,
}

/// The simulated robot.
#[derive(Clone, Debug)]
pub struct Plant {
    pose: Pose,
    wheels: Wheels,
    left: Wheel,
    right: Wheel,
    noise: Option<Normal<f64>>,
    rng: ChaCha8Rng,
    distance_m: f64,
}

impl Plant {
    /// A robot standing still at `pose`, its wheels driven by the motors of `motor`. `rng`
    /// feeds the wheel noise.
    pub fn new(
        pose: Pose,
        wheels: Wheels,
        config: PlantConfig,
        motor: &MotorSection,
        rng: ChaCha8Rng,
    ) -> Self {
        let noise = if config.wheel_noise_radps > 0.0 {
            Normal::new(0.0, config.wheel_noise_radps).ok()
        } else {
            None
        };
        let wheel = |right| {
            let (motor, encoder) = motor.wheel(right);
            Wheel { motor, encoder }
        };
        Self {
            pose,
            wheels,
            left: wheel(false),
            right: wheel(true),
            noise,
            rng,
            distance_m: 0.0,
        }
    }

    /// True pose.
    pub fn pose(&self) -> Pose {
        self.pose
    }

    /// Distance driven so far [m].
    pub fn distance_m(&self) -> f64 {
        self.distance_m
    }

    /// Wheel speeds (left, right) of the motors [rad/s].
    pub fn wheel_speeds_radps(&self) -> (f64, f64) {
        (
            self.left.motor.speed_radps(),
            self.right.motor.speed_radps(),
        )
    }

    /// Wheel angles (left, right) turned since the start [rad].
    pub fn wheel_angles_rad(&self) -> (f64, f64) {
        (self.left.motor.angle_rad(), self.right.motor.angle_rad())
    }

    /// What the encoders read now.
    pub fn encoder_counts(&self) -> EncoderCounts {
        EncoderCounts {
            left: self.left.encoder.count(self.left.motor.angle_rad()),
            right: self.right.encoder.count(self.right.motor.angle_rad()),
        }
    }

    /// Advances by `dt_s` with the duties (left, right) of the motor drivers: the motors, the
    /// noise, then the exact integration of (1) at the mean body speeds of the step.
    pub fn step(&mut self, left_duty: f64, right_duty: f64, dt_s: f64) {
        if dt_s.is_nan() || dt_s <= 0.0 {
            return;
        }
        let (l0, r0) = self.wheel_angles_rad();
        self.left.motor.step(finite_or_zero(left_duty), dt_s);
        self.right.motor.step(finite_or_zero(right_duty), dt_s);
        self.move_body(l0, r0, dt_s);
    }

    /// Advances by `dt_s` with the wheels turning at the given speeds [rad/s] (no motor model):
    /// for a world whose wheel motion is known only as a command (a real MCU's telemetry).
    pub fn step_wheel_speeds(&mut self, left_radps: f64, right_radps: f64, dt_s: f64) {
        if dt_s.is_nan() || dt_s <= 0.0 {
            return;
        }
        let (l0, r0) = self.wheel_angles_rad();
        self.left.motor.turn(finite_or_zero(left_radps), dt_s);
        self.right.motor.turn(finite_or_zero(right_radps), dt_s);
        self.move_body(l0, r0, dt_s);
    }

    /// Moves the body by what the wheels turned since (`l0`, `r0`) over `dt_s`.
    fn move_body(&mut self, l0: f64, r0: f64, dt_s: f64) {
        let (l1, r1) = self.wheel_angles_rad();
        // The mean wheel speeds over the step: the pose moves by what the wheels turned.
        let (mut wl, mut wr) = ((l1 - l0) / dt_s, (r1 - r0) / dt_s);
        if let Some(n) = self.noise {
            wl += n.sample(&mut self.rng);
            wr += n.sample(&mut self.rng);
        }
        let (v, omega) = self.wheels.body_from_wheels(wl, wr);
        self.pose = integrate(self.pose, v, omega, dt_s);
        self.distance_m += v.abs() * dt_s;
    }
}

fn finite_or_zero(x: f64) -> f64 {
    if x.is_finite() {
        x
    } else {
        0.0
    }
}

/// Exact solution of (1) for constant v and omega over dt.
pub fn integrate(p: Pose, v_mps: f64, omega_radps: f64, dt_s: f64) -> Pose {
    let dphi = omega_radps * dt_s;
    let phi1 = p.phi_rad + dphi;
    if dphi.abs() < 1e-9 {
        // Straight (midpoint heading keeps second order).
        let pm = p.phi_rad + 0.5 * dphi;
        Pose::new(
            p.x_m - v_mps * dt_s * pm.sin(),
            p.y_m + v_mps * dt_s * pm.cos(),
            phi1,
        )
    } else {
        let r = v_mps / omega_radps;
        Pose::new(
            p.x_m + r * (phi1.cos() - p.phi_rad.cos()),
            p.y_m + r * (phi1.sin() - p.phi_rad.sin()),
            phi1,
        )
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use std::f64::consts::PI;

    const W: Wheels = Wheels {
        wheel_radius_m: 0.1,
        track_width_m: 0.4,
    };

    /// Ideal motors of 10 rad/s at full duty: the duty times 10 is the wheel speed.
    fn plant(cfg: PlantConfig) -> Plant {
        Plant::new(
            Pose::default(),
            W,
            cfg,
            &MotorSection::ideal(10.0),
            ChaCha8Rng::seed_from_u64(1),
        )
    }

    #[test]
    fn equal_wheels_drive_straight_along_plus_y() {
        let mut p = plant(PlantConfig::default());
        for _ in 0..100 {
            p.step(0.2, 0.2, 0.01);
        }
        // v = 0.1 * 2 = 0.2 m/s for 1 s.
        let q = p.pose();
        assert!(q.x_m.abs() < 1e-12 && (q.y_m - 0.2).abs() < 1e-12 && q.phi_rad.abs() < 1e-12);
        assert!((p.distance_m() - 0.2).abs() < 1e-12);
    }

    #[test]
    fn faster_right_wheel_turns_left_on_a_circle() {
        let mut p = plant(PlantConfig::default());
        // w_l = 1, w_r = 3: v = 0.2, omega = 0.1 * 2 / 0.4 = 0.5 rad/s, radius 0.4 m.
        let steps = (PI / 0.5 / 0.001).round() as usize; // half a turn
        for _ in 0..steps {
            p.step(0.1, 0.3, 0.001);
        }
        let q = p.pose();
        assert!((q.phi_rad - PI).abs() < 1e-3);
        // Half a left turn from the origin heading +y ends at (-0.8, 0).
        assert!((q.x_m + 0.8).abs() < 1e-3 && q.y_m.abs() < 1e-3, "{q:?}");
    }

    #[test]
    fn the_pose_follows_the_motor_lag_not_the_duty() {
        let motor = MotorSection {
            time_constant_s: 0.1,
            coulomb_friction_duty: 0.0,
            viscous_friction_duty_per_radps: 0.0,
            ..MotorSection::ideal(10.0)
        };
        let mut p = Plant::new(
            Pose::default(),
            W,
            PlantConfig::default(),
            &motor,
            ChaCha8Rng::seed_from_u64(1),
        );
        for _ in 0..100 {
            p.step(0.1, 0.1, 0.001);
        }
        // After one time constant the wheels turn at 1 - e^-1 of 1 rad/s, and have turned
        // 0.1 e^-1 rad: the robot drove r times that.
        let (l, r) = p.wheel_speeds_radps();
        assert!((l - (1.0 - (-1.0f64).exp())).abs() < 1e-9 && (l - r).abs() < 1e-12);
        let turned = 0.1 * (-1.0f64).exp();
        assert!((p.pose().y_m - 0.1 * turned).abs() < 1e-9, "{:?}", p.pose());
    }

    #[test]
    fn the_encoders_read_the_wheel_angles() {
        let mut p = plant(PlantConfig::default());
        for _ in 0..100 {
            p.step(0.1, -0.2, 0.01);
        }
        // 1 rad and -2 rad at 65536 counts per turn.
        let c = p.encoder_counts();
        let per_rad = 65536.0 / std::f64::consts::TAU;
        assert_eq!(c.left, (1.0f64 * per_rad).floor() as i32);
        assert_eq!(c.right, (-2.0f64 * per_rad).floor() as i32);
    }

    #[test]
    fn wheel_noise_is_seeded() {
        let cfg = PlantConfig {
            wheel_noise_radps: 0.2,
        };
        let run = |seed| {
            let mut p = Plant::new(
                Pose::default(),
                W,
                cfg,
                &MotorSection::ideal(10.0),
                ChaCha8Rng::seed_from_u64(seed),
            );
            for _ in 0..500 {
                p.step(0.2, 0.2, 0.01);
            }
            p.pose()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
        // Noise bends the straight line.
        assert!(run(3).x_m.abs() > 1e-6);
    }
}
