//! The MCU step of the closed loop is swappable: any [`Mcu`] runs behind the simulated link. A
//! board that relays the firmware but never drives its wheels runs the plan to its end on the
//! switching timer and reaches nothing, and the metrics say so.

use vpf_firmware::node::MeasurementStats;
use vpf_firmware::odometry::EncoderCounts;
use vpf_host::sim::mcu::{Mcu, McuTick};
use vpf_host::sim::run::{prepare, run, run_prepared, RunOptions};
use vpf_host::sim::sim_board::SimBoard;
use vpf_protocol::DecodeStats;
use vpf_tests::builtin_world;

/// The simulated board with its motor outputs cut.
struct StalledWheels(SimBoard);

impl Mcu for StalledWheels {
    fn receive(&mut self, bytes: &[u8], now_us: u64) {
        Mcu::receive(&mut self.0, bytes, now_us);
    }
    fn tick(&mut self, now_us: u64, encoders: EncoderCounts) -> McuTick {
        McuTick {
            left_duty: 0.0,
            right_duty: 0.0,
            ..Mcu::tick(&mut self.0, now_us, encoders)
        }
    }
    fn poll_tx(&mut self, out: &mut [u8]) -> usize {
        Mcu::poll_tx(&mut self.0, out)
    }
    fn decode_stats(&self) -> DecodeStats {
        Mcu::decode_stats(&self.0)
    }
    fn measurement_stats(&self) -> MeasurementStats {
        Mcu::measurement_stats(&self.0)
    }
}

fn options() -> RunOptions {
    RunOptions {
        seed: Some(1),
        max_keys: Some(5),
        pixel_sigma_px: None,
    }
}

#[test]
fn the_simulated_board_as_the_mcu_step_is_the_default_run() {
    let world = builtin_world("paper-6.2-ffrtw");
    let setup = prepare(&world, &options()).unwrap();
    let a = run_prepared(&world, &setup, SimBoard::new(&world.scenario.motor)).unwrap();
    let b = run(&world, &options()).unwrap();
    assert_eq!(a.metrics, b.metrics);
    assert!(a.metrics.completed, "{:?}", a.metrics);
}

#[test]
fn a_board_that_never_drives_completes_nothing() {
    let world = builtin_world("paper-6.2-ffrtw");
    let setup = prepare(&world, &options()).unwrap();
    let m = run_prepared(
        &world,
        &setup,
        StalledWheels(SimBoard::new(&world.scenario.motor)),
    )
    .unwrap()
    .metrics;
    assert!(m.distance_m < 1e-9, "{m:?}");
    assert!(!m.completed, "{m:?}");
    // Only key 0, where the robot stands, is reached.
    assert_eq!(m.key_images_reached, 1, "{m:?}");
    assert_eq!(m.missed_key_images, vec![1, 2, 3, 4]);
    assert!(m.final_distance_to_last_key_m > 5.0, "{m:?}");
}
