//! The whole loop with the wheels in it: the firmware's odometry comes from the encoders the
//! motor model turns, so when the wheels do not do what they are told, the controller's distance
//! follows the wheels. A controller that counted its own command would fail these tests.

use std::cell::RefCell;
use std::rc::Rc;

use vpf_firmware::node::MeasurementStats;
use vpf_firmware::odometry::EncoderCounts;
use vpf_host::sim::mcu::{Mcu, McuTick};
use vpf_host::sim::motor::MotorSection;
use vpf_host::sim::run::{prepare, run_prepared, RunOptions, RunOutput};
use vpf_host::sim::sim_board::SimBoard;
use vpf_protocol::DecodeStats;
use vpf_tests::builtin_world;

/// What the controller reported of its distance.
#[derive(Clone, Copy, Debug, Default)]
struct Watch {
    /// The controller's odometry after the last tick [m].
    odometry_m: f64,
    /// The integral of the commanded v [m].
    commanded_m: f64,
    last_us: Option<u64>,
    last_v_mps: f64,
    /// Control ticks, and runs of the speed loop between them.
    ticks: u64,
    speed_runs: u64,
    /// Time of the last tick or run, and the largest time between two of them [us].
    last_run_us: u64,
    max_run_gap_us: u64,
}

/// The simulated board, watched.
struct Watched {
    board: SimBoard,
    watch: Rc<RefCell<Watch>>,
}

impl Mcu for Watched {
    fn receive(&mut self, bytes: &[u8], now_us: u64) {
        self.board.receive(bytes, now_us);
    }
    fn tick(&mut self, now_us: u64, encoders: EncoderCounts) -> McuTick {
        let tick = self.board.tick(now_us, encoders);
        let mut w = self.watch.borrow_mut();
        w.ticks += 1;
        w.max_run_gap_us = w.max_run_gap_us.max(now_us - w.last_run_us);
        w.last_run_us = now_us;
        if let Some(last_us) = w.last_us {
            w.commanded_m += w.last_v_mps * (now_us - last_us) as f64 * 1e-6;
        }
        w.last_us = Some(now_us);
        w.last_v_mps = tick.probe.v_mps;
        w.odometry_m = tick
            .probe
            .odometry_m
            .expect("the simulated board reports it");
        tick
    }
    fn speed_loop_runs(&self) -> u16 {
        self.board.speed_loop_runs()
    }
    fn speed_loop_run(&mut self, now_us: u64, encoders: EncoderCounts) -> Option<(f64, f64)> {
        let mut w = self.watch.borrow_mut();
        w.speed_runs += 1;
        w.max_run_gap_us = w.max_run_gap_us.max(now_us - w.last_run_us);
        w.last_run_us = now_us;
        self.board.speed_loop_run(now_us, encoders)
    }
    fn poll_tx(&mut self, out: &mut [u8]) -> usize {
        self.board.poll_tx(out)
    }
    fn decode_stats(&self) -> DecodeStats {
        self.board.decode_stats()
    }
    fn measurement_stats(&self) -> MeasurementStats {
        self.board.measurement_stats()
    }
}

fn run_with(motor: MotorSection) -> (RunOutput, Watch) {
    let mut world = builtin_world("paper-6.2-rt");
    world.scenario.motor = motor;
    let setup = prepare(
        &world,
        &RunOptions {
            seed: Some(1),
            max_keys: Some(6),
            pixel_sigma_px: None,
        },
    )
    .unwrap();
    let watch = Rc::new(RefCell::new(Watch::default()));
    let board = Watched {
        board: SimBoard::new(&motor),
        watch: Rc::clone(&watch),
    };
    let out = run_prepared(&world, &setup, board).unwrap();
    let w = *watch.borrow();
    (out, w)
}

#[test]
fn with_weak_motors_the_odometry_follows_the_wheels_not_the_command() {
    // 30 % of the torque: at full duty the wheels reach 15 (0.3 - 0.02) / 1.03 = 4.1 rad/s
    // (0.34 m/s), below the 4.85 rad/s of the segments' 0.4 m/s.
    let weak = MotorSection {
        left_strength: 0.3,
        right_strength: 0.3,
        ..MotorSection::default()
    };
    let (out, w) = run_with(weak);
    // The speed loop at its own rate: 10 runs per 100 Hz control period, 1 ms apart.
    assert!(w.ticks > 1000, "{w:?}");
    assert!(w.speed_runs.abs_diff(9 * w.ticks) <= 9, "{w:?}");
    assert_eq!(w.max_run_gap_us, 1000, "{w:?}");
    let m = &out.metrics;
    let truth_m = m.distance_m;
    eprintln!(
        "weak motors: odometry {:.3} m, command {:.3} m, true {truth_m:.3} m; completed {}",
        w.odometry_m, w.commanded_m, m.completed
    );
    assert!(truth_m > 5.0, "{m:?}");
    // The encoders' distance is the true one within 0.5 % (counts, the last tick's travel).
    assert!(
        (w.odometry_m - truth_m).abs() < 0.005 * truth_m,
        "odometry {} vs {truth_m}",
        w.odometry_m
    );
    // The command promised clearly more.
    assert!(
        w.commanded_m > 1.05 * truth_m,
        "command {} vs {truth_m}",
        w.commanded_m
    );
    // The route is still followed, only slower.
    assert!(m.key_images_reached >= 5, "{m:?}");
}

#[test]
fn an_encoder_that_reads_two_percent_far_shows_in_the_odometry() {
    let (nominal, w_nominal) = run_with(MotorSection::default());
    let truth_m = nominal.metrics.distance_m;
    let ratio = w_nominal.odometry_m / truth_m;
    eprintln!("default wheels: odometry / true distance {ratio:.5}");
    assert!((ratio - 1.0).abs() < 0.002, "{ratio}");
    // The right encoder reads 2 % far: the speed loop holds the right wheel 2 % slow, and the
    // odometry (the mean of both wheels) reads 1 % more than the robot drove.
    let biased = MotorSection {
        right_encoder_scale: 1.02,
        ..MotorSection::default()
    };
    let (out, w) = run_with(biased);
    let ratio = w.odometry_m / out.metrics.distance_m;
    eprintln!("right encoder 2 % far: odometry / true distance {ratio:.5}");
    assert!((ratio - 1.01).abs() < 0.003, "{ratio}");
    // The camera keeps the robot on the path all the same.
    assert!(out.metrics.key_images_reached >= 5, "{:?}", out.metrics);
}
