//! The firmware's wheel speed loop through the motor model, and the odometry from the encoder
//! counts against the plant's ground truth.

use super::*;
use crate::sim::plant::{Plant, PlantConfig, Wheels};
use crate::sim::pose::Pose;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use vpf_firmware::odometry::body_travel;
use vpf_protocol::DriveParams;

/// The controller's default tick [s].
const TICK_S: f64 = 0.01;
/// Runs of the speed loop per tick at the default `[motor] speed_loop_hz` (one plant step each).
const SUBSTEPS: usize = 10;

/// One wheel of a board on the default `[motor]`, driving its own model.
struct Rig {
    wheel: BoardWheel,
    motor: crate::sim::motor::Motor,
    encoder: crate::sim::motor::Encoder,
}

impl Rig {
    fn new(section: &MotorSection) -> Self {
        let (motor, encoder) = section.wheel(false);
        Self {
            wheel: BoardWheel::new(section),
            motor,
            encoder,
        }
    }

    /// One tick toward `target_radps`: at each run of the speed loop the encoder in, the
    /// loop, the duty held until the next run.
    fn tick(&mut self, target_radps: f32) {
        let run_s = TICK_S / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            self.wheel
                .pins
                .count
                .set(self.encoder.count(self.motor.angle_rad()));
            let _ = self.wheel.servo.update(target_radps, run_s as f32);
            let duty = self.wheel.pins.signed_duty();
            self.motor.step(duty, run_s);
        }
    }
}

#[test]
fn the_speed_loop_tracks_a_step_through_the_motor_model() {
    let section = MotorSection::default();
    let mut rig = Rig::new(&section);
    let target = 4.0;
    let mut peak = 0.0f64;
    let mut speeds = Vec::new();
    for _ in 0..100 {
        rig.tick(target as f32);
        peak = peak.max(rig.motor.speed_radps());
        speeds.push(rig.motor.speed_radps());
    }
    // Within 2 % from 50 ms on (2.5 motor time constants), overshoot under 5 %, and the mean
    // of the last 0.5 s within 0.5 % despite the friction the feedforward does not know.
    for (k, w) in speeds.iter().enumerate().skip(4) {
        assert!((w - target).abs() < 0.02 * target, "tick {k}: {w}");
    }
    assert!(peak < 1.05 * target, "overshoot {peak}");
    let tail = &speeds[50..];
    let mean = tail.iter().sum::<f64>() / tail.len() as f64;
    assert!((mean - target).abs() < 0.005 * target, "mean {mean}");
    // Without the integral the friction leaves an error: c / (kp + (1 + omega_free b) /
    // omega_free) = 0.06 rad/s, 1.5 %.
    let mut p_only = Rig::new(&MotorSection {
        speed_ki: 0.0,
        ..section
    });
    for _ in 0..100 {
        p_only.tick(target as f32);
    }
    assert!(p_only.motor.speed_radps() < 0.99 * target);
}

#[test]
fn a_weaker_motor_is_held_at_speed_until_the_duty_runs_out() {
    let weak = MotorSection {
        left_strength: 0.6,
        ..MotorSection::default()
    };
    let mut rig = Rig::new(&weak);
    for _ in 0..200 {
        rig.tick(4.0);
    }
    assert!(
        (rig.motor.speed_radps() - 4.0).abs() < 0.04,
        "{:?}",
        rig.motor
    );
    // 12 rad/s is beyond what 60 % of the torque reaches at full duty: the wheel saturates at
    // omega_free (0.6 - c) / (1 + omega_free b).
    for _ in 0..200 {
        rig.tick(12.0);
    }
    let limit = 15.0 * (0.6 - 0.02) / (1.0 + 15.0 * 0.002);
    assert!(
        (rig.motor.speed_radps() - limit).abs() < 0.01,
        "{:?}",
        rig.motor
    );
}

