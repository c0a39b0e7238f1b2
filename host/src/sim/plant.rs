//! The robot: a unicycle (1) driven by wheel speed commands through the differential-drive
//! geometry, with an optional first-order motor lag and seeded wheel-speed noise.

use super::pose::Pose;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};
use serde::{Deserialize, Serialize};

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

/// Actuator imperfections.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize, Default)]
#[serde(deny_unknown_fields, default)]
pub struct PlantConfig {
    /// First-order motor time constant [s]; 0 applies commands at once.
    pub motor_tau_s: f64,
    /// Standard deviation of Gaussian noise added to each wheel speed at each step [rad/s].
    pub wheel_noise_radps: f64,
}

/// The simulated robot.
#[derive(Clone, Debug)]
pub struct Plant {
    pose: Pose,
    wheels: Wheels,
    config: PlantConfig,
    left_radps: f64,
    right_radps: f64,
    noise: Option<Normal<f64>>,
    rng: ChaCha8Rng,
    distance_m: f64,
}

impl Plant {
    /// A robot standing still at `pose`. `rng` feeds the wheel noise.
    pub fn new(pose: Pose, wheels: Wheels, config: PlantConfig, rng: ChaCha8Rng) -> Self {
        let noise = if config.wheel_noise_radps > 0.0 {
            Normal::new(0.0, config.wheel_noise_radps).ok()
        } else {
            None
        };
        Self {
            pose,
            wheels,
            config,
            left_radps: 0.0,
            right_radps: 0.0,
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

    /// Actual wheel speeds (left, right) [rad/s], after the motor lag.
    pub fn wheel_speeds_radps(&self) -> (f64, f64) {
        (self.left_radps, self.right_radps)
    }

    /// Advances by `dt_s` with commanded wheel speeds: motor lag, noise, then the exact
    /// integration of (1) at constant (v, omega) over the step.
    pub fn step(&mut self, cmd_left_radps: f64, cmd_right_radps: f64, dt_s: f64) {
        if dt_s.is_nan() || dt_s <= 0.0 {
            return;
        }
        let (cl, cr) = (
            finite_or_zero(cmd_left_radps),
            finite_or_zero(cmd_right_radps),
        );
        if self.config.motor_tau_s > 0.0 {
            let a = 1.0 - (-dt_s / self.config.motor_tau_s).exp();
            self.left_radps += a * (cl - self.left_radps);
            self.right_radps += a * (cr - self.right_radps);
        } else {
            self.left_radps = cl;
            self.right_radps = cr;
        }
        let (mut wl, mut wr) = (self.left_radps, self.right_radps);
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

    fn plant(cfg: PlantConfig) -> Plant {
        Plant::new(Pose::default(), W, cfg, ChaCha8Rng::seed_from_u64(1))
    }

    #[test]
    fn equal_wheels_drive_straight_along_plus_y() {
        let mut p = plant(PlantConfig::default());
        for _ in 0..100 {
            p.step(2.0, 2.0, 0.01);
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
            p.step(1.0, 3.0, 0.001);
        }
        let q = p.pose();
        assert!((q.phi_rad - PI).abs() < 1e-3);
        // Half a left turn from the origin heading +y ends at (-0.8, 0).
        assert!((q.x_m + 0.8).abs() < 1e-3 && q.y_m.abs() < 1e-3, "{q:?}");
    }

    #[test]
    fn motor_lag_is_first_order() {
        let mut p = plant(PlantConfig {
            motor_tau_s: 0.1,
            wheel_noise_radps: 0.0,
        });
        for _ in 0..100 {
            p.step(1.0, 1.0, 0.001);
        }
        // After one time constant: 1 - e^-1.
        let (l, r) = p.wheel_speeds_radps();
        assert!((l - (1.0 - (-1.0f64).exp())).abs() < 1e-9 && (l - r).abs() < 1e-12);
    }

    #[test]
    fn wheel_noise_is_seeded() {
        let cfg = PlantConfig {
            motor_tau_s: 0.0,
            wheel_noise_radps: 0.2,
        };
        let run = |seed| {
            let mut p = Plant::new(Pose::default(), W, cfg, ChaCha8Rng::seed_from_u64(seed));
            for _ in 0..500 {
                p.step(2.0, 2.0, 0.01);
            }
            p.pose()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
        // Noise bends the straight line.
        assert!(run(3).x_m.abs() > 1e-6);
    }
}
