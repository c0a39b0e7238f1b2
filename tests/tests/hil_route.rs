//! A short route on the emulated board (QEMU mps2-an386): the firmware image in the loop
//! completes it within the simulator's bounds for the same scenario and seed, its clock agrees
//! with the loop's, its cost figures are counted, and a second run repeats the first exactly.

mod hil_common;

use vpf_host::hil::{run_hil, HilOptions};
use vpf_host::sim::run::RunOptions;
use vpf_tests::{builtin_world, run_world};

#[test]
fn a_short_route_on_the_emulated_board_stays_within_the_simulators_bounds() {
    let Some(qemu) = hil_common::qemu() else {
        return;
    };
    let world = builtin_world("paper-6.2-rt");
    let keys = 8;
    let sim = run_world(&world, keys, 1).metrics;
    let opts = HilOptions {
        run: RunOptions {
            seed: Some(1),
            max_keys: Some(keys),
            pixel_sigma_px: None,
        },
        qemu,
        cut_host_link_at_us: None,
    };
    let out = run_hil(&world, &opts, &mut |_, _| {}).unwrap_or_else(|e| panic!("{e}"));
    let hil = &out.run.metrics;
    assert!(sim.completed, "the simulator's run must complete: {sim:?}");
    assert!(hil.completed, "on the board: {hil:?}");
    assert_eq!(hil.key_images_reached, keys);
    let ratio = hil.mean_position_error_m / sim.mean_position_error_m;
    assert!(
        (0.8..=1.2).contains(&ratio),
        "mean position error {} m on the board, {} m in the simulator",
        hil.mean_position_error_m,
        sim.mean_position_error_m
    );
    assert!(hil.max_position_error_m <= 1.2 * sim.max_position_error_m + 0.01);
    assert!((hil.duration_s - sim.duration_s).abs() < 0.05 * sim.duration_s);
    let f = &out.figures;
    assert_eq!(
        f.clock_mismatches, 0,
        "the board's clock runs with the loop's"
    );
    assert!(f.ticks as f64 >= sim.duration_s * 100.0 * 0.99);
    assert!(f.running_tick.samples > 1000 && f.running_tick.median > 100);
    assert!(f.measurement_frame_decode.samples > 100);
    assert!(f.image.flash_bytes > 1024 && f.image.static_ram_bytes > 0);
    // The firmware's telemetry, at 10 Hz: its odometry ends at the board's last tick's.
    let telemetry = &out.log.telemetry;
    assert!(
        telemetry.len() as f64 >= sim.duration_s * 10.0 * 0.95,
        "{}",
        telemetry.len()
    );
    let (_, last) = telemetry.last().unwrap_or_else(|| panic!("no telemetry"));
    let last_tick = out.log.ticks.last().unwrap_or_else(|| panic!("no tick"));
    assert!((last.odometry_m - last_tick.report.odometry_m).abs() < 0.05);

    // Deterministic for a seed: a second run gives the same metrics and instruction counts.
    let again = run_hil(&world, &opts, &mut |_, _| {}).unwrap_or_else(|e| panic!("{e}"));
    // The estimator's wall times are the only figures that are not deterministic.
    let json = |m: &vpf_host::sim::metrics::Metrics| {
        let mut m = m.clone();
        m.estimator = m.estimator.without_wall_times();
        vpf_host::sim::metrics::to_json(&m).unwrap_or_else(|e| panic!("{e}"))
    };
    assert_eq!(json(&again.run.metrics), json(hil));
    assert_eq!(again.figures, out.figures);
    assert_eq!(again.log.ticks, out.log.ticks);
}