#[test]
fn odometry_from_the_counts_follows_the_true_route() {
    let section = MotorSection::default();
    let wheels = Wheels {
        wheel_radius_m: 0.0825,
        track_width_m: 0.33,
    };
    let drive = DriveParams::default();
    let mut plant = Plant::new(
        Pose::default(),
        wheels,
        PlantConfig::default(),
        &section,
        ChaCha8Rng::seed_from_u64(1),
    );
    let mut left = BoardWheel::new(&section);
    let mut right = BoardWheel::new(&section);
    let mut odometry = WheelOdometry::new(section.counts_per_rev);
    let (mut x, mut y, mut phi, mut odometry_m) = (0.0f64, 0.0f64, 0.0f64, 0.0f64);
    // 60 s: straight, a left arc, a right arc, with speed changes.
    for k in 0..6000 {
        let t = k as f64 * TICK_S;
        let (v, omega) = match (t / 10.0) as u32 {
            0 | 3 => (0.3, 0.0),
            1 => (0.25, 0.4),
            2 => (0.35, -0.3),
            4 => (0.2, 0.8),
            _ => (0.4, -0.1),
        };
        let target_l = (v - omega * 0.165) / 0.0825;
        let target_r = (v + omega * 0.165) / 0.0825;
        let counts = plant.encoder_counts();
        left.pins.count.set(counts.left);
        right.pins.count.set(counts.right);
        let travel = odometry.update(counts);
        let b = body_travel(&drive, travel);
        let (ds, dphi) = (f64::from(b.distance_m), f64::from(b.heading_rad));
        x -= ds * (phi + 0.5 * dphi).sin();
        y += ds * (phi + 0.5 * dphi).cos();
        phi += dphi;
        odometry_m += ds;
        let run_s = TICK_S / SUBSTEPS as f64;
        for run in 0..SUBSTEPS {
            if run > 0 {
                let counts = plant.encoder_counts();
                left.pins.count.set(counts.left);
                right.pins.count.set(counts.right);
            }
            let _ = left.servo.update(target_l as f32, run_s as f32);
            let _ = right.servo.update(target_r as f32, run_s as f32);
            plant.step(left.pins.signed_duty(), right.pins.signed_duty(), run_s);
        }
    }
    let truth = plant.pose();
    let distance_m = plant.distance_m();
    // The last tick's travel is not read yet: at most 0.4 m/s * 10 ms behind, plus a count.
    eprintln!(
        "odometry {odometry_m:.4} m, truth {distance_m:.4} m; pose ({x:.3}, {y:.3}, {phi:.4}) vs {truth:?}"
    );
    assert!(distance_m > 15.0);
    assert!(
        (odometry_m - distance_m).abs() < 0.005,
        "{odometry_m} vs {distance_m}"
    );
    let position_error_m = ((x - truth.x_m).powi(2) + (y - truth.y_m).powi(2)).sqrt();
    assert!(position_error_m < 0.02, "{position_error_m}");
    assert!((phi - truth.phi_rad).abs() < 0.01);
}

#[test]
fn a_zero_target_rests_the_wheel_without_hunting() {
    let mut rig = Rig::new(&MotorSection::default());
    for _ in 0..100 {
        rig.tick(3.0);
    }
    for _ in 0..20 {
        rig.tick(0.0);
    }
    assert_eq!(rig.wheel.pins.signed_duty(), 0.0);
    assert_eq!(rig.motor.speed_radps(), 0.0);
    let angle = rig.motor.angle_rad();
    for _ in 0..500 {
        rig.tick(0.0);
    }
    assert_eq!(rig.motor.angle_rad(), angle);
}

/// One wheel on the default `[motor]` whose speed loop runs at `speed_loop_hz`, the plant
/// sub-stepped at each run, for `t_s` toward `target_radps`: the wheel speed every millisecond.
fn step_response(
    section: &MotorSection,
    speed_loop_hz: u32,
    target_radps: f32,
    t_s: f64,
) -> Vec<f64> {
    let mut rig = Rig::new(section);
    let run_s = 1.0 / f64::from(speed_loop_hz);
    let per_ms = (1e-3 / run_s).max(1.0) as usize;
    let steps_per_run = ((run_s / 1e-3).round() as usize).max(1);
    let mut speeds = Vec::new();
    let runs = (t_s / run_s).round() as usize;
    for k in 0..runs {
        rig.wheel
            .pins
            .count
            .set(rig.encoder.count(rig.motor.angle_rad()));
        let _ = rig.wheel.servo.update(target_radps, run_s as f32);
        let duty = rig.wheel.pins.signed_duty();
        for _ in 0..steps_per_run {
            rig.motor.step(duty, run_s / steps_per_run as f64);
            if per_ms == 1 {
                speeds.push(rig.motor.speed_radps());
            }
        }
        if per_ms > 1 && (k + 1) % per_ms == 0 {
            speeds.push(rig.motor.speed_radps());
        }
    }
    speeds
}

#[test]
fn the_speed_loop_tracks_a_step_at_its_own_rate_and_not_at_the_control_rate() {
    let section = MotorSection::default();
    let target = 4.0;
    let bound = |speeds: &[f64]| -> Result<(), String> {
        // Within 2 % from 15 ms on (0.8 motor time constants), overshoot under 3 %, the mean of
        // the last 100 ms within 0.5 %.
        let peak = speeds.iter().copied().fold(0.0, f64::max);
        if peak > 1.03 * target {
            return Err(format!("overshoot to {peak}"));
        }
        if let Some((ms, w)) = speeds
            .iter()
            .enumerate()
            .skip(15)
            .find(|(_, w)| (*w - target).abs() > 0.02 * target)
        {
            return Err(format!("{w} at {ms} ms"));
        }
        let tail = &speeds[speeds.len() - 100..];
        let mean = tail.iter().sum::<f64>() / tail.len() as f64;
        if (mean - target).abs() > 0.005 * target {
            return Err(format!("mean {mean}"));
        }
        Ok(())
    };
    let at_rate = step_response(&section, section.speed_loop_hz, target as f32, 0.3);
    assert_eq!(at_rate.len(), 300);
    bound(&at_rate).unwrap();
    // The same gains run at the control rate (100 Hz) break the bound.
    let at_tick = step_response(&section, 100, target as f32, 0.3);
    assert!(bound(&at_tick).is_err());
}
